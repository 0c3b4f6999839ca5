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
mod pipelines;
pub mod scene;
mod shaders;

pub use camera::OrbitCamera;
pub use gpu::{MSAA_SAMPLES, Renderer};
pub use pipelines::{COLOR_FORMAT, DEPTH_FORMAT};
pub use scene::{FrameCamera, Instance, LineVertex, Scene, Shape};
pub use shaders::SHADERS;
