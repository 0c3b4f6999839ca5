//! The 3D renderer: wgpu pipelines, meshes and buffers that draw a [`Scene`] of instanced
//! spheres, cylinders, cones and lines into an offscreen, multisampled target.
//!
//! It knows nothing of egui (rerun's `re_renderer` is the model): the window hands it plain
//! data each frame and blits the result into its own render pass, and the headless tests
//! and screenshots read the same target back. Everything here is glam `f32`; transforms are
//! named `world_from_object`. GPU structs are `#[repr(C)]` with explicit padding.

pub mod camera;
mod gpu;
pub mod headless;
pub mod mesh;
pub mod scene;

pub use camera::OrbitCamera;
pub use gpu::{COLOR_FORMAT, DEPTH_FORMAT, MSAA_SAMPLES, Renderer};
pub use scene::{FrameCamera, Instance, LineVertex, Scene, Shape};

/// WGSL sources of every pipeline, by file name (validated by naga in the tests).
pub const SHADERS: [(&str, &str); 3] = [
    ("mesh.wgsl", include_str!("../../shaders/mesh.wgsl")),
    ("line.wgsl", include_str!("../../shaders/line.wgsl")),
    ("blit.wgsl", include_str!("../../shaders/blit.wgsl")),
];
