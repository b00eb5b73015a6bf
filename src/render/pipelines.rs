//! Creation of the render pipelines (tissue, mesh, translucent mesh, ray-cast shells, flat,
//! lines) and their shared layout.

use super::gpu::{FlatVertex, Globals, LineInstance, MeshVertex, ShellInstance};
use wgpu::VertexStepMode as Step;

/// Depth format of the renderer's own depth attachment.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

const COMMON: &str = include_str!("../../shaders/common.wgsl");

/// All pipelines of the scene renderer.
pub struct Pipelines {
    /// The bind group layout of the per-frame uniforms.
    pub globals_layout: wgpu::BindGroupLayout,
    /// Tissue block and layers (one pass, no vertex buffer).
    pub tissue: wgpu::RenderPipeline,
    /// Lit opaque meshes.
    pub mesh: wgpu::RenderPipeline,
    /// Lit translucent meshes (a half-space obstacle's plane): depth-tested, not depth-writing.
    pub mesh_translucent: wgpu::RenderPipeline,
    /// The ray-cast translucent shells of spheres and capsules (one instance each).
    pub shell: wgpu::RenderPipeline,
    /// Translucent flat geometry.
    pub flat: wgpu::RenderPipeline,
    /// Depth-tested screen-space lines.
    pub lines_depth: wgpu::RenderPipeline,
    /// Screen-space lines on top of everything.
    pub lines_overlay: wgpu::RenderPipeline,
}

/// A shader module of `body` with the shared uniforms prepended.
pub(super) fn shader(device: &wgpu::Device, label: &str, body: &str) -> wgpu::ShaderModule {
    let source = format!("{COMMON}\n{body}");
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

/// Straight-alpha blending.
pub(super) fn alpha_blend() -> Option<wgpu::BlendState> {
    Some(wgpu::BlendState {
        color: wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::SrcAlpha,
            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
            operation: wgpu::BlendOperation::Add,
        },
        alpha: wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
            operation: wgpu::BlendOperation::Add,
        },
    })
}

/// What differs between the pipelines.
pub(super) struct Spec<'a> {
    pub(super) label: &'a str,
    pub(super) module: &'a wgpu::ShaderModule,
    pub(super) buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub(super) cull: Option<wgpu::Face>,
    pub(super) depth_write: bool,
    pub(super) depth_compare: wgpu::CompareFunction,
    pub(super) blend: Option<wgpu::BlendState>,
}

/// One render pipeline of the scene renderer: `s` drawn into `format` with `sample_count`
/// samples and the renderer's depth attachment, bind groups as in `layout`.
pub(super) fn build_pipeline(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    sample_count: u32,
    layout: &wgpu::PipelineLayout,
    s: Spec,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(s.label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: s.module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: s.buffers,
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: s.cull,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(s.depth_write),
            depth_compare: Some(s.depth_compare),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: sample_count,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: s.module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: s.blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The layout of the one uniform every pipeline reads, [`Globals`].
fn globals_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("needlesteer globals"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<Globals>() as u64),
            },
            count: None,
        }],
    })
}

/// A vertex buffer of `T`s with `attributes`, stepped per vertex or per instance.
fn buffer<T>(attributes: &[wgpu::VertexAttribute], step: Step) -> wgpu::VertexBufferLayout<'_> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<T>() as u64,
        step_mode: step,
        attributes,
    }
}

impl Pipelines {
    /// Build every pipeline for colour `format` and `sample_count` samples.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat, sample_count: u32) -> Self {
        let globals_layout = globals_layout(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("needlesteer layout"),
            bind_group_layouts: &[Some(&globals_layout)],
            immediate_size: 0,
        });
        let build = |s: Spec| build_pipeline(device, format, sample_count, &layout, s);

        let tissue_sm = shader(
            device,
            "tissue.wgsl",
            include_str!("../../shaders/tissue.wgsl"),
        );
        let mesh_sm = shader(device, "mesh.wgsl", include_str!("../../shaders/mesh.wgsl"));
        let shell_sm = shader(
            device,
            "shell.wgsl",
            include_str!("../../shaders/shell.wgsl"),
        );
        let flat_sm = shader(device, "flat.wgsl", include_str!("../../shaders/flat.wgsl"));
        let lines_sm = shader(
            device,
            "lines.wgsl",
            include_str!("../../shaders/lines.wgsl"),
        );

        let mesh_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4];
        let mesh_buf = [Some(buffer::<MeshVertex>(&mesh_attrs, Step::Vertex))];
        let flat_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let flat_buf = [Some(buffer::<FlatVertex>(&flat_attrs, Step::Vertex))];
        let shell_attrs = wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4, 2 => Float32x4];
        let shell_buf = [Some(buffer::<ShellInstance>(&shell_attrs, Step::Instance))];
        let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Float32x3, 3 => Float32, 4 => Float32x4];
        let line_buf = [Some(buffer::<LineInstance>(&line_attrs, Step::Instance))];

        let tissue = build(Spec {
            label: "tissue",
            module: &tissue_sm,
            buffers: &[],
            // The face corners in tissue.wgsl wind counter-clockwise seen from inside the
            // block, so culling "back" faces keeps the far walls (and works with the eye inside).
            cull: Some(wgpu::Face::Back),
            depth_write: false,
            depth_compare: wgpu::CompareFunction::Always,
            blend: None,
        });
        let mesh = build(Spec {
            label: "mesh",
            module: &mesh_sm,
            buffers: &mesh_buf,
            cull: None,
            depth_write: true,
            depth_compare: wgpu::CompareFunction::Less,
            blend: alpha_blend(),
        });
        let mesh_translucent = build(Spec {
            label: "mesh (translucent)",
            module: &mesh_sm,
            buffers: &mesh_buf,
            cull: None,
            depth_write: false,
            depth_compare: wgpu::CompareFunction::LessEqual,
            blend: alpha_blend(),
        });
        let shell = build(Spec {
            label: "shell",
            module: &shell_sm,
            buffers: &shell_buf,
            // The bounding box's far walls, as the tissue pass (the eye may be inside).
            cull: Some(wgpu::Face::Back),
            depth_write: false,
            depth_compare: wgpu::CompareFunction::LessEqual,
            blend: alpha_blend(),
        });
        let flat = build(Spec {
            label: "flat",
            module: &flat_sm,
            buffers: &flat_buf,
            cull: None,
            depth_write: false,
            depth_compare: wgpu::CompareFunction::LessEqual,
            blend: alpha_blend(),
        });
        let lines_depth = build(Spec {
            label: "lines (depth-tested)",
            module: &lines_sm,
            buffers: &line_buf,
            cull: None,
            depth_write: false,
            depth_compare: wgpu::CompareFunction::LessEqual,
            blend: alpha_blend(),
        });
        let lines_overlay = build(Spec {
            label: "lines (overlay)",
            module: &lines_sm,
            buffers: &line_buf,
            cull: None,
            depth_write: false,
            depth_compare: wgpu::CompareFunction::Always,
            blend: alpha_blend(),
        });
        Self {
            globals_layout,
            tissue,
            mesh,
            mesh_translucent,
            shell,
            flat,
            lines_depth,
            lines_overlay,
        }
    }
}

/// A render pass on one colour attachment (optionally resolved) and the renderer's depth
/// buffer, cleared and discarded.
pub(super) fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    view: &wgpu::TextureView,
    resolve_target: Option<&wgpu::TextureView>,
    load: wgpu::LoadOp<wgpu::Color>,
    depth: &wgpu::TextureView,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target,
            ops: wgpu::Operations {
                load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}
