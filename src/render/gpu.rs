//! The wgpu side: pipelines, meshes and buffers, created once; per frame only uploads.
//!
//! A frame is drawn into an offscreen multisampled colour target with a depth buffer, then
//! resolved into a single-sample texture that the window blits into its own pass and the
//! tests read back. Targets are re-created only when the viewport's size changes and the
//! instance buffer only when it must grow (doubling), so nothing is re-created per frame.

use std::collections::HashMap;
use std::sync::Arc;

use super::pipelines::{self, COLOR_FORMAT, DEPTH_FORMAT, FrameUniforms, GpuMesh};
use super::scene::{FrameCamera, Instance, Scene, Shape};

/// Samples per pixel when multisampling is on (4 is the count every adapter supports).
pub const MSAA_SAMPLES: u32 = 4;

struct Targets {
    size: [u32; 2],
    /// The multisampled colour target, absent when rendering one sample per pixel.
    msaa: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    blit_bind_group: Option<wgpu::BindGroup>,
}

/// A growable GPU buffer: recreated only when the data outgrows it.
struct GrowBuffer {
    buffer: wgpu::Buffer,
    capacity: u64,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl GrowBuffer {
    fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages) -> Self {
        let capacity = 64 * 1024;
        Self {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: capacity,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            capacity,
            usage,
            label,
        }
    }

    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        let needed = bytes.len() as u64;
        if needed > self.capacity {
            self.capacity = needed.next_power_of_two();
            self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: self.capacity,
                usage: self.usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
    }
}

/// Draw ranges of the last uploaded scene.
#[derive(Default, Clone)]
struct Batches {
    shapes: Vec<(Shape, u32, u32)>,
    translucent: Option<(u32, u32)>,
    line_vertices: u32,
    background: [f32; 4],
}

/// The renderer's GPU state. Create once; call [`Renderer::render`] each frame.
pub struct Renderer {
    samples: u32,
    mesh_pipeline: wgpu::RenderPipeline,
    translucent_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    blit_pipeline: Option<wgpu::RenderPipeline>,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    uniforms: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    meshes: HashMap<Shape, GpuMesh>,
    instances: GrowBuffer,
    lines: GrowBuffer,
    targets: Option<Targets>,
    batches: Batches,
    /// The scene in the target now: an unchanged frame is not drawn again.
    last_scene: Option<Scene>,
    /// The shared content and camera last drawn by `render_shared`.
    last_shared: Option<Arc<Scene>>,
    last_camera: Option<FrameCamera>,
    /// Frames actually drawn, for tests and diagnostics.
    frames_drawn: u64,
}

impl Renderer {
    /// Builds pipelines and meshes. `output_format` is the format of the pass the image is
    /// blitted into (the window's), or `None` when it is only read back; `msaa` turns 4×
    /// multisampling on.
    pub fn new(
        device: &wgpu::Device,
        output_format: Option<wgpu::TextureFormat>,
        msaa: bool,
    ) -> Self {
        let samples = if msaa { MSAA_SAMPLES } else { 1 };
        let frame = pipelines::frame_binding(device);
        let scene = pipelines::scene_pipelines(device, &frame.layout, samples);
        let blit_layout = pipelines::blit_layout(device);
        let blit_pipeline =
            output_format.map(|format| pipelines::blit_pipeline(device, &blit_layout, format));
        Self {
            samples,
            mesh_pipeline: scene.mesh,
            translucent_pipeline: scene.translucent,
            line_pipeline: scene.line,
            blit_pipeline,
            blit_layout,
            sampler: pipelines::blit_sampler(device),
            uniforms: frame.uniforms,
            frame_bind_group: frame.bind_group,
            meshes: pipelines::meshes(device),
            instances: GrowBuffer::new(device, "hexcal instances", wgpu::BufferUsages::VERTEX),
            lines: GrowBuffer::new(device, "hexcal lines", wgpu::BufferUsages::VERTEX),
            targets: None,
            batches: Batches::default(),
            last_scene: None,
            last_shared: None,
            last_camera: None,
            frames_drawn: 0,
        }
    }

    fn ensure_targets(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        let size = [size[0].clamp(1, 8192), size[1].clamp(1, 8192)];
        if self.targets.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        };
        let texture = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let msaa = (self.samples > 1).then(|| {
            texture(
                "hexcal msaa colour",
                COLOR_FORMAT,
                self.samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
        });
        let depth = texture(
            "hexcal depth",
            DEPTH_FORMAT,
            self.samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let resolved = texture(
            "hexcal resolved colour",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let resolved_view = resolved.create_view(&Default::default());
        let blit_bind_group = self.blit_pipeline.as_ref().map(|_| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("hexcal blit"),
                layout: &self.blit_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&resolved_view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&self.sampler),
                    },
                ],
            })
        });
        self.targets = Some(Targets {
            size,
            msaa: msaa.map(|m| m.create_view(&Default::default())),
            depth: depth.create_view(&Default::default()),
            resolved,
            resolved_view,
            blit_bind_group,
        });
    }

    /// Uploads `scene` and records its drawing into the offscreen target of `size` pixels.
    /// An unchanged scene (compared whole) is not drawn again.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        size: [u32; 2],
    ) {
        let resized = self.ensure_size(device, size);
        // Most frames of a workbench change nothing in 3D (a hovered button, a tooltip):
        // keep the image instead of drawing it again.
        if !resized && self.last_scene.as_ref() == Some(scene) {
            return;
        }
        self.last_scene = Some(scene.clone());
        self.last_shared = None;
        self.upload(device, queue, scene);
        self.write_camera(queue, &FrameCamera::of(scene));
        self.draw(encoder);
    }

    /// Draws `content` (its instances and lines; its camera fields are ignored) seen
    /// through `camera`. The content is uploaded only when it is another `Arc` than last
    /// time, so orbiting the camera over 100,000 measured poses costs a uniform write, not
    /// a copy of every instance; nothing is drawn when neither changed.
    pub fn render_shared(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        content: &Arc<Scene>,
        camera: &FrameCamera,
        size: [u32; 2],
    ) {
        let resized = self.ensure_size(device, size);
        let same_content = self
            .last_shared
            .as_ref()
            .is_some_and(|c| Arc::ptr_eq(c, content));
        let same_camera = self.last_camera.as_ref() == Some(camera);
        if !resized && same_content && same_camera {
            return;
        }
        if !same_content {
            self.upload(device, queue, content);
            self.last_shared = Some(content.clone());
            self.last_scene = None;
        }
        self.write_camera(queue, camera);
        self.draw(encoder);
    }

    /// Makes the targets `size`; true when they were (re)made.
    fn ensure_size(&mut self, device: &wgpu::Device, size: [u32; 2]) -> bool {
        let wanted = [size[0].clamp(1, 8192), size[1].clamp(1, 8192)];
        let resized = self.targets.as_ref().is_none_or(|t| t.size != wanted);
        self.ensure_targets(device, size);
        resized
    }

    fn write_camera(&mut self, queue: &wgpu::Queue, camera: &FrameCamera) {
        let uniforms = FrameUniforms {
            clip_from_world: camera.clip_from_world.to_cols_array_2d(),
            eye_position: camera.eye_position.extend(1.0).to_array(),
            light_direction: camera.light_direction.extend(0.0).to_array(),
        };
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));
        self.last_camera = Some(*camera);
    }

    fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) {
        // One buffer for every shape's instances, each shape a contiguous range.
        let mut all: Vec<Instance> = Vec::with_capacity(scene.instance_count());
        let mut shapes = Vec::new();
        for shape in Shape::ALL {
            let list = scene.instances(shape);
            if !list.is_empty() {
                let start = all.len() as u32;
                all.extend_from_slice(list);
                shapes.push((shape, start, all.len() as u32));
            }
        }
        let translucent = (!scene.translucent_cylinders.is_empty()).then(|| {
            let start = all.len() as u32;
            all.extend_from_slice(&scene.translucent_cylinders);
            (start, all.len() as u32)
        });
        self.instances
            .write(device, queue, bytemuck::cast_slice(&all));
        self.lines
            .write(device, queue, bytemuck::cast_slice(&scene.lines));
        self.batches = Batches {
            shapes,
            translucent,
            line_vertices: scene.lines.len() as u32,
            background: scene.background,
        };
    }

    fn draw(&mut self, encoder: &mut wgpu::CommandEncoder) {
        self.frames_drawn += 1;
        let Some(t) = &self.targets else { return };
        let [r, g, b, a] = self.batches.background.map(f64::from);
        // Multisampled: draw into the MSAA target and resolve; otherwise draw directly.
        let (view, resolve_target, store) = match &t.msaa {
            Some(msaa) => (msaa, Some(&t.resolved_view), wgpu::StoreOp::Discard),
            None => (&t.resolved_view, None, wgpu::StoreOp::Store),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("hexcal 3d"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                    store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &t.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.frame_bind_group, &[]);
        if self.batches.line_vertices > 0 {
            pass.set_pipeline(&self.line_pipeline);
            pass.set_vertex_buffer(0, self.lines.buffer.slice(..));
            pass.draw(0..self.batches.line_vertices, 0..1);
        }
        pass.set_pipeline(&self.mesh_pipeline);
        pass.set_vertex_buffer(1, self.instances.buffer.slice(..));
        for &(shape, start, end) in &self.batches.shapes {
            if let Some(mesh) = self.meshes.get(&shape) {
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.index_count, 0, start..end);
            }
        }
        if let (Some((start, end)), Some(mesh)) =
            (self.batches.translucent, self.meshes.get(&Shape::Cylinder))
        {
            pass.set_pipeline(&self.translucent_pipeline);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, start..end);
        }
    }

    /// Draws the last rendered image over the current viewport of `pass` (the window's).
    pub fn blit(&self, pass: &mut wgpu::RenderPass<'_>) {
        let (Some(pipeline), Some(bind_group)) = (
            &self.blit_pipeline,
            self.targets
                .as_ref()
                .and_then(|t| t.blit_bind_group.as_ref()),
        ) else {
            return;
        };
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, bind_group, &[]);
        pass.draw(0..3, 0..1);
    }

    /// The resolved texture of the last frame, for reading back.
    pub fn resolved_texture(&self) -> Option<&wgpu::Texture> {
        self.targets.as_ref().map(|t| &t.resolved)
    }

    /// Frames drawn so far (unchanged frames are skipped).
    pub fn frames_drawn(&self) -> u64 {
        self.frames_drawn
    }

    /// Whether this renderer multisamples (4×).
    pub fn msaa(&self) -> bool {
        self.samples > 1
    }

    /// Number of instanced draw calls the last frame issued (one per non-empty shape).
    pub fn draw_calls(&self) -> usize {
        self.batches.shapes.len()
            + usize::from(self.batches.translucent.is_some())
            + usize::from(self.batches.line_vertices > 0)
    }
}
