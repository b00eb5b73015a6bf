//! Where an arc reaches a depth, in closed form: the arrival law's predictions run the needle
//! on exact arcs (curvature along the needle, not along the depth). Units: mm, 1/mm.

use glam::{DVec2, DVec3};

/// A tip pose for prediction: where it is and its unit tangent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position, mm.
    pub position: DVec3,
    /// Unit tangent.
    pub tangent: DVec3,
}

impl Pose {
    /// The pose at (x, y, z) with slopes dx/dz, dy/dz.
    pub fn from_slopes(x: f64, y: f64, z: f64, dx_dz: f64, dy_dz: f64) -> Self {
        Self {
            position: DVec3::new(x, y, z),
            tangent: DVec3::new(dx_dz, dy_dz, 1.0).normalize(),
        }
    }

    /// The pose after following the arc that bends toward `bend` (a direction in the
    /// transverse plane, (x, y); its part along the tangent is ignored) with curvature `kappa`
    /// until the depth `depth`: exact, the circle in the plane of the tangent and the bending
    /// direction. A depth behind the tip, or a tangent that never gets there, leaves the pose
    /// where it is.
    pub fn arc_to_depth(&self, bend: DVec2, kappa: f64, depth: f64) -> Pose {
        let dz = depth - self.position.z;
        let t = self.tangent;
        if dz <= 0.0 || t.z <= 0.0 {
            return *self;
        }
        let u = DVec3::new(bend.x, bend.y, 0.0);
        let normal = u - t * u.dot(t);
        let n_len = normal.length();
        if kappa.abs() * dz < 1e-12 || n_len < 1e-12 {
            return Pose {
                position: self.position + t * (dz / t.z),
                tangent: t,
            };
        }
        let n = normal / n_len;
        // z(φ) = z0 + (t_z·sin φ + n_z·(1 − cos φ))/κ at the turned angle φ = κ·s: with
        // τ = tan(φ/2) the depth condition is (2n_z − c)τ² + 2t_zτ − c = 0, c = κ·dz; the
        // root taken is the one continuous at c = 0.
        let (a, b, c) = (t.z, n.z, kappa * dz);
        let disc = a * a + c * (2.0 * b - c);
        if disc < 0.0 {
            // The circle turns back before that depth: as deep as it goes.
            return *self;
        }
        let tau = c / (a + disc.sqrt());
        let phi = 2.0 * tau.atan();
        let (sin, cos) = phi.sin_cos();
        Pose {
            position: self.position + (t * sin + n * (1.0 - cos)) / kappa,
            tangent: t * cos + n * sin,
        }
    }

    /// The pose after the straight line along the tangent to `depth`.
    pub fn straight_to_depth(&self, depth: f64) -> Pose {
        self.arc_to_depth(DVec2::ZERO, 0.0, depth)
    }

    /// The transverse position (x, y), mm.
    pub fn transverse(&self) -> DVec2 {
        self.position.truncate()
    }
}

/// In the plane: the deflection and slope (y, dy/dz) after the arc of signed curvature `k`
/// (1/mm, toward +y) from (`y`, `slope`) over `dz` mm of depth. Exact: sin θ grows by k·dz, and
/// the chord's slope is tan of the mean angle, (sin θ0 + sin θ1)/(cos θ0 + cos θ1). An arc
/// that turns back before then stops at the turn.
#[inline]
pub fn planar_arc(y: f64, slope: f64, k: f64, dz: f64) -> (f64, f64) {
    if dz <= 0.0 {
        return (y, slope);
    }
    let c0 = 1.0 / (1.0 + slope * slope).sqrt();
    let s0 = slope * c0;
    let s1 = (s0 + k * dz).clamp(-1.0 + 1e-12, 1.0 - 1e-12);
    let c1 = (1.0 - s1 * s1).sqrt();
    (y + dz * (s0 + s1) / (c0 + c1), s1 / c1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arc_reaches_the_depth_on_its_circle() {
        let start = Pose::from_slopes(0.3, -0.2, 10.0, 0.01, -0.02);
        for (bend, kappa) in [
            (DVec2::Y, 0.003),
            (DVec2::new(-0.6, 0.8), 0.01),
            (DVec2::NEG_Y, 0.008),
        ] {
            let end = start.arc_to_depth(bend, kappa, 90.0);
            assert!((end.position.z - 90.0).abs() < 1e-9, "{end:?}");
            // On the circle: the centre is 1/κ along the normal, and the end is 1/κ from it.
            let u = DVec3::new(bend.x, bend.y, 0.0);
            let n = (u - start.tangent * u.dot(start.tangent)).normalize();
            let centre = start.position + n / kappa;
            assert!(((end.position - centre).length() - 1.0 / kappa).abs() < 1e-9);
            assert!((end.tangent.length() - 1.0).abs() < 1e-12);
            assert!(end.tangent.dot(end.position - centre).abs() < 1e-9);
        }
    }

    #[test]
    fn the_planar_closed_form_is_the_spatial_arc_in_the_plane() {
        for (slope, k) in [
            (0.0f64, 0.003f64),
            (0.05, -0.004),
            (-0.08, 0.01),
            (0.02, 0.0),
        ] {
            let start = Pose::from_slopes(0.0, 0.4, 20.0, 0.0, slope);
            let bend = DVec2::new(0.0, k.signum());
            let end = start.arc_to_depth(bend, k.abs(), 110.0);
            let (y, m) = planar_arc(0.4, slope, k, 90.0);
            assert!((y - end.position.y).abs() < 1e-9, "{y} vs {end:?}");
            assert!((m - end.tangent.y / end.tangent.z).abs() < 1e-9);
        }
    }

    #[test]
    fn no_curvature_is_the_straight_line_and_the_small_angle_parabola_is_close() {
        let start = Pose::from_slopes(0.0, 1.0, 0.0, 0.0, 0.02);
        let line = start.straight_to_depth(100.0);
        assert!((line.position.y - 3.0).abs() < 1e-12);
        let arc = start.arc_to_depth(DVec2::Y, 0.003, 100.0);
        let parabola = 1.0 + 0.02 * 100.0 + 0.5 * 0.003 * 100.0 * 100.0;
        // 18.46 against 18.0: the angle reaches 0.32 rad, and an arc bends by cos³θ more per
        // mm of depth than the parabola says.
        assert!(
            (arc.position.y - parabola).abs() < 0.03 * parabola,
            "{arc:?}"
        );
        assert!(
            arc.position.y > parabola,
            "the exact arc bends more per mm of depth"
        );
    }
}
