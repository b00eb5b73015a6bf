//! [`SceneRenderer`]: records the draw of a scene snapshot into a colour texture view. One
//! long-lived renderer per primitive, each with its buffers and its per-frame draw data (the
//! pattern of re_renderer): the tissue (`tissue_pass.rs`), the needle tube
//! (`tube_renderer.rs`), the glyph and the target (`mesh_renderer.rs`), the obstacles
//! (`obstacle_renderer.rs`), the ribbon and the ultrasound plane (`flat_renderer.rs`), the
//! ultrasound image (`image_quad.rs`) and the lines (`line_renderer.rs`). This file holds the
//! uniforms and the attachments, and orders the passes.

use glam::{Mat4, Vec3};

use super::camera::Camera;
use super::display::DisplaySpace;
use super::flat_renderer::{FlatDraw, FlatRenderer};
use super::gpu::{Globals, MAX_LAYERS};
use super::image_quad::ImageQuad;
use super::line_renderer::{LineDraw, LineRenderer};
use super::mesh_renderer::{MeshDraw, MeshRenderer};
use super::moving_tissue::MovingTissue;
use super::obstacle_renderer::{ObstacleDraw, ObstacleRenderer};
use super::options::RenderOptions;
use super::overlay;
use super::pipelines::{DEPTH_FORMAT, Pipelines, begin_pass};
use super::tissue_pass::{Background, TissueFrame, TissuePass};
use super::tube_renderer::{TubeDraw, TubeRenderer};
use crate::palette::{self, Color};
use crate::scene::SceneSnapshot;

/// Depth (and MSAA colour) attachments for one target size.
struct Attachments {
    size: [u32; 2],
    depth: wgpu::TextureView,
    msaa: Option<wgpu::TextureView>,
}

/// What [`SceneRenderer::prepare`] uploaded for one frame: each primitive's draw data, that
/// [`SceneRenderer::paint`] records passes from (the buffers themselves are the renderers').
#[derive(Debug, Clone, Copy)]
pub struct PreparedFrame {
    size: [u32; 2],
    globals: Globals,
    draw_tissue: bool,
    tube: TubeDraw,
    meshes: MeshDraw,
    obstacles: ObstacleDraw,
    flats: FlatDraw,
    lines: LineDraw,
}

/// Draws [`SceneSnapshot`]s with wgpu: a long-lived renderer (pipelines, the uniforms, one
/// renderer per primitive with its buffers) with per-frame draw data. Create once per device
/// and target format; each frame [`SceneRenderer::prepare`] (geometry and uploads) then
/// [`SceneRenderer::paint`] (passes), or [`SceneRenderer::render`] for both.
pub struct SceneRenderer {
    pipelines: Pipelines,
    format: wgpu::TextureFormat,
    sample_count: u32,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    attachments: Option<Attachments>,
    tissue: TissuePass,
    tube: TubeRenderer,
    meshes: MeshRenderer,
    obstacles: ObstacleRenderer,
    flats: FlatRenderer,
    image_quad: ImageQuad,
    lines: LineRenderer,
}

impl SceneRenderer {
    /// A renderer for targets of `target_format` with `sample_count` samples per pixel
    /// (1 or 4; other values fall back to 1). See [`SceneRenderer::preferred_sample_count`].
    pub fn new(
        device: &wgpu::Device,
        target_format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let sample_count = if sample_count == 4 { 4 } else { 1 };
        let pipelines = Pipelines::new(device, target_format, sample_count);
        let image_quad = ImageQuad::new(
            device,
            target_format,
            sample_count,
            &pipelines.globals_layout,
        );
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("needlesteer globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("needlesteer globals"),
            layout: &pipelines.globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let moving = MovingTissue::new(device, target_format, &pipelines.globals_layout);
        Self {
            pipelines,
            image_quad,
            format: target_format,
            sample_count,
            globals,
            bind_group,
            attachments: None,
            tissue: TissuePass::new(moving),
            tube: TubeRenderer::new(),
            meshes: MeshRenderer::new(),
            obstacles: ObstacleRenderer::new(),
            flats: FlatRenderer::new(),
            lines: LineRenderer::new(),
        }
    }

    /// 4× MSAA on a hardware adapter, 1× (anti-aliasing in the shaders) on a CPU adapter,
    /// where MSAA multiplies the cost of every translucent pixel.
    pub fn preferred_sample_count(adapter: &wgpu::AdapterInfo) -> u32 {
        if adapter.device_type == wgpu::DeviceType::Cpu {
            1
        } else {
            4
        }
    }

    /// The sample count in use.
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// The colour format the pipelines were built for.
    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Frames so far whose tissue pass was copied from the cache instead of drawn.
    pub fn tissue_cache_hits(&self) -> u64 {
        self.tissue.cache_hits()
    }

    /// Frames so far whose tissue was drawn at reduced resolution because the camera moved.
    pub fn moving_frames(&self) -> u64 {
        self.tissue.moving_frames()
    }

    /// True when the last frame's tissue was drawn at reduced resolution: draw one more frame
    /// once the camera rests, and it is drawn sharp (a front end that repaints only on input
    /// should ask for that frame).
    pub fn needs_refine(&self) -> bool {
        self.tissue.refine_pending()
    }

    /// Ultrasound frames uploaded to the image quad's texture so far.
    pub fn ultrasound_uploads(&self) -> u64 {
        self.image_quad.uploads()
    }

    /// Plans drawn in the last frame: the current one and the fading re-plans before it.
    pub fn plans_shown(&self) -> usize {
        self.lines.plans_shown()
    }

    /// Rings in the needle tube mesh (a thinned subset of the path points, see `tube`).
    pub fn tube_rings(&self) -> usize {
        self.tube.rings()
    }

    fn ensure_attachments(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.attachments.as_ref().is_some_and(|a| a.size == size) {
            return;
        }
        let extent = wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        };
        let make = |label, format, samples| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        let depth = make("needlesteer depth", DEPTH_FORMAT, self.sample_count);
        let msaa = (self.sample_count > 1)
            .then(|| make("needlesteer msaa", self.format, self.sample_count));
        self.attachments = Some(Attachments { size, depth, msaa });
    }

    #[allow(clippy::too_many_arguments)]
    /// Record a render of `snapshot` into `target`, a 2-D texture in the renderer's target
    /// format with `RENDER_ATTACHMENT` usage (add `COPY_SRC | COPY_DST`, as
    /// [`super::target_texture`] does, to let a single-sample renderer reuse its cached tissue
    /// pass): [`SceneRenderer::prepare`], then [`SceneRenderer::paint`]. The depth and MSAA
    /// attachments are the renderer's own (recreated when the size changes). A zero size draws
    /// nothing. Uniforms and meshes are written through `queue`, so render one frame per submit
    /// of `encoder`.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target_texture: &wgpu::Texture,
        snapshot: &SceneSnapshot,
        camera: &Camera,
        options: &RenderOptions,
    ) {
        let size = [target_texture.width(), target_texture.height()];
        if let Some(frame) = self.prepare(device, queue, size, snapshot, camera, options) {
            self.paint(device, encoder, target_texture, &frame, options);
        }
    }

    /// Build this frame's geometry and upload it with the uniforms (the long-lived buffers grow
    /// as needed; the tube only appends its new rings). Returns what [`SceneRenderer::paint`]
    /// draws, or `None` for a size of zero or above the device's limit.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        size: [u32; 2],
        snapshot: &SceneSnapshot,
        camera: &Camera,
        options: &RenderOptions,
    ) -> Option<PreparedFrame> {
        let max = device.limits().max_texture_dimension_2d;
        if size[0] == 0 || size[1] == 0 || size[0] > max || size[1] > max {
            return None;
        }
        self.ensure_attachments(device, size);
        let ds = DisplaySpace::new(snapshot.scene, options.effective_exaggeration());
        let aspect = size[0] as f32 / size[1] as f32;
        let vp = camera.display_view_proj(aspect, options);
        let globals = self.globals(snapshot, &ds, camera, vp, size, options);
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let radius = snapshot.scene.needle_radius as f32 * options.effective_radius_scale();
        let tube = self.tube.prepare(device, queue, snapshot.path, ds, radius);
        let meshes = self.meshes.prepare(device, queue, snapshot, &ds, radius);
        let obstacles = self.obstacles.prepare(device, queue, snapshot, &ds);
        let flats = self.flats.prepare(device, queue, snapshot, &ds, options);
        self.image_quad
            .prepare(device, queue, snapshot, &ds, options);
        let lines = self
            .lines
            .prepare(device, queue, snapshot, &ds, camera, size, options);
        Some(PreparedFrame {
            size,
            globals,
            draw_tissue: !snapshot.scene.layers.is_empty(),
            tube,
            meshes,
            obstacles,
            flats,
            lines,
        })
    }

    /// Record the passes that draw a prepared frame into `target_texture` (of the prepared
    /// size): the tissue (cached on a single-sample renderer), the tube and meshes, the
    /// translucent geometry, then the lines and labels.
    pub fn paint(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target_texture: &wgpu::Texture,
        frame: &PreparedFrame,
        options: &RenderOptions,
    ) {
        if [target_texture.width(), target_texture.height()] != frame.size {
            return;
        }
        let target_view = target_texture.create_view(&Default::default());
        let target = &target_view;
        let Some(att) = &self.attachments else { return };
        let clear = clear_op(self.clear_color(options));
        let background_cached = frame.draw_tissue
            && self.sample_count == 1
            && target_texture
                .usage()
                .contains(wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC);
        let background = if background_cached {
            let f = TissueFrame {
                pipelines: &self.pipelines,
                bind_group: &self.bind_group,
                depth: &att.depth,
                format: self.format,
                clear,
            };
            self.tissue
                .put_into(device, encoder, target_texture, &frame.globals, &f)
        } else {
            Background::InPass
        };
        let (view, resolve) = match &att.msaa {
            Some(m) => (m, Some(target)),
            None => (target, None),
        };
        let load = if background == Background::InTarget {
            wgpu::LoadOp::Load
        } else {
            clear
        };
        let mut pass = begin_pass(
            encoder,
            "needlesteer scene",
            view,
            resolve,
            load,
            &att.depth,
        );
        pass.set_bind_group(0, &self.bind_group, &[]);
        match background {
            Background::InPass if frame.draw_tissue => {
                pass.set_pipeline(&self.pipelines.tissue);
                pass.draw(0..36, 0..1);
            }
            Background::Coarse => self.tissue.scale_up(&mut pass),
            Background::InPass | Background::InTarget => {}
        }
        let p = &self.pipelines;
        // Opaque, then translucent, then the lines: the order the blending needs.
        self.tube.draw(&mut pass, p, &frame.tube);
        self.meshes.draw(&mut pass, p, &frame.meshes);
        self.obstacles.draw(&mut pass, p, &frame.obstacles);
        self.flats.draw(&mut pass, p, &frame.flats);
        self.image_quad.draw(&mut pass);
        self.lines.draw(&mut pass, p, &frame.lines);
    }

    /// The background clear colour in the target's encoding.
    fn clear_color(&self, options: &RenderOptions) -> [f32; 4] {
        if self.format.is_srgb() {
            options.background
        } else {
            Color(options.background).srgb()
        }
    }

    fn globals(
        &self,
        snapshot: &SceneSnapshot,
        ds: &DisplaySpace,
        camera: &Camera,
        vp: Mat4,
        size: [u32; 2],
        options: &RenderOptions,
    ) -> Globals {
        let scene = snapshot.scene;
        let mut layer_start = [[0.0f32; 4]; 2];
        let mut layer_end = [[0.0f32; 4]; 2];
        let mut layer_tint = [[0.0f32; 4]; MAX_LAYERS];
        let n = scene.layers.len().min(MAX_LAYERS);
        for (i, l) in scene.layers.iter().take(n).enumerate() {
            // Layers beyond the last shaded one are folded into it.
            let end = if i + 1 == n { ds.depth as f64 } else { l.end };
            layer_start[i / 4][i % 4] = l.start as f32;
            layer_end[i / 4][i % 4] = end as f32;
            layer_tint[i] = palette::layer_tint(&l.name, i).linear();
        }
        let eye = camera.eye(options);
        let back = camera.back();
        let light = (back * 0.6 + camera.up() * 0.7 + camera.right() * 0.3).normalize_or(Vec3::Y);
        let e = ds.exaggeration;
        let (w, h) = (size[0] as f32, size[1] as f32);
        Globals {
            view_proj: vp.to_cols_array_2d(),
            inv_view_proj: vp.inverse().to_cols_array_2d(),
            eye: [
                eye.x,
                eye.y,
                eye.z,
                if camera.orthographic { 1.0 } else { 0.0 },
            ],
            viewport: [w, h, 1.0 / w, 1.0 / h],
            light: [
                light.x,
                light.y,
                light.z,
                if self.sample_count == 1 { 1.0 } else { 0.0 },
            ],
            block_min: ds.block_min().extend(e).to_array(),
            block_max: ds
                .block_max()
                .extend(if options.show_grid { 1.0 } else { 0.0 })
                .to_array(),
            background: options.background,
            params: [
                n as f32,
                if self.format.is_srgb() { 0.0 } else { 1.0 },
                overlay::grid_step_mm(e) * e,
                overlay::GRID_STEP_Z_MM,
            ],
            layer_start,
            layer_end,
            layer_tint,
        }
    }
}

fn clear_op(c: [f32; 4]) -> wgpu::LoadOp<wgpu::Color> {
    wgpu::LoadOp::Clear(wgpu::Color {
        r: c[0] as f64,
        g: c[1] as f64,
        b: c[2] as f64,
        a: c[3] as f64,
    })
}
