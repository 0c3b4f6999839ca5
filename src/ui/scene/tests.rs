//! The scenes' unit tests: what each picture holds for a given state (colours, counts,
//! places), without a GPU.

use glam::Vec3;

use crate::measurement::PoseId;
use crate::model::{Axes, Pose, Robot};
use crate::render::{OrbitCamera, Scene};

use super::super::colors::{WARNING_SRGB, error_color, leg_color, srgb};
use super::super::state::view::{ErrorShow, OverlayPose, default_magnification, robot_size};
use super::*;

fn sspm() -> Robot {
    crate::sspm_robot()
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
fn the_pivot_marker_sits_at_the_pivot_and_its_cross_follows_the_axes() {
    let robot = sspm();
    let pose = Pose::new(5.0, -3.0, 100.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let pivot = nalgebra::Vector3::new(10.0, 0.0, 20.0);
    let mut base = Scene::default();
    add_pivot(&mut base, &robot, &pose, &pivot, Axes::Base);
    assert_eq!(base.markers.len(), 1);
    // γ = 90°: the platform's x is the base's y, so the pivot is at (5, 7, 120).
    let at = base.markers[0].translation();
    assert!((at - Vec3::new(5.0, 7.0, 120.0)).length() < 1e-4, "{at}");
    let mut tool = Scene::default();
    add_pivot(&mut tool, &robot, &pose, &pivot, Axes::Platform);
    // The first arm is along x: the base's x, or the platform's (the base's y).
    let arm = |s: &Scene| {
        let p = |k: usize| Vec3::from_slice(&s.lines[k].position[..3]);
        (p(1) - p(0)).normalize()
    };
    assert!((arm(&base) - Vec3::X).length() < 1e-5);
    assert!((arm(&tool) - Vec3::Y).length() < 1e-5);
}

#[test]
fn the_grid_follows_the_robot_size() {
    let r = crate::sspm_robot();
    assert_eq!(grid_mm(&r), 10.0, "the demo keeps its 10 mm grid");
    let mut big = r.clone();
    for b in &mut big.base_joints {
        *b *= 4.0;
    }
    assert_eq!(grid_mm(&big), 50.0);
}

#[test]
fn many_poses_draw_their_errors_as_lines_but_the_selected_one_in_full() {
    let r = crate::sspm_robot();
    let cam = OrbitCamera::default();
    let scene_of = |n: usize| {
        let overlay: Vec<OverlayPose> = (0..n)
            .map(|i| {
                let measured = Pose::new(i as f64 * 0.01, 0.0, 101.0, 0.0, 0.0, 0.0);
                let mut before = measured;
                before.position.x -= 0.2;
                OverlayPose {
                    measured,
                    point: false,
                    outlier: false,
                    before: Some(before),
                    after: None,
                }
            })
            .collect();
        build_scene(&SceneInput {
            robot: &r,
            pose: r.home,
            ghost: None,
            overlay: &overlay,
            show: ErrorShow::Before,
            magnification: 100.0,
            scale_max_mm: 0.5,
            selected: Some(0),
            hovered: None,
            camera: &cam,
            aspect: 1.5,
        })
    };
    // The robot's own triads have arrow heads too.
    let robot_cones = scene_of(0).cones.len();
    let few = scene_of(10);
    assert_eq!(few.cones.len() - robot_cones, 10, "an arrow head per error");
    let many = scene_of(DETAIL_LIMIT + 1);
    assert_eq!(
        many.cones.len() - robot_cones,
        1,
        "only the selected pose keeps its arrow"
    );
    // Each other pose: its error (1 line), and every second one its triad (3 lines).
    assert!(many.lines.len() / 2 >= DETAIL_LIMIT + DETAIL_LIMIT / 2 * 3);
    assert!(many.lines.len() / 2 < DETAIL_LIMIT * 3 + 100);
    assert!(many.instance_count() < few.instance_count() + 50);
}

#[test]
fn points_are_drawn_without_triads_and_outliers_are_ringed() {
    let r = sspm();
    let cam = OrbitCamera::default();
    let scene_of = |point: bool, outlier: bool| {
        let measured = Pose::new(1.0, 2.0, 101.0, 0.0, 0.0, 0.0);
        let mut before = measured;
        before.position.x -= 0.2;
        let overlay = [OverlayPose {
            measured,
            before: Some(before),
            after: None,
            point,
            outlier,
        }];
        build_scene(&SceneInput {
            robot: &r,
            pose: r.home,
            ghost: None,
            overlay: &overlay,
            show: ErrorShow::Before,
            magnification: 100.0,
            scale_max_mm: 0.5,
            selected: None,
            hovered: None,
            camera: &cam,
            aspect: 1.5,
        })
    };
    let frame = scene_of(false, false);
    let point = scene_of(true, false);
    // A frame: its measured triad (3 lines) and the predicted one (3); a point: neither,
    // a marker instead, and the same error arrow.
    assert_eq!(frame.lines.len() - point.lines.len(), 2 * 6);
    assert_eq!(point.markers.len(), frame.markers.len() + 1);
    assert_eq!(point.cones.len(), frame.cones.len());
    let ringed = scene_of(true, true);
    assert_eq!(
        ringed.translucent_cylinders.len(),
        point.translucent_cylinders.len() + 1
    );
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
        point: false,
        outlier: false,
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

#[test]
fn the_machine_preview_marks_flagged_and_selected_poses() {
    use crate::cmm::assemble::{LabelMap, assemble};
    use crate::cmm::probing::ProbeSetup;
    use crate::sim::features::probe;
    let r = sspm();
    let data = crate::io::parse_measurements(
        super::super::state::document::DEMO_MEASUREMENTS,
        std::path::Path::new("m.csv"),
        &r,
    )
    .unwrap()
    .measurements;
    let features = probe(&data, &ProbeSetup::default());
    let map = LabelMap::default();
    let ids: Vec<PoseId> = data.iter().map(|m| m.id.clone()).collect();
    let poses = assemble(&features, &map, &ids).unwrap();
    let roles: Vec<_> = features.iter().map(|f| map.classify(f)).collect();
    let n = poses.len();
    let mut flagged = vec![false; n];
    flagged[2] = true;
    let mut used = vec![true; n];
    used[2] = false;
    let cam = OrbitCamera::default();
    let input = McsSceneInput {
        features: &features,
        roles: &roles,
        poses: &poses,
        used: &used,
        flagged: &flagged,
        robot: Some(&r),
        selected: None,
        hovered: None,
        camera: &cam,
        aspect: 1.5,
    };
    let s = build_mcs_scene(&input);
    let [wr, wg, wb] = WARNING_SRGB;
    let warn = srgb(wr, wg, wb, 1.0);
    assert_eq!(s.spheres.len(), 1, "one flagged pose");
    assert_eq!(s.spheres[0].color, warn);
    let origin = v3(&poses[2].1.platform.origin());
    assert!((s.spheres[0].translation() - origin).length() < 1e-3);
    // Every feature is drawn; the table lies below the lowest of them.
    let lowest = features
        .iter()
        .map(|f| f.geometry.location().z as f32)
        .fold(f32::INFINITY, f32::min);
    let (lo, hi) = mcs_bounds(&features, &poses).unwrap();
    assert!(table_grid(lo, hi).z < lowest);
    assert!(s.markers.len() >= features.len());
    let selected = build_mcs_scene(&McsSceneInput {
        selected: Some(5),
        ..input
    });
    assert_eq!(
        selected.spheres.len(),
        2,
        "the flagged and the selected pose"
    );
}

#[test]
fn an_xy_map_becomes_tiles_at_its_height_and_a_tilt_map_none() {
    use crate::analysis::clearance::{ClearanceMap, MapValue, Slice};
    let values: Vec<f64> = (0..9)
        .map(|k| if k == 4 { f64::NAN } else { k as f64 * 1e-3 })
        .collect();
    let mut map = ClearanceMap {
        slice: Slice::Height {
            z_mm: 100.0,
            half_mm: 10.0,
        },
        value: MapValue::WorstPosition,
        n: 3,
        range: [(-10.0, 10.0), (-10.0, 10.0)],
        values,
        singular: 1,
        unreachable: 0,
    };
    let mut s = Scene::default();
    add_map_tiles(&mut s, &map);
    assert_eq!(s.cylinders.len(), 8, "the NaN cell is left out");
    for t in &s.cylinders {
        assert!((t.translation().z - 99.85).abs() < 1e-4);
    }
    assert_eq!(s.cylinders[0].color, error_color(0.0));
    assert_eq!(s.cylinders[7].color, error_color(1.0));
    map.slice = Slice::Tilt { half_rad: 0.1 };
    let mut s = Scene::default();
    add_map_tiles(&mut s, &map);
    assert!(s.cylinders.is_empty());
}
