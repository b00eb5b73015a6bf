//! Closed-form circular-arc primitives shared by the planar and the spatial needle models.
//!
//! Units: arc length in mm, curvature in 1/mm, angles in rad.

/// Below this |κ·s| the arc functions switch to their Taylor series, which are exact to
/// machine precision there and, unlike the direct formulas, do not lose digits as κ → 0.
const SERIES_LIMIT: f64 = 1e-4;

/// Displacement of a tip that travels an arc of length `s` (mm) with signed curvature `k` (1/mm),
/// expressed in the tip's own frame at the start of the arc: `(along, toward)` where `along` is
/// the distance along the initial heading (`sin(k s)/k`) and `toward` the distance toward the
/// centre of curvature (`(1 − cos(k s))/k`, signed like `k`). Also returns `(cos(k s), sin(k s))`,
/// the rotation of the heading over the arc.
#[inline]
pub fn arc_displacement(k: f64, s: f64) -> ArcStep {
    let phi = k * s;
    let (sin_phi, cos_phi) = phi.sin_cos();
    let (along, toward) = if phi.abs() < SERIES_LIMIT {
        let p2 = phi * phi;
        (s * (1.0 - p2 / 6.0), s * phi * (0.5 - p2 / 24.0))
    } else {
        (sin_phi / k, (1.0 - cos_phi) / k)
    };
    ArcStep {
        along,
        toward,
        cos_phi,
        sin_phi,
    }
}

/// The result of [`arc_displacement`]: a rigid planar motion of the tip over one arc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcStep {
    /// Displacement along the initial heading, mm.
    pub along: f64,
    /// Displacement toward the initial normal (the side the needle curves to when k > 0), mm.
    pub toward: f64,
    /// cos of the heading change k·s.
    pub cos_phi: f64,
    /// sin of the heading change k·s.
    pub sin_phi: f64,
}

/// Arc length (mm) at which an arc first gains depth `delta` (mm), for a tip whose tangent has
/// depth component `a` (= cos θ in the plane) and whose bending direction has depth component `b`
/// (= −sin θ for k > 0), bending with curvature `kappa` ≥ 0 (1/mm).
///
/// Closed form of `a·sin(κs)/κ + b·(1 − cos κs)/κ = delta`. Returns `None` when the arc turns back
/// before reaching that depth.
pub fn arc_length_to_depth_gain(a: f64, b: f64, kappa: f64, delta: f64) -> Option<f64> {
    if delta <= 0.0 {
        return Some(0.0);
    }
    if kappa * delta < 1e-12 {
        return (a > 0.0).then(|| delta / a);
    }
    let r = a.hypot(b);
    let arg = (kappa * delta - b) / r;
    if !(-1.0..=1.0).contains(&arg) {
        return None;
    }
    let phi = b.atan2(a) + arg.asin();
    (phi >= 0.0).then(|| phi / kappa)
}

/// Arc length (mm) at which a planar arc that starts at depth `z0` with heading angle `theta0`
/// (rad, from the z axis) and signed curvature `k` (1/mm) first reaches depth `z_target` (mm):
/// eq. (1)–(3) solved for `sin θ(s) = sin θ0 + k (z − z0)`.
pub fn planar_arc_length_to_depth(z0: f64, theta0: f64, k: f64, z_target: f64) -> Option<f64> {
    let (s, c) = theta0.sin_cos();
    arc_length_to_depth_gain(c, -k.signum() * s, k.abs(), z_target - z0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_and_direct_forms_agree_at_the_switch() {
        let k = 1e-3;
        for &s in &[0.099, 0.1, 0.101] {
            let a = arc_displacement(k, s);
            let phi = k * s;
            assert!((a.along - phi.sin() / k).abs() < 1e-14);
            assert!((a.toward - (1.0 - phi.cos()) / k).abs() < 1e-12);
        }
    }

    #[test]
    fn zero_curvature_is_a_straight_line() {
        let a = arc_displacement(0.0, 3.0);
        assert_eq!(a.along, 3.0);
        assert_eq!(a.toward, 0.0);
        assert_eq!(a.sin_phi, 0.0);
    }

    #[test]
    fn depth_crossing_matches_closed_form() {
        let (k, theta0) = (0.002, 0.01);
        let s = planar_arc_length_to_depth(0.0, theta0, k, 50.0).unwrap();
        let z = ((theta0 + k * s).sin() - theta0.sin()) / k;
        assert!((z - 50.0).abs() < 1e-9);
    }
}
