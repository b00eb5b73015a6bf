//! Whether a scenario's target can be reached: from the nominal entry pose, one
//! constant-curvature arc bending with at most a given curvature must reach it (a bevel-tip
//! needle steers by choosing the bending plane and, with flips or duty-cycling, any curvature
//! up to its own; it cannot bend harder). Closed form: an arc from p₀ tangent to t₀ through
//! the point p₀ + d has curvature κ = 2·|d⊥| / |d|², where d⊥ is d's part across t₀.
//!
//! Against the needle's curvature (`needle.curvature`) it says whether the target can be
//! reached at all: scenario validation refuses one that cannot. Against the design's
//! conservative estimate (`design.curvature_estimate`) it says whether reaching it is
//! guaranteed: the design report states it with its margin.

use glam::DVec3;

use super::model::Scenario;

/// The reachability of a scenario's target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// The curvature the arc to the target needs, 1/mm.
    pub needed_curvature: f64,
    /// The curvature it was judged against, 1/mm.
    pub available_curvature: f64,
    /// How far the target is off the entry tangent, mm.
    pub offset: f64,
    /// How far off the entry tangent an arc of the available curvature gets at the target's
    /// distance along it, mm (0 when the target is not ahead).
    pub reach: f64,
    /// Distance along the entry tangent to the target, mm.
    pub along: f64,
}

impl Reach {
    /// Whether one arc with κ ≤ the available curvature reaches the target.
    pub fn reachable(&self) -> bool {
        self.along > 0.0 && self.needed_curvature <= self.available_curvature
    }

    /// How much farther off the tangent the target could be, mm (negative: by how much it is
    /// out of reach).
    pub fn margin(&self) -> f64 {
        self.reach - self.offset
    }
}

/// The nominal entry pose's tangent: θ₀ in the y–z plane turned by the yaw toward +x.
fn entry_tangent(sc: &Scenario) -> DVec3 {
    let (s, c) = sc.needle.initial_angle.sin_cos();
    let (sy, cy) = sc.needle.initial_yaw.sin_cos();
    // R_y(yaw) · (0, sin θ₀, cos θ₀).
    DVec3::new(c * sy, s, c * cy)
}

/// The nominal entry pose: the tip's position (mm) and unit tangent.
pub fn entry_pose(sc: &Scenario) -> (DVec3, DVec3) {
    (
        DVec3::new(sc.needle.initial_lateral, 0.0, 0.0),
        entry_tangent(sc),
    )
}

/// Where the target is planned, mm: (x_d, y_d, depth).
pub fn target_point(sc: &Scenario) -> DVec3 {
    DVec3::new(sc.target.lateral, sc.target.deflection, sc.insertion.depth)
}

/// The reach of `sc`'s target from its nominal entry pose with curvature at most `k` (1/mm).
pub fn reach(sc: &Scenario, k: f64) -> Reach {
    let (p0, t0) = entry_pose(sc);
    let target = target_point(sc);
    let d = target - p0;
    let along = d.dot(t0);
    let offset = (d - t0 * along).length();
    let needed_curvature = if d.length_squared() > 0.0 {
        2.0 * offset / d.length_squared()
    } else {
        0.0
    };
    // The arc's offset after `along` mm along the tangent: (1 − √(1 − (κ·along)²)) / κ.
    let reach = if along <= 0.0 || k <= 0.0 {
        0.0
    } else if k * along >= 1.0 {
        1.0 / k
    } else {
        (1.0 - (1.0 - (k * along).powi(2)).sqrt()) / k
    };
    Reach {
        needed_curvature,
        available_curvature: k,
        offset,
        reach,
        along,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(lateral: f64, deflection: f64) -> Scenario {
        let mut sc = crate::scenario::load("paper-set1").unwrap().scenario;
        sc.target.lateral = lateral;
        sc.target.deflection = deflection;
        sc.needle.initial_angle = 0.0;
        sc
    }

    fn reach_est(sc: &Scenario) -> Reach {
        reach(sc, sc.design.curvature_estimate)
    }

    #[test]
    fn the_boundary_is_the_arc_of_the_design_curvature() {
        let sc = scenario(0.0, 0.0);
        let (k, l) = (sc.design.curvature_estimate, sc.insertion.depth);
        // The target exactly on the arc of curvature k: (1 − cos(k s)) / k off at depth sin(k s)/k.
        let s = (k * l).asin() / k;
        let edge = (1.0 - (k * s).cos()) / k;
        let r = reach_est(&scenario(0.0, edge));
        assert!((r.reach - edge).abs() < 1e-9, "{} vs {edge}", r.reach);
        assert!((r.needed_curvature - k).abs() < 1e-9);
        // Either side of it, in any direction of the transverse plane.
        for angle in [0.0, 1.0, 2.5, 4.0] {
            let (x, y) = (f64::sin(angle), f64::cos(angle));
            let inside = reach_est(&scenario(x * (edge - 0.01), y * (edge - 0.01)));
            let outside = reach_est(&scenario(x * (edge + 0.01), y * (edge + 0.01)));
            assert!(inside.reachable() && inside.margin() > 0.0, "{inside:?}");
            assert!(
                !outside.reachable() && outside.margin() < 0.0,
                "{outside:?}"
            );
        }
    }
}
