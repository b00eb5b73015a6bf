//! The tissue's renderer: the layered block ray-marched in one pass, drawn once and kept while
//! nothing it depends on changes (camera, size, exaggeration, layers: all in its key, the
//! frame's uniforms), and drawn at reduced resolution while the camera moves. On a software
//! adapter the tissue pass is the costliest of a frame (one ray-box intersection and layer
//! composition per covered pixel); during an insertion with a still camera it is the same
//! picture every frame, so a frame copies it instead of drawing it.

use super::gpu::Globals;
use super::moving_tissue::MovingTissue;
use super::pipelines::{Pipelines, begin_pass};

/// The tissue image kept, with the uniforms it was drawn with (its size is the frame's).
struct TissueCache {
    globals: Globals,
    texture: wgpu::Texture,
}

/// Where a frame's tissue background comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Background {
    /// Already in the target (copied from the cache, or drawn and cached): load it.
    InTarget,
    /// Drawn coarse while the camera moves: the scene pass scales it up first.
    Coarse,
    /// Drawn by the scene pass itself (multisampled targets), if there is tissue.
    InPass,
}

/// What the tissue pass needs of the scene renderer for one frame.
pub(super) struct TissueFrame<'a> {
    /// The pipelines and the bind group of the frame's uniforms.
    pub pipelines: &'a Pipelines,
    pub bind_group: &'a wgpu::BindGroup,
    /// The depth attachment of the frame's size.
    pub depth: &'a wgpu::TextureView,
    /// The target's format and the clear of its background.
    pub format: wgpu::TextureFormat,
    pub clear: wgpu::LoadOp<wgpu::Color>,
}

/// The cached image, and the reduced-resolution pass while the camera moves.
pub(super) struct TissuePass {
    cache: Option<TissueCache>,
    /// Frames that reused the cache.
    cache_hits: u64,
    moving: MovingTissue,
    /// The uniforms of the last frame's tissue pass (a change since: the camera moves).
    last: Option<Globals>,
    /// Frames drawn at reduced resolution.
    moving_frames: u64,
    /// The camera stopped: the next frame refines to full resolution.
    refine_pending: bool,
}

impl TissuePass {
    /// Nothing cached; `moving` draws the reduced-resolution pass.
    pub(super) fn new(moving: MovingTissue) -> Self {
        Self {
            cache: None,
            cache_hits: 0,
            moving,
            last: None,
            moving_frames: 0,
            refine_pending: false,
        }
    }

    /// Frames so far whose tissue pass was copied from the cache instead of drawn.
    pub(super) fn cache_hits(&self) -> u64 {
        self.cache_hits
    }

    /// Frames so far whose tissue was drawn at reduced resolution because the camera moved.
    pub(super) fn moving_frames(&self) -> u64 {
        self.moving_frames
    }

    /// The last frame's tissue was drawn at reduced resolution.
    pub(super) fn refine_pending(&self) -> bool {
        self.refine_pending
    }

    /// Scale the coarse tissue up as the scene pass's first draw.
    pub(super) fn scale_up(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.moving.scale_up(pass);
    }

    /// Put the tissue pass into `target`: copied from the cache when the cache holds it for
    /// these uniforms; at reduced resolution when they changed since the last frame (the camera
    /// moves); else drawn into `target` and copied into the cache for the next frames.
    pub(super) fn put_into(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        globals: &Globals,
        f: &TissueFrame<'_>,
    ) -> Background {
        let size = target.size();
        if let Some(c) = &self.cache
            && c.texture.size() == size
            && bytemuck::bytes_of(&c.globals) == bytemuck::bytes_of(globals)
        {
            self.cache_hits += 1;
            self.last = Some(*globals);
            self.refine_pending = false;
            encoder.copy_texture_to_texture(
                c.texture.as_image_copy(),
                target.as_image_copy(),
                size,
            );
            return Background::InTarget;
        }
        let view = target.create_view(&Default::default());
        let moving = self
            .last
            .is_some_and(|l| bytemuck::bytes_of(&l) != bytemuck::bytes_of(globals));
        self.last = Some(*globals);
        self.refine_pending = moving;
        if moving {
            self.moving_frames += 1;
            self.moving.draw_coarse(
                device,
                encoder,
                [size.width, size.height],
                &f.pipelines.tissue,
                f.bind_group,
                f.clear,
            );
            return Background::Coarse;
        }
        {
            let mut pass = begin_pass(encoder, "needlesteer tissue", &view, None, f.clear, f.depth);
            pass.set_bind_group(0, f.bind_group, &[]);
            pass.set_pipeline(&f.pipelines.tissue);
            pass.draw(0..36, 0..1);
        }
        let texture = match self.cache.take() {
            Some(c) if c.texture.size() == size => c.texture,
            _ => device.create_texture(&wgpu::TextureDescriptor {
                label: Some("needlesteer tissue cache"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: f.format,
                usage: wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            }),
        };
        encoder.copy_texture_to_texture(target.as_image_copy(), texture.as_image_copy(), size);
        self.cache = Some(TissueCache {
            globals: *globals,
            texture,
        });
        Background::InTarget
    }
}
