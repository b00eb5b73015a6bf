//! The image tracker's B-mode frame drawn where it was taken: a textured quad at the probe plane,
//! over the part of the plane the view shows (the display's exaggeration of x and y applies to
//! the image too, so the needle's echo lies where the tube crosses the plane). The texture is
//! uploaded only when the tracker has a new frame.

use glam::Vec3;

use super::display::DisplaySpace;
use super::gpu::texture_2d;
use super::options::RenderOptions;
use super::pipelines::{Spec, alpha_blend, build_pipeline, shader};
use crate::scene::SceneSnapshot;

/// One vertex of the quad (display space, texture coordinates).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ImageVertex {
    position: [f32; 3],
    uv: [f32; 2],
}

struct FrameTexture {
    size: [u32; 2],
    texture: wgpu::Texture,
    bind_group: wgpu::BindGroup,
}

/// The long-lived quad renderer: pipeline, sampler, texture and vertex buffer.
pub struct ImageQuad {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    sampler: wgpu::Sampler,
    vertices: wgpu::Buffer,
    texture: Option<FrameTexture>,
    uploaded: Option<u64>,
    visible: bool,
    uploads: u64,
}

impl ImageQuad {
    /// Build the pipeline for colour `format` and `sample_count` samples, with the renderer's
    /// per-frame uniforms at group 0 and the frame texture at group 1.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        sample_count: u32,
        globals_layout: &wgpu::BindGroupLayout,
    ) -> Self {
        let module = &shader(
            device,
            "image.wgsl",
            include_str!("../../shaders/image.wgsl"),
        );
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("needlesteer ultrasound frame"),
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
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("needlesteer image layout"),
            bind_group_layouts: &[Some(globals_layout), Some(&layout)],
            immediate_size: 0,
        });
        let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x2];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<ImageVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attrs,
        })];
        let pipeline = build_pipeline(
            device,
            format,
            sample_count,
            &pipeline_layout,
            Spec {
                label: "ultrasound image",
                module,
                buffers: &buffers,
                cull: None,
                depth_write: false,
                depth_compare: wgpu::CompareFunction::LessEqual,
                blend: alpha_blend(),
            },
        );
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("needlesteer ultrasound sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let vertices = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("needlesteer ultrasound quad"),
            size: (6 * std::mem::size_of::<ImageVertex>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            layout,
            pipeline,
            sampler,
            vertices,
            texture: None,
            uploaded: None,
            visible: false,
            uploads: 0,
        }
    }

    /// Frames uploaded so far.
    pub fn uploads(&self) -> u64 {
        self.uploads
    }

    /// Upload the snapshot's frame if new and place the quad; nothing is drawn without an
    /// image tracker, with the ultrasound hidden, or before the first frame.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snapshot: &SceneSnapshot,
        ds: &DisplaySpace,
        options: &RenderOptions,
    ) {
        self.visible = false;
        let Some(tracker) = snapshot.ultrasound.filter(|_| options.show_ultrasound) else {
            return;
        };
        let Some(record) = tracker.last_record() else {
            return;
        };
        let p = tracker.params();
        let size = [p.width, p.height];
        if self.uploaded != Some(record.index)
            || self.texture.as_ref().is_none_or(|t| t.size != size)
        {
            let Some(frame) = tracker.render_last_frame() else {
                return;
            };
            if self.texture.as_ref().is_none_or(|t| t.size != size) {
                self.texture = Some(self.create_texture(device, size));
            }
            let Some(t) = &self.texture else { return };
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &t.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &frame.gray,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(size[0]),
                    rows_per_image: Some(size[1]),
                },
                wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: 1,
                },
            );
            self.uploaded = Some(record.index);
            self.uploads += 1;
        }
        // The image's extent (mm) and the part of the plane the view shows, intersected.
        let (w_mm, h_mm) = (p.width as f64 * p.pixel, p.height as f64 * p.pixel);
        let (x0, x1) = (-0.5 * w_mm, 0.5 * w_mm);
        let (y0, y1) = (p.standoff - h_mm, p.standoff);
        let e = f64::from(ds.exaggeration);
        let shown = (snapshot.scene.ultrasound_half_size * e).min(f64::from(ds.half)) / e;
        let (lx, hx) = (x0.max(-shown), x1.min(shown));
        let (ly, hy) = (y0.max(-shown), y1.min(shown));
        if lx >= hx || ly >= hy {
            return;
        }
        let z = snapshot.ultrasound_center.z as f32;
        let corner = |x: f64, y: f64| ImageVertex {
            position: Vec3::new((x * e) as f32, (y * e) as f32, z).to_array(),
            uv: [((x - x0) / w_mm) as f32, ((y1 - y) / h_mm) as f32],
        };
        let (a, b, c, d) = (
            corner(lx, ly),
            corner(hx, ly),
            corner(hx, hy),
            corner(lx, hy),
        );
        queue.write_buffer(&self.vertices, 0, bytemuck::cast_slice(&[a, b, c, a, c, d]));
        self.visible = true;
    }

    fn create_texture(&self, device: &wgpu::Device, size: [u32; 2]) -> FrameTexture {
        let texture = texture_2d(
            device,
            "needlesteer ultrasound frame",
            size,
            wgpu::TextureFormat::R8Unorm,
            wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        );
        let view = texture.create_view(&Default::default());
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("needlesteer ultrasound frame"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        });
        FrameTexture {
            size,
            texture,
            bind_group,
        }
    }

    /// Draw the quad if prepared (the pass has the per-frame uniforms at group 0).
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let Some(t) = self.texture.as_ref().filter(|_| self.visible) else {
            return;
        };
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(1, &t.bind_group, &[]);
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.draw(0..6, 0..1);
    }
}
