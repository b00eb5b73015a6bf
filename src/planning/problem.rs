//! What the planners solve: a tip pose, a target, the obstacles and the curvature bound, and
//! the one test both use to prune what can no longer reach the target.

use glam::DVec3;

use super::shape::Obstacle;

/// What to plan: from a tip pose to a target among obstacles, with bounded curvature.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// The tip's position, mm.
    pub start: DVec3,
    /// The tip's unit tangent.
    pub tangent: DVec3,
    /// The target, mm.
    pub target: DVec3,
    /// What must not be touched, each with its margin.
    pub obstacles: &'a [Obstacle],
    /// The plan's curvature bound, 1/mm.
    pub kappa_max: f64,
    /// Keep the plan in the plane of the start's tangent and the target (a planar
    /// controller steers in one plane only).
    pub planar: bool,
}

/// Whether one arc with κ ≤ `kappa_max` from (`p`, `t`) reaches `q`: q ahead and
/// 2·|d⊥| ≤ κ_max·|d|².
#[inline]
pub fn reaches(p: DVec3, t: DVec3, q: DVec3, kappa_max: f64) -> bool {
    let d = q - p;
    let along = d.dot(t);
    if along <= 0.0 {
        return false;
    }
    let d2 = d.length_squared();
    let off2 = (d2 - along * along).max(0.0);
    4.0 * off2 <= kappa_max * kappa_max * d2 * d2
}
