//! The translucent flat geometry's renderer: the sliding-surface ribbon along the path and the
//! ultrasound plane at the tip, rebuilt each frame ([`FlatDraw`] is the frame's vertex count).

use super::display::DisplaySpace;
use super::geometry;
use super::gpu::FlatVertex;
use super::grow_buffer::GrowBuffer;
use super::options::RenderOptions;
use super::pipelines::Pipelines;
use crate::palette;
use crate::scene::SceneSnapshot;

/// This frame's flat geometry: its vertex count.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct FlatDraw {
    vertices: u32,
}

/// The ribbon's and the plane's vertices and buffer.
pub(super) struct FlatRenderer {
    scratch: Vec<FlatVertex>,
    buffer: GrowBuffer,
}

impl FlatRenderer {
    /// Nothing drawn yet.
    pub(super) fn new() -> Self {
        Self {
            scratch: Vec::new(),
            buffer: GrowBuffer::new("flat geometry", wgpu::BufferUsages::VERTEX),
        }
    }

    /// Build and upload the ribbon and the plane, as `options` shows them.
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snapshot: &SceneSnapshot,
        ds: &DisplaySpace,
        options: &RenderOptions,
    ) -> FlatDraw {
        self.scratch.clear();
        let scene = snapshot.scene;
        if options.show_surface_ribbon {
            let s_s = snapshot.controller.switching_threshold;
            geometry::surface_ribbon(&mut self.scratch, ds, snapshot.path, scene.target.y, s_s);
        }
        if options.show_ultrasound && !snapshot.path.is_empty() {
            let q = geometry::ultrasound_plane(
                ds,
                snapshot.ultrasound_center.z as f32,
                scene.ultrasound_half_size as f32,
            );
            geometry::quad(
                &mut self.scratch,
                q,
                palette::ULTRASOUND.with_alpha(0.10).linear(),
            );
        }
        self.buffer
            .upload(device, queue, bytemuck::cast_slice(&self.scratch));
        FlatDraw {
            vertices: self.scratch.len() as u32,
        }
    }

    /// Draw them (translucent).
    pub(super) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, p: &Pipelines, d: &FlatDraw) {
        self.buffer
            .draw::<FlatVertex>(pass, &p.flat, d.vertices, None);
    }
}
