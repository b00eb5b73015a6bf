//! Duty-cycled spinning (eq. 22–23): in each period the needle spins for T_rot (whole turns) and
//! is inserted without rotation for T_ins, so that the mean curvature is
//! k_des = k_max (1 − α) with α = T_rot / (T_rot + T_ins). k_des = 0 means continuous spinning.

use super::{Action, ControlInput, Decision, Reason, SlidingSurface};

/// Open-loop duty-cycle spinning for a desired curvature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DutyCycle {
    /// Surface, for display only.
    pub surface: SlidingSurface,
    /// Desired curvature, 1/mm (sign picks the bevel side during insertion phases).
    pub desired_curvature: f64,
    /// Spin time per period, s (whole turns at the rotation speed).
    pub spin_time: f64,
    /// Full turns per period.
    pub turns: u32,
    /// Period, s.
    pub period: f64,
    next_period: f64,
}

impl DutyCycle {
    /// Duty cycle for k_des (1/mm) with a needle of maximum curvature k_max (1/mm), a period (s)
    /// and the axial rotation speed (rad/s).
    pub fn new(
        surface: SlidingSurface,
        k_des: f64,
        k_max: f64,
        period: f64,
        rotation_speed: f64,
    ) -> Self {
        let alpha = duty_factor(k_des, k_max);
        let turn_time = std::f64::consts::TAU / rotation_speed;
        // Spinning needs a finite rotation speed (validation refuses "inf" for this kind); built
        // directly with an infinite one, the controller never spins rather than spinning zero-length.
        let turns = if turn_time.is_nan() || turn_time <= 0.0 || !turn_time.is_finite() {
            0
        } else {
            let turns = (alpha * period / turn_time).round() as u32;
            if alpha > 0.0 { turns.max(1) } else { turns }
        };
        Self {
            surface,
            desired_curvature: k_des,
            spin_time: turns as f64 * turn_time,
            turns,
            period,
            next_period: f64::NEG_INFINITY,
        }
    }

    /// The realised duty factor α after rounding to whole turns.
    pub fn realised_alpha(&self) -> f64 {
        (self.spin_time / self.period).min(1.0)
    }

    /// Decide at one sample.
    pub fn decide(&mut self, input: &ControlInput) -> Decision {
        let s = self.surface.value(input);
        let side = if self.desired_curvature < 0.0 { -1 } else { 1 };
        if self.desired_curvature != 0.0 && input.bevel != side {
            return Decision {
                action: Action::Flip,
                reason: Reason::DutyCycleInsert,
                s,
            };
        }
        if input.time >= self.next_period && self.turns > 0 {
            self.next_period = input.time + self.spin_time.max(self.period);
            return Decision {
                action: Action::Spin {
                    duration: self.spin_time,
                    turns: self.turns,
                },
                reason: Reason::DutyCycleSpin,
                s,
            };
        }
        Decision {
            action: Action::Keep,
            reason: Reason::DutyCycleInsert,
            s,
        }
    }
}

/// α of eq. 23 for a desired curvature: 1 − |k_des| / k_max, clamped to [0, 1].
pub fn duty_factor(k_des: f64, k_max: f64) -> f64 {
    (1.0 - k_des.abs() / k_max).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infinite_rotation_speed_never_spins() {
        use crate::scenario::SurfaceKind;
        let surface = SlidingSurface {
            kind: SurfaceKind::Time,
            b: 1.0,
            c: 1.0,
        };
        let mut dc = DutyCycle::new(surface, 0.0, 0.002, 1.0, f64::INFINITY);
        assert_eq!(dc.turns, 0);
        let input = ControlInput {
            time: 5.0,
            since_sensing: 5.0,
            e: 0.0,
            de_dt: 0.0,
            de_dz: 0.0,
            bevel: 1,
            lateral: None,
            roll: 0.0,
        };
        assert_eq!(dc.decide(&input).action, Action::Keep);
    }

    #[test]
    fn eq_23_duty_factor() {
        assert_eq!(duty_factor(0.0, 0.002), 1.0);
        assert!((duty_factor(0.001, 0.002) - 0.5).abs() < 1e-15);
        assert_eq!(duty_factor(0.002, 0.002), 0.0);
    }
}
