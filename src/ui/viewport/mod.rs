//! The 3D view inside egui, one file a part: `bridge` the renderer behind an
//! `egui_wgpu::CallbackTrait` (egui's `custom3d_wgpu` pattern), `input` the camera and
//! picking, `workbench` the workbench's view and what is drawn over it, `preview` the import
//! wizard's machine-coordinate view.

mod bridge;
mod input;
mod preview;
mod workbench;

pub use bridge::{install_renderer, msaa_by_default};
pub use preview::show_preview;
pub use workbench::show;
