//! A plan: constant-curvature arcs end to end from the tip's pose to the target, each with its
//! roll, and the path the controller follows from it: the desired (x, y) at each depth.

use glam::DVec3;

use super::arc::Arc;
use super::shape::Obstacle;

/// Spacing of the samples a plan's clearance is bounded from, mm.
pub const CLEARANCE_SPACING: f64 = 0.5;

/// The planned path at one depth: where the tip should be and its slopes, mm and mm/mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Desired {
    /// x_d, mm.
    pub x: f64,
    /// y_d, mm.
    pub y: f64,
    /// dx_d/dz.
    pub dx_dz: f64,
    /// dy_d/dz.
    pub dy_dz: f64,
}

/// Arcs from a start pose to the target; each starts where the one before ends, on its tangent.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The arcs in order.
    pub arcs: Vec<Arc>,
    /// The curvature bound it was planned with, 1/mm.
    pub kappa_max: f64,
    /// A lower bound on its clearance to every obstacle's margin, mm (∞ without obstacles).
    pub clearance: f64,
    /// How many leading arcs are committed rather than planned (the needle runs them before
    /// the controller may roll it; they bend with the needle's own curvature, not the bound).
    pub committed: usize,
}

impl Plan {
    /// A plan of `arcs` under the bound `kappa_max`, its clearance to `obstacles` bounded.
    pub fn new(arcs: Vec<Arc>, kappa_max: f64, obstacles: &[Obstacle]) -> Self {
        let clearance = arcs
            .iter()
            .map(|a| a.clearance(obstacles, CLEARANCE_SPACING))
            .fold(f64::INFINITY, f64::min);
        Self {
            arcs,
            kappa_max,
            clearance,
            committed: 0,
        }
    }

    /// The same plan with its first `n` arcs marked committed.
    pub fn committed(self, n: usize) -> Self {
        Self {
            committed: n.min(self.arcs.len()),
            ..self
        }
    }

    /// Its length along the needle, mm.
    pub fn length(&self) -> f64 {
        self.arcs.iter().map(|a| a.length).sum()
    }

    /// Where it ends.
    pub fn end(&self) -> Option<DVec3> {
        self.arcs.last().map(Arc::end)
    }

    /// How many times the bending direction changes along it (the rolls it asks for).
    pub fn rolls(&self) -> usize {
        self.arcs
            .windows(2)
            .filter(|w| {
                let bend = |a: &Arc| a.normal * a.kappa;
                (bend(&w[0]) - bend(&w[1])).length() > 1e-12
            })
            .count()
    }

    /// The largest curvature of its planned (not committed) arcs, 1/mm.
    pub fn max_curvature(&self) -> f64 {
        self.arcs[self.committed..]
            .iter()
            .map(|a| a.kappa)
            .fold(0.0, f64::max)
    }

    /// The plan's point and unit tangent at depth `z`: on the arc that reaches it, before the
    /// start on the first tangent, past the end on the last one.
    pub fn at_depth(&self, z: f64) -> Option<(DVec3, DVec3)> {
        let first = self.arcs.first()?;
        if z <= first.start.z {
            let t = first.tangent;
            return Some((first.start + t * ((z - first.start.z) / t.z), t));
        }
        for arc in &self.arcs {
            if z <= arc.end().z
                && let Some(s) = arc.length_at_depth(z)
            {
                return Some((arc.point(s), arc.tangent_at(s)));
            }
        }
        let last = self.arcs.last()?;
        let (end, t) = (last.end(), last.end_tangent());
        Some((end + t * ((z - end.z) / t.z), t))
    }

    /// The desired position and slopes at depth `z`.
    pub fn desired(&self, z: f64) -> Option<Desired> {
        let (p, t) = self.at_depth(z)?;
        Some(Desired {
            x: p.x,
            y: p.y,
            dx_dz: t.x / t.z,
            dy_dz: t.y / t.z,
        })
    }

    /// Points along it at most `spacing` mm apart, for drawing.
    pub fn polyline(&self, spacing: f64) -> Vec<DVec3> {
        let mut out = Vec::new();
        for arc in &self.arcs {
            let n = (arc.length / spacing).ceil().max(1.0) as usize;
            let from = if out.is_empty() { 0 } else { 1 };
            out.extend((from..=n).map(|i| arc.point(arc.length * i as f64 / n as f64)));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_desired_path_is_continuous_across_the_arcs() {
        let a = Arc::through(DVec3::ZERO, DVec3::Z, DVec3::new(0.0, 2.0, 50.0)).unwrap();
        let b = Arc::through(a.end(), a.end_tangent(), DVec3::new(1.0, 3.0, 120.0)).unwrap();
        let plan = Plan::new(vec![a, b], 0.01, &[]);
        assert_eq!(plan.rolls(), 1);
        assert!((plan.end().unwrap() - DVec3::new(1.0, 3.0, 120.0)).length() < 1e-9);
        let mut last = plan.desired(0.0).unwrap();
        for i in 1..=1200 {
            let d = plan.desired(i as f64 * 0.1).unwrap();
            assert!(
                (d.y - last.y).abs() < 0.01 && (d.x - last.x).abs() < 0.01,
                "at {i}"
            );
            assert!((d.dy_dz - last.dy_dz).abs() < 1e-3, "at {i}");
            last = d;
        }
        assert!((last.x - 1.0).abs() < 1e-9 && (last.y - 3.0).abs() < 1e-9);
        assert_eq!(plan.clearance, f64::INFINITY);
    }
}
