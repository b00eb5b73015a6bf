//! A session: the simulated [`Plant`] (needle, tissue, actuator: the truth), the tracker that
//! samples it, and the controller side ([`Steering`]: estimator, controller, flip scheduling)
//! advanced together on simulated time. Over a link the same [`Steering`] is fed by a real or
//! remote plant (`crate::link`; `needlesteer rig` steps this same [`Plant`] on the wall
//! clock). Between events (tracker ticks, rotation start/end, speed changes, segment
//! boundaries, the target depth) the tip moves on one exact arc or twist; a boundary inside a
//! step is solved for, so the run stops exactly at the target depth. Units: mm, s, rad.

mod cruise;
mod cruise3d;
mod cruise_arrival;
pub mod lanes;
mod snapshot;
pub mod stepping;

use std::collections::VecDeque;

use glam::{DMat3, DVec3};

// A trial's metrics live below the session and the link (both report them); here for the
// paths that name them with the session.
pub use crate::trial_metrics::{MetricsAccumulator, TrialMetrics};

use crate::control::Decision;
use crate::events::{Event, Observer, Tick, WarningKind};
use crate::mechanics::Mechanics;
use crate::plant::{Moved, Needle, NeedleModel, Plant, Rotation, TrialDraw};
use crate::scenario::{Scenario, SpeedStep};
use crate::sensing::{CaptureTruth, Estimate, LateralNoise, Reading, Tracker};
use crate::steering::{Advice, Authority, RollOrder, Steering};
use crate::tissue::TissueProfile;

/// Which needle model a session integrates.
/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Finish {
    /// The tip reached the target depth.
    TargetReached,
    /// insertion.max_time ran out.
    TimedOut,
}

struct Pending {
    deliver_at: f64,
    reading: Reading,
    truth: CaptureTruth,
    /// For a 3D controller: the reading's x and the truth the x estimator may use.
    lateral: Option<(Option<f64>, CaptureTruth)>,
}

/// What a session does not change: the scenario's limits and timing.
struct Config {
    target_depth: f64,
    target_deflection: f64,
    pre_insertion: f64,
    period: f64,
    latency: f64,
    max_time: f64,
    theta_max: f64,
    tan_theta_max: f64,
    schedule: Vec<SpeedStep>,
    layer_names: Vec<String>,
    /// How the true target moves on its own.
    motion: crate::scenario::TargetMotionSpec,
}

/// The tracker sampling the plant, and its readings on their way (the latency).
struct Sensors {
    tracker: Tracker,
    /// The x axis of the readings, for a 3D controller.
    lateral: Option<LateralNoise>,
    pending: VecDeque<Pending>,
}

/// Simulated time and the event clocks: tracker slots, the speed schedule, sensing start.
struct Clock {
    time: f64,
    scheduled: bool,
    schedule_index: usize,
    clock_index: u64,
    at_clock: bool,
    sensing_since: Option<f64>,
    /// The guard holds the needle before an obstacle ([`Steering::obstacle_hold`]): the speed
    /// asked for meanwhile, applied once the hold ends.
    held: Option<f64>,
}

/// What is measured of the run: the metric sums, the metrics, the end, warning latches.
struct Measurements {
    accumulator: MetricsAccumulator,
    metrics: TrialMetrics,
    finish: Option<Finish>,
    angle_warned: bool,
    /// The scenario's obstacles, the truth the clearance is measured to.
    obstacles: Vec<crate::planning::Obstacle>,
    /// The least clearance of the tip to their margins so far, mm (∞ without obstacles).
    least_clearance: f64,
}

/// A running insertion: the simulated plant and the controller side ([`Steering`]) on one
/// simulated clock.
pub struct Session {
    cfg: Config,
    plant: Plant,
    sensors: Sensors,
    clock: Clock,
    measured: Measurements,
    steer: Steering,
}

impl Session {
    /// A session for one trial of `sc` with the given random draws. The needle model is the
    /// planar unicycle when `needle.rotation_speed = "inf"`, the spatial model otherwise.
    pub fn new(sc: &Scenario, draw: &TrialDraw) -> Self {
        Self::with_model(sc, draw, NeedleModel::for_scenario(sc))
    }

    /// Like [`new`](Self::new) with an explicit model: the spatial model with instantaneous
    /// flips must reproduce the planar one exactly (used to verify the reduction).
    pub fn with_model(sc: &Scenario, draw: &TrialDraw, model: NeedleModel) -> Self {
        Self::assembled(sc, draw, model, Steering::for_scenario(sc))
    }

    /// A session for one trial of `sc` whose controller side starts with `first`, the plan
    /// [`crate::steering::first_plan`] made for `sc` once for all its trials.
    pub fn with_first_plan(
        sc: &Scenario,
        draw: &TrialDraw,
        first: Option<Result<crate::planning::Plan, crate::planning::NoPlan>>,
    ) -> Self {
        let steer = Steering::with_first_plan(sc, first);
        Self::assembled(sc, draw, NeedleModel::for_scenario(sc), steer)
    }

    fn assembled(sc: &Scenario, draw: &TrialDraw, model: NeedleModel, steer: Steering) -> Self {
        Self {
            cfg: Config {
                target_depth: sc.insertion.depth,
                target_deflection: sc.target.deflection,
                pre_insertion: sc.needle.pre_insertion,
                period: 1.0 / sc.sensing.rate,
                latency: sc.sensing.latency,
                max_time: sc.max_time(),
                theta_max: sc.design.theta_max,
                tan_theta_max: sc.design.theta_max.tan(),
                schedule: sc.insertion.schedule.clone(),
                layer_names: sc.tissue.layers.iter().map(|l| l.name.clone()).collect(),
                motion: sc.target.motion,
            },
            plant: Plant::new(sc, draw, model),
            sensors: Sensors {
                tracker: Tracker::new(sc, draw.sensor_seed),
                lateral: sc
                    .controller
                    .kind_is_3d()
                    .then(|| LateralNoise::new(sc, draw.sensor_seed)),
                pending: VecDeque::with_capacity(
                    ((sc.sensing.latency * sc.sensing.rate).ceil() as usize) + 2,
                ),
            },
            clock: Clock {
                time: 0.0,
                scheduled: true,
                schedule_index: 0,
                clock_index: 0,
                at_clock: false,
                sensing_since: None,
                held: None,
            },
            measured: Measurements {
                accumulator: MetricsAccumulator::default(),
                metrics: TrialMetrics {
                    trial: draw.index,
                    initial_angle_rad: draw.initial_angle,
                    curvature_scale: draw.curvature_scale,
                    three_d: sc.is_3d(),
                    ..TrialMetrics::default()
                },
                finish: None,
                angle_warned: false,
                obstacles: crate::planning::obstacles_of(&sc.obstacles),
                least_clearance: f64::INFINITY,
            },
            steer,
        }
    }

    /// Run trial `index` of `sc` under master seed `seed` to the end and return its metrics.
    pub fn simulate(sc: &Scenario, seed: u64, index: u64) -> TrialMetrics {
        Session::new(sc, &TrialDraw::draw(sc, seed, index)).run_to_end(&mut ())
    }

    /// Run to the end with the scenario's speed schedule; returns the trial's metrics. The
    /// Monte Carlo's fast path, a loop of its own: the session sits below `insertion`, whose
    /// driver steps it, and runs here unwatched in steps as long as the run (the hold-off's
    /// fits need no solves).
    pub fn run_to_end<O: Observer>(&mut self, obs: &mut O) -> TrialMetrics {
        self.clock.scheduled = true;
        // Run to its end unwatched, no state in between is read: the hold-off's fits need no
        // solves.
        self.steer
            .set_unwatched_to_the_end(!O::WANTS_TICKS && !O::WANTS_EVENTS);
        while self.measured.finish.is_none() {
            let stop = self.cfg.max_time + self.cfg.period;
            self.advance_to(stop, obs);
        }
        self.steer.set_unwatched_to_the_end(false);
        self.metrics()
    }

    /// Advance by `dt` seconds at the commanded speed `speed` mm/s (the clinician's input);
    /// the scenario's schedule is ignored from now on.
    pub fn step<O: Observer>(&mut self, dt: f64, speed: f64, obs: &mut O) {
        self.clock.scheduled = false;
        self.command_speed(speed);
        let stop = self.clock.time + dt.max(0.0);
        self.advance_to(stop, obs);
    }

    /// Advance simulated time to `t_stop` (s) or until the run ends.
    pub fn advance_to<O: Observer>(&mut self, t_stop: f64, obs: &mut O) {
        while self.measured.finish.is_none() && self.clock.time < t_stop {
            self.cruise(t_stop, obs);
            if self.clock.time >= self.cfg.max_time {
                self.time_out(obs);
                break;
            }
            let next_clock = self.clock.clock_index as f64 * self.cfg.period;
            let mut t_next = if next_clock < t_stop {
                next_clock
            } else {
                t_stop
            };
            let mut whole_period = self.clock.at_clock && t_next == next_clock;
            let mut earlier = |t: f64| {
                if t < t_next {
                    t_next = t;
                    whole_period = false;
                }
            };
            earlier(self.cfg.max_time);
            if let Some(p) = self.sensors.pending.front() {
                earlier(p.deliver_at);
            }
            if let Some(t) = self.plant.next_change_after(self.clock.time) {
                earlier(t);
            }
            let next_step = if self.clock.scheduled {
                self.cfg.schedule.get(self.clock.schedule_index).copied()
            } else {
                None
            };
            if let Some(s) = next_step {
                earlier(s.at);
            }
            // A step from one clock slot to the next uses the exact period, so consecutive ticks
            // have bit-identical arcs and the arc's sin/cos are computed once.
            let dt = if whole_period {
                self.cfg.period
            } else {
                t_next - self.clock.time
            };
            self.clock.at_clock = false;
            // A rotation turns the needle even while it stands (the rig's plant does the same).
            if dt > 0.0 && self.plant.moves() && !self.move_or_stop_at_boundary(dt, obs) {
                continue;
            }
            self.clock.time = t_next;
            self.finish_rotation(obs);
            if let Some(s) = next_step
                && self.clock.time >= s.at
            {
                self.command_speed(s.speed);
                self.clock.schedule_index += 1;
            }
            if self.clock.time >= next_clock {
                self.clock.at_clock = true;
                self.clock.clock_index += 1;
                self.on_clock(obs);
            }
            while let Some(p) = self.sensors.pending.front() {
                if p.deliver_at > self.clock.time {
                    break;
                }
                let p = self.sensors.pending.pop_front().expect("front exists");
                self.deliver(p.reading, p.truth, p.lateral, obs);
            }
        }
    }

    /// Move `dt` s; returns false (having moved only up to it) if a boundary was met first.
    #[inline]
    fn move_or_stop_at_boundary<O: Observer>(&mut self, dt: f64, obs: &mut O) -> bool {
        let boundary = self.plant.segment_end().min(self.cfg.target_depth);
        let moved = self.plant.step(dt, self.clock.time, boundary);
        self.measured.accumulator.pose_sample(
            self.plant.needle().tan_theta().abs(),
            self.plant.needle().x(),
        );
        if !self.measured.obstacles.is_empty() {
            self.sample_clearance();
        }
        let Moved::ToBoundary(tb) = moved else {
            return true;
        };
        self.clock.time += tb;
        if boundary >= self.cfg.target_depth {
            self.reach_target(obs);
        } else if let Some(layer) = self.plant.enter_next_segment() {
            obs.on_event(&Event::LayerEntered {
                time: self.clock.time,
                depth: self.plant.needle().z(),
                layer: self.cfg.layer_names[layer].clone(),
            });
        }
        false
    }

    /// The true e: y − y_d, y_d the plan's at the tip's depth when there is a plan.
    #[inline]
    pub(super) fn path_error(&self) -> f64 {
        match self.steer.plan() {
            None => self.plant.needle().y() - self.cfg.target_deflection,
            Some(_) => self.plant.needle().y() - self.steer.desired(self.plant.needle().z()).y,
        }
    }

    /// Take the tip's clearance to the obstacles into the metrics.
    fn sample_clearance(&mut self) {
        let tip = self.plant.needle().position();
        if let Some((c, _)) = crate::planning::nearest(&self.measured.obstacles, tip) {
            self.measured.least_clearance = self.measured.least_clearance.min(c);
        }
    }

    /// The path curvature at the tip now, 1/mm: the tissue's, times the speed law if it is on.
    #[inline]
    pub(crate) fn kappa_now(&self) -> f64 {
        self.plant.kappa()
    }

    /// Where the target is now, mm: as planned, moved on its own (`[target.motion]`) or pushed
    /// by the bevel's force on the tissue (`target.bevel_force`).
    pub fn target_position(&self) -> DVec3 {
        self.plant.target_at(self.clock.time)
    }

    /// Whether the true target moves (on its own or pushed by the bevel).
    fn target_moves(&self) -> bool {
        self.plant.target_moves()
    }

    /// The physics beyond the kinematic model that this session runs.
    pub fn mechanics(&self) -> &Mechanics {
        self.plant.mechanics()
    }

    /// Echogenicity of the tissue layer at the image plane (1 for the Gaussian tracker, which
    /// makes no image).
    fn echogenicity_at_the_plane(&self) -> f64 {
        if self.sensors.tracker.image().is_none() {
            return 1.0;
        }
        self.plant.echogenicity_at_the_plane()
    }

    /// What the x estimator may use of the truth: x as its `y`, dx/dz as its `tan_theta`.
    fn lateral_truth(&self) -> CaptureTruth {
        let tangent = self.plant.needle().frame(self.plant.bevel()).z_axis;
        CaptureTruth {
            z: self.plant.needle().z(),
            y: self.plant.needle().x(),
            tan_theta: tangent.x / tangent.z,
            speed: self.plant.speed(),
        }
    }

    fn truth(&self) -> CaptureTruth {
        CaptureTruth {
            z: self.plant.needle().z(),
            y: self.plant.needle().y(),
            tan_theta: self.plant.needle().tan_theta(),
            speed: self.plant.speed(),
        }
    }

    fn on_clock<O: Observer>(&mut self, obs: &mut O) {
        self.sensors
            .tracker
            .observe_tip(self.plant.needle().position());
        if self.clock.sensing_since.is_none() && self.plant.needle().z() >= self.cfg.pre_insertion {
            self.clock.sensing_since = Some(self.clock.time);
            obs.on_event(&Event::SensingStarted {
                time: self.clock.time,
                depth: self.plant.needle().z(),
            });
        }
        if self.clock.sensing_since.is_none() {
            if O::WANTS_TICKS {
                let tick = self.tick(None, None, None);
                obs.on_tick(&tick);
            }
            return;
        }
        let truth = self.truth();
        let echo = self.echogenicity_at_the_plane();
        let reading =
            self.sensors
                .tracker
                .measure(self.plant.sensed_deflection(), self.cfg.period, echo);
        let lateral = self.lateral_reading(reading);
        if self.cfg.latency > 0.0 {
            self.sensors.pending.push_back(Pending {
                deliver_at: self.clock.time + self.cfg.latency,
                reading,
                truth,
                lateral,
            });
        } else {
            self.deliver(reading, truth, lateral, obs);
        }
    }

    /// The x of a reading just taken, with x's truth at capture, for a 3D controller: none
    /// when the tracker did not find the tip.
    #[inline(always)]
    pub(super) fn lateral_reading(
        &mut self,
        reading: Reading,
    ) -> Option<(Option<f64>, CaptureTruth)> {
        let noise = self.sensors.lateral.as_mut()?;
        let x = match reading {
            Reading::Found { .. } => self
                .sensors
                .tracker
                .measure_lateral(self.plant.sensed_lateral(), noise),
            Reading::Missing => None,
        };
        Some((x, self.lateral_truth()))
    }

    /// Feed an externally supplied reading (e.g. a non-finite value from a faulty tracker) as
    /// if the tracker had delivered it now. Public for tests and for live tracker input.
    pub fn deliver_reading<O: Observer>(&mut self, reading: Option<f64>, obs: &mut O) {
        let truth = self.truth();
        let reading = match reading {
            Some(y) => Reading::Found { y, outlier: false },
            None => Reading::Missing,
        };
        let lateral = self
            .steer
            .wants_lateral()
            .then(|| (Some(self.plant.needle().x()), self.lateral_truth()));
        self.deliver(reading, truth, lateral, obs);
    }

    /// Hand one reading (with its x for a 3D controller) to the controller side and carry out
    /// what it orders.
    pub(super) fn deliver<O: Observer>(
        &mut self,
        reading: Reading,
        captured: CaptureTruth,
        lateral: Option<(Option<f64>, CaptureTruth)>,
        obs: &mut O,
    ) {
        if let Some((x, truth)) = lateral {
            self.steer.on_lateral_reading(x, &truth);
        }
        if !self.cfg.motion.is_none() {
            // A tracked target: the controller side sees where it is now.
            let target = self.target_position();
            let depth = self.plant.needle().z();
            self.steer.on_target(target, self.clock.time, depth, obs);
        }
        let since_sensing = self.clock.time - self.clock.sensing_since.unwrap_or(self.clock.time);
        let verdict = self.steer.on_reading(
            self.clock.time,
            since_sensing,
            self.plant.needle().z(),
            reading.value(),
            &captured,
            self.plant.is_rotating(),
            obs,
        );
        if verdict.dropout {
            self.measured.metrics.dropouts += 1;
        }
        if verdict.rejected {
            self.measured.metrics.outliers_rejected += 1;
        }
        if let Some(order) = verdict.order {
            self.execute(order, obs);
        }
        if self.steer.obstacle_hold().is_some() != self.clock.held.is_some() {
            self.on_obstacle_hold(obs);
        }
        let e = self.path_error();
        self.measured.accumulator.error_sample(e);
        self.measured
            .accumulator
            .band_sample(verdict.outside_band, self.cfg.period);
        self.check_angle(obs);
        if O::WANTS_TICKS {
            let tick = self.tick(verdict.measured, verdict.estimate, verdict.decision);
            obs.on_tick(&tick);
        }
    }

    /// The speed asked for (the clinician's or the schedule's): the plant's, unless the guard
    /// holds the needle before an obstacle.
    fn command_speed(&mut self, speed: f64) {
        match &mut self.clock.held {
            Some(asked) => *asked = speed,
            None => self.plant.set_speed(speed),
        }
    }

    /// The guard's hold before an obstacle began or ended: stop the needle with an alarm, or
    /// go on at the speed asked for meanwhile.
    fn on_obstacle_hold<O: Observer>(&mut self, obs: &mut O) {
        let (time, depth) = (self.clock.time, self.plant.needle().z());
        let alarm = crate::events::Alarm::ObstacleAhead;
        match self.clock.held.take() {
            None => {
                self.clock.held = Some(self.plant.speed());
                self.plant.set_speed(0.0);
                self.measured.metrics.obstacle_stops += 1;
                obs.on_event(&Event::Alarm { time, depth, alarm });
            }
            Some(asked) => {
                self.plant.set_speed(asked);
                obs.on_event(&Event::AlarmCleared { time, depth, alarm });
            }
        }
    }

    /// Take a teaching edit of the world: `edited` is the scenario with it made
    /// ([`crate::scenario::WorldEdit::applied`]), `change` says what it was. The true target
    /// and obstacles move at once, and the controller side steers and plans to them
    /// ([`Steering::on_world_edited`]).
    pub fn on_world_edited<O: Observer>(&mut self, edited: &Scenario, change: &str, obs: &mut O) {
        let (time, depth) = (self.clock.time, self.plant.needle().z());
        obs.on_event(&Event::WorldEdited {
            time,
            depth,
            change: change.to_string(),
        });
        self.cfg.target_deflection = edited.target.deflection;
        self.plant.set_target(crate::scenario::target_point(edited));
        self.measured.obstacles = crate::planning::obstacles_of(&edited.obstacles);
        self.steer.on_world_edited(edited, time, depth, obs);
        if self.steer.obstacle_hold().is_some() != self.clock.held.is_some() {
            self.on_obstacle_hold(obs);
        }
    }

    /// The alarm in force: the guard holds the needle before an obstacle.
    pub fn alarm(&self) -> Option<crate::events::Alarm> {
        self.clock.held.map(|_| crate::events::Alarm::ObstacleAhead)
    }

    fn tick(
        &self,
        measured: Option<f64>,
        estimate: Option<Estimate>,
        decision: Option<Decision>,
    ) -> Tick {
        Tick {
            time: self.clock.time,
            position: self.plant.needle().position(),
            theta: self.plant.needle().theta(),
            roll: self.plant.roll(),
            tip_roll: Some(self.plant.tip_roll()),
            bevel: self.plant.bevel(),
            rotating: self.plant.is_rotating(),
            speed: self.plant.speed(),
            // To the target, as every view shows it (they do not draw a plan yet).
            error: Some(self.plant.needle().y() - self.cfg.target_deflection),
            sensed: self.clock.sensing_since.is_some(),
            measured,
            estimate,
            surface: decision.map(|d| d.s),
            reason: decision.map(|d| d.reason),
            flips: self.steer.flips(),
            target: self.target_moves().then(|| self.target_position()),
            robot_depth: None,
            transverse: self.steer.transverse_plane(),
            arrival_kept: self.steer.arrival_prediction().map(|a| a.kept.to_array()),
        }
    }

    fn check_angle<O: Observer>(&mut self, obs: &mut O) {
        let tan = self.plant.needle().tan_theta().abs();
        if !self.measured.angle_warned && tan > self.cfg.tan_theta_max {
            self.measured.angle_warned = true;
            if !O::WANTS_EVENTS {
                return;
            }
            let theta = tan.atan();
            obs.on_event(&Event::Warning {
                time: self.clock.time,
                depth: self.plant.needle().z(),
                kind: WarningKind::AngleLimit,
                message: format!(
                    "|θ| = {theta:.4} rad exceeds θ* = {:.4} rad",
                    self.cfg.theta_max
                ),
            });
        } else if tan < 0.9 * self.cfg.tan_theta_max {
            self.measured.angle_warned = false;
        }
    }

    /// Ask the controller side what a decision means now, and carry out any rotation.
    fn apply<O: Observer>(&mut self, d: Decision, obs: &mut O) {
        let rotating = self.plant.is_rotating();
        if let Some(order) =
            self.steer
                .apply(d, self.clock.time, self.plant.needle().z(), rotating, obs)
        {
            self.execute(order, obs);
        }
    }

    /// The actuator carries out a rotation the controller side ordered.
    fn execute<O: Observer>(&mut self, order: RollOrder, obs: &mut O) {
        let depth = self.plant.needle().z();
        let duration = order
            .spin_duration
            .unwrap_or(order.angle.abs() / self.plant.rotation_rate());
        self.measured.metrics.rotations += order.half_turns;
        self.measured.metrics.flip_depths_mm.push(depth);
        self.measured.metrics.total_rotation_rad += order.angle.abs();
        obs.on_event(&Event::FlipStarted {
            number: order.number,
            time: self.clock.time,
            depth,
            surface: order.decision.s,
            to_bevel: order.to_bevel,
            angle: order.angle,
            reason: order.decision.reason,
        });
        let finished = self.plant.start_rotation(
            order.number,
            order.angle,
            order.to_bevel,
            duration,
            self.clock.time,
        );
        if finished {
            obs.on_event(&Event::FlipFinished {
                number: order.number,
                time: self.clock.time,
                depth,
            });
        }
    }

    /// End the rotation if it is due now.
    fn finish_rotation<O: Observer>(&mut self, obs: &mut O) {
        if let Some(r) = self.plant.end_rotation_due(self.clock.time) {
            obs.on_event(&Event::FlipFinished {
                number: r.number,
                time: self.clock.time,
                depth: self.plant.needle().z(),
            });
        }
    }

    fn reach_target<O: Observer>(&mut self, obs: &mut O) {
        self.measured.finish = Some(Finish::TargetReached);
        self.measured.metrics.reached = true;
        // The path's last sample is to y_d like the others; the targeting error is to where
        // the target is now (the same unless the tissue moved it).
        self.measured.accumulator.error_sample(self.path_error());
        let error = self.plant.needle().y() - self.target_position().y;
        self.close_metrics();
        obs.on_event(&Event::TargetReached {
            time: self.clock.time,
            depth: self.plant.needle().z(),
            error,
            lateral: self.plant.needle().x(),
        });
    }

    fn time_out<O: Observer>(&mut self, obs: &mut O) {
        self.measured.finish = Some(Finish::TimedOut);
        self.close_metrics();
        if !O::WANTS_EVENTS {
            return;
        }
        obs.on_event(&Event::Warning {
            time: self.clock.time,
            depth: self.plant.needle().z(),
            kind: WarningKind::TimedOut,
            message: format!(
                "insertion.max_time = {:.1} s ran out at {:.1} mm of {:.1} mm",
                self.cfg.max_time,
                self.plant.needle().z(),
                self.cfg.target_depth
            ),
        });
    }

    fn close_metrics(&mut self) {
        let target = self.target_position();
        self.measured.metrics.target_error_mm = self.plant.needle().y() - target.y;
        self.measured.metrics.target_lateral_mm = self.plant.needle().x() - target.x;
        self.measured.metrics.duration_s = self.clock.time;
        self.measured.accumulator.fill(&mut self.measured.metrics);
        self.fill_clearance_into_metrics();
    }

    fn fill_clearance_into_metrics(&mut self) {
        self.measured.metrics.replans = self.steer.replans();
        let m = &mut self.measured;
        if !m.obstacles.is_empty() {
            m.metrics.min_clearance_mm = Some(m.least_clearance);
            m.metrics.margin_entered = m.least_clearance < 0.0;
        }
    }

    /// The metrics so far (final once the run has finished).
    pub fn metrics(&self) -> TrialMetrics {
        let mut m = self.measured.metrics.clone();
        if self.measured.finish.is_none() {
            let target = self.target_position();
            m.target_error_mm = self.plant.needle().y() - target.y;
            m.target_lateral_mm = self.plant.needle().x() - target.x;
            m.duration_s = self.clock.time;
            self.measured.accumulator.fill(&mut m);
            if !self.measured.obstacles.is_empty() {
                m.min_clearance_mm = Some(self.measured.least_clearance);
                m.margin_entered = self.measured.least_clearance < 0.0;
            }
            m.replans = self.steer.replans();
        }
        m
    }

    // ----- Clinician-in-the-loop controls -----

    /// Choose who executes flips. Switching clears any pending advice.
    pub fn set_authority(&mut self, authority: Authority) {
        self.steer.set_authority(authority);
    }

    /// Who executes flips.
    pub fn authority(&self) -> Authority {
        self.steer.authority()
    }

    /// The flip the controller is waiting for the clinician to confirm (advisory) or
    /// recommends (manual).
    pub fn advice(&self) -> Option<Advice> {
        self.steer.advice()
    }

    /// The clinician flips now (confirming advice, or on their own in manual mode). Returns the
    /// reaction time to the advice (s) if there was one, or `None` when no flip happened
    /// (a rotation is in progress, the budget is spent or the run is over).
    pub fn clinician_flip<O: Observer>(&mut self, obs: &mut O) -> Option<Option<f64>> {
        if self.measured.finish.is_some() || self.plant.is_rotating() {
            return None;
        }
        let (order, reaction) =
            self.steer
                .clinician_flip(self.clock.time, self.plant.needle().z(), obs)?;
        self.execute(order, obs);
        Some(reaction)
    }

    /// The controller side.
    pub fn steering(&self) -> &Steering {
        &self.steer
    }

    /// Have the controller side follow `plan` from now on, or steer straight at the target
    /// (`None`: the bench's no-planner baseline). The obstacles stay measured.
    pub fn set_plan(&mut self, plan: Option<crate::planning::Plan>) {
        self.steer.set_plan(plan);
    }

    // ----- Read-only state for views -----

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.clock.time
    }
    /// The needle model and its pose.
    pub fn needle(&self) -> &Needle {
        self.plant.needle()
    }
    /// Tip position (x, y, z), mm.
    pub fn tip_position(&self) -> DVec3 {
        self.plant.needle().position()
    }
    /// Tip frame (columns x_b, y_b = bevel side, z_b = tangent).
    pub fn tip_frame(&self) -> DMat3 {
        self.plant.needle().frame(self.plant.bevel())
    }
    /// Bevel side the needle has or is rotating to.
    pub fn bevel(&self) -> i8 {
        self.plant.bevel()
    }
    /// Axial roll of the base (what the motor turned), rad.
    pub fn roll(&self) -> f64 {
        self.plant.roll()
    }
    /// Axial roll of the tip, rad: the base's roll unless the shaft twists (`needle.torsion`).
    pub fn tip_roll(&self) -> f64 {
        self.plant.tip_roll()
    }
    /// The rotation in progress.
    pub fn rotation(&self) -> Option<Rotation> {
        self.plant.rotation()
    }
    /// Commanded speed, mm/s.
    pub fn speed(&self) -> f64 {
        self.plant.speed()
    }
    /// Flips started so far.
    pub fn flips(&self) -> u32 {
        self.steer.flips()
    }
    /// The flip budget.
    pub fn max_rotations(&self) -> u32 {
        self.steer.max_rotations()
    }
    /// True once the budget is spent.
    pub fn budget_spent(&self) -> bool {
        self.steer.flips() >= self.steer.max_rotations()
    }
    /// The target depth, mm.
    pub fn target_depth(&self) -> f64 {
        self.cfg.target_depth
    }
    /// The desired deflection y_d, mm.
    pub fn target_deflection(&self) -> f64 {
        self.cfg.target_deflection
    }
    /// How the run ended, if it has.
    pub fn finish(&self) -> Option<Finish> {
        self.measured.finish
    }
    /// True once the run is over.
    pub fn is_finished(&self) -> bool {
        self.measured.finish.is_some()
    }
    /// The latest estimate.
    pub fn last_estimate(&self) -> Option<Estimate> {
        self.steer.last_estimate()
    }
    /// The latest controller decision.
    pub fn last_decision(&self) -> Option<Decision> {
        self.steer.last_decision()
    }
    /// The latest accepted tracker reading, mm.
    pub fn last_measured(&self) -> Option<f64> {
        self.steer.last_measured()
    }
    /// When the tracker first saw the tip, s.
    pub fn sensing_since(&self) -> Option<f64> {
        self.clock.sensing_since
    }
    /// The Table I threshold s_s, mm, if the controller has one.
    pub fn switching_threshold(&self) -> Option<f64> {
        self.steer.switching_threshold()
    }
    /// θ* of the design, rad.
    pub fn theta_max(&self) -> f64 {
        self.cfg.theta_max
    }
    /// The tissue's curvature profile.
    pub fn profile(&self) -> &TissueProfile {
        self.plant.profile()
    }
    /// Index of the tissue layer at the tip.
    pub fn current_layer(&self) -> usize {
        self.plant.layer()
    }
    /// Curvature at the tip, 1/mm (with the speed law, if it is on, at the current speed).
    pub fn current_curvature(&self) -> f64 {
        self.kappa_now()
    }
    /// The tracker (the image tracker's frames, for the views).
    pub fn tracker(&self) -> &Tracker {
        &self.sensors.tracker
    }

    /// Tracker period, s.
    pub fn sensor_period(&self) -> f64 {
        self.cfg.period
    }
    /// Tracker latency, s.
    pub fn sensing_latency(&self) -> f64 {
        self.cfg.latency
    }
}
