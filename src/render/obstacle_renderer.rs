//! The obstacles' renderer: the translucent shells (spheres and capsules, ray-cast in closed
//! form) and the half-spaces' planes, rebuilt and uploaded only when the obstacles, the
//! display space or the alarm changed ([`ObstacleDraw`] is what the frame draws of them).

use super::display::DisplaySpace;
use super::gpu::{MeshVertex, ShellInstance};
use super::grow_buffer::GrowBuffer;
use super::obstacles::{self, ShellKey};
use super::pipelines::Pipelines;
use crate::scene::SceneSnapshot;

/// This frame's obstacles: the shells and the planes' vertices.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ObstacleDraw {
    shells: u32,
    plane_vertices: u32,
}

/// The obstacles' geometry, buffers and what they were built for.
pub(super) struct ObstacleRenderer {
    shells: Vec<ShellInstance>,
    planes: Vec<MeshVertex>,
    shell_buffer: GrowBuffer,
    plane_buffer: GrowBuffer,
    /// What the buffers were built for.
    drawn: Option<ShellKey>,
}

impl ObstacleRenderer {
    /// Nothing built yet.
    pub(super) fn new() -> Self {
        let vb = wgpu::BufferUsages::VERTEX;
        Self {
            shells: Vec::new(),
            planes: Vec::new(),
            shell_buffer: GrowBuffer::new("obstacle shells", vb),
            plane_buffer: GrowBuffer::new("half-space planes", vb),
            drawn: None,
        }
    }

    /// Rebuild and upload the shells and planes if what they show changed.
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snapshot: &SceneSnapshot,
        ds: &DisplaySpace,
    ) -> ObstacleDraw {
        let key = obstacles::shell_key(snapshot, ds);
        if self.drawn != Some(key) {
            self.shells.clear();
            self.planes.clear();
            obstacles::obstacle_shells(&mut self.shells, &mut self.planes, snapshot, ds);
            self.shell_buffer
                .upload(device, queue, bytemuck::cast_slice(&self.shells));
            self.plane_buffer
                .upload(device, queue, bytemuck::cast_slice(&self.planes));
            self.drawn = Some(key);
        }
        ObstacleDraw {
            shells: self.shells.len() as u32,
            plane_vertices: self.planes.len() as u32,
        }
    }

    /// Draw the planes, then the shells (both translucent, after the opaque geometry).
    pub(super) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, p: &Pipelines, d: &ObstacleDraw) {
        self.plane_buffer
            .draw::<MeshVertex>(pass, &p.mesh_translucent, d.plane_vertices, None);
        // A shell is a box of 36 vertices around the obstacle, ray-cast in its fragments.
        self.shell_buffer
            .draw::<ShellInstance>(pass, &p.shell, d.shells, Some(36));
    }
}
