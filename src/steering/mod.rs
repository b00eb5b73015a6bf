//! The controller side of an insertion: what needlesteer decides from what it is told, whoever
//! moves the needle. It turns tracker readings into an estimate, asks the controller, schedules
//! flips (budget, rotation direction, the clinician's authority) and, for a linked rig, guards
//! the insertion speed ([`SpeedGuard`]). It never sees the truth: the in-process simulated plant
//! ([`crate::session::Session`]), the rig simulator over TCP and real hardware all feed it the
//! same way. Units: mm, s, rad.

mod arrival;
mod estimation;
mod guard;
mod look_ahead;
mod orders;
mod policy;
mod route;
mod schedule;
mod shaft;
mod target_predictor;

pub use arrival::{ArrivalDecision, ArrivalLaw, ArrivalPrediction, Pose, funnel_is_clear};
pub(crate) use arrival::{ArrivalLaneConstants, TipFilter};
pub use estimation::Lateral;
pub use guard::{GuardChange, GuardInput, GuardLimits, GuardOutput, Resume, SpeedGuard};
pub use look_ahead::{AheadView, ObstacleHold};
pub use orders::{Advice, Authority, RollOrder};
pub use route::first_plan;
pub use shaft::ShaftLookback;
pub use target_predictor::TargetPredictor;

use crate::control::{Action, ControlInput, Controller, Decision, LateralInput, Reason};
use crate::events::{Event, Observer, ReplanReason, Transverse, WarningKind};
use crate::planning::{Desired, NoPlan, Obstacle, Plan, PlanAnswer, PlanRequest};
use crate::scenario::{PlannerSpec, RotationDirection, Scenario, SteeringLaw};
use crate::sensing::{CaptureTruth, Estimate, Estimator, TimePolyfit};

use estimation::Estimation;
use policy::ArrivalSteering;
use route::Route;
use schedule::FlipSchedule;

/// What the controller side made of one tracker reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// The reading as accepted (None: missing, non-finite or refused by the outlier gate), mm.
    pub measured: Option<f64>,
    /// The estimate after it.
    pub estimate: Option<Estimate>,
    /// The controller's decision, when the estimate was available.
    pub decision: Option<Decision>,
    /// The rotation the plant is to carry out now.
    pub order: Option<RollOrder>,
    /// The reading was missing or non-finite.
    pub dropout: bool,
    /// The outlier gate refused the reading.
    pub rejected: bool,
    /// The sliding surface (3D: the sliding vector's length) was past s_s at this decision.
    pub outside_band: bool,
}
/// The controller side's state, by responsibility: what it estimates of the tip
/// ([`estimation`](Estimation), `estimation.rs`), where it steers (the plan, the target and
/// its motion, the guard's look-ahead: [`Route`], `route.rs`), how it turns the needle (the
/// flips, the budget, the clinician's authority: [`FlipSchedule`], `schedule.rs`), and which
/// law decides: the paper's controller, or the arrival law beside it (`policy.rs`).
pub struct Steering {
    pub(crate) estimation: Estimation,
    route: Route,
    pub(crate) schedule: FlipSchedule,
    pub(crate) controller: Controller,
    pub(crate) last_decision: Option<Decision>,
    /// The depth of the last reading, mm.
    last_depth: f64,
    /// The insertion speed at the last reading, mm/s.
    last_speed: f64,
    /// The arrival law (`controller.law = "arrival"`): its tip filter replaces the estimator,
    /// and it decides the rotations.
    arrival: Option<ArrivalSteering>,
}

impl Steering {
    /// The controller side a scenario asks for, with the needle's initial bevel (planning
    /// around its obstacles, if it has any).
    pub fn for_scenario(sc: &Scenario) -> Self {
        Self::with_first_plan(sc, first_plan(sc))
    }

    /// The same with the first plan already made ([`first_plan`] of the same scenario): the
    /// trials of a Monte Carlo run share it, since it depends on the scenario alone.
    pub fn with_first_plan(sc: &Scenario, first: Option<Result<Plan, NoPlan>>) -> Self {
        Self {
            estimation: Estimation::for_scenario(sc),
            route: Route::for_scenario(sc, first),
            schedule: FlipSchedule::for_scenario(sc),
            controller: Controller::for_scenario(sc),
            last_decision: None,
            last_depth: 0.0,
            last_speed: 0.0,
            arrival: ArrivalSteering::for_scenario(sc),
        }
    }

    /// What a 3D controller sees in the transverse plane now; `None` for a planar law or
    /// before both axes have an estimate.
    pub fn transverse_plane(&self) -> Option<Transverse> {
        let Controller::Sliding3d(ctl) = &self.controller else {
            return None;
        };
        let want = self.desired(self.last_depth);
        let lateral = self.lateral_input(0.0, &want, self.last_speed)?;
        let ey = self.at_tip(self.estimation.last_estimate?, 1);
        let input = ControlInput {
            time: 0.0,
            since_sensing: 0.0,
            e: ey.y - want.y,
            de_dt: ey.dy_dt - want.dy_dz * self.last_speed,
            de_dz: ey.dy_dz - want.dy_dz,
            bevel: self.schedule.bevel,
            lateral: Some(lateral),
            roll: self.schedule.roll,
        };
        let (s_x, s_y) = ctl.vector(&input);
        Some(Transverse {
            error: [lateral.e, input.e],
            slope: [lateral.de_dz, ey.dy_dz],
            surface: [s_x, s_y],
            roll: self.schedule.roll,
        })
    }

    /// The x channel as a 3D controller takes it, `to_go` mm before the target's depth; `None`
    /// without a 3D controller or before x has an estimate.
    fn lateral_input(&self, to_go: f64, want: &Desired, speed: f64) -> Option<LateralInput> {
        let l = self.estimation.lateral.as_ref()?;
        let est = self.at_tip(l.last_estimate?, 0);
        Some(LateralInput {
            e: est.y - want.x,
            de_dt: est.dy_dt - want.dx_dz * speed,
            de_dz: est.dy_dz - want.dx_dz,
            to_go,
        })
    }

    /// Take one tracker reading (`None`: the tracker did not find the tip) captured at `capture`
    /// (for a real rig: the measured depth, the reading and the commanded speed), at `time` s,
    /// `since_sensing` s after the tracker first saw the tip, with the tip at `depth` mm.
    /// `hold` forbids starting a rotation now (one is still being carried out, or the data is
    /// not fresh enough to act on). Nor does one start while the needle is not advancing
    /// (`capture.speed` ≤ 0): at rest the fitted ė is the tracker's noise, and turning a
    /// needle that does not advance steers nothing and spends the flip budget.
    #[allow(clippy::too_many_arguments)]
    pub fn on_reading<O: Observer>(
        &mut self,
        time: f64,
        since_sensing: f64,
        depth: f64,
        value: Option<f64>,
        capture: &CaptureTruth,
        hold: bool,
        obs: &mut O,
    ) -> Verdict {
        self.warn_refusal_once(time, depth, obs);
        let advancing = capture.speed > 0.0;
        let hold = hold || !advancing;
        // Nobody reads a Monte Carlo trial's state before its end, and in the hold-off no
        // decision needs an estimate: the fits take the readings without solving (the
        // estimates after it are the same).
        let out = if self.arrival.is_some() {
            self.observe_arrival(time, value, capture)
        } else {
            let solve = self.solves::<O>(since_sensing);
            self.take_lateral(solve);
            let fit = self.reading_to_fit(value, capture.z, 1);
            if solve {
                self.estimation.estimator.push(fit, capture)
            } else {
                self.estimation.estimator.push_unsolved(fit, capture)
            }
        };
        let mut verdict = Verdict {
            measured: None,
            estimate: out.estimate,
            decision: None,
            order: None,
            dropout: false,
            rejected: false,
            outside_band: false,
        };
        match value {
            None => {
                verdict.dropout = true;
                obs.on_event(&Event::Dropout {
                    time,
                    depth,
                    non_finite: false,
                });
            }
            Some(v) if !v.is_finite() => {
                verdict.dropout = true;
                obs.on_event(&Event::Dropout {
                    time,
                    depth,
                    non_finite: true,
                });
            }
            Some(v) if out.rejected => {
                verdict.rejected = true;
                obs.on_event(&Event::OutlierRejected {
                    time,
                    depth,
                    value: v,
                });
            }
            Some(_) => {}
        }
        verdict.measured = value.filter(|v| v.is_finite() && !out.rejected);
        self.estimation.last_measured = verdict.measured;
        self.estimation.last_estimate = out.estimate;
        self.last_depth = capture.z;
        self.last_speed = capture.speed;
        if self.route.replanner.is_some() {
            self.check_tube(time, capture.z, obs);
            self.check_ahead(time, capture.z, obs);
        }
        if let Some(est) = out.estimate {
            let (d, outside) = self.decision_on(
                est,
                time,
                since_sensing,
                depth,
                capture.speed,
                O::WANTS_TICKS,
            );
            verdict.decision = Some(d);
            verdict.outside_band = outside;
        }
        self.last_decision = verdict.decision;
        if let Some(d) = verdict.decision {
            verdict.order = self.apply(d, time, depth, hold, obs);
        }
        verdict
    }

    /// The decision on estimate `est` of a reading at `time` s, `since_sensing` s after the
    /// tracker first saw the tip, with the tip at `depth` mm inserting at `speed` mm/s (the
    /// controller's, or the arrival law's when it decides), and whether s is outside the
    /// band. `watched`: someone shows the arrival prediction.
    #[inline]
    fn decision_on(
        &mut self,
        est: Estimate,
        time: f64,
        since_sensing: f64,
        depth: f64,
        speed: f64,
        watched: bool,
    ) -> (Decision, bool) {
        let input = self.control_input(est, time, since_sensing, depth, speed);
        // Where the arrival law decides, the paper's law gives only its s (the pure laws' full
        // decision is not made).
        let decision = match self.arrival_decision(time, since_sensing, depth, speed, watched) {
            Some((action, reason)) => Decision {
                action,
                reason,
                s: self.controller.surface_value(&input),
            },
            None => self.controller.decide(&input),
        };
        (decision, self.outside_band(&input, decision.s))
    }

    /// Whether s (mm) at `input` is outside the band (never in the hold-off).
    #[inline]
    fn outside_band(&self, input: &ControlInput, s: f64) -> bool {
        input.since_sensing >= self.controller.holdoff() && self.controller.outside_band(input, s)
    }

    /// The controller's input on estimate `est` (see [`decision_on`](Self::decision_on)).
    #[inline]
    fn control_input(
        &self,
        est: Estimate,
        time: f64,
        since_sensing: f64,
        depth: f64,
        speed: f64,
    ) -> ControlInput {
        // At the reading's capture depth (the tip's on a rig may be a later one).
        let want = self.desired(self.last_depth);
        let lateral = self
            .estimation
            .lateral
            .as_ref()
            .and_then(|l| self.lateral_input(l.target_depth - depth, &want, speed));
        let est = if self.estimation.lateral.is_some() {
            self.at_tip(est, 1)
        } else {
            self.predicted(est)
        };
        ControlInput {
            time,
            since_sensing,
            e: est.y - want.y,
            de_dt: est.dy_dt - want.dy_dz * speed,
            de_dz: est.dy_dz - want.dy_dz,
            bevel: self.schedule.bevel,
            lateral,
            roll: self.schedule.roll,
        }
    }

    /// The arrival law's reading `value` (found, finite) on the session's tight loop: exactly
    /// what [`on_reading`](Self::on_reading) does with it for a planar law with no plan, no
    /// tracked target, no latency, automatic flips and the needle advancing, but the carrying
    /// out of a rotation, which the caller does with [`apply`](Self::apply) when the decision
    /// is not to keep. Returns whether the decision (kept as [`last_decision`]
    /// (Self::last_decision), none before the filter has a state) is to act, whether s is
    /// outside the band and whether the filter's gate refused the reading: three flags, not
    /// the decision itself, since a struct handed back through memory at every reading costs
    /// the loop a stalled load.
    #[inline]
    pub(crate) fn on_arrival_reading<O: Observer>(
        &mut self,
        time: f64,
        since_sensing: f64,
        value: f64,
        capture: &CaptureTruth,
        obs: &mut O,
    ) -> ArrivalStep {
        let depth = capture.z;
        self.warn_refusal_once(time, depth, obs);
        let out = self.observe_arrival(time, Some(value), capture);
        if out.rejected {
            obs.on_event(&Event::OutlierRejected { time, depth, value });
        }
        self.estimation.last_measured = (!out.rejected).then_some(value);
        self.estimation.last_estimate = out.estimate;
        self.last_depth = depth;
        self.last_speed = capture.speed;
        let mut step = ArrivalStep {
            acts: false,
            outside_band: false,
            refused: out.rejected,
        };
        let Some(est) = out.estimate else {
            self.last_decision = None;
            return step;
        };
        // Each branch writes its own decision: one value merged from two would be built on
        // the stack and copied, a stalled load at every reading.
        let speed = capture.speed;
        let input = self.control_input(est, time, since_sensing, depth, speed);
        let s = match self.arrival_decision(time, since_sensing, depth, speed, O::WANTS_TICKS) {
            Some((action, reason)) => {
                let s = self.controller.surface_value(&input);
                step.acts = action != Action::Keep;
                self.last_decision = Some(Decision { action, reason, s });
                s
            }
            None => {
                let d = self.controller.decide(&input);
                step.acts = d.action != Action::Keep;
                self.last_decision = Some(d);
                d.s
            }
        };
        step.outside_band = self.outside_band(&input, s);
        step
    }

    /// The latest decision.
    pub fn last_decision(&self) -> Option<Decision> {
        self.last_decision
    }

    /// The Table I threshold s_s, mm, if the controller has one.
    pub fn switching_threshold(&self) -> Option<f64> {
        self.controller.switching_threshold()
    }
}

/// What the tight loop needs of one reading (see [`Steering::on_arrival_reading`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ArrivalStep {
    /// The decision is to act (not to keep the bevel).
    pub(crate) acts: bool,
    /// s was outside the band.
    pub(crate) outside_band: bool,
    /// The filter's gate refused the reading.
    pub(crate) refused: bool,
}

/// The component on axis `axis` (0: x, 1: y) of the bending direction at roll `roll`, rad.
fn bend(roll: f64, axis: usize) -> f64 {
    let (x, y) = crate::control::sliding3d::bending_direction(roll);
    if axis == 0 { x } else { y }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::events::Trace;

    #[test]
    fn the_estimate_is_predicted_forward_by_the_compensated_latency() {
        let sc = crate::scenario::load("paper-set1")
            .expect("bundled")
            .scenario;
        let mut st = Steering::for_scenario(&sc);
        let est = Estimate {
            y: 1.0,
            dy_dt: 0.5,
            dy_dz: 0.25,
        };
        assert_eq!(st.predicted(est), est, "no latency: unchanged");
        st.set_latency_compensation(0.2);
        let p = st.predicted(est);
        assert!((p.y - 1.1).abs() < 1e-12 && p.dy_dt == 0.5 && p.dy_dz == 0.25);
        st.set_latency_compensation(f64::NAN);
        assert_eq!(st.latency_compensation(), 0.0, "non-finite turns it off");
        st.set_latency_compensation(-1.0);
        assert_eq!(st.latency_compensation(), 0.0);
    }

    fn steering() -> Steering {
        let mut sc = crate::scenario::load("paper-set1").unwrap().scenario;
        sc.controller.holdoff = 0.0;
        sc.sensing.derivative = crate::scenario::DerivativeKind::Exact;
        Steering::for_scenario(&sc)
    }

    /// A reading far above y_d with the bevel driving it further: the controller wants a flip.
    fn far_above(s: &mut Steering, hold: bool, obs: &mut Trace) -> Verdict {
        let capture = CaptureTruth {
            z: 50.0,
            y: 3.0,
            tan_theta: 0.02,
            speed: 2.0,
        };
        s.on_reading(10.0, 10.0, 50.0, Some(3.0), &capture, hold, obs)
    }

    #[test]
    fn no_rotation_starts_while_held_and_one_starts_once_released() {
        let mut s = steering();
        let mut obs = Trace::default();
        let held = far_above(&mut s, true, &mut obs);
        assert_eq!(held.decision.map(|d| d.action), Some(Action::Flip));
        assert_eq!(
            held.order, None,
            "held: a rotation under way or untrusted data"
        );
        assert_eq!((s.flips(), s.bevel()), (0, 1));
        let free = far_above(&mut s, false, &mut obs);
        let order = free.order.expect("a flip");
        assert_eq!((order.number, order.to_bevel, s.flips()), (1, -1, 1));
        assert!((order.angle.abs() - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn no_rotation_starts_while_the_needle_does_not_advance() {
        let mut s = steering();
        let mut obs = Trace::default();
        let at_rest = CaptureTruth {
            z: 50.0,
            y: 3.0,
            tan_theta: 0.02,
            speed: 0.0,
        };
        let v = s.on_reading(10.0, 10.0, 50.0, Some(3.0), &at_rest, false, &mut obs);
        assert_eq!(v.decision.map(|d| d.action), Some(Action::Flip));
        assert_eq!(
            v.order, None,
            "at rest: the decision waits for the needle to move"
        );
        assert_eq!((s.flips(), s.bevel()), (0, 1));
        let moving = far_above(&mut s, false, &mut obs);
        assert!(moving.order.is_some(), "moving again: the flip starts");
    }

    #[test]
    fn advisory_mode_asks_and_the_clinician_answers() {
        let mut s = steering();
        s.set_authority(Authority::Advisory);
        let mut obs = Trace::default();
        assert_eq!(far_above(&mut s, false, &mut obs).order, None);
        assert!(s.advice().is_some());
        assert!(
            obs.events
                .iter()
                .any(|e| matches!(e, Event::FlipAdvised { .. }))
        );
        let (order, reaction) = s.clinician_flip(12.5, 51.0, &mut obs).expect("a flip");
        assert_eq!(order.to_bevel, -1);
        assert_eq!(reaction, Some(2.5));
        assert!(s.advice().is_none());
    }
}
