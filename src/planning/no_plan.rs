//! Why there is no plan (`NoPlan`), each answer with what it found: the curvature needed, the
//! obstacle in the way, or the obstacles that refused the search's arcs most often.

use glam::DVec3;

use super::shape::Obstacle;

/// Why there is no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoPlan {
    /// No arc with κ ≤ κ_max reaches the target from the start (nor does any path: bending
    /// hardest from the start gets farthest off the tangent).
    #[error(
        "the target is not reachable: it needs κ = {needed:.5} 1/mm, the plan may bend at most \
         {available:.5} 1/mm"
    )]
    Unreachable {
        /// The curvature of the one arc to it, 1/mm (∞: it is not ahead).
        needed: f64,
        /// κ_max, 1/mm.
        available: f64,
        /// Where the plan would start, mm.
        from: DVec3,
        /// The tip's unit tangent there.
        tangent: DVec3,
        /// The target, mm.
        target: DVec3,
    },
    /// The start is inside an obstacle's margin.
    #[error("the tip is inside the margin of obstacle {obstacle} ({clearance:.2} mm)")]
    StartBlocked {
        /// The obstacle's name.
        obstacle: String,
        /// The start's clearance, mm (negative).
        clearance: f64,
    },
    /// The target is inside an obstacle's margin.
    #[error("the target is inside the margin of obstacle {obstacle} ({clearance:.2} mm)")]
    TargetBlocked {
        /// The obstacle's name.
        obstacle: String,
        /// The target's clearance, mm (negative).
        clearance: f64,
    },
    /// The arc the needle runs before the controller may roll it (the pre-insertion and the
    /// hold-off, bending toward the initial bevel) enters an obstacle's margin.
    #[error(
        "the first {length:.1} mm, which the needle runs toward its initial bevel before the \
         controller may roll it, enter the margin of obstacle {obstacle}"
    )]
    CommittedBlocked {
        /// The obstacle's name.
        obstacle: String,
        /// The committed arc's length, mm.
        length: f64,
        /// How far along it first enters the margin, mm.
        enters_at: f64,
    },
    /// The tree's node budget was spent, or it stopped growing, without a path: the way is
    /// blocked or narrower than the tree found.
    #[error(
        "no path found in {nodes} nodes ({samples} samples): the way is blocked or too \
         narrow{}",
        closed_by(.closing)
    )]
    NotFound {
        /// Nodes grown.
        nodes: usize,
        /// Samples drawn.
        samples: usize,
        /// The obstacles that refused the search's arcs most often, the most first (at most
        /// three): those that close the way.
        closing: Vec<String>,
    },
    /// In the plane, no path of the lattice's arcs (switching at its slice depths) gets round
    /// the obstacles: the way is blocked at that resolution.
    #[error(
        "blocked: no path in the plane gets round the obstacles (searched {poses} poses at \
         {slice} mm slices, cells {lateral} mm × {heading} rad){}",
        closed_by(.closing)
    )]
    Blocked {
        /// The obstacles that refused the lattice's arcs most often, the most first (at most
        /// three).
        closing: Vec<String>,
        /// Poses expanded.
        poses: usize,
        /// The lattice's slice depth, mm.
        slice: f64,
        /// Its cells' lateral size, mm.
        lateral: f64,
        /// Its cells' heading size, rad.
        heading: f64,
    },
    /// The time budget was spent first.
    #[error(
        "no path found within the time budget ({seconds:.3} s, {nodes} nodes){}",
        closed_by(.closing)
    )]
    OutOfTime {
        /// Nodes grown.
        nodes: usize,
        /// The budget, s.
        seconds: f64,
        /// The obstacles that refused the search's arcs most often (as for `NotFound`).
        closing: Vec<String>,
    },
}

/// "; closed by a, b" for the names `closing`, nothing for none.
fn closed_by(closing: &[String]) -> String {
    if closing.is_empty() {
        return String::new();
    }
    let names: Vec<String> = closing.iter().map(|n| format!("\"{n}\"")).collect();
    format!(
        "; the arcs it tried were refused most often by {}",
        names.join(", ")
    )
}

/// The names of the (at most three) obstacles with the most `hits`, the most first (the first
/// of equals); none with no hit.
pub(super) fn closing(obstacles: &[Obstacle], hits: &[u32]) -> Vec<String> {
    let mut order: Vec<usize> = (0..hits.len()).filter(|&i| hits[i] > 0).collect();
    order.sort_by(|&a, &b| hits[b].cmp(&hits[a]).then(a.cmp(&b)));
    order
        .into_iter()
        .take(3)
        .map(|i| obstacles[i].name.clone())
        .collect()
}

impl NoPlan {
    /// The reason in two words, for counts.
    pub fn kind(&self) -> &'static str {
        match self {
            NoPlan::Unreachable { .. } => "unreachable",
            NoPlan::StartBlocked { .. } => "start blocked",
            NoPlan::TargetBlocked { .. } => "target blocked",
            NoPlan::CommittedBlocked { .. } => "committed arc blocked",
            NoPlan::NotFound { .. } => "not found",
            NoPlan::Blocked { .. } => "blocked",
            NoPlan::OutOfTime { .. } => "out of time",
        }
    }
}
