//! An orbit camera around a target point, z up (the robot's base frame).

use glam::{Mat4, Vec2, Vec3};

/// Orbit camera: looks at `target` from `distance` along the direction given by `yaw`
/// (about z from +x) and `pitch` (above the xy plane).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OrbitCamera {
    pub target: [f32; 3],
    pub distance: f32,
    pub yaw: f32,
    pub pitch: f32,
    /// Vertical field of view (rad).
    pub fov_y: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self::iso(Vec3::new(0.0, 0.0, 50.0), 320.0)
    }
}

impl OrbitCamera {
    const PITCH_LIMIT: f32 = 1.55;

    pub fn iso(target: Vec3, distance: f32) -> Self {
        Self {
            target: target.to_array(),
            distance,
            yaw: -0.9,
            pitch: 0.45,
            fov_y: 0.6,
        }
    }

    pub fn target(&self) -> Vec3 {
        Vec3::from(self.target)
    }

    /// Unit vector from the target toward the eye.
    pub fn back(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(cp * cy, cp * sy, sp)
    }

    pub fn eye(&self) -> Vec3 {
        self.target() + self.back() * self.distance
    }

    fn up(&self) -> Vec3 {
        // Straight down or up the z axis the usual up vector degenerates; use the yaw then.
        if self.pitch.abs() > 1.5 {
            let (sy, cy) = self.yaw.sin_cos();
            -Vec3::new(cy, sy, 0.0) * self.pitch.signum()
        } else {
            Vec3::Z
        }
    }

    pub fn view_from_world(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye(), self.target(), self.up())
    }

    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        let near = (self.distance * 0.01).max(0.05);
        let far = self.distance * 20.0 + 2000.0;
        Mat4::perspective_rh(self.fov_y, aspect.max(1e-3), near, far)
    }

    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_view(aspect) * self.view_from_world()
    }

    /// Rotates by screen-space drag (radians per unit of `delta`).
    pub fn orbit(&mut self, delta: Vec2) {
        self.yaw -= delta.x;
        self.pitch = (self.pitch + delta.y).clamp(-Self::PITCH_LIMIT, Self::PITCH_LIMIT);
    }

    /// Moves the target in the view plane by a drag of `delta` pixels in a view `height`
    /// pixels tall, so the point under the cursor follows it.
    pub fn pan(&mut self, delta: Vec2, height: f32) {
        let world_per_pixel = 2.0 * self.distance * (self.fov_y * 0.5).tan() / height.max(1.0);
        let view = self.view_from_world().inverse();
        let right = view.transform_vector3(Vec3::X);
        let up = view.transform_vector3(Vec3::Y);
        let t = self.target() + (-right * delta.x + up * delta.y) * world_per_pixel;
        self.target = t.to_array();
    }

    /// Zooms by `factor` (< 1 closer) toward the world point `toward`, which stays put
    /// on screen.
    pub fn zoom_toward(&mut self, factor: f32, toward: Option<Vec3>) {
        let factor = factor.clamp(0.2, 5.0);
        let new_distance = (self.distance * factor).clamp(1.0, 50_000.0);
        let actual = new_distance / self.distance;
        if let Some(p) = toward {
            let t = p + (self.target() - p) * actual;
            self.target = t.to_array();
        }
        self.distance = new_distance;
    }

    /// World ray through normalised device coordinates `ndc` (x right, y up, −1..1).
    pub fn ray(&self, ndc: Vec2, aspect: f32) -> (Vec3, Vec3) {
        let inv = self.clip_from_world(aspect).inverse();
        let near = inv.project_point3(ndc.extend(0.0));
        let far = inv.project_point3(ndc.extend(1.0));
        (near, (far - near).normalize_or_zero())
    }

    /// Frames a bounding sphere so it fills the view.
    pub fn fit(&mut self, center: Vec3, radius: f32, aspect: f32) {
        let half_v = self.fov_y * 0.5;
        let half_h = (half_v.tan() * aspect.max(0.1)).atan();
        let half = half_v.min(half_h);
        self.target = center.to_array();
        self.distance = (radius.max(1.0) / half.sin()) * 1.05;
    }

    pub fn preset(&mut self, preset: ViewPreset) {
        let (yaw, pitch) = match preset {
            ViewPreset::Iso => (-0.9, 0.45),
            ViewPreset::Top => (-std::f32::consts::FRAC_PI_2, Self::PITCH_LIMIT),
            ViewPreset::Front => (-std::f32::consts::FRAC_PI_2, 0.0),
            ViewPreset::Side => (0.0, 0.0),
        };
        self.yaw = yaw;
        self.pitch = pitch;
    }
}

/// Standard view directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewPreset {
    Iso,
    Top,
    Front,
    Side,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoom_toward_keeps_the_point_on_screen() {
        let mut c = OrbitCamera::default();
        let p = Vec3::new(30.0, -10.0, 40.0);
        let before = c.clip_from_world(1.5).project_point3(p);
        c.zoom_toward(0.7, Some(p));
        let after = c.clip_from_world(1.5).project_point3(p);
        assert!((before.truncate() - after.truncate()).length() < 1e-4);
    }

    #[test]
    fn the_ray_through_the_centre_hits_the_target() {
        let c = OrbitCamera::default();
        let (o, d) = c.ray(Vec2::ZERO, 1.3);
        let to_target = (c.target() - o).normalize();
        assert!(d.dot(to_target) > 0.99999);
    }
}
