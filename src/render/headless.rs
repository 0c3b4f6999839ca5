//! Rendering without a window: a device of its own, the same [`Renderer`], and the image
//! read back to RGBA bytes. Used by the rendering tests and by tools that want a picture of
//! the 3D view alone.

use super::gpu::Renderer;
use super::scene::Scene;

/// Why no headless device could be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HeadlessError {
    #[error("no GPU adapter found (a Vulkan driver such as Mesa's lavapipe is needed): {0}")]
    NoAdapter(String),
    #[error("the GPU device could not be created: {0}")]
    NoDevice(String),
    #[error("reading the image back failed: {0}")]
    Readback(String),
}

/// An RGBA8 image, rows top to bottom, sRGB-encoded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbaImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl RgbaImage {
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [
            self.pixels[i],
            self.pixels[i + 1],
            self.pixels[i + 2],
            self.pixels[i + 3],
        ]
    }
}

/// A device and renderer with no window.
pub struct Headless {
    device: wgpu::Device,
    queue: wgpu::Queue,
    renderer: Renderer,
    /// Adapter name and backend, for messages.
    pub adapter: String,
}

impl Headless {
    /// A headless renderer with 4× multisampling.
    pub fn new() -> Result<Self, HeadlessError> {
        Self::with_msaa(true)
    }

    pub fn with_msaa(msaa: bool) -> Result<Self, HeadlessError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::LowPower,
            ..Default::default()
        }))
        .map_err(|e| HeadlessError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("hexcal headless"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| HeadlessError::NoDevice(e.to_string()))?;
        let renderer = Renderer::new(&device, None, msaa);
        Ok(Self {
            device,
            queue,
            renderer,
            adapter: format!("{} ({:?})", info.name, info.backend),
        })
    }

    /// Renders `scene` at `width × height` and reads the image back.
    pub fn render(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
    ) -> Result<RgbaImage, HeadlessError> {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("hexcal headless"),
            });
        self.renderer.render(
            &self.device,
            &self.queue,
            &mut encoder,
            scene,
            [width, height],
        );
        self.finish(encoder, width, height)
    }

    /// Renders shared `content` through `camera`, as the window does, and reads it back.
    pub fn render_shared(
        &mut self,
        content: &std::sync::Arc<Scene>,
        camera: &super::FrameCamera,
        width: u32,
        height: u32,
    ) -> Result<RgbaImage, HeadlessError> {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("hexcal headless shared"),
            });
        self.renderer.render_shared(
            &self.device,
            &self.queue,
            &mut encoder,
            content,
            camera,
            [width, height],
        );
        self.finish(encoder, width, height)
    }

    /// Submits the frame and reads the image back.
    fn finish(
        &mut self,
        encoder: wgpu::CommandEncoder,
        width: u32,
        height: u32,
    ) -> Result<RgbaImage, HeadlessError> {
        self.queue.submit([encoder.finish()]);
        let texture = self
            .renderer
            .resolved_texture()
            .ok_or_else(|| HeadlessError::Readback("no target".into()))?;
        let pixels = read_texture(&self.device, &self.queue, texture, width, height)?;
        Ok(RgbaImage {
            width,
            height,
            pixels,
        })
    }

    /// Frames the renderer actually drew (an unchanged scene is not drawn again).
    pub fn frames_drawn(&self) -> u64 {
        self.renderer.frames_drawn()
    }

    /// Draw calls of the last frame.
    pub fn draw_calls(&self) -> usize {
        self.renderer.draw_calls()
    }
}

/// The bytes of a 4-byte-per-texel texture of `width × height`, rows top to bottom.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, HeadlessError> {
    let unpadded = width * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let padded = unpadded.div_ceil(align) * align;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("hexcal readback"),
        size: u64::from(padded) * u64::from(height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("hexcal readback"),
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| HeadlessError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| HeadlessError::Readback(e.to_string()))?
        .map_err(|e| HeadlessError::Readback(e.to_string()))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| HeadlessError::Readback(e.to_string()))?;
    let mut pixels = Vec::with_capacity((unpadded * height) as usize);
    for row in data.chunks(padded as usize).take(height as usize) {
        pixels.extend_from_slice(&row[..unpadded as usize]);
    }
    drop(data);
    buffer.unmap();
    Ok(pixels)
}
