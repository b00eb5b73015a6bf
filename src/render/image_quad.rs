//! The snapshot's ultrasound image (the image tracker's B-mode frame, or a frame received over
//! the link) drawn where it was taken: a textured quad on the plane its placement gives (the
//! received frame's own pixel axes and origin in the insertion frame, not re-centred on the
//! tissue axis), over the part of the probe plane the view shows. The display's exaggeration of
//! x and y applies to the image's corners too, so the needle's echo lies where the tube crosses
//! the plane when the probe calibration is right, and off it when it is not. The texture is
//! uploaded only when the frame index is new.

use glam::DVec3;

use super::display::DisplaySpace;
use super::gpu::texture_2d;
use super::options::RenderOptions;
use super::pipelines::{Spec, alpha_blend, build_pipeline, shader};
use crate::scene::{SceneSnapshot, UltrasoundImage};

/// One vertex of the quad (display space, texture coordinates).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ImageVertex {
    position: [f32; 3],
    uv: [f32; 2],
}

/// What identifies an uploaded frame: its pixels' source, frame index and size.
type UploadKey = ((u8, usize), u64, [u32; 2]);

/// The clipped polygon has at most 8 corners (a quad cut by 4 lines): 6 fan triangles.
const MAX_VERTICES: usize = 18;

/// A corner of the drawn image: world mm and texture coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Corner {
    world: DVec3,
    uv: [f64; 2],
}

/// The part of `image` drawn: its outer corners (pixel edges) where its placement puts them,
/// cut to the shown window |x|, |y| ≤ `shown` (world mm) of the probe plane; a convex polygon
/// with texture coordinates (u along the columns, v along the rows; 0–1 over the image).
fn image_polygon(image: &UltrasoundImage, shown: f64) -> Vec<Corner> {
    let corners = image.placement.corners(image.width, image.height);
    let uv = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut poly: Vec<Corner> = corners
        .iter()
        .zip(uv)
        .map(|(&world, uv)| Corner { world, uv })
        .collect();
    if !poly.iter().all(|c| c.world.is_finite()) {
        return Vec::new();
    }
    // Sutherland–Hodgman against the four sides of the window: inside where f(p) ≤ 0.
    let sides: [fn(DVec3, f64) -> f64; 4] = [
        |p, s| p.x - s,
        |p, s| -p.x - s,
        |p, s| p.y - s,
        |p, s| -p.y - s,
    ];
    for side in sides {
        let mut out = Vec::with_capacity(poly.len() + 1);
        for (i, &a) in poly.iter().enumerate() {
            let b = poly[(i + 1) % poly.len()];
            let (fa, fb) = (side(a.world, shown), side(b.world, shown));
            if fa <= 0.0 {
                out.push(a);
            }
            if (fa <= 0.0) != (fb <= 0.0) {
                let t = fa / (fa - fb);
                out.push(Corner {
                    world: a.world.lerp(b.world, t),
                    uv: [
                        a.uv[0] + (b.uv[0] - a.uv[0]) * t,
                        a.uv[1] + (b.uv[1] - a.uv[1]) * t,
                    ],
                });
            }
        }
        poly = out;
        if poly.len() < 3 {
            return Vec::new();
        }
    }
    poly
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
    uploaded: Option<UploadKey>,
    visible: bool,
    count: u32,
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
            size: (MAX_VERTICES * std::mem::size_of::<ImageVertex>()) as u64,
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
            count: 0,
            uploads: 0,
        }
    }

    /// Frames uploaded so far.
    pub fn uploads(&self) -> u64 {
        self.uploads
    }

    /// Upload the snapshot's image if new and place the quad; nothing is drawn without an
    /// image, with the ultrasound hidden, or when the image lies outside the shown window.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snapshot: &SceneSnapshot,
        ds: &DisplaySpace,
        options: &RenderOptions,
    ) {
        self.visible = false;
        self.count = 0;
        let Some(image) = snapshot.image.filter(|_| options.show_ultrasound) else {
            return;
        };
        let size = [image.width, image.height];
        let max = device.limits().max_texture_dimension_2d;
        if size[0] == 0 || size[1] == 0 || size[0] > max || size[1] > max {
            return;
        }
        let key = (image.pixels.source_key(), image.index, size);
        if self.uploaded != Some(key) || self.texture.as_ref().is_none_or(|t| t.size != size) {
            let Some(gray) = image.pixels.gray8() else {
                return;
            };
            if gray.len() < (size[0] as usize) * (size[1] as usize) {
                return;
            }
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
                &gray,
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
            self.uploaded = Some(key);
            self.uploads += 1;
        }
        let e = f64::from(ds.exaggeration);
        let shown = (snapshot.scene.ultrasound_half_size * e).min(f64::from(ds.half)) / e;
        let polygon = image_polygon(&image, shown);
        if polygon.len() < 3 {
            return;
        }
        // A fan over the convex polygon, each corner through the display transform (x·e, y·e, z)
        // like the needle, so the image's echo lies where the tube crosses the plane.
        let vertex = |c: &Corner| ImageVertex {
            position: ds.point(c.world).to_array(),
            uv: [c.uv[0] as f32, c.uv[1] as f32],
        };
        let mut vertices = Vec::with_capacity(MAX_VERTICES);
        for pair in polygon[1..].windows(2) {
            vertices.extend([vertex(&polygon[0]), vertex(&pair[0]), vertex(&pair[1])]);
        }
        queue.write_buffer(&self.vertices, 0, bytemuck::cast_slice(&vertices));
        self.count = vertices.len() as u32;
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
        pass.draw(0..self.count, 0..1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{ImagePixels, ImagePlacement};
    use crate::sensing::image::UltrasoundSpec;

    fn image(placement: ImagePlacement, width: u32, height: u32) -> UltrasoundImage<'static> {
        UltrasoundImage {
            index: 1,
            width,
            height,
            pixels: ImagePixels::Gray8(&[]),
            placement,
            detection_px: None,
            truth_px: None,
        }
    }

    #[test]
    fn the_probe_frame_is_the_window_cut_from_its_extent() {
        // What the quad drew before images had a placement: x within ±w/2, y from the standoff
        // down by the image height, cut to the window; u along x, v down from the probe face.
        let p = UltrasoundSpec::default();
        let shown = 3.9;
        let poly = image_polygon(
            &image(ImagePlacement::of_probe(&p, 42.0), p.width, p.height),
            shown,
        );
        let (w_mm, h_mm) = (f64::from(p.width) * p.pixel, f64::from(p.height) * p.pixel);
        let (x0, y1) = (-0.5 * w_mm, p.standoff);
        assert_eq!(poly.len(), 4);
        for c in &poly {
            assert!(
                (c.world.x.abs() - shown).abs() < 1e-9 && (c.world.y.abs() - shown).abs() < 1e-9
            );
            assert!((c.world.z - 42.0).abs() < 1e-12);
            assert!((c.uv[0] - (c.world.x - x0) / w_mm).abs() < 1e-9);
            assert!((c.uv[1] - (y1 - c.world.y) / h_mm).abs() < 1e-9);
        }
    }

    #[test]
    fn a_turned_frame_is_cut_to_a_convex_polygon_keeping_its_texture_mapping() {
        // 45° in the plane, 10 × 10 mm: its corners stick out of a ±4 mm window.
        let (s, c) = std::f64::consts::FRAC_PI_4.sin_cos();
        let placement = ImagePlacement {
            origin: DVec3::new(0.0, -5.0 * 2f64.sqrt() + 0.05 * 2f64.sqrt(), 10.0),
            col_step: DVec3::new(0.1 * c, 0.1 * s, 0.0),
            row_step: DVec3::new(-0.1 * s, 0.1 * c, 0.0),
        };
        let poly = image_polygon(&image(placement, 100, 100), 4.0);
        assert_eq!(poly.len(), 8, "{poly:?}");
        for k in &poly {
            assert!(k.world.x.abs() <= 4.0 + 1e-9 && k.world.y.abs() <= 4.0 + 1e-9);
            // The texture coordinate still names the pixel under the point.
            let col = k.uv[0] * 100.0 - 0.5;
            let row = k.uv[1] * 100.0 - 0.5;
            assert!((placement.point_at(col, row) - k.world).length() < 1e-9);
        }
        // Entirely outside the window: nothing.
        let far = ImagePlacement {
            origin: DVec3::new(20.0, 0.0, 10.0),
            ..placement
        };
        assert!(image_polygon(&image(far, 100, 100), 4.0).is_empty());
        // Degenerate (NaN) placements draw nothing.
        let nan = ImagePlacement {
            origin: DVec3::NAN,
            ..placement
        };
        assert!(image_polygon(&image(nan, 100, 100), 4.0).is_empty());
    }
}
