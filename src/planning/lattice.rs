//! A complete search in the plane: a lattice of exact constant-curvature arcs over depth
//! slices. From each pose it tries bending hardest either way and going straight for one slice
//! (`SLICE` mm of depth), so its paths switch curvature only at slice depths; poses that land in
//! the same cell of lateral offset and heading are merged (the first one kept). Every pose is
//! checked for a clear, steerable last arc to the target. The search ends when one is found or
//! when no pose is left: then the field is blocked at the lattice's resolution, which the tree
//! of [`super::rrt`] could never say. Deterministic; exact arcs throughout, the cells only
//! decide which poses to keep.

use std::collections::HashSet;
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
    let mut lattice = Lattice::new(p);
    let mut frontier = vec![0usize];
    let mut depth = p.start.z;
    let mut expanded = 0usize;
    let mut found = Vec::new();
    let mut first_found: Option<f64> = None;
    while !frontier.is_empty() {
        if began.elapsed().as_secs_f64() > time_budget {
            return Err(LatticeEnd::OutOfTime {
                poses: expanded,
                hits: lattice.hits,
            });
        }
        // The paths that end at this slice are candidates; the search goes on `WINDOW` mm past
        // the first for others (the caller keeps the one that keeps farthest from the
        // margins: the needle follows it with an error).
        let before = found.len();
        lattice.ways_from(&frontier, &mut found);
        if found.len() > before {
            first_found.get_or_insert(depth);
        }
        if first_found.is_some_and(|z| depth >= z + WINDOW) {
            break;
        }
        let next = depth + SLICE;
        if next >= p.target.z {
            break;
        }
        expanded += frontier.len();
        frontier = lattice.slice_on(&frontier, next);
        depth = next;
    }
    if found.is_empty() {
        Err(LatticeEnd::Blocked {
            poses: expanded,
            hits: lattice.hits,
        })
    } else {
        Ok((found, expanded))
    }
}

/// The lattice of one search: its poses, the plane it lies in and what refused its arcs.
struct Lattice<'a> {
    p: &'a Problem<'a>,
    /// The lateral axis of the plane.
    across: DVec3,
    /// The plane's normal: an in-plane tangent τ bends toward ±(normal × τ).
    normal: DVec3,
    poses: Vec<Pose>,
    /// How often each obstacle refused an arc: those that close the way.
    hits: Vec<u32>,
}

impl<'a> Lattice<'a> {
    fn new(p: &'a Problem<'a>) -> Self {
        let across = (DVec3::Y - p.tangent * p.tangent.y)
            .try_normalize()
            .unwrap_or(DVec3::X);
        Self {
            p,
            across,
            normal: p.tangent.cross(across),
            poses: vec![Pose {
                position: p.start,
                tangent: p.tangent,
                parent: 0,
                arc: None,
            }],
            hits: vec![0; p.obstacles.len()],
        }
    }

    /// Whether `a` clears every margin (counting the obstacle that refuses it).
    fn clear(&mut self, a: &Arc) -> bool {
        match a.blocked_by(self.p.obstacles, CLEARANCE_SPACING) {
            Some(i) => {
                self.hits[i] += 1;
                false
            }
            None => true,
        }
    }

    /// The cell of a pose at `q` heading along `t`: lateral offset and heading, rounded.
    fn cell(&self, q: DVec3, t: DVec3) -> (i64, i64) {
        let lateral = (q - self.p.start).dot(self.across);
        let heading = t.dot(self.across).atan2(t.dot(self.p.tangent));
        (
            (lateral / LATERAL_CELL).round() as i64,
            (heading / HEADING_CELL).round() as i64,
        )
    }

    /// The arcs from the start to pose `at`, then `last`, each run on one circle joined.
    fn path_to(&self, mut at: usize, last: Arc) -> Vec<Arc> {
        let mut arcs = vec![last];
        while let Some(a) = self.poses[at].arc {
            arcs.push(a);
            at = self.poses[at].parent;
        }
        arcs.reverse();
        merged(arcs)
    }

    /// Each pose of `frontier` whose one arc to the target is clear and within the bound: its
    /// way, added to `found`.
    fn ways_from(&mut self, frontier: &[usize], found: &mut Vec<Vec<Arc>>) {
        for &i in frontier {
            let (q, t) = (self.poses[i].position, self.poses[i].tangent);
            if let Some(last) = Arc::through(q, t, self.p.target)
                && last.kappa <= self.p.kappa_max
                && self.clear(&last)
            {
                found.push(self.path_to(i, last));
            }
        }
    }

    /// The poses one slice on from `frontier`, at depth `next`: straight and bending hardest
    /// either way from each, those that clear every margin and can still reach the target, one
    /// per cell.
    fn slice_on(&mut self, frontier: &[usize], next: f64) -> Vec<usize> {
        let p = self.p;
        let mut cells: HashSet<(i64, i64)> = HashSet::new();
        let mut following = Vec::new();
        for &i in frontier {
            let (q, t) = (self.poses[i].position, self.poses[i].tangent);
            let side = self.normal.cross(t).normalize();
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
                if !reaches(end, end_tangent, p.target, p.kappa_max) || !self.clear(&arc) {
                    continue;
                }
                if !cells.insert(self.cell(end, end_tangent)) {
                    continue;
                }
                self.poses.push(Pose {
                    position: end,
                    tangent: end_tangent,
                    parent: i,
                    arc: Some(arc),
                });
                following.push(self.poses.len() - 1);
            }
        }
        following
    }
}
