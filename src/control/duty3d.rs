//! Duty-cycled spinning as a proportional 3D law (`controller.kind = "duty3d"`), after Minhas
//! et al., *Modeling of needle steering via duty-cycled spinning* (EMBC 2007): in each period
//! the needle spins whole turns for a share α of it and is inserted without rotation for the
//! rest, so the path's mean curvature is κ(1 − α) along the bending direction it is held at.
//!
//! The law is proportional to what one arc needs: at the start of each period it takes the
//! target's offset from the tip's tangent line at the target's depth, d⊥ = −(e + de/dz·Δz)
//! per axis (Δz: the depth to go), the curvature of the one arc that reaches it,
//! κ_req = 2|d⊥| / (Δz² + |d⊥|²) (`scenario::reach`'s closed form), and α = 1 − κ_req/κ
//! (eq. 23, clamped to [0, 1]). It spins ⌊α·T / T_turn⌉ whole turns, then rolls the bevel so it
//! bends along d⊥ and inserts until the period ends.

use std::f64::consts::TAU;

use super::duty_cycle::duty_factor;
use super::sliding3d::{roll_toward, wrap_angle};
use super::{Action, ControlInput, Decision, Reason, SlidingSurface};

/// Below this the bevel counts as aimed, rad.
const AIMED: f64 = 1e-6;

/// The duty-cycled proportional 3D law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Duty3d {
    /// The surface, for display only.
    pub surface: SlidingSurface,
    /// No rotations for this long after sensing starts, s.
    pub holdoff: f64,
    /// The needle's curvature κ the duty factor is taken against, 1/mm.
    pub curvature: f64,
    /// The period T, s.
    pub period: f64,
    /// The most one tracker period's spin step may turn, rad (just under one period at the
    /// actuator's speed).
    pub step: f64,
    /// One whole turn at the actuator's speed, s.
    pub turn_time: f64,
    period_end: f64,
    spin_left: f64,
    aim: f64,
    last_roll: f64,
}

impl Duty3d {
    /// The law for a needle of curvature `curvature` (1/mm) with a period of `period` s, an
    /// actuator of `rotation_speed` rad/s sampled at `rate` Hz, and no rotations for `holdoff`
    /// s after sensing starts.
    pub fn new(
        surface: SlidingSurface,
        holdoff: f64,
        curvature: f64,
        period: f64,
        rotation_speed: f64,
        rate: f64,
    ) -> Self {
        Self {
            surface,
            holdoff,
            curvature,
            period,
            step: rotation_speed / rate * super::SPIN_STEP_SHARE,
            turn_time: TAU / rotation_speed,
            period_end: f64::NEG_INFINITY,
            spin_left: 0.0,
            aim: 0.0,
            last_roll: 0.0,
        }
    }

    /// The curvature one arc from the tip needs to reach the target (1/mm), and the roll that
    /// bends toward it (rad; `None` on the tangent line).
    pub fn required(input: &ControlInput) -> (f64, Option<f64>) {
        let (e_x, m_x, to_go) = match input.lateral {
            Some(l) => (l.e, l.de_dz, l.to_go.max(1.0)),
            None => (0.0, 0.0, 1.0),
        };
        let d_x = -(e_x + m_x * to_go);
        let d_y = -(input.e + input.de_dz * to_go);
        let off = d_x.hypot(d_y);
        let kappa = 2.0 * off / (to_go * to_go + off * off);
        (kappa, (off > 0.0).then(|| roll_toward(d_x, d_y)))
    }

    /// The duty factor α the law would set now.
    pub fn alpha(&self, input: &ControlInput) -> f64 {
        duty_factor(Self::required(input).0, self.curvature)
    }

    /// Decide at one sample: the spin steps first, then the aim, then insertion.
    pub fn decide(&mut self, input: &ControlInput) -> Decision {
        let s = self.surface.value(input);
        let spun = (input.roll - self.last_roll).max(0.0);
        self.last_roll = input.roll;
        self.spin_left = (self.spin_left - spun).max(0.0);
        let decision = |action, reason| Decision { action, reason, s };
        if input.since_sensing < self.holdoff {
            return decision(Action::Keep, Reason::Holdoff);
        }
        if input.time >= self.period_end {
            let (kappa, aim) = Self::required(input);
            let alpha = duty_factor(kappa, self.curvature);
            let turns = if self.turn_time.is_finite() && self.turn_time > 0.0 {
                (alpha * self.period / self.turn_time).round()
            } else {
                0.0
            };
            self.spin_left = turns * TAU;
            self.aim = aim.unwrap_or(input.roll);
            self.period_end = input.time + self.period.max(turns * self.turn_time);
        }
        if self.spin_left > AIMED {
            return decision(
                Action::Roll {
                    angle: self.step.min(self.spin_left),
                },
                Reason::DutyCycleSpin,
            );
        }
        let off = wrap_angle(self.aim - input.roll);
        if off.abs() > AIMED {
            return decision(Action::Roll { angle: off }, Reason::Reorient);
        }
        decision(Action::Keep, Reason::DutyCycleInsert)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::LateralInput;
    use crate::scenario::SurfaceKind;
    use std::f64::consts::PI;

    fn law() -> Duty3d {
        let surface = SlidingSurface {
            kind: SurfaceKind::Time,
            b: 15.0,
            c: 1.0,
        };
        Duty3d::new(surface, 0.0, 0.003, 2.0, 5.0 * PI, 20.0)
    }

    fn input(time: f64, e_x: f64, e_y: f64, roll: f64, to_go: f64) -> ControlInput {
        ControlInput {
            time,
            since_sensing: time,
            e: e_y,
            de_dt: 0.0,
            de_dz: 0.0,
            bevel: 1,
            lateral: Some(LateralInput {
                e: e_x,
                de_dt: 0.0,
                de_dz: 0.0,
                to_go,
            }),
            roll,
        }
    }

    #[test]
    fn the_required_arc_is_the_closed_form_and_bends_toward_the_target() {
        // The target 2 mm toward −x at 100 mm: κ = 2·2 / (100² + 2²), bending toward −x (roll π/2).
        let (k, aim) = Duty3d::required(&input(0.0, 2.0, 0.0, 0.0, 100.0));
        assert!((k - 4.0 / 10004.0).abs() < 1e-15);
        assert!((aim.expect("off the line") - PI / 2.0).abs() < 1e-12);
        // On the tangent line: spin all the way (α = 1), nothing to aim at.
        let (k, aim) = Duty3d::required(&input(0.0, 0.0, 0.0, 0.0, 100.0));
        assert_eq!((k, aim), (0.0, None));
    }

    #[test]
    fn a_period_spins_its_whole_turns_then_aims_then_inserts() {
        let mut c = law();
        // κ_req ≈ 0.0015 of κ = 0.003: α ≈ 0.5, about 1 s of the 2 s period in whole turns of 0.4 s.
        let e_x = 0.0015 * 100.0 * 100.0 / 2.0;
        let first = input(0.0, e_x, 0.0, 0.0, 100.0);
        let alpha = c.alpha(&first);
        let turns = (alpha * 2.0 / 0.4f64).round();
        let (mut t, mut roll, mut spun) = (0.0, 0.0, 0.0);
        loop {
            let d = c.decide(&input(t, e_x, 0.0, roll, 100.0));
            match (d.action, d.reason) {
                (Action::Roll { angle }, Reason::DutyCycleSpin) => {
                    assert!(angle > 0.0 && angle <= c.step + 1e-12);
                    spun += angle;
                    roll += angle;
                }
                (Action::Roll { angle }, Reason::Reorient) => roll += angle,
                (Action::Keep, Reason::DutyCycleInsert) => break,
                other => panic!("{other:?}"),
            }
            t += 0.05;
        }
        assert!(
            (spun - turns * TAU).abs() < 1e-9,
            "{spun} rad for {turns} turns"
        );
        assert!(
            (wrap_angle(roll) - PI / 2.0).abs() < 1e-9,
            "aimed toward −x: {roll}"
        );
        // It inserts until the period ends, then starts the next.
        let d = c.decide(&input(1.9, e_x, 0.0, roll, 100.0));
        assert_eq!(d.action, Action::Keep);
        let d = c.decide(&input(2.05, e_x, 0.0, roll, 100.0));
        assert_eq!(d.reason, Reason::DutyCycleSpin);
    }

    #[test]
    fn a_spin_step_that_was_not_carried_out_is_ordered_again() {
        let mut c = law();
        let d0 = c.decide(&input(0.0, 0.0, 0.0, 0.0, 100.0));
        assert_eq!(d0.reason, Reason::DutyCycleSpin);
        // The roll did not change (the step was held): the whole spin is still to come.
        let left = c.spin_left;
        let d1 = c.decide(&input(0.05, 0.0, 0.0, 0.0, 100.0));
        assert_eq!(d1.reason, Reason::DutyCycleSpin);
        assert_eq!(c.spin_left, left);
    }
}
