//! A teaching attempt's ghost in a recording (`docs/teaching.md`): the controller's path on the
//! same draws at the trainee's speeds, logged once when the attempt is scored, faint, in the 3D
//! view and the side and top views (exaggerated like the path), and cleared when a new run
//! shows none.

use rerun::{Clear, LineStrips3D, RecordingStream, RecordingStreamResult};

use super::colors::rgba;
use super::entities as e;
use super::side_log::log_in_side_and_top;
use crate::palette;
use crate::scene::{PathPoint, SceneSnapshot};

/// What of the ghost was logged last: its length and last point (`None`: nothing shown).
#[derive(Debug, Default)]
pub struct GhostLog {
    logged: Option<(usize, [u64; 3])>,
}

fn key(ghost: &[PathPoint]) -> Option<(usize, [u64; 3])> {
    let last = ghost.last()?;
    Some((ghost.len(), last.position.to_array().map(f64::to_bits)))
}

impl GhostLog {
    /// At the snapshot's instant (the caller has set the timelines): the ghost when it
    /// appeared or changed, a clear when it went.
    pub fn log_snapshot(
        &mut self,
        rec: &RecordingStream,
        snap: &SceneSnapshot<'_>,
    ) -> RecordingStreamResult<()> {
        let now = key(snap.ghost);
        if now == self.logged {
            return Ok(());
        }
        self.logged = now;
        if now.is_none() {
            for entity in [e::WORLD_GHOST, e::SIDE_GHOST, e::TOP_GHOST] {
                rec.log(entity, &Clear::flat())?;
            }
            return Ok(());
        }
        let color = rgba(palette::GHOST);
        let world: Vec<glam::DVec3> = snap.ghost.iter().map(|p| p.position).collect();
        rec.log(
            e::WORLD_GHOST,
            &LineStrips3D::new([world.iter().map(|p| p.as_vec3().to_array())])
                .with_colors([color])
                .with_radii([0.1_f32]),
        )?;
        log_in_side_and_top(rec, [e::SIDE_GHOST, e::TOP_GHOST], &world, color, 1.5)?;
        Ok(())
    }
}
