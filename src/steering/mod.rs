//! The controller side of an insertion: what needlesteer decides from what it is told, whoever
//! moves the needle. It turns tracker readings into an estimate, asks the controller, schedules
//! flips (budget, rotation direction, the clinician's authority) and, for a linked rig, guards
//! the insertion speed ([`SpeedGuard`]). It never sees the truth: the in-process simulated plant
//! ([`crate::session::Session`]), the rig simulator over TCP and real hardware all feed it the
//! same way. Units: mm, s, rad.

mod arrival;
mod guard;
mod look_ahead;
mod orders;
mod shaft;
mod target_predictor;

pub use arrival::{ArrivalDecision, ArrivalLaw, ArrivalPrediction, Pose, funnel_is_clear};
pub use guard::{GuardChange, GuardInput, GuardLimits, GuardOutput, Resume, SpeedGuard};
pub use look_ahead::{AheadView, ObstacleHold};
pub use orders::{Advice, Authority, RollOrder};
pub use shaft::ShaftLookback;
pub use target_predictor::TargetPredictor;

use crate::control::{Action, ControlInput, Controller, Decision, LateralInput, Reason};
use crate::events::{Event, Observer, ReplanReason, Transverse, WarningKind};
use crate::planning::{Desired, NoPlan, Obstacle, Plan, Problem};
use crate::scenario::{PlannerSpec, RotationDirection, Scenario, SteeringLaw};
use crate::sensing::{CaptureTruth, Estimate, Estimator, TimePolyfit};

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

/// The out-of-plane channel of the controller side: x's own estimator, on the same fit as y's.
#[derive(Debug, Clone)]
pub struct Lateral {
    estimator: Estimator,
    target: f64,
    /// The target's depth, mm.
    target_depth: f64,
    last_estimate: Option<Estimate>,
    last_measured: Option<f64>,
}

impl Lateral {
    /// The latest estimate of x (its `y` field is x, mm; its derivatives are x's).
    pub fn last_estimate(&self) -> Option<Estimate> {
        self.last_estimate
    }

    /// The latest accepted x reading, mm.
    pub fn last_measured(&self) -> Option<f64> {
        self.last_measured
    }

    /// x_d, mm.
    pub fn target(&self) -> f64 {
        self.target
    }

    /// The target's depth, mm (the depth to go is measured to it).
    pub fn target_depth(&self) -> f64 {
        self.target_depth
    }
}

/// What the controller side re-plans with: the obstacles (margins widened for following),
/// the planner's settings, and where and when it planned last.
#[derive(Debug, Clone)]
struct Replanner {
    obstacles: Vec<Obstacle>,
    /// The obstacles with their own margins (not widened), that the guard's look-ahead keeps
    /// clear of.
    guarded: Vec<Obstacle>,
    spec: PlannerSpec,
    kappa_max: f64,
    /// The needle's nominal curvature, 1/mm: a target past the plan's bound but within one
    /// clear arc of it is steered to directly.
    needle_kappa: f64,
    planar: bool,
    /// The target the plan ends at, mm.
    planned_target: glam::DVec3,
    /// When it last tried, s.
    last_try: f64,
    /// Re-plans made.
    replans: u32,
    /// The last try failed (warned once per streak).
    failing: bool,
}

/// Slack on the re-plan period, s: readings come on the tracker's clock, and a reading one
/// period after the last try must count as due despite the rounding of the times' difference.
const PERIOD_SLACK: f64 = 1e-6;

impl Replanner {
    /// Whether a re-plan may be tried at `time` s: re-planning is on and the last try is at
    /// least one period (`1 / planner.rate`) ago.
    fn due(&self, time: f64) -> bool {
        self.spec.rate > 0.0 && time - self.last_try >= 1.0 / self.spec.rate - PERIOD_SLACK
    }

    /// A try at `time` s: the next is due one period after this period's start. Readings
    /// come on a jittery clock (a link's), so the periods are kept in step rather than
    /// restarted at each try: on average at most `planner.rate` tries a second, and one per
    /// period while something asks at every reading.
    fn tried(&mut self, time: f64) {
        let period = 1.0 / self.spec.rate;
        self.last_try = if self.spec.rate > 0.0 && time - self.last_try < 2.0 * period {
            self.last_try + period
        } else {
            time
        };
    }

    /// What re-planning around `sc`'s obstacles needs; `None` without obstacles.
    fn for_scenario(sc: &Scenario) -> Option<Self> {
        (!sc.obstacles.is_empty()).then(|| Replanner {
            obstacles: crate::planning::planning_obstacles(sc),
            guarded: crate::planning::obstacles_of(&sc.obstacles),
            spec: sc.planner,
            kappa_max: crate::planning::kappa_max(sc),
            needle_kappa: sc.needle.curvature,
            planar: !sc.controller.kind_is_3d(),
            planned_target: crate::scenario::target_point(sc),
            last_try: f64::NEG_INFINITY,
            replans: 0,
            failing: false,
        })
    }
}

/// The plan a scenario's controller side starts with: `None` without obstacles, else the plan
/// around them or why there is none (`planning::plan_scenario`).
pub fn first_plan(sc: &Scenario) -> Option<Result<Plan, NoPlan>> {
    (!sc.obstacles.is_empty()).then(|| crate::planning::plan_scenario(sc).map(|p| p.plan))
}

/// How far the tracked target may be from the plan's end before a re-plan, mm.
const TARGET_MOVED: f64 = 0.1;

/// The controller side's state: estimator, controller and flip scheduling.
pub struct Steering {
    pub(crate) estimator: Estimator,
    pub(crate) controller: Controller,
    target_deflection: f64,
    max_rotations: u32,
    direction: RotationDirection,
    authority: Authority,
    advice: Option<Advice>,
    pub(crate) last_estimate: Option<Estimate>,
    pub(crate) last_decision: Option<Decision>,
    pub(crate) last_measured: Option<f64>,
    flips: u32,
    pub(crate) bevel: i8,
    /// The roll the controller side ordered so far (where it believes the bevel is), rad.
    roll: f64,
    /// The out-of-plane channel, for a 3D controller.
    lateral: Option<Lateral>,
    /// For a 3D controller with a tracker behind the tip: each axis's carry from the shaft to
    /// the tip, x then y.
    lookback: Option<[ShaftLookback; 2]>,
    /// The x reading [`on_reading`](Self::on_reading) takes before its own, as
    /// [`on_lateral_reading`](Self::on_lateral_reading) left it.
    pending_lateral: Option<(Option<f64>, CaptureTruth)>,
    /// Nobody reads the state until the run ends (a Monte Carlo trial run to its end).
    unwatched_to_the_end: bool,
    /// The path planned around the obstacles: its (x, y) at each depth replaces the fixed
    /// target in e.
    plan: Option<Plan>,
    /// Why the scenario's obstacles have no plan (the controller then steers at the target).
    no_plan: Option<NoPlan>,
    /// The depth of the last reading, mm.
    last_depth: f64,
    /// The insertion speed at the last reading, mm/s.
    last_speed: f64,
    /// What re-planning needs, when the scenario has obstacles.
    replanner: Option<Replanner>,
    /// Where the tracker last saw the target, mm (none: it is where it was planned).
    tracked_target: Option<glam::DVec3>,
    /// Where the tracked target will be when the tip arrives, mm: what the controller steers
    /// and plans to (the tracked position when its motion is not predictable).
    aim: Option<glam::DVec3>,
    /// The tracked target's motion, fitted to predict `aim`.
    predictor: TargetPredictor,
    budget_warned: bool,
    /// The look-ahead's last finding: the path ahead with the bevel kept, to the obstacles.
    ahead: Option<AheadView>,
    /// The look-ahead found the path ahead entering a margin that no re-plan avoids: the
    /// needle must not advance.
    hold: Option<ObstacleHold>,
    /// The tracker's latency the controller compensates, s (0: none).
    latency_compensation: f64,
    /// The arrival law (`controller.law = "arrival"`): its tip filter replaces the estimator,
    /// and it decides the rotations.
    arrival: Option<ArrivalSteering>,
}

/// The arrival law as the controller side runs it: the law, the target's depth, and whether it
/// may leave the plan in hand for the target.
#[derive(Debug, Clone)]
struct ArrivalSteering {
    law: ArrivalLaw,
    target_depth: f64,
    /// Every path the law may take from the tip to the target clears the obstacles (always
    /// true without a plan); checked at most every [`FUNNEL_PERIOD`] s until it is.
    free: bool,
    funnel_checked_at: f64,
}

/// How often the arrival law checks whether it may leave the plan for the target, s.
const FUNNEL_PERIOD: f64 = 0.1;

impl Steering {
    /// The controller side a scenario asks for, with the needle's initial bevel (planning
    /// around its obstacles, if it has any).
    pub fn for_scenario(sc: &Scenario) -> Self {
        Self::with_first_plan(sc, first_plan(sc))
    }

    /// The same with the first plan already made ([`first_plan`] of the same scenario): the
    /// trials of a Monte Carlo run share it, since it depends on the scenario alone.
    pub fn with_first_plan(sc: &Scenario, first: Option<Result<Plan, NoPlan>>) -> Self {
        let (plan, no_plan) = match first {
            None => (None, None),
            Some(Ok(p)) => (Some(p), None),
            Some(Err(e)) => (None, Some(e)),
        };
        Self {
            estimator: Estimator::for_scenario(sc),
            controller: Controller::for_scenario(sc),
            target_deflection: sc.target.deflection,
            max_rotations: sc.controller.max_rotations,
            direction: sc.needle.rotation_direction,
            authority: Authority::Automatic,
            advice: None,
            last_estimate: None,
            last_decision: None,
            last_measured: None,
            flips: 0,
            bevel: if sc.needle.initial_bevel >= 0 { 1 } else { -1 },
            roll: if sc.needle.initial_bevel >= 0 {
                0.0
            } else {
                std::f64::consts::PI
            },
            lateral: sc.controller.kind_is_3d().then(|| Lateral {
                estimator: Estimator::for_scenario(sc),
                target: sc.target.lateral,
                target_depth: sc.insertion.depth,
                last_estimate: None,
                last_measured: None,
            }),
            pending_lateral: None,
            unwatched_to_the_end: false,
            plan,
            no_plan,
            last_depth: 0.0,
            last_speed: 0.0,
            replanner: Replanner::for_scenario(sc),
            tracked_target: None,
            aim: None,
            predictor: TargetPredictor::default(),
            budget_warned: false,
            ahead: None,
            hold: None,
            lookback: (sc.controller.kind_is_3d()
                && sc.sensing.behind_tip > 0.0
                && sc.controller.law == SteeringLaw::Paper)
                .then(|| {
                    let k = sc.sensing.shaft_curvature.unwrap_or(sc.needle.curvature);
                    [ShaftLookback::new(sc.sensing.behind_tip, k); 2]
                }),
            latency_compensation: if sc.sensing.compensate_latency {
                sc.sensing.latency
            } else {
                0.0
            },
            arrival: (sc.controller.law == SteeringLaw::Arrival).then(|| {
                let roll = if sc.needle.initial_bevel >= 0 {
                    0.0
                } else {
                    std::f64::consts::PI
                };
                ArrivalSteering {
                    law: ArrivalLaw::for_scenario(sc, !sc.controller.kind_is_3d(), roll),
                    target_depth: sc.insertion.depth,
                    free: sc.obstacles.is_empty(),
                    funnel_checked_at: f64::NEG_INFINITY,
                }
            }),
        }
    }

    /// The arrival law's last prediction of where the tip lands, with the law in use
    /// (`controller.law = "arrival"`).
    pub fn arrival_prediction(&self) -> Option<ArrivalPrediction> {
        self.arrival.as_ref().and_then(|a| a.law.prediction())
    }

    /// The arrival law's state, with the law in use.
    pub fn arrival_law(&self) -> Option<&ArrivalLaw> {
        self.arrival.as_ref().map(|a| &a.law)
    }

    /// Whether the arrival law steers to the target now (not following the plan in hand):
    /// `None` without the law.
    pub fn arrival_is_free(&self) -> Option<bool> {
        self.arrival.as_ref().map(|a| a.free || self.plan.is_none())
    }

    /// Whether the run goes to its end with nobody reading the state in between (a Monte Carlo
    /// trial): then the hold-off's readings go into the fits without solving for estimates no
    /// decision needs, and [`last_estimate`](Self::last_estimate) and
    /// [`last_decision`](Self::last_decision) are `None` until the hold-off ends.
    pub fn set_unwatched_to_the_end(&mut self, on: bool) {
        self.unwatched_to_the_end = on;
    }

    /// Compensate a tracker latency of `secs` s: each decision is taken on the estimate
    /// predicted forward by it, y + ẏ·latency (the fitted derivative), so the controller acts
    /// on where the tip is when the command lands rather than where it was imaged. Negative or
    /// non-finite values turn it off.
    pub fn set_latency_compensation(&mut self, secs: f64) {
        self.latency_compensation = if secs.is_finite() { secs.max(0.0) } else { 0.0 };
    }

    /// The latency compensated, s.
    pub fn latency_compensation(&self) -> f64 {
        self.latency_compensation
    }

    /// The estimate at command time: `est` (at acquisition) predicted forward by the latency.
    pub fn predicted(&self, est: Estimate) -> Estimate {
        if self.latency_compensation > 0.0 {
            Estimate {
                y: est.y + est.dy_dt * self.latency_compensation,
                ..est
            }
        } else {
            est
        }
    }

    /// The estimate the 3D controller acts on for axis `axis` (0: x, 1: y):
    /// [`predicted`](Self::predicted) by the latency, then carried from the tracked point on
    /// the shaft to the tip ([`ShaftLookback`]; its slope is what the rolls aim by, so a lag
    /// there overshoots).
    fn at_tip(&self, est: Estimate, axis: usize) -> Estimate {
        let est = self.predicted(est);
        match &self.lookback {
            Some(l) => l[axis].at_tip(est),
            None => est,
        }
    }

    /// The reading the estimator of axis `axis` fits: `value` as read, or carried by the
    /// shaft's lookback.
    fn reading_to_fit(&mut self, value: Option<f64>, depth: f64, axis: usize) -> Option<f64> {
        let roll = self.roll;
        match &mut self.lookback {
            Some(l) => l[axis].reading_to_fit(value, depth, bend(roll, axis)),
            None => value,
        }
    }

    /// Whether the controller steers out of the plane: it wants each reading's x
    /// ([`on_lateral_reading`](Self::on_lateral_reading)) before the reading itself.
    pub fn wants_lateral(&self) -> bool {
        self.lateral.is_some()
    }

    /// The out-of-plane channel, for a 3D controller.
    pub fn lateral(&self) -> Option<&Lateral> {
        self.lateral.as_ref()
    }

    /// What a 3D controller sees in the transverse plane now; `None` for a planar law or
    /// before both axes have an estimate.
    pub fn transverse_plane(&self) -> Option<Transverse> {
        let Controller::Sliding3d(ctl) = &self.controller else {
            return None;
        };
        let want = self.desired(self.last_depth);
        let lateral = self.lateral_input(0.0, &want, self.last_speed)?;
        let ey = self.at_tip(self.last_estimate?, 1);
        let input = ControlInput {
            time: 0.0,
            since_sensing: 0.0,
            e: ey.y - want.y,
            de_dt: ey.dy_dt - want.dy_dz * self.last_speed,
            de_dz: ey.dy_dz - want.dy_dz,
            bevel: self.bevel,
            lateral: Some(lateral),
            roll: self.roll,
        };
        let (s_x, s_y) = ctl.vector(&input);
        Some(Transverse {
            error: [lateral.e, input.e],
            slope: [lateral.de_dz, ey.dy_dz],
            surface: [s_x, s_y],
            roll: self.roll,
        })
    }

    /// The x channel as a 3D controller takes it, `to_go` mm before the target's depth; `None`
    /// without a 3D controller or before x has an estimate.
    fn lateral_input(&self, to_go: f64, want: &Desired, speed: f64) -> Option<LateralInput> {
        let l = self.lateral.as_ref()?;
        let est = self.at_tip(l.last_estimate?, 0);
        Some(LateralInput {
            e: est.y - want.x,
            de_dt: est.dy_dt - want.dx_dz * speed,
            de_dz: est.dy_dz - want.dx_dz,
            to_go,
        })
    }

    /// Whether a reading `since_sensing` s after sensing started is fitted with its estimate
    /// solved (or only taken into the fit: in an unwatched run's hold-off, where no decision
    /// needs it).
    #[inline]
    fn solves<O: Observer>(&self, since_sensing: f64) -> bool {
        self.solves_in_holdoff::<O>() || since_sensing >= self.controller.holdoff()
    }

    /// Whether readings in the hold-off are fitted with their estimates solved: unless the run
    /// goes to its end unwatched ([`set_unwatched_to_the_end`](Self::set_unwatched_to_the_end))
    /// under automatic control and `O` wants neither ticks nor events.
    #[inline]
    pub(crate) fn solves_in_holdoff<O: Observer>(&self) -> bool {
        !self.unwatched_to_the_end
            || O::WANTS_TICKS
            || O::WANTS_EVENTS
            || self.authority != Authority::Automatic
    }

    /// For the 3D fast path: x's and y's plain time fits, when each fit's estimate reaches the
    /// controller as it is (no shaft lookback, no latency compensation) and no x reading is
    /// pending.
    pub(crate) fn plain_time_fits_3d(&mut self) -> Option<(&mut TimePolyfit, &mut TimePolyfit)> {
        if self.lookback.is_some()
            || self.latency_compensation != 0.0
            || self.pending_lateral.is_some()
        {
            return None;
        }
        let x = self.lateral.as_mut()?.estimator.plain_time_fit()?;
        let y = self.estimator.plain_time_fit()?;
        Some((x, y))
    }

    /// What a reading leaves of x for the display (the 3D fast path's exit): the accepted x
    /// reading and x's estimate.
    pub(crate) fn set_lateral_last(&mut self, measured: Option<f64>, estimate: Option<Estimate>) {
        if let Some(l) = self.lateral.as_mut() {
            l.last_measured = measured;
            l.last_estimate = estimate;
        }
    }

    /// The path planned around the scenario's obstacles, if there is one.
    pub fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }

    /// Why the scenario's obstacles have no plan, if they have none.
    pub fn no_plan(&self) -> Option<&NoPlan> {
        self.no_plan.as_ref()
    }

    /// Follow `plan` from now on (a re-plan), or steer at the fixed target (`None`).
    pub fn set_plan(&mut self, plan: Option<Plan>) {
        self.plan = plan;
    }

    /// Where the tip should be at depth `z` (mm): on the plan, or at the target (where the
    /// tracker last saw it, or where it was planned).
    pub fn desired(&self, z: f64) -> Desired {
        let fixed = match self.aim {
            Some(p) => Desired {
                x: if self.lateral.is_some() { p.x } else { 0.0 },
                y: p.y,
                dx_dz: 0.0,
                dy_dz: 0.0,
            },
            None => Desired {
                x: self.lateral.as_ref().map_or(0.0, |l| l.target),
                y: self.target_deflection,
                dx_dz: 0.0,
                dy_dz: 0.0,
            },
        };
        self.plan
            .as_ref()
            .and_then(|p| p.desired(z))
            .unwrap_or(fixed)
    }

    /// Re-plans made so far.
    pub fn replans(&self) -> u32 {
        self.replanner.as_ref().map_or(0, |r| r.replans)
    }

    /// Where the tracker last saw the target, mm.
    pub fn tracked_target(&self) -> Option<glam::DVec3> {
        self.tracked_target
    }

    /// Where the controller steers: where the tracked target will be when the tip arrives
    /// (its periodic motion predicted), else where it was last seen, mm.
    pub fn aim(&self) -> Option<glam::DVec3> {
        self.aim
    }

    /// Take a tracked target position (mm) at `time` s with the tip at `depth` mm: the
    /// controller steers to where it will be when the tip arrives ([`aim`](Self::aim)), and
    /// with obstacles re-plans to that (at most `planner.rate` times a second) once it is more
    /// than 0.1 mm from where the plan ends.
    pub fn on_target<O: Observer>(
        &mut self,
        target: glam::DVec3,
        time: f64,
        depth: f64,
        obs: &mut O,
    ) {
        self.tracked_target = Some(target);
        self.predictor.push(time, target);
        // Where it will be when the tip gets there, at the speed now.
        let arrival =
            (self.last_speed > 0.0).then(|| time + (target.z - depth).max(0.0) / self.last_speed);
        let aim = arrival
            .and_then(|t| self.predictor.predict(t))
            .map_or(target, |p| glam::DVec3::new(p.x, p.y, target.z));
        self.aim = Some(aim);
        let due = self
            .replanner
            .as_ref()
            .is_some_and(|r| (aim - r.planned_target).length() > TARGET_MOVED && r.due(time));
        if due {
            self.replan(time, depth, aim, ReplanReason::TargetMoved, obs);
        }
    }

    /// The world was edited (teaching, [`crate::scenario::WorldEdit`]): `sc` has the new
    /// target and obstacles. The controller side steers to that target and plans around those
    /// obstacles at once: from the tip's estimated pose once there is one, else from the entry
    /// as a fresh run would. A failed re-plan keeps the plan in hand and warns; the guard's
    /// look-ahead still holds the needle before any margin.
    pub fn on_world_edited<O: Observer>(
        &mut self,
        sc: &Scenario,
        time: f64,
        depth: f64,
        obs: &mut O,
    ) {
        self.target_deflection = sc.target.deflection;
        if let Some(l) = self.lateral.as_mut() {
            l.target = sc.target.lateral;
        }
        let replans = self.replanner.as_ref().map_or(0, |r| r.replans);
        self.replanner = Replanner::for_scenario(sc).map(|r| Replanner { replans, ..r });
        // Indices into the old obstacles: the next reading finds them again.
        self.ahead = None;
        if let Some(a) = self.arrival.as_mut() {
            a.free = sc.obstacles.is_empty();
            a.target_depth = sc.insertion.depth;
        }
        if self.replanner.is_none() {
            (self.plan, self.no_plan, self.hold) = (None, None, None);
            return;
        }
        let target = match self.tracked_target {
            Some(_) => self.aim.unwrap_or(crate::scenario::target_point(sc)),
            None => crate::scenario::target_point(sc),
        };
        if self.estimated_pose(depth).is_some() {
            if self.replan(time, depth, target, ReplanReason::WorldEdited, obs) {
                self.hold = None;
            }
            return;
        }
        if let Some(r) = self.replanner.as_mut() {
            r.last_try = time;
        }
        match crate::planning::plan_scenario(sc) {
            Ok(p) => {
                obs.on_event(&Event::Replanned {
                    time,
                    depth,
                    arcs: p.plan.arcs.len(),
                    target: target.to_array(),
                    reason: ReplanReason::WorldEdited,
                });
                if let Some(r) = self.replanner.as_mut() {
                    r.replans += 1;
                }
                (self.plan, self.no_plan) = (Some(p.plan), None);
            }
            Err(e) => {
                obs.on_event(&Event::Warning {
                    time,
                    depth,
                    kind: WarningKind::NoPlan,
                    message: format!(
                        "no plan around the obstacles as edited, the controller steers \
                         straight at the target: {e}"
                    ),
                });
                (self.plan, self.no_plan) = (None, Some(e));
            }
        }
    }

    /// The tip's estimated position and unit tangent at `depth` (mm), once there is an
    /// estimate.
    pub(crate) fn estimated_pose(&self, depth: f64) -> Option<(glam::DVec3, glam::DVec3)> {
        let est = self.last_estimate?;
        let lat = self.lateral.as_ref().and_then(|l| l.last_estimate);
        let start = glam::DVec3::new(lat.map_or(0.0, |e| e.y), est.y, depth);
        let tangent = glam::DVec3::new(lat.map_or(0.0, |e| e.dy_dz), est.dy_dz, 1.0).normalize();
        Some((start, tangent))
    }

    /// Plan again from the tip's estimated pose at `depth` to `target`; on failure the plan
    /// in hand is kept and a warning says why (once per streak of failures). Returns whether
    /// it found a way (a plan, or one clear arc straight at the target).
    fn replan<O: Observer>(
        &mut self,
        time: f64,
        depth: f64,
        target: glam::DVec3,
        reason: ReplanReason,
        obs: &mut O,
    ) -> bool {
        let Some((start, tangent)) = self.estimated_pose(depth) else {
            return false;
        };
        let Some(r) = self.replanner.as_mut() else {
            return false;
        };
        r.tried(time);
        let problem = Problem {
            start,
            tangent,
            target,
            obstacles: &r.obstacles,
            kappa_max: r.kappa_max,
            planar: r.planar,
        };
        // The new plan (none: steer straight at the target), and why there is no plan.
        let found = match crate::planning::plan(&problem, &r.spec) {
            Ok(p) => Some((Some(p.plan), None)),
            // Past the plan's bound, but one clear arc the needle can bend reaches it: steer
            // straight at it (the fixed-target law uses all the curvature there is).
            Err(e)
                if crate::planning::Arc::through(start, tangent, target).is_some_and(|a| {
                    a.kappa <= r.needle_kappa
                        && a.clears(&r.obstacles, crate::planning::CLEARANCE_SPACING)
                }) =>
            {
                Some((None, Some(e)))
            }
            Err(e) => {
                if !r.failing {
                    obs.on_event(&Event::Warning {
                        time,
                        depth,
                        kind: WarningKind::NoPlan,
                        message: format!("no new plan, the last one is kept: {e}"),
                    });
                }
                r.failing = true;
                self.no_plan = Some(e);
                None
            }
        };
        let Some((plan, no_plan)) = found else {
            return false;
        };
        r.planned_target = target;
        r.replans += 1;
        r.failing = false;
        obs.on_event(&Event::Replanned {
            time,
            depth,
            arcs: plan.as_ref().map_or(0, |p| p.arcs.len()),
            target: target.to_array(),
            reason,
        });
        self.plan = plan;
        self.no_plan = no_plan;
        true
    }

    /// With a plan: re-plan when the estimate at `depth` is farther than `planner.tube` from
    /// it (tried at most `planner.rate` times a second).
    fn check_tube<O: Observer>(&mut self, time: f64, depth: f64, obs: &mut O) {
        let (Some(r), Some(est)) = (&self.replanner, self.last_estimate) else {
            return;
        };
        if self.plan.is_none() || !r.due(time) {
            return;
        }
        let want = self.desired(depth);
        let x = self
            .lateral
            .as_ref()
            .and_then(|l| l.last_estimate)
            .map_or(0.0, |e| e.y - want.x);
        if x.hypot(est.y - want.y) > r.spec.tube {
            let target = r.planned_target;
            self.replan(time, depth, target, ReplanReason::LeftTheTube, obs);
        }
    }

    /// The roll the controller side ordered so far, rad (0: bending toward +y).
    pub fn roll(&self) -> f64 {
        self.roll
    }

    /// Take the x (mm) of the reading [`on_reading`](Self::on_reading) takes next, captured
    /// at `capture` (its `y` and `tan_theta` the truth's x and dx/dz, for the exact
    /// estimator). `None`: not found. Nothing without a 3D controller. x's estimator takes it
    /// in `on_reading`, just before y's takes its reading.
    pub fn on_lateral_reading(&mut self, value: Option<f64>, capture: &CaptureTruth) {
        if self.lateral.is_some() {
            self.pending_lateral = Some((value, *capture));
        }
    }

    /// Take the pending x reading into x's estimator; `solve`: with its estimate.
    fn take_lateral(&mut self, solve: bool) {
        let Some((value, capture)) = self.pending_lateral.take() else {
            return;
        };
        let value = value.filter(|v| v.is_finite());
        let fit = self.reading_to_fit(value, capture.z, 0);
        let Some(lat) = self.lateral.as_mut() else {
            return;
        };
        let out = if solve {
            lat.estimator.push(fit, &capture)
        } else {
            lat.estimator.push_unsolved(fit, &capture)
        };
        lat.last_measured = value.filter(|_| !out.rejected);
        lat.last_estimate = out.estimate;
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
                self.estimator.push(fit, capture)
            } else {
                self.estimator.push_unsolved(fit, capture)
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
        self.last_measured = verdict.measured;
        self.last_estimate = out.estimate;
        self.last_depth = capture.z;
        self.last_speed = capture.speed;
        if self.replanner.is_some() {
            self.check_tube(time, capture.z, obs);
            self.check_ahead(time, capture.z, obs);
        }
        let want = self.desired(capture.z);
        let lateral = self
            .lateral
            .as_ref()
            .and_then(|l| self.lateral_input(l.target_depth - depth, &want, capture.speed));
        verdict.decision = out.estimate.map(|est| {
            let est = if self.lateral.is_some() {
                self.at_tip(est, 1)
            } else {
                self.predicted(est)
            };
            let input = ControlInput {
                time,
                since_sensing,
                e: est.y - want.y,
                de_dt: est.dy_dt - want.dy_dz * capture.speed,
                de_dz: est.dy_dz - want.dy_dz,
                bevel: self.bevel,
                lateral,
                roll: self.roll,
            };
            let paper = self.controller.decide(&input);
            verdict.outside_band = since_sensing >= self.controller.holdoff()
                && self.controller.outside_band(&input, paper.s);
            match self.arrival_decision(time, since_sensing, depth, capture.speed, O::WANTS_TICKS) {
                Some((action, reason)) => Decision {
                    action,
                    reason,
                    s: paper.s,
                },
                None => paper,
            }
        });
        self.last_decision = verdict.decision;
        if let Some(d) = verdict.decision {
            verdict.order = self.apply(d, time, depth, hold, obs);
        }
        verdict
    }

    /// The arrival law takes a reading (y's `value`, and x's pending one in 3D) captured at
    /// `capture`, `time` s being its delivery: its filter's estimates replace the estimator's.
    fn observe_arrival(
        &mut self,
        time: f64,
        value: Option<f64>,
        capture: &CaptureTruth,
    ) -> crate::sensing::EstimatorOutput {
        let x = self
            .pending_lateral
            .take()
            .and_then(|(v, _)| v.filter(|v| v.is_finite()));
        let captured_at = time - self.latency_compensation;
        let Some(a) = self.arrival.as_mut() else {
            return crate::sensing::EstimatorOutput {
                estimate: None,
                rejected: false,
            };
        };
        let seen = a.law.observe(
            captured_at,
            capture.z,
            capture.speed,
            value.filter(|v| v.is_finite()),
            x,
        );
        let (estimate, lateral, rejected) = match seen {
            Some((e, l, r)) => (Some(e), l, r),
            None => (None, None, false),
        };
        if let Some(l) = self.lateral.as_mut() {
            l.last_measured = x;
            l.last_estimate = lateral;
        }
        crate::sensing::EstimatorOutput { estimate, rejected }
    }

    /// Where the controller steers when it steers straight at the target: where the tracker
    /// last saw it (predicted to the tip's arrival), or where it was planned; (x, y), mm.
    fn target_now(&self) -> glam::DVec2 {
        match self.aim {
            Some(p) => glam::DVec2::new(if self.lateral.is_some() { p.x } else { 0.0 }, p.y),
            None => glam::DVec2::new(
                self.lateral.as_ref().map_or(0.0, |l| l.target),
                self.target_deflection,
            ),
        }
    }

    /// The arrival law's decision at a reading delivered at `time` s, `since_sensing` s after
    /// sensing started, with the tip at `depth` mm inserting at `speed` mm/s: `None` without
    /// the law, in the hold-off, or while it follows a plan (the paper's surface then decides)
    /// because some path it could take to the target would cross an obstacle's margin.
    /// `watched`: someone shows its prediction at every reading.
    fn arrival_decision(
        &mut self,
        time: f64,
        since_sensing: f64,
        depth: f64,
        speed: f64,
        watched: bool,
    ) -> Option<(Action, Reason)> {
        if self.arrival.is_none() || since_sensing < self.controller.holdoff() {
            return None;
        }
        let target = self.target_now();
        let uncertainty = if self.tracked_target.is_some() {
            self.predictor.uncertainty()
        } else {
            0.0
        };
        // With a plan: whether every path to the target clears the obstacles, asked again
        // every period (the target moves, the tip runs on) and at once after the guard saw a
        // margin ahead.
        let checks = self.plan.is_some()
            && self
                .arrival
                .as_ref()
                .is_some_and(|a| time - a.funnel_checked_at >= FUNNEL_PERIOD);
        let tip = checks
            .then(|| self.estimated_pose(depth).map(|(p, _)| p))
            .flatten();
        let a = self.arrival.as_mut()?;
        if checks {
            a.funnel_checked_at = time;
            let goal = glam::DVec3::new(target.x, target.y, a.target_depth);
            let kappa = a.law.kappa().map_or(0.0, |(k, sigma)| k + 2.0 * sigma);
            let obstacles = self.replanner.as_ref().map_or(&[][..], |r| &r.guarded[..]);
            a.free =
                tip.is_some_and(|tip| funnel_is_clear(tip, goal, kappa, uncertainty, obstacles));
        }
        if self.plan.is_some() && !a.free {
            return None;
        }
        let planar = self.lateral.is_none();
        Some(
            match a.law.decide(
                depth,
                speed,
                self.roll,
                target,
                a.target_depth,
                uncertainty,
                watched,
            )? {
                ArrivalDecision::Keep(reason) => (Action::Keep, reason),
                ArrivalDecision::Rotate(_) if planar => (Action::Flip, Reason::ArrivalRotateNow),
                ArrivalDecision::Rotate(angle) => {
                    (Action::Roll { angle }, Reason::ArrivalRotateNow)
                }
            },
        )
    }

    /// The guard saw a margin ahead: the arrival law follows the plan again until its funnel
    /// to the target is found clear, a period from now at the soonest.
    fn leave_arrival_for_the_plan(&mut self, time: f64) {
        if let Some(a) = self.arrival.as_mut() {
            a.free = false;
            a.funnel_checked_at = time;
        }
    }

    /// What a decision means under the current authority: a rotation to carry out now, advice
    /// for the clinician, or nothing (always nothing while `hold`).
    pub(crate) fn apply<O: Observer>(
        &mut self,
        d: Decision,
        time: f64,
        depth: f64,
        hold: bool,
        obs: &mut O,
    ) -> Option<RollOrder> {
        match d.action {
            Action::Keep => {
                if self.authority != Authority::Automatic {
                    self.advice = None;
                }
                None
            }
            Action::Flip | Action::Roll { .. } if hold => None,
            Action::Flip | Action::Roll { .. } => match self.authority {
                Authority::Automatic => self.rotate(d, time, depth, obs),
                Authority::Advisory | Authority::Manual => {
                    if self.advice.is_none() {
                        self.advice = Some(Advice {
                            since: time,
                            decision: d,
                        });
                        if self.authority == Authority::Advisory {
                            obs.on_event(&Event::FlipAdvised {
                                time,
                                depth,
                                surface: d.s,
                                reason: d.reason,
                            });
                        }
                    }
                    None
                }
            },
            Action::Spin { .. } if hold => None,
            Action::Spin { duration, turns } => {
                self.flips += 1;
                self.roll += std::f64::consts::TAU * turns as f64;
                Some(RollOrder {
                    number: self.flips,
                    angle: std::f64::consts::TAU * turns as f64,
                    half_turns: 2 * turns,
                    to_bevel: self.bevel,
                    spin_duration: Some(duration),
                    decision: d,
                })
            }
        }
    }

    /// The rotation decision `d` asks for (a 180° flip, or a 3D controller's roll), if the
    /// budget allows (a spent budget is warned about once).
    fn rotate<O: Observer>(
        &mut self,
        d: Decision,
        time: f64,
        depth: f64,
        obs: &mut O,
    ) -> Option<RollOrder> {
        // A spinning controller's continuous rolls are not flips: no budget, no half turns.
        let spins = self.controller.spins();
        if !spins && self.flips >= self.max_rotations {
            if !self.budget_warned {
                self.budget_warned = true;
                obs.on_event(&Event::Warning {
                    time,
                    depth,
                    kind: WarningKind::BudgetSpent,
                    message: format!("flip budget of {} spent: no more flips", self.max_rotations),
                });
            }
            return None;
        }
        use std::f64::consts::{PI, TAU};
        let policy = match self.direction {
            RotationDirection::Same => 1.0,
            RotationDirection::Alternate => [1.0, -1.0][(self.flips % 2) as usize],
            RotationDirection::Balanced => [1.0, 1.0, -1.0, -1.0][(self.flips % 4) as usize],
        };
        let angle = match d.action {
            // A spin step goes the way the controller says.
            Action::Roll { angle } if spins => angle,
            Action::Roll { angle } if angle.abs() < PI - 1e-9 => match self.direction {
                // Always the same way: the positive roll to the same direction.
                RotationDirection::Same => angle.rem_euclid(TAU),
                _ => angle,
            },
            // A flip, or a half turn (within rounding of the summed rolls): the policy's way.
            _ => PI * policy,
        };
        self.flips += 1;
        if let Some(a) = self.arrival.as_mut() {
            a.law.rotated(time, self.roll, self.roll + angle);
        }
        self.roll += angle;
        self.bevel = if self.roll.cos() >= 0.0 { 1 } else { -1 };
        Some(RollOrder {
            number: self.flips,
            angle,
            half_turns: u32::from(!spins),
            to_bevel: self.bevel,
            spin_duration: None,
            decision: d,
        })
    }

    /// The clinician flips now (confirming advice, or on their own in manual mode). Returns the
    /// order and the reaction time to the advice (s) if there was one; `None` when the budget
    /// is spent.
    pub fn clinician_flip<O: Observer>(
        &mut self,
        time: f64,
        depth: f64,
        obs: &mut O,
    ) -> Option<(RollOrder, Option<f64>)> {
        let advice = self.advice.take();
        let decision = Decision {
            action: advice.map_or(Action::Flip, |a| a.decision.action),
            reason: advice.map_or(Reason::Never, |a| a.decision.reason),
            s: self.last_decision.map_or(0.0, |d| d.s),
        };
        let order = self.rotate(decision, time, depth, obs)?;
        Some((order, advice.map(|a| time - a.since)))
    }

    /// Forget the estimator's samples (the tracker was gone for longer than the fit's window).
    pub fn reset_estimate(&mut self) {
        self.estimator.reset();
        self.last_estimate = None;
        self.last_measured = None;
    }

    /// How many missing tracker slots in a row clear the estimate.
    pub fn estimate_window_slots(&self) -> u64 {
        self.estimator.window_slots()
    }

    /// Choose who executes flips. Switching clears any pending advice.
    pub fn set_authority(&mut self, authority: Authority) {
        self.authority = authority;
        self.advice = None;
    }

    /// Who executes flips.
    pub fn authority(&self) -> Authority {
        self.authority
    }
    /// The flip waiting for the clinician (advisory) or recommended (manual).
    pub fn advice(&self) -> Option<Advice> {
        self.advice
    }
    /// Rotations ordered so far.
    pub fn flips(&self) -> u32 {
        self.flips
    }
    /// The flip budget.
    pub fn max_rotations(&self) -> u32 {
        self.max_rotations
    }
    /// The bevel side the controller has ordered: +1 (mode 1) or −1.
    pub fn bevel(&self) -> i8 {
        self.bevel
    }
    /// The desired deflection y_d, mm.
    pub fn target_deflection(&self) -> f64 {
        self.target_deflection
    }
    /// The latest estimate.
    pub fn last_estimate(&self) -> Option<Estimate> {
        self.last_estimate
    }
    /// The latest decision.
    pub fn last_decision(&self) -> Option<Decision> {
        self.last_decision
    }
    /// The latest accepted reading, mm.
    pub fn last_measured(&self) -> Option<f64> {
        self.last_measured
    }
    /// The Table I threshold s_s, mm, if the controller has one.
    pub fn switching_threshold(&self) -> Option<f64> {
        self.controller.switching_threshold()
    }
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
