//! The GPU objects a [`Renderer`](super::Renderer) makes once: the frame's uniforms and
//! their bind group, the mesh, translucent and line pipelines of the 3D pass, the blit that
//! draws the resolved image into the window's pass, and the meshes of the instanced shapes.
//! Each is one step of `Renderer::new`.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::mesh::{Vertex, mesh_for};
use super::scene::{Instance, LineVertex, Shape};
use super::shaders::SHADERS;

/// Colour format of the offscreen target (stored sRGB-encoded, blended in linear).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Uniforms shared by the mesh and line shaders. 96 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(super) struct FrameUniforms {
    pub(super) clip_from_world: [[f32; 4]; 4],
    pub(super) eye_position: [f32; 4],
    pub(super) light_direction: [f32; 4],
}

/// A shape's mesh on the GPU.
pub(super) struct GpuMesh {
    pub(super) vertices: wgpu::Buffer,
    pub(super) indices: wgpu::Buffer,
    pub(super) index_count: u32,
}

/// The frame's uniform buffer, its bind group and the 3D pass's pipeline layout.
pub(super) struct FrameBinding {
    pub uniforms: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
    pub layout: wgpu::PipelineLayout,
}

pub(super) fn frame_binding(device: &wgpu::Device) -> FrameBinding {
    let frame_layout =
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("hexcal frame"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<FrameUniforms>() as u64
                    ),
                },
                count: None,
            }],
        });
    let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("hexcal frame uniforms"),
        size: std::mem::size_of::<FrameUniforms>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("hexcal frame"),
        layout: &frame_layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniforms.as_entire_binding(),
        }],
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("hexcal 3d"),
        bind_group_layouts: &[Some(&frame_layout)],
        immediate_size: 0,
    });

    FrameBinding {
        uniforms,
        bind_group: frame_bind_group,
        layout,
    }
}

/// The 3D pass's pipelines: opaque meshes, translucent meshes and lines.
pub(super) struct ScenePipelines {
    pub mesh: wgpu::RenderPipeline,
    pub translucent: wgpu::RenderPipeline,
    pub line: wgpu::RenderPipeline,
}

pub(super) fn scene_pipelines(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    samples: u32,
) -> ScenePipelines {
    let depth = Some(wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Less),
        stencil: wgpu::StencilState::default(),
        bias: wgpu::DepthBiasState::default(),
    });
    let multisample = wgpu::MultisampleState {
        count: samples,
        mask: !0,
        alpha_to_coverage_enabled: false,
    };
    // Opaque geometry replaces; only the translucent pass blends. A software
    // rasteriser pays for blending on every sample, so this matters there.
    let color_target = [Some(wgpu::ColorTargetState {
        format: COLOR_FORMAT,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })];
    let blended_target = [Some(wgpu::ColorTargetState {
        format: COLOR_FORMAT,
        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
        write_mask: wgpu::ColorWrites::ALL,
    })];

    let mesh_module = shader(device, "mesh.wgsl");
    let mesh_buffers = [
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Instance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![
                2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
            ],
        }),
    ];
    // Opaque and translucent meshes differ only in blending and depth writes.
    let mesh_pipeline_with = |label, targets: &[Option<wgpu::ColorTargetState>], write| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module: &mesh_module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &mesh_buffers,
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: depth.clone().map(|d| wgpu::DepthStencilState {
                depth_write_enabled: Some(write),
                ..d
            }),
            multisample,
            fragment: Some(wgpu::FragmentState {
                module: &mesh_module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets,
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let mesh_pipeline = mesh_pipeline_with("hexcal meshes", &color_target, true);
    let translucent_pipeline =
        mesh_pipeline_with("hexcal translucent meshes", &blended_target, false);

    let line_module = shader(device, "line.wgsl");
    let line_buffers = [Some(wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<LineVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4],
    })];
    let line_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("hexcal lines"),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: &line_module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &line_buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::LineList,
            ..Default::default()
        },
        depth_stencil: depth,
        multisample,
        fragment: Some(wgpu::FragmentState {
            module: &line_module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &color_target,
        }),
        multiview_mask: None,
        cache: None,
    });

    ScenePipelines {
        mesh: mesh_pipeline,
        translucent: translucent_pipeline,
        line: line_pipeline,
    }
}

/// The bind group layout of the blit: the resolved image and its sampler.
pub(super) fn blit_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("hexcal blit"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}

/// The blit into a pass of `format` (the window's), converting to sRGB where that format
/// does not, and its sampler.
pub(super) fn blit_pipeline(
    device: &wgpu::Device,
    blit_layout: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    let module = shader(device, "blit.wgsl");
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("hexcal blit"),
        bind_group_layouts: &[Some(blit_layout)],
        immediate_size: 0,
    });
    let entry = if format.is_srgb() {
        "fs_to_srgb_target"
    } else {
        "fs_to_linear_target"
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("hexcal blit"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

pub(super) fn blit_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("hexcal blit"),
        mag_filter: wgpu::FilterMode::Nearest,
        min_filter: wgpu::FilterMode::Nearest,
        ..Default::default()
    })
}

/// One vertex and index buffer per instanced shape.
pub(super) fn meshes(device: &wgpu::Device) -> HashMap<Shape, GpuMesh> {
    Shape::ALL
        .iter()
        .map(|&shape| {
            let data = mesh_for(shape);
            let mesh = GpuMesh {
                vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("hexcal mesh vertices"),
                    contents: bytemuck::cast_slice(&data.vertices),
                    usage: wgpu::BufferUsages::VERTEX,
                }),
                indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("hexcal mesh indices"),
                    contents: bytemuck::cast_slice(&data.indices),
                    usage: wgpu::BufferUsages::INDEX,
                }),
                index_count: data.indices.len() as u32,
            };
            (shape, mesh)
        })
        .collect()
}

/// The module of one of [`SHADERS`] by its file name.
fn shader(device: &wgpu::Device, name: &str) -> wgpu::ShaderModule {
    let source = SHADERS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .unwrap_or_default();
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}
