//! The tissue pass while the camera moves: drawn at 1/[`MOVING_SCALE`] of the frame's width and
//! height and scaled up to it (nearest texel), so a moving frame pays a fraction of the per-pixel
//! ray-box and layer work that dominates a frame on a software adapter. The first still frame
//! after the motion is drawn at full resolution again (and cached by the renderer).

use super::pipelines::{DEPTH_FORMAT, Spec, build_pipeline, shader};

/// The reduced tissue resolution while the camera moves: 1/`MOVING_SCALE` of the width and of
/// the height.
pub const MOVING_SCALE: u32 = 3;

/// The reduced-resolution target for one frame size.
struct LowTarget {
    frame_size: [u32; 2],
    view: wgpu::TextureView,
    depth: wgpu::TextureView,
    bind_group: wgpu::BindGroup,
}

/// The blit pipeline and the reduced-resolution target.
pub(super) struct MovingTissue {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
    low: Option<LowTarget>,
}

impl MovingTissue {
    /// For single-sample targets of `format`; group 0 of the blit is the renderer's globals.
    pub(super) fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        globals_layout: &wgpu::BindGroupLayout,
    ) -> Self {
        let texture_entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty,
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("needlesteer moving tissue"),
            entries: &[texture_entry(
                0,
                wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
            )],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("needlesteer moving tissue"),
            bind_group_layouts: &[Some(globals_layout), Some(&layout)],
            immediate_size: 0,
        });
        let module = shader(device, "blit.wgsl", include_str!("../../shaders/blit.wgsl"));
        let pipeline = build_pipeline(
            device,
            format,
            1,
            &pipeline_layout,
            Spec {
                label: "needlesteer moving tissue blit",
                module: &module,
                buffers: &[],
                // The tissue pass's faces: the same pixels.
                cull: Some(wgpu::Face::Back),
                depth_write: false,
                depth_compare: wgpu::CompareFunction::Always,
                blend: None,
            },
        );
        Self {
            pipeline,
            layout,
            format,
            low: None,
        }
    }

    fn make_low(&self, device: &wgpu::Device, frame_size: [u32; 2]) -> LowTarget {
        {
            let size = frame_size.map(|s| s.div_ceil(MOVING_SCALE).max(1));
            let make = |label, format, usage| {
                super::gpu::texture_2d(device, label, size, format, usage)
                    .create_view(&Default::default())
            };
            let view = make(
                "needlesteer moving tissue",
                self.format,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            );
            let depth = make(
                "needlesteer moving tissue depth",
                DEPTH_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            );
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("needlesteer moving tissue"),
                layout: &self.layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                }],
            });
            LowTarget {
                frame_size,
                view,
                depth,
                bind_group,
            }
        }
    }

    /// Record the tissue drawn by `tissue` (with the renderer's `globals` bind group) at the
    /// reduced resolution for a frame of `frame_size`, cleared to `clear` first.
    pub(super) fn draw_coarse(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        frame_size: [u32; 2],
        tissue: &wgpu::RenderPipeline,
        globals: &wgpu::BindGroup,
        clear: wgpu::LoadOp<wgpu::Color>,
    ) {
        if self.low.as_ref().is_none_or(|l| l.frame_size != frame_size) {
            self.low = Some(self.make_low(device, frame_size));
        }
        let Some(low) = &self.low else { return };
        let mut pass = super::pipelines::begin_pass(
            encoder,
            "needlesteer moving tissue",
            &low.view,
            None,
            clear,
            &low.depth,
        );
        pass.set_bind_group(0, globals, &[]);
        pass.set_pipeline(tissue);
        pass.draw(0..36, 0..1);
    }

    /// Draw the coarse tissue over the block's pixels as the first draw of the scene pass (one
    /// pass fewer than a separate blit: on a software adapter each pass reads and writes the
    /// whole target). Needs the renderer's globals bound at group 0.
    pub(super) fn scale_up(&self, pass: &mut wgpu::RenderPass<'_>) {
        let Some(low) = &self.low else { return };
        pass.set_bind_group(1, &low.bind_group, &[]);
        pass.set_pipeline(&self.pipeline);
        pass.draw(0..36, 0..1);
    }
}
