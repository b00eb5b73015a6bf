//! Where the controller side steers: the plan around the obstacles and its re-planning, the
//! target where the tracker sees it and where it will be when the tip arrives, and what the
//! guard's look-ahead found ahead.

use super::*;

/// What the controller side re-plans with: the obstacles (margins widened for following),
/// the planner's settings, and where and when it planned last.
#[derive(Debug, Clone)]
pub(super) struct Replanner {
    /// Shared with the requests that carry them to the planner ([`PlanRequest`]).
    pub(super) obstacles: std::sync::Arc<[Obstacle]>,
    /// The obstacles with their own margins (not widened), that the guard's look-ahead keeps
    /// clear of.
    pub(super) guarded: Vec<Obstacle>,
    pub(super) spec: PlannerSpec,
    pub(super) kappa_max: f64,
    /// The needle's nominal curvature, 1/mm: a target past the plan's bound but within one
    /// clear arc of it is steered to directly.
    pub(super) needle_kappa: f64,
    pub(super) planar: bool,
    /// The target the plan ends at, mm.
    pub(super) planned_target: glam::DVec3,
    /// When it last tried, s.
    pub(super) last_try: f64,
    /// Re-plans made.
    pub(super) replans: u32,
    /// The last try failed (warned once per streak).
    pub(super) failing: bool,
    /// The scenario's keys a refusal names.
    pub(super) keys: crate::planning::RefusalKeys,
    /// Where the guard's look-ahead (the needle's curvature, `planner.look_ahead` long) is
    /// sampled.
    pub(super) ahead_samples: crate::planning::AheadSamples,
}

/// Slack on the re-plan period, s: readings come on the tracker's clock, and a reading one
/// period after the last try must count as due despite the rounding of the times' difference.
const PERIOD_SLACK: f64 = 1e-6;

impl Replanner {
    /// Whether a re-plan may be tried at `time` s: re-planning is on and the last try is at
    /// least one period (`1 / planner.rate`) ago.
    pub(super) fn due(&self, time: f64) -> bool {
        self.spec.rate > 0.0 && time - self.last_try >= 1.0 / self.spec.rate - PERIOD_SLACK
    }

    /// A try at `time` s: the next is due one period after this period's start. Readings
    /// come on a jittery clock (a link's), so the periods are kept in step rather than
    /// restarted at each try: on average at most `planner.rate` tries a second, and one per
    /// period while something asks at every reading.
    pub(super) fn tried(&mut self, time: f64) {
        let period = 1.0 / self.spec.rate;
        self.last_try = if self.spec.rate > 0.0 && time - self.last_try < 2.0 * period {
            self.last_try + period
        } else {
            time
        };
    }

    /// What re-planning around `sc`'s obstacles needs; `None` without obstacles.
    pub(super) fn for_scenario(sc: &Scenario) -> Option<Self> {
        (!sc.obstacles.is_empty()).then(|| Replanner {
            obstacles: crate::planning::planning_obstacles(sc).into(),
            guarded: crate::planning::obstacles_of(&sc.obstacles),
            spec: sc.planner,
            kappa_max: crate::planning::kappa_max(sc),
            needle_kappa: sc.needle.curvature,
            planar: !sc.controller.kind_is_3d(),
            planned_target: crate::scenario::target_point(sc),
            last_try: f64::NEG_INFINITY,
            replans: 0,
            failing: false,
            keys: crate::planning::RefusalKeys::of(sc),
            ahead_samples: crate::planning::AheadSamples::of(&crate::planning::Arc {
                start: glam::DVec3::ZERO,
                tangent: glam::DVec3::Z,
                normal: glam::DVec3::Y,
                kappa: sc.needle.curvature,
                length: sc.planner.look_ahead,
            }),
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

/// The route's state.
pub(super) struct Route {
    /// The desired deflection y_d, mm (a fixed target's).
    pub(super) target_deflection: f64,
    /// The path planned around the obstacles: its (x, y) at each depth replaces the fixed
    /// target in e.
    pub(super) plan: Option<Plan>,
    /// Why the scenario's obstacles have no plan (the controller then steers at the target).
    pub(super) no_plan: Option<NoPlan>,
    /// What re-planning needs, when the scenario has obstacles.
    pub(super) replanner: Option<Replanner>,
    /// Where the tracker last saw the target, mm (none: it is where it was planned).
    pub(super) tracked_target: Option<glam::DVec3>,
    /// Where the tracked target will be when the tip arrives, mm: what the controller steers
    /// and plans to (the tracked position when its motion is not predictable).
    pub(super) aim: Option<glam::DVec3>,
    /// The tracked target's motion, fitted to predict `aim`.
    pub(super) predictor: TargetPredictor,
    /// The look-ahead's last finding: the path ahead with the bevel kept, to the obstacles.
    pub(super) ahead: Option<AheadView>,
    /// The look-ahead found the path ahead entering a margin that no re-plan avoids: the
    /// needle must not advance.
    pub(super) hold: Option<ObstacleHold>,
    /// The first plan's refusal was warned about (at the first reading).
    pub(super) refusal_warned: bool,
    /// Re-plans answered elsewhere ([`Steering::defer_replans`]); `None`: planned at once.
    pub(super) deferred: Option<Deferred>,
}

/// Re-plans handed to whoever plans off the control thread: the request not yet taken, and
/// the one being answered.
#[derive(Debug, Default)]
pub(super) struct Deferred {
    /// Requests made, for their ids.
    made: u64,
    /// The newest request, until its owner takes it ([`Steering::take_plan_request`]).
    outbox: Option<PlanRequest>,
    /// The request being answered: one at a time.
    in_flight: Option<InFlight>,
}

/// What the controller side remembers of a request being answered.
#[derive(Debug, Clone)]
struct InFlight {
    id: u64,
    target: glam::DVec3,
    reason: ReplanReason,
    /// The roll and tracked target when it was asked (a hold that follows a refusal waits
    /// for one of them to change, as it does after a refusal planned at once).
    asked_with: (f64, Option<glam::DVec3>),
}

/// What a re-plan came to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Replanned {
    /// A way was found (a plan, or one clear arc straight at the target).
    Found,
    /// No way from here (or no pose or obstacles to plan from or around).
    Refused,
    /// Asked of the planner off the control thread just now; the answer comes later
    /// ([`Steering::on_plan_answer`]).
    Asked,
    /// Not asked: the planner off the control thread is still answering the last request,
    /// made at least one re-plan period ago (a try is made at most once a period).
    Pending,
}

impl Route {
    /// `sc`'s route, with its first plan (or why there is none).
    pub(super) fn for_scenario(sc: &Scenario, first: Option<Result<Plan, NoPlan>>) -> Self {
        let (plan, no_plan) = match first {
            None => (None, None),
            Some(Ok(p)) => (Some(p), None),
            Some(Err(e)) => (None, Some(e)),
        };
        Self {
            target_deflection: sc.target.deflection,
            plan,
            no_plan,
            replanner: Replanner::for_scenario(sc),
            tracked_target: None,
            aim: None,
            predictor: TargetPredictor::default(),
            ahead: None,
            hold: None,
            refusal_warned: false,
            deferred: None,
        }
    }
}

impl Steering {
    /// The path planned around the scenario's obstacles, if there is one.
    pub fn plan(&self) -> Option<&Plan> {
        self.route.plan.as_ref()
    }

    /// Why the scenario's obstacles have no plan, if they have none.
    pub fn no_plan(&self) -> Option<&NoPlan> {
        self.route.no_plan.as_ref()
    }

    /// What to change in the scenario so that the planner finds a plan where it last found
    /// none: the key and by how much ([`crate::planning::RefusalKeys::remedy`]).
    pub fn no_plan_remedy(&self) -> Option<String> {
        let (r, why) = self
            .route
            .replanner
            .as_ref()
            .zip(self.route.no_plan.as_ref())?;
        Some(r.keys.remedy(why))
    }

    /// At the first reading: a scenario whose obstacles have no plan says so, with what to
    /// change, the same on every front end (the controller side is where it is known).
    pub(super) fn warn_refusal_once<O: Observer>(&mut self, time: f64, depth: f64, obs: &mut O) {
        if self.route.refusal_warned || !O::WANTS_EVENTS {
            return;
        }
        self.route.refusal_warned = true;
        if self.route.plan.is_some() {
            return;
        }
        let (Some(why), Some(remedy)) = (self.route.no_plan.as_ref(), self.no_plan_remedy()) else {
            return;
        };
        obs.on_event(&Event::Warning {
            time,
            depth,
            kind: WarningKind::NoPlan,
            message: format!(
                "no plan around the obstacles, the controller steers straight at the target: \
                 {why}; to plan: {remedy}"
            ),
        });
    }

    /// Follow `plan` from now on (a re-plan), or steer at the fixed target (`None`).
    pub fn set_plan(&mut self, plan: Option<Plan>) {
        self.withdraw_replan();
        self.route.plan = plan;
    }

    /// Where the tip should be at depth `z` (mm): on the plan, or at the target (where the
    /// tracker last saw it, or where it was planned).
    pub fn desired(&self, z: f64) -> Desired {
        let fixed = match self.route.aim {
            Some(p) => Desired {
                x: if self.estimation.lateral.is_some() {
                    p.x
                } else {
                    0.0
                },
                y: p.y,
                dx_dz: 0.0,
                dy_dz: 0.0,
            },
            None => Desired {
                x: self.estimation.lateral.as_ref().map_or(0.0, |l| l.target),
                y: self.route.target_deflection,
                dx_dz: 0.0,
                dy_dz: 0.0,
            },
        };
        self.route
            .plan
            .as_ref()
            .and_then(|p| p.desired(z))
            .unwrap_or(fixed)
    }

    /// Re-plans made so far.
    pub fn replans(&self) -> u32 {
        self.route.replanner.as_ref().map_or(0, |r| r.replans)
    }

    /// Where the tracker last saw the target, mm.
    pub fn tracked_target(&self) -> Option<glam::DVec3> {
        self.route.tracked_target
    }

    /// Where the controller steers: where the tracked target will be when the tip arrives
    /// (its periodic motion predicted), else where it was last seen, mm.
    pub fn aim(&self) -> Option<glam::DVec3> {
        self.route.aim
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
        self.route.tracked_target = Some(target);
        self.route.predictor.push(time, target);
        // Where it will be when the tip gets there, at the speed now.
        let arrival =
            (self.last_speed > 0.0).then(|| time + (target.z - depth).max(0.0) / self.last_speed);
        let aim = arrival
            .and_then(|t| self.route.predictor.predict(t))
            .map_or(target, |p| glam::DVec3::new(p.x, p.y, target.z));
        self.route.aim = Some(aim);
        let due = self
            .route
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
        self.route.target_deflection = sc.target.deflection;
        if let Some(l) = self.estimation.lateral.as_mut() {
            l.target = sc.target.lateral;
        }
        let replans = self.route.replanner.as_ref().map_or(0, |r| r.replans);
        self.route.replanner = Replanner::for_scenario(sc).map(|r| Replanner { replans, ..r });
        self.withdraw_replan();
        // Indices into the old obstacles: the next reading finds them again.
        self.route.ahead = None;
        if let Some(a) = self.arrival.as_mut() {
            a.free = sc.obstacles.is_empty();
            a.target_depth = sc.insertion.depth;
            a.law.reconsider();
        }
        if self.route.replanner.is_none() {
            (self.route.plan, self.route.no_plan, self.route.hold) = (None, None, None);
            return;
        }
        let target = match self.route.tracked_target {
            Some(_) => self.route.aim.unwrap_or(crate::scenario::target_point(sc)),
            None => crate::scenario::target_point(sc),
        };
        if self.estimated_pose(depth).is_some() {
            if self.replan(time, depth, target, ReplanReason::WorldEdited, obs) == Replanned::Found
            {
                self.route.hold = None;
            }
            return;
        }
        if let Some(r) = self.route.replanner.as_mut() {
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
                if let Some(r) = self.route.replanner.as_mut() {
                    r.replans += 1;
                }
                (self.route.plan, self.route.no_plan) = (Some(p.plan), None);
            }
            Err(e) => {
                obs.on_event(&Event::Warning {
                    time,
                    depth,
                    kind: WarningKind::NoPlan,
                    message: format!(
                        "no plan around the obstacles as edited, the controller steers \
                         straight at the target: {e}; to plan: {}",
                        self.route
                            .replanner
                            .as_ref()
                            .map_or(String::new(), |r| r.keys.remedy(&e))
                    ),
                });
                (self.route.plan, self.route.no_plan) = (None, Some(e));
            }
        }
    }

    /// Plan again from the tip's estimated pose at `depth` to `target`; on failure the plan
    /// in hand is kept and a warning says why (once per streak of failures). Re-plans
    /// [deferred](Self::defer_replans) are asked and answered later, one at a time.
    pub(super) fn replan<O: Observer>(
        &mut self,
        time: f64,
        depth: f64,
        target: glam::DVec3,
        reason: ReplanReason,
        obs: &mut O,
    ) -> Replanned {
        let Some((start, tangent)) = self.estimated_pose(depth) else {
            return Replanned::Refused;
        };
        if self.replan_pending() {
            return Replanned::Pending;
        }
        let Some(r) = self.route.replanner.as_mut() else {
            return Replanned::Refused;
        };
        r.tried(time);
        let mut request = PlanRequest {
            id: 0,
            start,
            tangent,
            target,
            obstacles: r.obstacles.clone(),
            kappa_max: r.kappa_max,
            needle_kappa: r.needle_kappa,
            planar: r.planar,
            spec: r.spec,
        };
        let asked_with = (self.schedule.roll, self.route.tracked_target);
        let Some(d) = self.route.deferred.as_mut() else {
            let answer = request.answer();
            return self.take_answer(answer, time, depth, target, reason, obs);
        };
        d.made += 1;
        request.id = d.made;
        d.in_flight = Some(InFlight {
            id: d.made,
            target,
            reason,
            asked_with,
        });
        d.outbox = Some(request);
        Replanned::Asked
    }

    /// A re-plan's answer, planned at once or off the control thread: the plan (or the target
    /// straight ahead) is followed from now on, or the plan in hand is kept and a warning
    /// says why (once per streak of failures).
    fn take_answer<O: Observer>(
        &mut self,
        answer: PlanAnswer,
        time: f64,
        depth: f64,
        target: glam::DVec3,
        reason: ReplanReason,
        obs: &mut O,
    ) -> Replanned {
        let Some(r) = self.route.replanner.as_mut() else {
            return Replanned::Refused;
        };
        let (plan, no_plan) = match answer {
            PlanAnswer::Plan(p) => (Some(p), None),
            // Past the plan's bound, but one clear arc the needle can bend reaches it: steer
            // straight at it (the fixed-target law uses all the curvature there is).
            PlanAnswer::Straight(e) => (None, Some(e)),
            PlanAnswer::Refused(e) => {
                if !r.failing {
                    let now = if self.route.plan.is_some() {
                        "no new plan, the last one is kept"
                    } else {
                        "no plan from here, the controller steers straight at the target"
                    };
                    obs.on_event(&Event::Warning {
                        time,
                        depth,
                        kind: WarningKind::NoPlan,
                        message: format!("{now}: {e}; to plan: {}", r.keys.remedy(&e)),
                    });
                }
                r.failing = true;
                self.route.no_plan = Some(e);
                return Replanned::Refused;
            }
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
        self.route.plan = plan;
        self.route.no_plan = no_plan;
        Replanned::Found
    }

    /// Plan off the control thread from now on: a re-plan becomes a request for the owner to
    /// take ([`take_plan_request`](Self::take_plan_request)), answer where it likes (a
    /// [`crate::planning::PlanWorker`]) and hand back ([`on_plan_answer`](Self::on_plan_answer)),
    /// so a reading never waits for the planner. Until the answer comes the plan in hand is
    /// followed; the guard's look-ahead holds the needle before a margin if the answer takes
    /// longer than one re-plan period (`1 / planner.rate`).
    pub fn defer_replans(&mut self) {
        self.route.deferred.get_or_insert_with(Deferred::default);
    }

    /// Whether re-plans are answered off the control thread ([`defer_replans`](Self::defer_replans)).
    pub fn plans_deferred(&self) -> bool {
        self.route.deferred.is_some()
    }

    /// Plan at once again (a replay of a run that did): the default.
    pub fn plan_replans_at_once(&mut self) {
        self.route.deferred = None;
    }

    /// The newest re-plan asked for and not yet taken (with [`defer_replans`](Self::defer_replans)).
    pub fn take_plan_request(&mut self) -> Option<PlanRequest> {
        self.route.deferred.as_mut()?.outbox.take()
    }

    /// Whether a re-plan is being answered off the control thread.
    pub fn replan_pending(&self) -> bool {
        self.route
            .deferred
            .as_ref()
            .is_some_and(|d| d.in_flight.is_some())
    }

    /// The answer to request `id` ([`take_plan_request`](Self::take_plan_request)), taken at
    /// `time` s with the tip at `depth` mm: applied as a re-plan made at once would have
    /// been, now. An answer to a request since withdrawn (the world was edited, a plan set)
    /// is dropped.
    pub fn on_plan_answer<O: Observer>(
        &mut self,
        id: u64,
        answer: PlanAnswer,
        time: f64,
        depth: f64,
        obs: &mut O,
    ) {
        let Some(d) = self.route.deferred.as_mut() else {
            return;
        };
        if d.in_flight.as_ref().is_none_or(|f| f.id != id) {
            return;
        }
        let Some(asked) = d.in_flight.take() else {
            return;
        };
        let found = self.take_answer(answer, time, depth, asked.target, asked.reason, obs);
        match (asked.reason, found) {
            (ReplanReason::ObstacleAhead | ReplanReason::WorldEdited, Replanned::Found) => {
                self.route.hold = None;
            }
            (ReplanReason::ObstacleAhead, Replanned::Refused) => {
                self.hold_if_ahead_enters(time, asked.asked_with);
            }
            _ => {}
        }
    }

    /// Withdraw the re-plan being answered: its answer no longer fits (new obstacles, a plan
    /// set from outside).
    fn withdraw_replan(&mut self) {
        if let Some(d) = self.route.deferred.as_mut() {
            (d.outbox, d.in_flight) = (None, None);
        }
    }

    /// With a plan: re-plan when the estimate at `depth` is farther than `planner.tube` from
    /// it (tried at most `planner.rate` times a second).
    pub(super) fn check_tube<O: Observer>(&mut self, time: f64, depth: f64, obs: &mut O) {
        let (Some(r), Some(est)) = (&self.route.replanner, self.estimation.last_estimate) else {
            return;
        };
        if self.route.plan.is_none() || !r.due(time) {
            return;
        }
        let want = self.desired(depth);
        let x = self
            .estimation
            .lateral
            .as_ref()
            .and_then(|l| l.last_estimate)
            .map_or(0.0, |e| e.y - want.x);
        if x.hypot(est.y - want.y) > r.spec.tube {
            let target = r.planned_target;
            self.replan(time, depth, target, ReplanReason::LeftTheTube, obs);
        }
    }

    /// Where the controller steers when it steers straight at the target: where the tracker
    /// last saw it (predicted to the tip's arrival), or where it was planned; (x, y), mm.
    pub(super) fn target_now(&self) -> glam::DVec2 {
        match self.route.aim {
            Some(p) => glam::DVec2::new(
                if self.estimation.lateral.is_some() {
                    p.x
                } else {
                    0.0
                },
                p.y,
            ),
            None => glam::DVec2::new(
                self.estimation.lateral.as_ref().map_or(0.0, |l| l.target),
                self.route.target_deflection,
            ),
        }
    }

    /// The desired deflection y_d, mm.
    pub fn target_deflection(&self) -> f64 {
        self.route.target_deflection
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::events::Trace;

    /// A lesion just above the straight line at 70 mm, the bevel bending toward it and the
    /// readings along that line: 20 mm before it the look-ahead meets its margin, and the
    /// controller side re-plans below it.
    fn steering() -> Steering {
        let mut sc = crate::scenario::load("avoid-obstacles").unwrap().scenario;
        sc.controller.holdoff = 0.0;
        sc.sensing.derivative = crate::scenario::DerivativeKind::Exact;
        sc.needle.initial_bevel = 1;
        sc.planner.look_ahead = 20.0;
        sc.planner.clearance = 0.3;
        sc.obstacles.truncate(1);
        sc.obstacles[0].center = Some([0.0, 0.8, 70.0]);
        sc.obstacles[0].radius = Some(0.5);
        sc.obstacles[0].margin = 0.3;
        assert!(crate::scenario::violations(&sc).is_empty());
        let mut s = Steering::with_first_plan(&sc, None);
        s.route.plan = None;
        s
    }

    /// Reading `k`: 0.05 s apart, the tip on the straight line at 2 mm/s from 30 mm.
    fn read(s: &mut Steering, k: u32, obs: &mut Trace) -> (f64, f64) {
        let (t, z) = (f64::from(k) * 0.05, 30.0 + f64::from(k) * 0.1);
        let capture = CaptureTruth {
            z,
            y: 0.0,
            tan_theta: 0.0,
            speed: 2.0,
        };
        s.on_reading(t, t, z, Some(0.0), &capture, true, obs);
        (t, z)
    }

    fn tried(obs: &Trace) -> bool {
        obs.events.iter().any(|e| {
            matches!(e, Event::Replanned { .. })
                || matches!(
                    e,
                    Event::Warning {
                        kind: WarningKind::NoPlan,
                        ..
                    }
                )
        })
    }

    #[test]
    fn a_deferred_re_plan_is_asked_where_one_at_once_is_made_and_its_answer_is_the_same() {
        let (mut now, mut later) = (steering(), steering());
        later.defer_replans();
        let (mut a, mut b) = (Trace::default(), Trace::default());
        for k in 0..200 {
            read(&mut now, k, &mut a);
            let (t, z) = read(&mut later, k, &mut b);
            let request = later.take_plan_request();
            assert_eq!(request.is_some(), tried(&a), "reading {k}");
            let Some(request) = request else {
                continue;
            };
            assert!(later.replan_pending() && !tried(&b), "asked, not planned");
            later.on_plan_answer(request.id, request.answer(), t, z, &mut b);
            assert!(!later.replan_pending());
            assert_eq!(later.plan(), now.plan());
            assert_eq!(b.events, a.events, "the same re-plan, at the same reading");
            assert_eq!(later.obstacle_hold(), now.obstacle_hold());
            assert!(now.plan().is_some(), "{:?}", a.events);
            return;
        }
        panic!("no re-plan in 20 mm: {:?}", a.events);
    }

    #[test]
    fn an_unanswered_re_plan_holds_the_needle_after_one_period_and_its_answer_releases_it() {
        let mut s = steering();
        s.defer_replans();
        let mut obs = Trace::default();
        let mut k = 0;
        let (request, asked_at) = loop {
            let (t, _) = read(&mut s, k, &mut obs);
            k += 1;
            if let Some(r) = s.take_plan_request() {
                break (r, t);
            }
            assert!(k < 200, "no re-plan asked");
        };
        // Asked, the tip still short of the margin: it goes on as after a recent try.
        assert!(s.obstacle_hold().is_none());
        let (t, z) = loop {
            let (t, z) = read(&mut s, k, &mut obs);
            k += 1;
            if s.obstacle_hold().is_some() {
                break (t, z);
            }
            assert!(
                t < asked_at + 1.0,
                "never held while the planner was silent"
            );
        };
        // Not before one re-plan period (1 / planner.rate = 0.1 s) has passed unanswered.
        assert!(
            t >= asked_at + 0.1 - 1e-9,
            "held at {t}, asked at {asked_at}"
        );
        assert!(s.take_plan_request().is_none(), "one request at a time");
        let answer = request.answer();
        assert!(answer.found_a_way(), "{answer:?}");
        s.on_plan_answer(request.id, answer, t, z, &mut obs);
        assert!(s.obstacle_hold().is_none() && s.plan().is_some());
    }

    #[test]
    fn an_answer_to_a_withdrawn_request_is_dropped() {
        let mut s = steering();
        s.defer_replans();
        let mut obs = Trace::default();
        for k in 0..200 {
            let (t, z) = read(&mut s, k, &mut obs);
            if let Some(request) = s.take_plan_request() {
                s.set_plan(None);
                s.on_plan_answer(request.id, request.answer(), t, z, &mut obs);
                assert!(s.plan().is_none() && !tried(&obs));
                return;
            }
        }
        panic!("no re-plan asked");
    }
}
