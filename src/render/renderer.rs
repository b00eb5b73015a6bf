//! [`SceneRenderer`]: records the draw of a scene snapshot into a colour texture view.

use glam::{Mat4, Vec3};

use super::camera::Camera;
use super::display::DisplaySpace;
use super::geometry;
use super::gpu::{FlatVertex, Globals, LineInstance, MAX_LAYERS, MeshVertex, ShellInstance};
use super::image_quad::ImageQuad;
use super::lines::LineBatch;
use super::moving_tissue::MovingTissue;
use super::obstacles::{self, PlanTrail};
use super::options::RenderOptions;
use super::overlay;
use super::pipelines::{DEPTH_FORMAT, Pipelines, begin_pass};
use super::tube::{self, TubeMesh};
use crate::palette::{self, Color};
use crate::scene::SceneSnapshot;

/// A GPU buffer that grows (to the next power of two) when more data arrives.
struct GrowBuffer {
    buffer: Option<wgpu::Buffer>,
    capacity: u64,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl GrowBuffer {
    fn new(label: &'static str, usage: wgpu::BufferUsages) -> Self {
        Self {
            buffer: None,
            capacity: 0,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            label,
        }
    }

    /// Make room for `bytes`; returns true if the buffer was (re)created (contents lost).
    fn reserve(&mut self, device: &wgpu::Device, bytes: u64) -> bool {
        if self.buffer.is_some() && bytes <= self.capacity {
            return false;
        }
        let capacity = bytes.max(4096).next_power_of_two();
        self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(self.label),
            size: capacity,
            usage: self.usage,
            mapped_at_creation: false,
        }));
        self.capacity = capacity;
        true
    }

    /// Replace the contents with `data`.
    fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) {
        self.reserve(device, data.len() as u64);
        if let Some(b) = &self.buffer
            && !data.is_empty()
        {
            queue.write_buffer(b, 0, data);
        }
    }

    fn slice(&self, bytes: u64) -> Option<wgpu::BufferSlice<'_>> {
        self.buffer
            .as_ref()
            .filter(|_| bytes > 0)
            .map(|b| b.slice(..bytes))
    }
}

/// Depth (and MSAA colour) attachments for one target size.
struct Attachments {
    size: [u32; 2],
    depth: wgpu::TextureView,
    msaa: Option<wgpu::TextureView>,
}

/// The tissue pass drawn once and kept while nothing it depends on changes (camera, size,
/// exaggeration, layers: all in its key, the frame's uniforms). On a software adapter the
/// tissue pass is the costliest of a frame (one ray-box intersection and layer composition per
/// covered pixel); during an insertion with a still camera it is the same picture every frame,
/// so a frame copies it instead of drawing it.
struct TissueCache {
    /// The uniforms it was drawn with (the texture's size is the frame size).
    globals: Globals,
    texture: wgpu::Texture,
}

/// Where a frame's tissue background comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Background {
    /// Already in the target (copied from the cache, or drawn and cached): load it.
    InTarget,
    /// Drawn coarse while the camera moves: the scene pass scales it up first.
    Coarse,
    /// Drawn by the scene pass itself (multisampled targets), if there is tissue.
    InPass,
}

/// What [`SceneRenderer::prepare`] uploaded for one frame: the per-frame draw data that
/// [`SceneRenderer::paint`] records passes from (the buffers themselves are the renderer's).
#[derive(Debug, Clone, Copy)]
pub struct PreparedFrame {
    size: [u32; 2],
    globals: Globals,
    draw_tissue: bool,
    tube_vertex_bytes: u64,
    tube_index_bytes: u64,
    tube_indices: u32,
    mesh_vertices: u32,
    shells: u32,
    plane_vertices: u32,
    flat_vertices: u32,
    depth_lines: u32,
    overlay_lines: u32,
}

/// Draws [`SceneSnapshot`]s with wgpu: a long-lived renderer (pipelines, growable buffers, the
/// tube mesh, the tissue cache) with per-frame draw data. Create once per device and target
/// format; each frame [`SceneRenderer::prepare`] (geometry and uploads) then
/// [`SceneRenderer::paint`] (passes), or [`SceneRenderer::render`] for both.
pub struct SceneRenderer {
    image_quad: ImageQuad,
    pipelines: Pipelines,
    format: wgpu::TextureFormat,
    sample_count: u32,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    attachments: Option<Attachments>,
    tissue: TissuePass,
    tube: TubeMesh,
    buffers: FrameBuffers,
    scratch: Scratch,
    plans: PlanTrail,
    /// What the obstacle shells in their buffer were built for.
    shells_drawn: Option<obstacles::ShellKey>,
}

/// The tissue pass: its cached image, and the reduced-resolution pass while the camera moves.
struct TissuePass {
    /// The last full-resolution tissue image and what it was drawn for.
    cache: Option<TissueCache>,
    /// Frames that reused the cache.
    cache_hits: u64,
    /// The tissue at reduced resolution while the camera moves.
    moving: MovingTissue,
    /// The uniforms of the last frame's tissue pass (a change since: the camera moves).
    last: Option<Globals>,
    /// Frames drawn at reduced resolution.
    moving_frames: u64,
    /// The camera stopped: the next frame refines to full resolution.
    refine_pending: bool,
}

/// The per-frame geometry's GPU buffers (each grows as needed and is reused).
struct FrameBuffers {
    tube_vertices: GrowBuffer,
    tube_indices: GrowBuffer,
    meshes: GrowBuffer,
    shells: GrowBuffer,
    planes: GrowBuffer,
    flats: GrowBuffer,
    lines_depth: GrowBuffer,
    lines_overlay: GrowBuffer,
}

/// CPU-side geometry built each frame before upload (kept to reuse its allocations).
#[derive(Default)]
struct Scratch {
    meshes: Vec<MeshVertex>,
    shells: Vec<ShellInstance>,
    planes: Vec<MeshVertex>,
    flats: Vec<FlatVertex>,
    lines: LineBatch,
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
        let vb = wgpu::BufferUsages::VERTEX;
        let moving = MovingTissue::new(device, target_format, &pipelines.globals_layout);
        Self {
            pipelines,
            image_quad,
            format: target_format,
            sample_count,
            globals,
            bind_group,
            attachments: None,
            tissue: TissuePass {
                cache: None,
                cache_hits: 0,
                moving,
                last: None,
                moving_frames: 0,
                refine_pending: false,
            },
            tube: TubeMesh::default(),
            buffers: FrameBuffers {
                tube_vertices: GrowBuffer::new("needle tube vertices", vb),
                tube_indices: GrowBuffer::new("needle tube indices", wgpu::BufferUsages::INDEX),
                meshes: GrowBuffer::new("meshes", vb),
                shells: GrowBuffer::new("obstacle shells", vb),
                planes: GrowBuffer::new("half-space planes", vb),
                flats: GrowBuffer::new("flat geometry", vb),
                lines_depth: GrowBuffer::new("lines", vb),
                lines_overlay: GrowBuffer::new("overlay lines", vb),
            },
            scratch: Scratch::default(),
            plans: PlanTrail::default(),
            shells_drawn: None,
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
        self.tissue.cache_hits
    }

    /// Frames so far whose tissue was drawn at reduced resolution because the camera moved.
    pub fn moving_frames(&self) -> u64 {
        self.tissue.moving_frames
    }

    /// True when the last frame's tissue was drawn at reduced resolution: draw one more frame
    /// once the camera rests, and it is drawn sharp (a front end that repaints only on input
    /// should ask for that frame).
    pub fn needs_refine(&self) -> bool {
        self.tissue.refine_pending
    }

    /// Ultrasound frames uploaded to the image quad's texture so far.
    pub fn ultrasound_uploads(&self) -> u64 {
        self.image_quad.uploads()
    }

    /// Plans drawn in the last frame: the current one and the fading re-plans before it.
    pub fn plans_shown(&self) -> usize {
        self.plans.shown()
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
        let (tube_vertex_bytes, tube_index_bytes) =
            self.prepare_tube(device, queue, snapshot, ds, radius);
        self.prepare_meshes(device, queue, snapshot, &ds, radius);
        self.prepare_flats(device, queue, snapshot, &ds, options);
        self.image_quad
            .prepare(device, queue, snapshot, &ds, options);
        overlay::build(
            &mut self.scratch.lines,
            snapshot,
            &ds,
            camera,
            size,
            options,
        );
        self.plans.update(snapshot);
        self.plans.lines(&mut self.scratch.lines.depth, &ds);
        ghost_lines(&mut self.scratch.lines.depth, snapshot.ghost, &ds);
        self.buffers.lines_depth.upload(
            device,
            queue,
            bytemuck::cast_slice(&self.scratch.lines.depth),
        );
        self.buffers.lines_overlay.upload(
            device,
            queue,
            bytemuck::cast_slice(&self.scratch.lines.overlay),
        );
        Some(PreparedFrame {
            size,
            globals,
            draw_tissue: !snapshot.scene.layers.is_empty(),
            tube_vertex_bytes,
            tube_index_bytes,
            tube_indices: self.tube.indices.len() as u32,
            mesh_vertices: self.scratch.meshes.len() as u32,
            shells: self.scratch.shells.len() as u32,
            plane_vertices: self.scratch.planes.len() as u32,
            flat_vertices: self.scratch.flats.len() as u32,
            depth_lines: self.scratch.lines.depth.len() as u32,
            overlay_lines: self.scratch.lines.overlay.len() as u32,
        })
    }

    /// The needle tube: append new rings, upload only what changed. Returns the bytes of its
    /// vertices and indices.
    fn prepare_tube(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snapshot: &SceneSnapshot,
        ds: DisplaySpace,
        radius: f32,
    ) -> (u64, u64) {
        let rebuilt = self.tube.update(snapshot.path, ds, radius);
        let vbytes = std::mem::size_of_val(self.tube.vertices.as_slice()) as u64;
        let ibytes = std::mem::size_of_val(self.tube.indices.as_slice()) as u64;
        let grown_v = self.buffers.tube_vertices.reserve(device, vbytes);
        let grown_i = self.buffers.tube_indices.reserve(device, ibytes);
        if rebuilt || grown_v || grown_i {
            self.tube.dirty_vertex = 0;
            self.tube.dirty_index = 0;
        }
        if let Some(b) = &self.buffers.tube_vertices.buffer
            && self.tube.dirty_vertex < self.tube.vertices.len()
        {
            let from = self.tube.dirty_vertex;
            let off = (from * std::mem::size_of::<MeshVertex>()) as u64;
            queue.write_buffer(b, off, bytemuck::cast_slice(&self.tube.vertices[from..]));
        }
        if let Some(b) = &self.buffers.tube_indices.buffer
            && self.tube.dirty_index < self.tube.indices.len()
        {
            let from = self.tube.dirty_index;
            let off = (from * std::mem::size_of::<u32>()) as u64;
            queue.write_buffer(b, off, bytemuck::cast_slice(&self.tube.indices[from..]));
        }
        self.tube.dirty_vertex = self.tube.vertices.len();
        self.tube.dirty_index = self.tube.indices.len();
        (vbytes, ibytes)
    }

    /// Small opaque meshes: the tip glyph and the target sphere.
    fn prepare_meshes(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snapshot: &SceneSnapshot,
        ds: &DisplaySpace,
        radius: f32,
    ) {
        self.scratch.meshes.clear();
        let scene = snapshot.scene;
        if !snapshot.path.is_empty() {
            let tip = ds.point(snapshot.tip.position);
            let color = tube::bevel_color(snapshot.tip.roll.cos() as f32);
            geometry::bevel_glyph(
                &mut self.scratch.meshes,
                ds,
                tip,
                snapshot.tip.frame,
                radius,
                color,
            );
        }
        if scene.target_radius > 0.0 {
            geometry::sphere(
                &mut self.scratch.meshes,
                ds.point(snapshot.target),
                scene.target_radius as f32,
                palette::TARGET.linear(),
            );
        }
        self.buffers
            .meshes
            .upload(device, queue, bytemuck::cast_slice(&self.scratch.meshes));
        // Rebuilt and uploaded only when the obstacles, the display space or the alarm changed.
        let key = obstacles::shell_key(snapshot, ds);
        if self.shells_drawn != Some(key) {
            self.scratch.shells.clear();
            self.scratch.planes.clear();
            obstacles::obstacle_shells(
                &mut self.scratch.shells,
                &mut self.scratch.planes,
                snapshot,
                ds,
            );
            self.buffers
                .shells
                .upload(device, queue, bytemuck::cast_slice(&self.scratch.shells));
            self.buffers
                .planes
                .upload(device, queue, bytemuck::cast_slice(&self.scratch.planes));
            self.shells_drawn = Some(key);
        }
    }

    /// Translucent flat geometry: the sliding-surface ribbon and the ultrasound plane.
    fn prepare_flats(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snapshot: &SceneSnapshot,
        ds: &DisplaySpace,
        options: &RenderOptions,
    ) {
        self.scratch.flats.clear();
        let scene = snapshot.scene;
        if options.show_surface_ribbon {
            let s_s = snapshot.controller.switching_threshold;
            geometry::surface_ribbon(
                &mut self.scratch.flats,
                ds,
                snapshot.path,
                scene.target.y,
                s_s,
            );
        }
        if options.show_ultrasound && !snapshot.path.is_empty() {
            let q = geometry::ultrasound_plane(
                ds,
                snapshot.ultrasound_center.z as f32,
                scene.ultrasound_half_size as f32,
            );
            geometry::quad(
                &mut self.scratch.flats,
                q,
                palette::ULTRASOUND.with_alpha(0.10).linear(),
            );
        }
        self.buffers
            .flats
            .upload(device, queue, bytemuck::cast_slice(&self.scratch.flats));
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
        let background_cached = frame.draw_tissue
            && self.sample_count == 1
            && target_texture
                .usage()
                .contains(wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC);
        let background = if background_cached {
            self.tissue_into(device, encoder, target_texture, &frame.globals, options)
        } else {
            Background::InPass
        };
        let Some(att) = &self.attachments else { return };
        let clear = self.clear_color(options);
        let (view, resolve) = match &att.msaa {
            Some(m) => (m, Some(target)),
            None => (target, None),
        };
        let load = if background == Background::InTarget {
            wgpu::LoadOp::Load
        } else {
            clear_op(clear)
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
            Background::Coarse => self.tissue.moving.scale_up(&mut pass),
            Background::InPass | Background::InTarget => {}
        }
        pass.set_pipeline(&self.pipelines.mesh);
        if let (Some(v), Some(i)) = (
            self.buffers.tube_vertices.slice(frame.tube_vertex_bytes),
            self.buffers.tube_indices.slice(frame.tube_index_bytes),
        ) && frame.tube_indices > 0
        {
            pass.set_vertex_buffer(0, v);
            pass.set_index_buffer(i, wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..frame.tube_indices, 0, 0..1);
        }
        let mesh_bytes = u64::from(frame.mesh_vertices) * std::mem::size_of::<MeshVertex>() as u64;
        if let Some(v) = self.buffers.meshes.slice(mesh_bytes) {
            pass.set_vertex_buffer(0, v);
            pass.draw(0..frame.mesh_vertices, 0..1);
        }
        let plane_bytes =
            u64::from(frame.plane_vertices) * std::mem::size_of::<MeshVertex>() as u64;
        if let Some(v) = self.buffers.planes.slice(plane_bytes) {
            pass.set_pipeline(&self.pipelines.mesh_translucent);
            pass.set_vertex_buffer(0, v);
            pass.draw(0..frame.plane_vertices, 0..1);
        }
        let shell_bytes = u64::from(frame.shells) * std::mem::size_of::<ShellInstance>() as u64;
        if let Some(v) = self.buffers.shells.slice(shell_bytes) {
            pass.set_pipeline(&self.pipelines.shell);
            pass.set_vertex_buffer(0, v);
            pass.draw(0..36, 0..frame.shells);
        }
        let flat_bytes = u64::from(frame.flat_vertices) * std::mem::size_of::<FlatVertex>() as u64;
        if let Some(v) = self.buffers.flats.slice(flat_bytes) {
            pass.set_pipeline(&self.pipelines.flat);
            pass.set_vertex_buffer(0, v);
            pass.draw(0..frame.flat_vertices, 0..1);
        }
        self.image_quad.draw(&mut pass);
        let stride = std::mem::size_of::<LineInstance>() as u64;
        for (buf, count, pipeline) in [
            (
                &self.buffers.lines_depth,
                frame.depth_lines,
                &self.pipelines.lines_depth,
            ),
            (
                &self.buffers.lines_overlay,
                frame.overlay_lines,
                &self.pipelines.lines_overlay,
            ),
        ] {
            if let Some(v) = buf.slice(u64::from(count) * stride) {
                pass.set_pipeline(pipeline);
                pass.set_vertex_buffer(0, v);
                pass.draw(0..6, 0..count);
            }
        }
    }

    /// Put the tissue pass into `target`: copied from the cache when the cache holds it for
    /// these uniforms; at reduced resolution when they changed since the last frame (the camera
    /// moves); else drawn into `target` and copied into the cache for the next frames.
    fn tissue_into(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        globals: &Globals,
        options: &RenderOptions,
    ) -> Background {
        let size = target.size();
        if let Some(c) = &self.tissue.cache
            && c.texture.size() == size
            && bytemuck::bytes_of(&c.globals) == bytemuck::bytes_of(globals)
        {
            self.tissue.cache_hits += 1;
            self.tissue.last = Some(*globals);
            self.tissue.refine_pending = false;
            encoder.copy_texture_to_texture(
                c.texture.as_image_copy(),
                target.as_image_copy(),
                size,
            );
            return Background::InTarget;
        }
        let Some(att) = &self.attachments else {
            return Background::InPass;
        };
        let view = target.create_view(&Default::default());
        let moving = self
            .tissue
            .last
            .is_some_and(|l| bytemuck::bytes_of(&l) != bytemuck::bytes_of(globals));
        self.tissue.last = Some(*globals);
        self.tissue.refine_pending = moving;
        if moving {
            self.tissue.moving_frames += 1;
            let clear = clear_op(self.clear_color(options));
            self.tissue.moving.draw_coarse(
                device,
                encoder,
                [size.width, size.height],
                &self.pipelines.tissue,
                &self.bind_group,
                clear,
            );
            return Background::Coarse;
        }
        {
            let load = clear_op(self.clear_color(options));
            let mut pass = begin_pass(encoder, "needlesteer tissue", &view, None, load, &att.depth);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_pipeline(&self.pipelines.tissue);
            pass.draw(0..36, 0..1);
        }
        let texture = match self.tissue.cache.take() {
            Some(c) if c.texture.size() == size => c.texture,
            _ => device.create_texture(&wgpu::TextureDescriptor {
                label: Some("needlesteer tissue cache"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: self.format,
                usage: wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            }),
        };
        encoder.copy_texture_to_texture(target.as_image_copy(), texture.as_image_copy(), size);
        self.tissue.cache = Some(TissueCache {
            globals: *globals,
            texture,
        });
        Background::InTarget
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

/// The controller's ghost path as a faint strip beside the trainee's (every few points: it is
/// a guide, not a measurement).
fn ghost_lines(out: &mut Vec<LineInstance>, ghost: &[crate::scene::PathPoint], ds: &DisplaySpace) {
    let step = (ghost.len() / 2000).max(1);
    let color = crate::palette::GHOST.linear();
    let mut pts: Vec<Vec3> = ghost
        .iter()
        .step_by(step)
        .map(|p| ds.point(p.position))
        .collect();
    if ghost.len() > 1 && !(ghost.len() - 1).is_multiple_of(step) {
        pts.extend(ghost.last().map(|p| ds.point(p.position)));
    }
    for w in pts.windows(2) {
        out.push(super::lines::world(w[0], w[1], 2.0, color));
    }
}
