//! The one bridge to the renderer, after egui's `custom3d_wgpu`: the [`Renderer`] created
//! once at start-up and kept in egui-wgpu's `callback_resources`, and the callback that
//! carries each frame's [`Scene`] to it.

use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu;

use crate::render::{FrameCamera, Renderer, Scene};

/// Whether 4× multisampling is the sensible default on this adapter: yes on a GPU; no on
/// a software rasteriser (lavapipe, llvmpipe), where it triples the 3D view's cost.
pub fn msaa_by_default(render_state: &egui_wgpu::RenderState) -> bool {
    render_state.adapter.get_info().device_type != wgpu::DeviceType::Cpu
}

/// Registers the renderer in egui-wgpu's callback resources. Call at start-up, and again
/// only when the anti-aliasing setting changes (it rebuilds the pipelines).
pub fn install_renderer(render_state: &egui_wgpu::RenderState, msaa: bool) {
    let renderer = Renderer::new(&render_state.device, Some(render_state.target_format), msaa);
    render_state
        .renderer
        .write()
        .callback_resources
        .insert(renderer);
}

/// One frame's drawing request: plain data, uploaded in `prepare`, drawn in `paint`. The
/// content is shared between frames until the state it shows changes; only the camera is
/// per frame.
struct ViewCallback {
    content: Arc<Scene>,
    camera: FrameCamera,
    size_px: [u32; 2],
}

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(renderer) = resources.get_mut::<Renderer>() {
            renderer.render_shared(
                device,
                queue,
                encoder,
                &self.content,
                &self.camera,
                self.size_px,
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = resources.get::<Renderer>() {
            renderer.blit(pass);
        }
    }
}

/// Hands a one-off scene to the renderer (or says why it cannot).
pub(super) fn paint_scene(ui: &mut egui::Ui, rect: egui::Rect, scene: Scene, gpu: bool) {
    let camera = FrameCamera::of(&scene);
    paint_shared(ui, rect, Arc::new(scene), camera, gpu);
}

/// Hands the content and this frame's camera to the renderer through the paint callback
/// (or says why it cannot).
pub(super) fn paint_shared(
    ui: &mut egui::Ui,
    rect: egui::Rect,
    content: Arc<Scene>,
    camera: FrameCamera,
    gpu: bool,
) {
    let ppp = ui.ctx().pixels_per_point();
    let size_px = [
        (rect.width() * ppp).round().max(1.0) as u32,
        (rect.height() * ppp).round().max(1.0) as u32,
    ];
    if gpu {
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            ViewCallback {
                content,
                camera,
                size_px,
            },
        ));
    } else {
        ui.painter()
            .rect_filled(rect, 0.0, egui::Color32::from_rgb(30, 33, 38));
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "3D view needs the wgpu renderer",
            egui::FontId::proportional(14.0),
            egui::Color32::GRAY,
        );
    }
}
