//! The lines' renderer: every segment of the frame in two instanced batches, depth-tested (the
//! plan with its fading re-plans, the ghost's path, the scene's guides) and on top (the overlay:
//! rulers, labels, the scale), built each frame into kept lists and buffers ([`LineDraw`]).

use glam::Vec3;

use super::camera::Camera;
use super::display::DisplaySpace;
use super::gpu::LineInstance;
use super::grow_buffer::GrowBuffer;
use super::lines::LineBatch;
use super::obstacles::PlanTrail;
use super::options::RenderOptions;
use super::overlay;
use super::pipelines::Pipelines;
use crate::scene::{PathPoint, SceneSnapshot};

/// This frame's lines: how many in each batch.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct LineDraw {
    depth: u32,
    overlay: u32,
}

/// The line lists, their buffers, and the plans shown (they fade out over re-plans).
pub(super) struct LineRenderer {
    batch: LineBatch,
    depth: GrowBuffer,
    overlay: GrowBuffer,
    plans: PlanTrail,
}

impl LineRenderer {
    /// Nothing drawn yet.
    pub(super) fn new() -> Self {
        let vb = wgpu::BufferUsages::VERTEX;
        Self {
            batch: LineBatch::default(),
            depth: GrowBuffer::new("lines", vb),
            overlay: GrowBuffer::new("overlay lines", vb),
            plans: PlanTrail::default(),
        }
    }

    /// Plans drawn in the last frame: the current one and the fading re-plans before it.
    pub(super) fn plans_shown(&self) -> usize {
        self.plans.shown()
    }

    /// Build and upload the frame's lines for a target of `size` pixels.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        snapshot: &SceneSnapshot,
        ds: &DisplaySpace,
        camera: &Camera,
        size: [u32; 2],
        options: &RenderOptions,
    ) -> LineDraw {
        overlay::build(&mut self.batch, snapshot, ds, camera, size, options);
        self.plans.update(snapshot);
        self.plans.lines(&mut self.batch.depth, ds);
        ghost_lines(&mut self.batch.depth, snapshot.ghost, ds);
        self.depth
            .upload(device, queue, bytemuck::cast_slice(&self.batch.depth));
        self.overlay
            .upload(device, queue, bytemuck::cast_slice(&self.batch.overlay));
        LineDraw {
            depth: self.batch.depth.len() as u32,
            overlay: self.batch.overlay.len() as u32,
        }
    }

    /// Draw the depth-tested lines, then the overlay's.
    pub(super) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, p: &Pipelines, d: &LineDraw) {
        // A line is a quad of 6 vertices per instance.
        self.depth
            .draw::<LineInstance>(pass, &p.lines_depth, d.depth, Some(6));
        self.overlay
            .draw::<LineInstance>(pass, &p.lines_overlay, d.overlay, Some(6));
    }
}

/// The controller's ghost path as a faint strip beside the trainee's (every few points: it is
/// a guide, not a measurement).
fn ghost_lines(out: &mut Vec<LineInstance>, ghost: &[PathPoint], ds: &DisplaySpace) {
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
