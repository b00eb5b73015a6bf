//! The planner: a rapidly-exploring random tree of constant-curvature arcs with
//! reachability-guided sampling (Patil & Alterovitz 2010). A sample extends only the nearest
//! node that can reach it with an arc of curvature ≤ κ_max, and a node is kept only if it can
//! still reach the target, so every branch stays steerable. Each new node tries the target
//! with one arc; the path found is then shortened by joining its points with fewer arcs.
//! Seeded and deterministic within its node budget; it says why when there is no plan. In the
//! plane the complete lattice search of [`super::lattice`] takes the tree's place: it finds a
//! path or shows there is none at its resolution.

use std::time::Instant;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::arc::Arc;
use super::lattice::{self, LatticeEnd};
pub use super::no_plan::NoPlan;
use super::no_plan::closing;
use super::plan::{CLEARANCE_SPACING, Plan};
use super::problem::{Problem, reaches};
use super::shape::nearest;
use crate::scenario::PlannerSpec;

/// A plan and what it took.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    /// The plan.
    pub plan: Plan,
    /// Nodes the tree grew (0: the direct arc was clear).
    pub nodes: usize,
    /// Wall-clock time spent, s.
    pub seconds: f64,
}

struct Node {
    position: DVec3,
    tangent: DVec3,
    parent: usize,
    arc: Option<Arc>,
}

/// Plan `problem` with `spec`'s seed and budgets.
pub fn plan(problem: &Problem, spec: &PlannerSpec) -> Result<Planned, NoPlan> {
    let began = Instant::now();
    let p = problem;
    let direct = direct_arc(p)?;
    let clear = |a: &Arc| a.clears(p.obstacles, CLEARANCE_SPACING);
    let done = |arcs: Vec<Arc>, nodes: usize| Planned {
        plan: Plan::new(arcs, p.kappa_max, p.obstacles),
        nodes,
        seconds: began.elapsed().as_secs_f64(),
    };
    if clear(&direct) {
        return Ok(done(vec![direct], 0));
    }
    // In the plane the lattice's answer is the answer. In 3D the planar answer comes first:
    // the lattice in the plane of the start's tangent and the lateral axis, its last arc to the
    // target in any plane; a way it finds is a 3D way, and where it finds none a way may still
    // leave the plane, and the tree looks.
    match lattice::search(p, spec.time_budget, began) {
        Ok((ways, poses)) => return Ok(done(widest(p, ways, &clear), poses)),
        Err(end) if p.planar => return Err(lattice_refusal(p, spec, end)),
        Err(_) => {}
    }
    let (arcs, grown) = grow_tree(p, spec, began)?;
    let arcs = shortened(p, &arcs, &clear).unwrap_or_else(|| truncated(p, arcs, &clear));
    Ok(done(arcs, grown))
}

/// The one arc from the start to the target, or why no plan can be: the start or the target
/// inside a margin, or the target beyond the curvature bound (bending hardest from the start
/// gets farthest off the tangent, so no path does better).
fn direct_arc(p: &Problem) -> Result<Arc, NoPlan> {
    let obstacles = p.obstacles;
    let blocked = |q: DVec3| nearest(obstacles, q).filter(|(c, _)| *c < 0.0);
    if let Some((clearance, i)) = blocked(p.start) {
        return Err(NoPlan::StartBlocked {
            obstacle: obstacles[i].name.clone(),
            clearance,
        });
    }
    if let Some((clearance, i)) = blocked(p.target) {
        return Err(NoPlan::TargetBlocked {
            obstacle: obstacles[i].name.clone(),
            clearance,
        });
    }
    let unreachable = |needed: f64| NoPlan::Unreachable {
        needed,
        available: p.kappa_max,
        from: p.start,
        tangent: p.tangent,
        target: p.target,
    };
    let direct =
        Arc::through(p.start, p.tangent, p.target).ok_or_else(|| unreachable(f64::INFINITY))?;
    if direct.kappa > p.kappa_max {
        return Err(unreachable(direct.kappa));
    }
    Ok(direct)
}

/// The lattice's end without a way, as the planar answer.
fn lattice_refusal(p: &Problem, spec: &PlannerSpec, end: LatticeEnd) -> NoPlan {
    match end {
        LatticeEnd::Blocked { poses, hits } => NoPlan::Blocked {
            closing: closing(p.obstacles, &hits),
            poses,
            slice: lattice::SLICE,
            lateral: lattice::LATERAL_CELL,
            heading: lattice::HEADING_CELL,
        },
        LatticeEnd::OutOfTime { poses, hits } => NoPlan::OutOfTime {
            nodes: poses,
            seconds: spec.time_budget,
            closing: closing(p.obstacles, &hits),
        },
    }
}

/// The tree (module doc), grown until one of its nodes reaches the target with one clear arc:
/// the tree's arcs to it and that arc, and the nodes grown; or why it stopped.
fn grow_tree(p: &Problem, spec: &PlannerSpec, began: Instant) -> Result<(Vec<Arc>, usize), NoPlan> {
    let obstacles = p.obstacles;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(spec.seed);
    let depth = p.target.z - p.start.z;
    // Across the start's tangent: in the plane, the steering plane's direction; in 3D, two.
    let across = (DVec3::Y - p.tangent * p.tangent.y)
        .try_normalize()
        .unwrap_or(DVec3::X);
    let across2 = p.tangent.cross(across);
    let mut nodes = vec![Node {
        position: p.start,
        tangent: p.tangent,
        parent: 0,
        arc: None,
    }];
    let mut slabs = Slabs::new(p.start.z);
    slabs.insert(0, p.start.z);
    // The tree has stopped growing: every reachable way is blocked (or too narrow for it).
    let stall_limit = 2000;
    let mut since_growth = 0;
    // How often each obstacle refused an arc the tree tried: those that close the way.
    let mut hits = vec![0u32; obstacles.len()];
    let refused = |a: &Arc, hits: &mut Vec<u32>| match a.blocked_by(obstacles, CLEARANCE_SPACING) {
        Some(i) => {
            hits[i] += 1;
            true
        }
        None => false,
    };
    let mut samples = 0;
    for iteration in 0.. {
        samples = iteration;
        if nodes.len() >= spec.max_nodes
            || since_growth >= stall_limit
            || iteration >= spec.max_samples
        {
            break;
        }
        since_growth += 1;
        if iteration % 64 == 63 && began.elapsed().as_secs_f64() > spec.time_budget {
            return Err(NoPlan::OutOfTime {
                nodes: nodes.len(),
                seconds: spec.time_budget,
                closing: closing(obstacles, &hits),
            });
        }
        let q = if rng.random::<f64>() < spec.goal_bias {
            p.target
        } else {
            // Uniform in the disc an arc of κ_max reaches from the start at a random depth
            // (the reachability-guided sampling: no sample the root cannot steer to).
            let along = rng.random_range(0.0..=depth);
            let radius = p.kappa_max * along * along / 2.0 + 0.25;
            let (a, b) = (rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
            let centre = p.start + p.tangent * along;
            if p.planar {
                centre + across * (a * radius)
            } else if a * a + b * b <= 1.0 {
                centre + (across * a + across2 * b) * radius
            } else {
                continue;
            }
        };
        let Some(from) = slabs.nearest_reaching(&nodes, q, p.kappa_max) else {
            continue;
        };
        let n = &nodes[from];
        let Some(arc) = Arc::through(n.position, n.tangent, q) else {
            continue;
        };
        let arc = arc.cut(spec.step);
        let (end, end_tangent) = (arc.end(), arc.end_tangent());
        if arc.length < 1e-6
            || !reaches(end, end_tangent, p.target, p.kappa_max)
            || refused(&arc, &mut hits)
        {
            continue;
        }
        since_growth = 0;
        slabs.insert(nodes.len(), end.z);
        nodes.push(Node {
            position: end,
            tangent: end_tangent,
            parent: from,
            arc: Some(arc),
        });
        if let Some(last) = Arc::through(end, end_tangent, p.target)
            && last.kappa <= p.kappa_max
            && !refused(&last, &mut hits)
        {
            let mut arcs = vec![last];
            let mut at = nodes.len() - 1;
            while let Some(a) = nodes[at].arc {
                arcs.push(a);
                at = nodes[at].parent;
            }
            arcs.reverse();
            return Ok((arcs, nodes.len()));
        }
    }
    Err(NoPlan::NotFound {
        nodes: nodes.len(),
        samples,
        closing: closing(obstacles, &hits),
    })
}

/// Depth of one slab of the tree's index, mm.
const SLAB: f64 = 2.0;

/// The tree's nodes indexed by depth slab, for the nearest node that can reach a sample: a
/// node farther in depth than the best distance found cannot be nearer, so the slabs are
/// visited outward from the sample's and the search ends at the first slab too far away. The
/// node chosen is the linear scan's (the nearest, the first of equals), in far fewer tests.
struct Slabs {
    origin: f64,
    nodes: Vec<Vec<usize>>,
}

impl Slabs {
    fn new(origin: f64) -> Self {
        Self {
            origin,
            nodes: Vec::new(),
        }
    }

    fn slab(&self, z: f64) -> usize {
        ((z - self.origin) / SLAB).floor().max(0.0) as usize
    }

    fn insert(&mut self, index: usize, z: f64) {
        let s = self.slab(z);
        if self.nodes.len() <= s {
            self.nodes.resize_with(s + 1, Vec::new);
        }
        self.nodes[s].push(index);
    }

    /// The index of the nearest of `nodes` that reaches `q` with κ ≤ `kappa_max`, the lowest
    /// index among equals.
    fn nearest_reaching(&self, nodes: &[Node], q: DVec3, kappa_max: f64) -> Option<usize> {
        let home = self.slab(q.z).min(self.nodes.len().saturating_sub(1));
        let mut best: Option<(f64, usize)> = None;
        // How far in depth slab `s` is from q at the least.
        let gap = |s: usize| {
            let (lo, hi) = (
                self.origin + s as f64 * SLAB,
                self.origin + (s + 1) as f64 * SLAB,
            );
            (lo - q.z).max(q.z - hi).max(0.0)
        };
        let visit = |s: usize, best: &mut Option<(f64, usize)>| {
            for &i in &self.nodes[s] {
                let n = &nodes[i];
                let d = (q - n.position).length_squared();
                let better = best.is_none_or(|(bd, bi)| d < bd || (d == bd && i < bi));
                if better && reaches(n.position, n.tangent, q, kappa_max) {
                    *best = Some((d, i));
                }
            }
        };
        let too_far = |s: usize, best: &Option<(f64, usize)>| {
            best.is_some_and(|(bd, _)| {
                let g = gap(s);
                g * g > bd
            })
        };
        visit(home, &mut best);
        let (mut down, mut up) = (home, home + 1);
        loop {
            let can_down = down > 0 && !too_far(down - 1, &best);
            let can_up = up < self.nodes.len() && !too_far(up, &best);
            if !can_down && !can_up {
                break;
            }
            if can_down {
                down -= 1;
                visit(down, &mut best);
            }
            if can_up {
                visit(up, &mut best);
                up += 1;
            }
        }
        best.map(|(_, i)| i)
    }
}

/// Of the lattice's `ways`, each shortened, the one whose least clearance to the margins is
/// the greatest (the first of equals).
fn widest(p: &Problem, ways: Vec<Vec<Arc>>, clear: &dyn Fn(&Arc) -> bool) -> Vec<Arc> {
    let mut best: Option<(f64, Vec<Arc>)> = None;
    for way in ways {
        let arcs = shortened(p, &way, clear).unwrap_or(way);
        let clearance = arcs
            .iter()
            .map(|a| a.clearance(p.obstacles, CLEARANCE_SPACING))
            .fold(f64::INFINITY, f64::min);
        if best.as_ref().is_none_or(|(c, _)| clearance > *c) {
            best = Some((clearance, arcs));
        }
    }
    best.expect("at least one way").1
}

/// `arcs` up to the first pose from which one clear, steerable arc reaches the target, and
/// that arc (the tree's arcs before it are kept as they are, so the path stays valid).
fn truncated(p: &Problem, mut arcs: Vec<Arc>, clear: &dyn Fn(&Arc) -> bool) -> Vec<Arc> {
    for k in 0..arcs.len() {
        let (at, tangent) = if k == 0 {
            (p.start, p.tangent)
        } else {
            (arcs[k - 1].end(), arcs[k - 1].end_tangent())
        };
        if let Some(last) = Arc::through(at, tangent, p.target)
            && last.kappa <= p.kappa_max
            && clear(&last)
        {
            arcs.truncate(k);
            arcs.push(last);
            return arcs;
        }
    }
    arcs
}

/// The path through the ends of `arcs` joined with as few arcs as it can: from each pose, the
/// farthest later point one clear, steerable arc reaches. `None` if a pose reaches none.
fn shortened(p: &Problem, arcs: &[Arc], clear: &dyn Fn(&Arc) -> bool) -> Option<Vec<Arc>> {
    let points: Vec<DVec3> = arcs.iter().map(Arc::end).collect();
    let last = points.len() - 1;
    let (mut at, mut tangent, mut next) = (p.start, p.tangent, 0);
    let mut out = Vec::new();
    while next <= last {
        let (arc, j) = (next..=last).rev().find_map(|j| {
            let arc = Arc::through(at, tangent, points[j])?;
            // One ulp over the bound is the same circle recomputed (an arc of κ_max itself):
            // it is taken at the bound.
            let steerable = arc.kappa <= p.kappa_max * (1.0 + 1e-12)
                && (j == last || reaches(arc.end(), arc.end_tangent(), p.target, p.kappa_max));
            let arc = Arc {
                kappa: arc.kappa.min(p.kappa_max),
                ..arc
            };
            (steerable && clear(&arc)).then_some((arc, j))
        })?;
        out.push(arc);
        (at, tangent, next) = (arc.end(), arc.end_tangent(), j + 1);
    }
    Some(out)
}
