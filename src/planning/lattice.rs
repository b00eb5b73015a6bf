//! A complete search in the plane: a lattice of exact constant-curvature arcs over depth
//! slices. From each pose it tries bending hardest either way and going straight for one slice
//! (`SLICE` mm of depth), so its paths switch curvature only at slice depths; poses that land in
//! the same cell of lateral offset and heading are merged (the first one kept). Every pose is
//! checked for a clear, steerable last arc to the target. The search ends when one is found or
//! when no pose is left: then the field is blocked at the lattice's resolution, which the tree
//! of [`super::rrt`] could never say. Deterministic; exact arcs throughout, the cells only
//! decide which poses to keep.

use std::collections::HashMap;
use std::time::Instant;

use glam::DVec3;

use super::arc::Arc;
use super::plan::CLEARANCE_SPACING;
use super::problem::{Problem, reaches};

/// Depth of one slice, mm.
pub const SLICE: f64 = 2.0;
/// Lateral size of a cell, mm.
pub const LATERAL_CELL: f64 = 0.1;
/// Heading size of a cell, rad.
pub const HEADING_CELL: f64 = 0.002;

/// How the lattice search ended without a path.
#[derive(Debug, Clone, PartialEq)]
pub enum LatticeEnd {
    /// No pose of the lattice is left that can still reach the target: blocked at this
    /// resolution. `poses`: how many it expanded.
    Blocked {
        /// Poses expanded.
        poses: usize,
        /// How often each obstacle refused an arc.
        hits: Vec<u32>,
    },
    /// The time budget ran out first.
    OutOfTime {
        /// Poses expanded.
        poses: usize,
        /// How often each obstacle refused an arc.
        hits: Vec<u32>,
    },
}

struct Pose {
    position: DVec3,
    tangent: DVec3,
    parent: usize,
    arc: Option<Arc>,
}

/// `arcs` with each run of slices on one circle (the same curvature, bending the same way)
/// joined into one arc: the same points, exactly.
fn merged(arcs: Vec<Arc>) -> Vec<Arc> {
    let mut out: Vec<Arc> = Vec::with_capacity(arcs.len());
    for b in arcs {
        if let Some(a) = out.last_mut() {
            let (sin, cos) = (a.kappa * a.length).sin_cos();
            let normal_at_end = a.normal * cos - a.tangent * sin;
            let same = a.kappa == b.kappa
                && (a.kappa == 0.0 || (b.normal - normal_at_end).length() < 1e-9);
            if same {
                a.length += b.length;
                continue;
            }
        }
        out.push(b);
    }
    out
}

/// How far past the first slice with a way to the target the search goes on for others, mm.
pub const WINDOW: f64 = 10.0;

/// Search the plane of `p`'s start tangent and the lateral axis for arcs around the obstacles.
/// Returns the ways found (each the arcs from the start to the target: every one from the
/// first slice that has one and the [`WINDOW`] mm after it) and the poses expanded.
pub fn search(
    p: &Problem,
    time_budget: f64,
    began: Instant,
) -> Result<(Vec<Vec<Arc>>, usize), LatticeEnd> {
    let obstacles = p.obstacles;
    // How often each obstacle refused an arc: those that close the way.
    let mut hits = vec![0u32; obstacles.len()];
    let clear = |a: &Arc, hits: &mut Vec<u32>| match a.blocked_by(obstacles, CLEARANCE_SPACING) {
        Some(i) => {
            hits[i] += 1;
            false
        }
        None => true,
    };
    let across = (DVec3::Y - p.tangent * p.tangent.y)
        .try_normalize()
        .unwrap_or(DVec3::X);
    // The plane's normal: an in-plane tangent τ bends toward ±(m × τ).
    let m = p.tangent.cross(across);
    let cell = |q: DVec3, t: DVec3| {
        let lateral = (q - p.start).dot(across);
        let heading = t.dot(across).atan2(t.dot(p.tangent));
        (
            (lateral / LATERAL_CELL).round() as i64,
            (heading / HEADING_CELL).round() as i64,
        )
    };
    let mut poses = vec![Pose {
        position: p.start,
        tangent: p.tangent,
        parent: 0,
        arc: None,
    }];
    let mut frontier = vec![0usize];
    let path_to = |poses: &[Pose], mut at: usize, last: Arc| {
        let mut arcs = vec![last];
        while let Some(a) = poses[at].arc {
            arcs.push(a);
            at = poses[at].parent;
        }
        arcs.reverse();
        merged(arcs)
    };
    let mut depth = p.start.z;
    let mut expanded = 0usize;
    let mut found = Vec::new();
    let mut first_found: Option<f64> = None;
    while !frontier.is_empty() {
        if began.elapsed().as_secs_f64() > time_budget {
            return Err(LatticeEnd::OutOfTime {
                poses: expanded,
                hits,
            });
        }
        // Each pose of this slice: the last arc. The paths that end here are candidates; the
        // search goes on `WINDOW` mm past the first for others (the caller keeps the one that
        // keeps farthest from the margins: the needle follows it with an error).
        for &i in &frontier {
            let (q, t) = (poses[i].position, poses[i].tangent);
            if let Some(last) = Arc::through(q, t, p.target)
                && last.kappa <= p.kappa_max
                && clear(&last, &mut hits)
            {
                found.push(path_to(&poses, i, last));
                first_found.get_or_insert(depth);
            }
        }
        if first_found.is_some_and(|z| depth >= z + WINDOW) {
            break;
        }
        let next = depth + SLICE;
        if next >= p.target.z {
            break;
        }
        let mut cells: HashMap<(i64, i64), usize> = HashMap::new();
        let mut following = Vec::new();
        for &i in &frontier {
            expanded += 1;
            let (q, t) = (poses[i].position, poses[i].tangent);
            let side = m.cross(t).normalize();
            // Straight first: where two poses share a cell, the one kept has bent the least,
            // and keeps the most curvature for what comes after (a target that moves).
            for (kappa, normal) in [(0.0, side), (p.kappa_max, side), (p.kappa_max, -side)] {
                let probe = Arc {
                    start: q,
                    tangent: t,
                    normal,
                    kappa,
                    length: 2.0 * SLICE / t.z.max(0.2),
                };
                let Some(s) = probe.length_at_depth(next) else {
                    continue;
                };
                let arc = probe.cut(s);
                let (end, end_tangent) = (arc.end(), arc.end_tangent());
                if !reaches(end, end_tangent, p.target, p.kappa_max) || !clear(&arc, &mut hits) {
                    continue;
                }
                let key = cell(end, end_tangent);
                if cells.contains_key(&key) {
                    continue;
                }
                poses.push(Pose {
                    position: end,
                    tangent: end_tangent,
                    parent: i,
                    arc: Some(arc),
                });
                cells.insert(key, poses.len() - 1);
                following.push(poses.len() - 1);
            }
        }
        frontier = following;
        depth = next;
    }
    if found.is_empty() {
        Err(LatticeEnd::Blocked {
            poses: expanded,
            hits,
        })
    } else {
        Ok((found, expanded))
    }
}
