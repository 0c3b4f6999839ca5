//! What every scene shares: the model's f64 poses and vectors as glam f32, and the empty
//! scene with the camera, the light and the background.

use glam::{Mat3, Mat4, Vec3};

use crate::model::Pose;
use crate::render::{OrbitCamera, Scene};

use super::super::colors::{BACKGROUND_SRGB, srgb};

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

/// A scene with the camera, the light (over the viewer's shoulder) and the background.
pub fn empty_scene(camera: &OrbitCamera, aspect: f32) -> Scene {
    let [br, bg, bb] = BACKGROUND_SRGB;
    Scene {
        clip_from_world: camera.clip_from_world(aspect),
        eye_position: camera.eye(),
        light_direction: (camera.target() - camera.eye()).normalize_or_zero()
            + Vec3::new(0.3, -0.2, -0.8),
        background: srgb(br, bg, bb, 1.0),
        ..Default::default()
    }
}
