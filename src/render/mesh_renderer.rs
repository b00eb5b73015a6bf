//! The small opaque meshes' renderer: the tip's bevel glyph and the target sphere, rebuilt each
//! frame into a kept vertex list and buffer ([`MeshDraw`] is the frame's vertex count).

use super::display::DisplaySpace;
use super::geometry;
use super::gpu::MeshVertex;
use super::grow_buffer::GrowBuffer;
use super::pipelines::Pipelines;
use super::tube;
use crate::palette;
use crate::scene::SceneSnapshot;

/// This frame's meshes: their vertex count.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct MeshDraw {
    vertices: u32,
}

/// The glyph's and the target's vertices and buffer.
pub(super) struct MeshRenderer {
    scratch: Vec<MeshVertex>,
    buffer: GrowBuffer,
}

impl MeshRenderer {
    /// Nothing drawn yet.
    pub(super) fn new() -> Self {
        Self {
            scratch: Vec::new(),
            buffer: GrowBuffer::new("meshes", wgpu::BufferUsages::VERTEX),
        }
    }

    /// Build and upload the glyph at the tip (needle radius `radius`) and the target sphere.
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snapshot: &SceneSnapshot,
        ds: &DisplaySpace,
        radius: f32,
    ) -> MeshDraw {
        self.scratch.clear();
        let scene = snapshot.scene;
        if !snapshot.path.is_empty() {
            let tip = ds.point(snapshot.tip.position);
            let color = tube::bevel_color(snapshot.tip.roll.cos() as f32);
            geometry::bevel_glyph(
                &mut self.scratch,
                ds,
                tip,
                snapshot.tip.frame,
                radius,
                color,
            );
        }
        if scene.target_radius > 0.0 {
            geometry::sphere(
                &mut self.scratch,
                ds.point(snapshot.target),
                scene.target_radius as f32,
                palette::TARGET.linear(),
            );
        }
        self.buffer
            .upload(device, queue, bytemuck::cast_slice(&self.scratch));
        MeshDraw {
            vertices: self.scratch.len() as u32,
        }
    }

    /// Draw them (opaque, depth-tested).
    pub(super) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, p: &Pipelines, d: &MeshDraw) {
        self.buffer
            .draw::<MeshVertex>(pass, &p.mesh, d.vertices, None);
    }
}
