//! The bevel's lateral force on the tissue displaces the tissue around the tip, and a target
//! embedded there with it. Kelvin's solution for a point force F in an infinite, homogeneous,
//! isotropic elastic solid (shear modulus G, Poisson's ratio ν) gives the displacement at r:
//!
//! ```text
//! u(r) = [ (3 − 4ν)·F + (F·r̂) r̂ ] / (16 π G (1 − ν) |r|)
//! ```
//!
//! The tissue pushes the tip toward the bevel side (that is why the needle curves), so the tip
//! pushes the tissue the other way: F = −F·y_b. The force acts on the bevel face, not a point:
//! |r| is regularised to √(|r|² + a²) with a the needle's outer radius. Small strains: the
//! displacement is evaluated at the planned target. Units: N, kPa, mm.

use glam::DVec3;

use crate::scenario::Scenario;

/// The displacement field of the bevel's force (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TissuePush {
    /// The force's magnitude, N.
    pub force: f64,
    /// The tissue's shear modulus, N/mm² (kPa / 1000).
    pub shear_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Regularisation radius a, mm (the needle's outer radius).
    pub core_radius: f64,
}

impl TissuePush {
    /// The field `sc` turns on with `target.bevel_force > 0`.
    pub fn for_scenario(sc: &Scenario) -> Option<Self> {
        (sc.target.bevel_force > 0.0).then_some(Self {
            force: sc.target.bevel_force,
            shear_modulus: sc.tissue.shear_modulus * 1e-3,
            poisson_ratio: sc.tissue.poisson_ratio,
            core_radius: sc.needle.radius,
        })
    }

    /// Displacement (mm) at `offset` (mm, from the tip) of a force along the unit vector
    /// `direction` (the force on the tissue).
    pub fn displacement(&self, offset: DVec3, direction: DVec3) -> DVec3 {
        let nu = self.poisson_ratio;
        let f = direction * self.force;
        let r2 = offset.length_squared() + self.core_radius * self.core_radius;
        let r = r2.sqrt();
        let along = offset * (f.dot(offset) / r2);
        (f * (3.0 - 4.0 * nu) + along)
            / (16.0 * std::f64::consts::PI * self.shear_modulus * (1.0 - nu) * r)
    }

    /// The displacement of the target at `target` by the bevel's force with the tip at `tip`
    /// and its bevel side `bevel_side` (unit vector y_b): the force on the tissue is −y_b.
    pub fn target_shift(&self, tip: DVec3, bevel_side: DVec3, target: DVec3) -> DVec3 {
        self.displacement(target - tip, -bevel_side)
    }

    /// The largest shift, with the tip at the target, mm: F(3 − 4ν) / (16 π G (1 − ν) a).
    pub fn shift_at_the_tip(&self) -> f64 {
        let nu = self.poisson_ratio;
        self.force * (3.0 - 4.0 * nu)
            / (16.0 * std::f64::consts::PI * self.shear_modulus * (1.0 - nu) * self.core_radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn push(core: f64) -> TissuePush {
        TissuePush {
            force: 0.05,
            shear_modulus: 8e-3,
            poisson_ratio: 0.45,
            core_radius: core,
        }
    }

    #[test]
    fn ahead_of_the_tip_the_shift_is_along_the_force_and_falls_as_one_over_r() {
        let p = push(0.0);
        let dir = DVec3::new(0.0, -1.0, 0.0);
        let u = p.displacement(DVec3::new(0.0, 0.0, 10.0), dir);
        let expected = 0.05 * (3.0 - 1.8) / (16.0 * std::f64::consts::PI * 8e-3 * 0.55 * 10.0);
        assert!((u - dir * expected).length() < 1e-15, "{u}");
        let u20 = p.displacement(DVec3::new(0.0, 0.0, 20.0), dir);
        assert!((u20.y * 2.0 - u.y).abs() < 1e-15);
        // Along the force the extra term adds F/(16πG(1−ν)r): (4 − 4ν) in all.
        let on_axis = p.displacement(DVec3::new(0.0, -10.0, 0.0), dir);
        assert!((on_axis.y / u.y - (4.0 - 1.8) / (3.0 - 1.8)).abs() < 1e-12);
        let p = push(0.635);
        assert!((p.displacement(DVec3::ZERO, dir).length() - p.shift_at_the_tip()).abs() < 1e-15);
    }

    #[test]
    fn the_field_satisfies_navier_s_equation() {
        // G ∇²u + G/(1 − 2ν) ∇(∇·u) = 0 away from the force (central differences, h = 1e-3).
        let p = push(0.0);
        let dir = DVec3::new(0.3, -0.9, 0.1).normalize();
        let u = |x: DVec3| p.displacement(x, dir);
        let h = 1e-3;
        let e = [DVec3::X, DVec3::Y, DVec3::Z];
        for x in [DVec3::new(1.0, 2.0, 3.0), DVec3::new(-4.0, 0.5, 2.0)] {
            let mut lap = DVec3::ZERO;
            for ei in e {
                lap += (u(x + ei * h) - 2.0 * u(x) + u(x - ei * h)) / (h * h);
            }
            let div = |x: DVec3| -> f64 {
                e.iter()
                    .enumerate()
                    .map(|(i, &ei)| (u(x + ei * h)[i] - u(x - ei * h)[i]) / (2.0 * h))
                    .sum()
            };
            let grad_div = DVec3::new(
                (div(x + e[0] * h) - div(x - e[0] * h)) / (2.0 * h),
                (div(x + e[1] * h) - div(x - e[1] * h)) / (2.0 * h),
                (div(x + e[2] * h) - div(x - e[2] * h)) / (2.0 * h),
            );
            let residual = lap + grad_div / (1.0 - 2.0 * p.poisson_ratio);
            assert!(
                residual.length() < 1e-4 * lap.length().max(1e-3),
                "{residual} vs {lap}"
            );
        }
    }
}
