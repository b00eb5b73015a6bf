//! The needle tube's renderer: its mesh (rings appended as the path grows) and its GPU buffers,
//! long-lived; each frame uploads only what changed and hands back [`TubeDraw`].

use super::display::DisplaySpace;
use super::gpu::MeshVertex;
use super::grow_buffer::GrowBuffer;
use super::pipelines::Pipelines;
use super::tube::TubeMesh;
use crate::scene::PathPoint;

/// This frame's tube: the bytes of its vertices and indices, and the index count.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct TubeDraw {
    vertex_bytes: u64,
    index_bytes: u64,
    indices: u32,
}

/// The tube's mesh and buffers.
pub(super) struct TubeRenderer {
    mesh: TubeMesh,
    vertices: GrowBuffer,
    indices: GrowBuffer,
}

impl TubeRenderer {
    /// No tube yet.
    pub(super) fn new() -> Self {
        Self {
            mesh: TubeMesh::default(),
            vertices: GrowBuffer::new("needle tube vertices", wgpu::BufferUsages::VERTEX),
            indices: GrowBuffer::new("needle tube indices", wgpu::BufferUsages::INDEX),
        }
    }

    /// Rings in the mesh (a thinned subset of the path points, see `tube`).
    pub(super) fn rings(&self) -> usize {
        self.mesh.rings()
    }

    /// Append the new rings of `path` (radius `radius` in display space `ds`) and upload only
    /// what changed.
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        path: &[PathPoint],
        ds: DisplaySpace,
        radius: f32,
    ) -> TubeDraw {
        let m = &mut self.mesh;
        let rebuilt = m.update(path, ds, radius);
        let vbytes = std::mem::size_of_val(m.vertices.as_slice()) as u64;
        let ibytes = std::mem::size_of_val(m.indices.as_slice()) as u64;
        let grown_v = self.vertices.reserve(device, vbytes);
        let grown_i = self.indices.reserve(device, ibytes);
        if rebuilt || grown_v || grown_i {
            m.dirty_vertex = 0;
            m.dirty_index = 0;
        }
        if m.dirty_vertex < m.vertices.len() {
            let from = m.dirty_vertex;
            let off = (from * std::mem::size_of::<MeshVertex>()) as u64;
            self.vertices
                .write_at(queue, off, bytemuck::cast_slice(&m.vertices[from..]));
        }
        if m.dirty_index < m.indices.len() {
            let from = m.dirty_index;
            let off = (from * std::mem::size_of::<u32>()) as u64;
            self.indices
                .write_at(queue, off, bytemuck::cast_slice(&m.indices[from..]));
        }
        m.dirty_vertex = m.vertices.len();
        m.dirty_index = m.indices.len();
        TubeDraw {
            vertex_bytes: vbytes,
            index_bytes: ibytes,
            indices: m.indices.len() as u32,
        }
    }

    /// Draw the tube (opaque, depth-tested).
    pub(super) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, p: &Pipelines, d: &TubeDraw) {
        if let (Some(v), Some(i)) = (
            self.vertices.slice(d.vertex_bytes),
            self.indices.slice(d.index_bytes),
        ) && d.indices > 0
        {
            pass.set_pipeline(&p.mesh);
            pass.set_vertex_buffer(0, v);
            pass.set_index_buffer(i, wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..d.indices, 0, 0..1);
        }
    }
}
