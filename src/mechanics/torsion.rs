//! Torsion of the needle shaft (Reed, Okamura and Cowan, "Modeling and control of needles with
//! torsional friction", IEEE TBME 2011), quasi-static: the base turns slowly against the
//! shaft's inertia, so only the shaft's torsional rigidity GJ and the Coulomb friction torque
//! per inserted length f matter.
//!
//! While the whole inserted length slips, the torque in the shaft grows linearly from 0 at the
//! tip to f·l at the entry point (inserted length l) and stays f·l along the free length L_f
//! outside the tissue. The twist between base and tip is the integral of torque / GJ:
//!
//! ```text
//! Δ(l) = f·l·(L_f + l/2) / GJ        GJ = G·π·(D⁴ − d⁴)/32
//! ```
//!
//! When the base stops, friction holds the shaft as it is (stick): the tip keeps lagging by Δ.
//! When the base reverses, the twist must unwind and rebuild the other way before the tip
//! moves again: 2Δ of base rotation without tip motion. The tip's roll is the base's roll
//! through a play (backlash) operator of half-width Δ, which is what [`Torsion::tip_roll`]
//! computes. A commanded 180° flip turns the tip by 180° − (Δ − lag already in that
//! direction), and not at all when that slack exceeds 180°.

use crate::scenario::Scenario;

/// The shaft's torsion model (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torsion {
    /// Friction torque per inserted length, N·mm/mm.
    pub friction: f64,
    /// Shaft length outside the tissue, mm.
    pub free_length: f64,
    /// Torsional rigidity G·J of the shaft, N·mm².
    pub rigidity: f64,
}

/// Polar second moment of area of a tube, mm⁴: π·(D⁴ − d⁴)/32.
pub fn polar_moment(outer_diameter: f64, inner_diameter: f64) -> f64 {
    std::f64::consts::PI * (outer_diameter.powi(4) - inner_diameter.powi(4)) / 32.0
}

impl Torsion {
    /// The model `sc` turns on with `needle.torsion.friction > 0`.
    pub fn for_scenario(sc: &Scenario) -> Option<Self> {
        let t = &sc.needle.torsion;
        (t.friction > 0.0).then(|| Self {
            friction: t.friction,
            free_length: t.free_length,
            rigidity: t.shaft_shear_modulus * polar_moment(t.outer_diameter, t.inner_diameter),
        })
    }

    /// The steady lag Δ of the tip behind a turning base at inserted length `inserted` mm, rad.
    pub fn lag(&self, inserted: f64) -> f64 {
        let l = inserted.max(0.0);
        self.friction * l * (self.free_length + 0.5 * l) / self.rigidity
    }

    /// The tip's roll after the base moved to `base` (rad) from a state where the tip was at
    /// `tip`, with play half-width `lag` (rad): the play operator.
    pub fn tip_roll(base: f64, tip: f64, lag: f64) -> f64 {
        tip.clamp(base - lag, base + lag)
    }

    /// How much base rotation (rad, ≥ 0) a rotation of sign `direction` spends before the tip
    /// starts to turn, when the tip now lags the base by `base − tip` and the play is `lag`.
    pub fn slack(base: f64, tip: f64, lag: f64, direction: f64) -> f64 {
        let behind = (base - tip) * direction.signum();
        (lag - behind).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn steel_18g(friction: f64) -> Torsion {
        Torsion {
            friction,
            free_length: 50.0,
            rigidity: 77_000.0 * polar_moment(1.27, 1.0),
        }
    }

    #[test]
    fn rigidity_of_the_papers_needle() {
        // π/32 · (1.27⁴ − 1⁴) = 0.157 22 mm⁴; × 77 GPa = 12 106 N·mm².
        let j = polar_moment(1.27, 1.0);
        assert!((j - 0.157_22).abs() < 1e-4, "{j}");
        assert!((steel_18g(1.0).rigidity - 12_106.0).abs() < 5.0);
    }

    #[test]
    fn steady_lag_is_the_integral_of_the_torque() {
        // Numerical integral of the torque profile: f·(l − s) inside (s from the entry), f·l
        // along the free length.
        let t = steel_18g(0.02);
        let l = 120.0;
        let n = 200_000;
        let ds = l / n as f64;
        let inside: f64 = (0..n)
            .map(|i| t.friction * (l - (i as f64 + 0.5) * ds) * ds)
            .sum();
        let twist = (inside + t.friction * l * t.free_length) / t.rigidity;
        assert!(
            (t.lag(l) - twist).abs() < 1e-9 * twist.max(1.0),
            "{} vs {twist}",
            t.lag(l)
        );
        // f = 0.02 N·mm/mm: 0.02·120·110 / 12 106 = 0.0218 rad (1.25°).
        assert!((t.lag(l) - 0.02 * 120.0 * 110.0 / t.rigidity).abs() < 1e-15);
        assert_eq!(t.lag(0.0), 0.0);
    }

    #[test]
    fn the_tip_follows_through_a_play_of_the_lag() {
        let lag = 0.3;
        // A monotone base rotation from rest: the tip waits for `lag`, then lags by `lag`.
        let mut tip = 0.0;
        for i in 0..=100 {
            let base = PI * i as f64 / 100.0;
            tip = Torsion::tip_roll(base, tip, lag);
            assert!((tip - (base - lag).max(0.0)).abs() < 1e-12);
        }
        assert!((tip - (PI - lag)).abs() < 1e-12);
        // Reversal: 2·lag of base rotation before the tip moves.
        assert!((Torsion::slack(PI, tip, lag, -1.0) - 2.0 * lag).abs() < 1e-12);
        assert!((Torsion::tip_roll(PI - 2.0 * lag + 1e-9, tip, lag) - tip).abs() < 1e-15);
        assert!(Torsion::tip_roll(PI - 2.0 * lag - 0.1, tip, lag) < tip);
        // Same direction again: no slack.
        assert!(Torsion::slack(PI, tip, lag, 1.0) < 1e-12);
    }
}
