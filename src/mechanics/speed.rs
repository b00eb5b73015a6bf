//! Speed-dependent path curvature: k(v) = k_ref · (v / v_ref)^(−β). Faster insertion cuts the
//! tissue with less time for the bevel's lateral load to deflect the tip in some gels (β > 0);
//! the literature is split on the sign and size, so β is a scenario key (docs/bench.md says
//! which value is a guess). β = 0 is off.

use crate::scenario::Scenario;

/// Slowest speed at which the law is applied, mm/s (below it the factor is held).
pub const MIN_SPEED: f64 = 0.05;

/// The speed law (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedCurvature {
    /// β, the exponent.
    pub exponent: f64,
    /// v_ref, mm/s: the speed at which the stated curvature holds.
    pub reference_speed: f64,
}

impl SpeedCurvature {
    /// The law `sc` turns on with `tissue.speed_exponent ≠ 0`.
    pub fn for_scenario(sc: &Scenario) -> Option<Self> {
        (sc.tissue.speed_exponent != 0.0).then_some(Self {
            exponent: sc.tissue.speed_exponent,
            reference_speed: sc.tissue.reference_speed,
        })
    }

    /// The factor on the curvature at speed `v` mm/s.
    pub fn factor(&self, v: f64) -> f64 {
        (v.max(MIN_SPEED) / self.reference_speed).powf(-self.exponent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_is_the_power_law() {
        let law = SpeedCurvature {
            exponent: 0.5,
            reference_speed: 2.0,
        };
        assert_eq!(law.factor(2.0), 1.0);
        assert!((law.factor(4.0) - 0.5f64.sqrt()).abs() < 1e-15);
        assert!((law.factor(0.5) - 2.0).abs() < 1e-15);
        assert_eq!(law.factor(0.0), law.factor(MIN_SPEED));
    }
}
