//! Builds the renderer's [`Scene`] from the model: the one place where the core's nalgebra
//! f64 becomes glam f32. Knows the look of things (colours, sizes), not how they are drawn.

use glam::{Mat3, Mat4, Vec3};

use crate::model::{LEGS, Pose, Robot};
use crate::render::{Instance, OrbitCamera, Scene};

/// Linear RGBA from sRGB bytes.
pub fn srgb(r: u8, g: u8, b: u8, a: f32) -> [f32; 4] {
    let lin = |c: u8| {
        let c = f32::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    [lin(r), lin(g), lin(b), a]
}

/// Colour of a leg at or beyond its stroke limit.
pub const WARNING_SRGB: [u8; 3] = [230, 40, 40];
pub const BACKGROUND_SRGB: [u8; 3] = [30, 33, 38];

/// `world_from_platform` of a pose as a glam matrix (world = the base frame).
pub fn world_from_pose(pose: &Pose) -> Mat4 {
    let r = pose.rotation();
    let col = |j: usize| Vec3::new(r[(0, j)] as f32, r[(1, j)] as f32, r[(2, j)] as f32);
    let m = Mat3::from_cols(col(0), col(1), col(2));
    Mat4::from_cols(
        m.x_axis.extend(0.0),
        m.y_axis.extend(0.0),
        m.z_axis.extend(0.0),
        v3(&pose.position).extend(1.0),
    )
}

pub fn v3(v: &nalgebra::Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Where each leg's length sits in its stroke: 0 at `leg_min`, 1 at `leg_max`.
pub fn stroke_fraction(robot: &Robot, length: f64) -> f64 {
    (length - robot.leg_min) / (robot.leg_max - robot.leg_min)
}

/// Leg colour by stroke use: steel blue in the middle, amber near a limit, the warning red
/// at or beyond one.
pub fn leg_color(fraction: f64) -> [f32; 4] {
    // At a limit counts as beyond it: the leg cannot move further that way.
    if !(fraction > 0.0 && fraction < 1.0) {
        let [r, g, b] = WARNING_SRGB;
        return srgb(r, g, b, 1.0);
    }
    let edge = (((fraction - 0.5).abs() * 2.0 - 0.7) / 0.3).clamp(0.0, 1.0) as f32;
    let calm = srgb(90, 140, 190, 1.0);
    let near = srgb(235, 170, 40, 1.0);
    std::array::from_fn(|i| calm[i] + (near[i] - calm[i]) * edge)
}

/// Error colour scale (a short viridis): 0 → dark blue, 1 → yellow.
pub fn error_color(t: f32) -> [f32; 4] {
    const STOPS: [[u8; 3]; 5] = [
        [68, 1, 84],
        [59, 82, 139],
        [33, 145, 140],
        [94, 201, 98],
        [253, 231, 37],
    ];
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f32;
    let a = STOPS[i];
    let b = STOPS[i + 1];
    let mix = |k: usize| (f32::from(a[k]) + (f32::from(b[k]) - f32::from(a[k])) * f) as u8;
    srgb(mix(0), mix(1), mix(2), 1.0)
}

/// Which error vectors to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ErrorShow {
    Before,
    #[default]
    After,
    Both,
}

/// One measured pose as drawn: the measured frame and the models' predictions.
#[derive(Debug, Clone, Copy)]
pub struct OverlayPose {
    pub measured: Pose,
    /// Nominal model's pose for the commanded legs.
    pub before: Option<Pose>,
    /// Calibrated model's pose for the commanded legs.
    pub after: Option<Pose>,
}

/// Everything the 3D view shows this frame.
pub struct SceneInput<'a> {
    /// The model being jogged and its pose.
    pub robot: &'a Robot,
    pub pose: Pose,
    /// The other model at the same commanded legs, drawn as a wireframe.
    pub ghost: Option<(&'a Robot, Pose)>,
    pub overlay: &'a [OverlayPose],
    pub show: ErrorShow,
    pub magnification: f32,
    /// Error (mm) that maps to the top of the colour scale.
    pub scale_max_mm: f32,
    pub selected: Option<usize>,
    pub hovered: Option<usize>,
    pub camera: &'a OrbitCamera,
    pub aspect: f32,
}

/// Spacing of the ground grid (mm).
pub const GRID_MM: f32 = 10.0;

/// A rough size of the robot (mm): the base diameter.
pub fn robot_size(robot: &Robot) -> f32 {
    (robot.base_radius() * 2.0).max(1.0) as f32
}

/// Magnification that makes the largest error about a sixth of the robot, rounded to the
/// nearest 1, 2 or 5 times a power of ten.
pub fn default_magnification(robot: &Robot, largest_error_mm: f64) -> f32 {
    if largest_error_mm <= 0.0 || !largest_error_mm.is_finite() {
        return 100.0;
    }
    let raw = f64::from(robot_size(robot)) / 6.0 / largest_error_mm;
    // The 1-2-5 value nearest on a log scale.
    let p = 10f64.powf(raw.log10().floor());
    let nice = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .min_by(|a, b| {
            let d = |m: f64| ((m * p) / raw).ln().abs();
            d(*a).total_cmp(&d(*b))
        })
        .unwrap_or(1.0);
    (nice * p).clamp(1.0, 10_000.0) as f32
}

pub fn build_scene(input: &SceneInput<'_>) -> Scene {
    let [br, bg, bb] = BACKGROUND_SRGB;
    let mut s = Scene {
        clip_from_world: input.camera.clip_from_world(input.aspect),
        eye_position: input.camera.eye(),
        light_direction: (input.camera.target() - input.camera.eye()).normalize_or_zero()
            + Vec3::new(0.3, -0.2, -0.8),
        background: srgb(br, bg, bb, 1.0),
        ..Default::default()
    };
    let robot = input.robot;
    let size = robot_size(robot);
    let base_z = robot
        .base_joints
        .iter()
        .map(|b| b.z as f32)
        .fold(f32::INFINITY, f32::min);

    // Ground grid just under the base plate.
    let grid_z = base_z - 6.0;
    let half = (size * 1.25 / GRID_MM).ceil() * GRID_MM;
    let minor = srgb(70, 75, 82, 1.0);
    let major = srgb(105, 110, 118, 1.0);
    let n = (half / GRID_MM) as i32;
    for i in -n..=n {
        let t = i as f32 * GRID_MM;
        let c = if i % 5 == 0 { major } else { minor };
        s.line(Vec3::new(t, -half, grid_z), Vec3::new(t, half, grid_z), c);
        s.line(Vec3::new(-half, t, grid_z), Vec3::new(half, t, grid_z), c);
    }

    // Base plate and its frame.
    let plate = srgb(120, 124, 130, 1.0);
    let base_r = robot.base_radius() as f32 + 10.0;
    s.cylinders.extend(Instance::along(
        Vec3::new(0.0, 0.0, base_z - 5.0),
        Vec3::new(0.0, 0.0, base_z - 1.0),
        base_r,
        plate,
    ));
    s.triad(Mat4::IDENTITY, size * 0.22, size * 0.006, 1.0);

    // Platform, legs, joints.
    let world_from_platform = world_from_pose(&input.pose);
    let plat_r = robot.platform_radius() as f32 + 7.0;
    let p0 = world_from_platform.transform_point3(Vec3::new(0.0, 0.0, 1.0));
    let p1 = world_from_platform.transform_point3(Vec3::new(0.0, 0.0, 5.0));
    // With measurements on show the plate would hide the frames near it: see through it.
    let plate_alpha = if input.overlay.is_empty() { 1.0 } else { 0.35 };
    let plate = Instance::along(p0, p1, plat_r, srgb(150, 154, 160, plate_alpha));
    if plate_alpha < 1.0 {
        s.translucent_cylinders.extend(plate);
    } else {
        s.cylinders.extend(plate);
    }
    s.triad(world_from_platform, size * 0.16, size * 0.005, 1.0);
    let legs = robot.leg_vectors(&input.pose);
    let joint = srgb(200, 200, 205, 1.0);
    let leg_r = size * 0.018;
    for (i, c) in legs.iter().enumerate() {
        let b = v3(&robot.base_joints[i]);
        let a = b + v3(c);
        let color = leg_color(stroke_fraction(robot, c.norm()));
        s.cylinders.extend(Instance::along(b, a, leg_r, color));
        s.spheres.push(Instance::sphere(b, leg_r * 1.7, joint));
        s.spheres.push(Instance::sphere(a, leg_r * 1.7, joint));
    }

    // The other model as a wireframe.
    if let Some((ghost, pose)) = &input.ghost {
        let c = srgb(190, 210, 255, 1.0);
        let g = world_from_pose(pose);
        let corners: Vec<Vec3> = ghost
            .platform_joints
            .iter()
            .map(|a| g.transform_point3(v3(a)))
            .collect();
        for i in 0..LEGS {
            s.line(v3(&ghost.base_joints[i]), corners[i], c);
            s.line(corners[i], corners[(i + 1) % LEGS], c);
        }
    }

    // Measured frames, predictions and magnified error vectors.
    let k = input.magnification;
    let triad_len = size * 0.06;
    let thin = size * 0.005;
    let scale = input.scale_max_mm.max(1e-9);
    for (j, o) in input.overlay.iter().enumerate() {
        let measured = world_from_pose(&o.measured);
        let pm = v3(&o.measured.position);
        let emphasis: f32 = if Some(j) == input.selected {
            2.2
        } else if Some(j) == input.hovered {
            1.6
        } else {
            1.0
        };
        s.line_triad(measured, triad_len * emphasis.min(1.6));
        let mut predicted = |model: &Option<Pose>, draw: bool| {
            let Some(model) = model else { return };
            if !draw {
                return;
            }
            let error = pm - v3(&model.position);
            let at = pm - error * k;
            let color = error_color(error.length() / scale);
            // The predicted frame, moved with the magnified error so it sits at the arrow's
            // tail, in dimmed axis colours.
            let frame = world_from_pose(model);
            let shifted = Mat4::from_translation(at - frame.transform_point3(Vec3::ZERO)) * frame;
            let o = shifted.transform_point3(Vec3::ZERO);
            for (axis, c) in [
                (Vec3::X, srgb(150, 90, 80, 1.0)),
                (Vec3::Y, srgb(90, 140, 90, 1.0)),
                (Vec3::Z, srgb(90, 110, 160, 1.0)),
            ] {
                s.line(o, shifted.transform_point3(axis * triad_len * 0.7), c);
            }
            s.markers
                .push(Instance::sphere(at, thin * 1.8 * emphasis, color));
            s.arrow(at, pm, thin * 1.2 * emphasis, color);
        };
        predicted(
            &o.before,
            matches!(input.show, ErrorShow::Before | ErrorShow::Both),
        );
        predicted(
            &o.after,
            matches!(input.show, ErrorShow::After | ErrorShow::Both),
        );
        if Some(j) == input.selected {
            s.spheres
                .push(Instance::sphere(pm, thin * 5.0, srgb(255, 210, 60, 1.0)));
        }
    }
    s
}

/// Centre and radius of a sphere around the robot and the measured poses.
pub fn scene_bounds(robot: &Robot, pose: &Pose, overlay: &[OverlayPose]) -> (Vec3, f32) {
    let mut pts: Vec<Vec3> = robot.base_joints.iter().map(v3).collect();
    let w = world_from_pose(pose);
    pts.extend(
        robot
            .platform_joints
            .iter()
            .map(|a| w.transform_point3(v3(a))),
    );
    pts.extend(overlay.iter().map(|o| v3(&o.measured.position)));
    let (lo, hi) = pts.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let center = (lo + hi) * 0.5;
    let radius = pts
        .iter()
        .map(|p| (*p - center).length())
        .fold(0.0, f32::max);
    (center, radius + 10.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sspm() -> Robot {
        crate::io::parse_robot(
            super::super::workbench::DEMO_ROBOT,
            std::path::Path::new("sspm.toml"),
        )
        .unwrap()
        .robot
    }

    #[test]
    fn magnification_makes_the_largest_arrow_about_a_sixth_of_the_robot() {
        let r = sspm();
        for err in [0.002, 0.007, 0.2, 0.35, 3.0] {
            let m = default_magnification(&r, err);
            let arrow = f64::from(m) * err;
            let sixth = f64::from(robot_size(&r)) / 6.0;
            assert!(
                (arrow / sixth) > 0.45 && (arrow / sixth) < 2.2,
                "error {err} mm: ×{m} gives {arrow:.1} mm against {sixth:.1} mm"
            );
        }
        assert_eq!(default_magnification(&r, 0.35), 50.0);
        // The control stops at ×10 000.
        assert_eq!(default_magnification(&r, 1e-5), 10_000.0);
    }

    #[test]
    fn legs_at_or_beyond_a_limit_take_the_warning_colour() {
        let [r, g, b] = WARNING_SRGB;
        let warn = srgb(r, g, b, 1.0);
        assert_eq!(leg_color(1.0), warn);
        assert_eq!(leg_color(1.2), warn);
        assert_eq!(leg_color(0.0), warn);
        assert_eq!(leg_color(-0.1), warn);
        assert_ne!(leg_color(0.5), warn);
        assert_ne!(leg_color(0.97), warn);
    }

    #[test]
    fn the_scene_has_the_robot_and_an_arrow_per_error() {
        let r = sspm();
        let cam = OrbitCamera::default();
        let measured = Pose::new(1.0, 2.0, 101.0, 0.0, 0.0, 0.0);
        let mut before = measured;
        before.position.x -= 0.2;
        let overlay = [OverlayPose {
            measured,
            before: Some(before),
            after: None,
        }];
        let input = SceneInput {
            robot: &r,
            pose: r.home,
            ghost: None,
            overlay: &overlay,
            show: ErrorShow::Both,
            magnification: 100.0,
            scale_max_mm: 0.5,
            selected: None,
            hovered: None,
            camera: &cam,
            aspect: 1.5,
        };
        let s = build_scene(&input);
        // 12 joints, and a marker at the predicted position.
        assert_eq!(s.spheres.len(), 12);
        assert_eq!(s.markers.len(), 1);
        // Base triad (3) and platform triad (3) shafts, 6 legs, base plate, one error shaft.
        assert_eq!(s.cylinders.len(), 3 + 3 + 6 + 1 + 1);
        assert_eq!(s.translucent_cylinders.len(), 1, "the platform plate");
        // The error arrow starts 100 × 0.2 mm = 20 mm before the measured point.
        let start = s.markers[0].translation();
        assert!((start - Vec3::new(1.0 - 20.0, 2.0, 101.0)).length() < 1e-3);
    }
}
