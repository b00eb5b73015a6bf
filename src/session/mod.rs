//! A session: the simulated plant (needle, tissue, tracker, actuator: the truth) and the
//! controller side ([`Steering`]: estimator, controller, flip scheduling) advanced together on
//! simulated time. The plant is in-process here; over a link the same [`Steering`] is fed by a
//! real or remote plant (`crate::link`). Between events (tracker ticks, rotation start/end, speed changes, segment
//! boundaries, the target depth) the tip moves on one exact arc or twist; a boundary inside a
//! step is solved for, so the run stops exactly at the target depth. Units: mm, s, rad.

mod cruise;
mod draw;
pub mod lanes;
mod metrics;
mod needle;
mod snapshot;
pub mod stepping;

use std::collections::VecDeque;

use glam::{DMat3, DVec3};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

pub use draw::{TrialDraw, mix64, stream_seed};
pub use metrics::{MetricsAccumulator, TrialMetrics};
pub use needle::Needle;

use crate::control::Decision;
use crate::events::{Event, Observer, Tick, WarningKind};
use crate::kinematics::{ArcStep, PlanarTip, SpatialTip, arc_displacement};
use crate::mechanics::{Mechanics, Torsion};
use crate::scenario::{RotationSpeed, Scenario, SpeedStep};
use crate::sensing::{CaptureTruth, Estimate, Reading, Tracker};
use crate::steering::{Advice, Authority, RollOrder, Steering};
use crate::tissue::TissueProfile;

/// Which needle model a session integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NeedleModel {
    /// The paper's planar unicycle (eq. 1–3).
    Planar,
    /// Webster's spatial bevel-tip model on SE(3).
    Spatial,
}

impl NeedleModel {
    /// The model a scenario implies: planar for instantaneous flips, spatial otherwise.
    pub fn for_scenario(sc: &Scenario) -> Self {
        if Torsion::for_scenario(sc).is_some() {
            // A flip that stops short leaves the bevel out of the plane.
            return NeedleModel::Spatial;
        }
        match sc.needle.rotation_speed {
            RotationSpeed::Instantaneous => NeedleModel::Planar,
            RotationSpeed::Finite(_) => NeedleModel::Spatial,
        }
    }
}

/// Trial `draw` of `sc` at the entry point: its tissue profile, the needle of `model` and the
/// initial bevel side. Every plant, in-process or the rig's, starts from these.
pub fn initial_plant(
    sc: &Scenario,
    draw: &TrialDraw,
    model: NeedleModel,
) -> (TissueProfile, Needle, i8) {
    let mut tissue_rng = Xoshiro256PlusPlus::seed_from_u64(draw.tissue_seed);
    let profile = TissueProfile::build(
        &sc.tissue,
        sc.needle.curvature,
        draw.curvature_scale,
        sc.insertion.depth,
        &mut tissue_rng,
    );
    let bevel = if sc.needle.initial_bevel >= 0 { 1 } else { -1 };
    let needle = match model {
        NeedleModel::Planar => Needle::Planar(PlanarTip::new(0.0, 0.0, draw.initial_angle)),
        NeedleModel::Spatial => {
            Needle::Spatial(SpatialTip::new(DVec3::ZERO, draw.initial_angle, bevel))
        }
    };
    (profile, needle, bevel)
}

/// An axial rotation in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    /// Flip number.
    pub number: u32,
    /// Start time, s.
    pub start: f64,
    /// End time, s.
    pub end: f64,
    /// Signed roll rate of the base, rad/s.
    pub rate: f64,
    /// When the tip starts to turn, s: the start, unless the shaft's torsion must first wind
    /// up (`needle.torsion`); the tip turns at the base's rate from then to the end.
    pub tip_start: f64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Finish {
    /// The tip reached the target depth.
    TargetReached,
    /// insertion.max_time ran out.
    TimedOut,
}

/// The last arc computed: between events the tip keeps the same curvature and arc length per
/// tracker tick, so the sin/cos of k·s are reused instead of recomputed.
#[derive(Default)]
struct ArcCache {
    key: (f64, f64),
    arc: Option<ArcStep>,
}

impl ArcCache {
    #[inline]
    fn get(&mut self, k: f64, s: f64) -> &ArcStep {
        if self.arc.is_none() || self.key != (k, s) {
            self.key = (k, s);
            self.arc = Some(arc_displacement(k, s));
        }
        self.arc.as_ref().expect("just filled")
    }
}

struct Pending {
    deliver_at: f64,
    reading: Reading,
    truth: CaptureTruth,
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
    rotation_rate: f64,
    schedule: Vec<SpeedStep>,
    layer_names: Vec<String>,
    /// Echogenicity of each layer (image tracker).
    layer_echogenicity: Vec<f64>,
    /// How far the image plane sits behind the tip, mm (image tracker).
    plane_offset: f64,
    /// The physics beyond the kinematic model that the scenario turns on.
    mech: Mechanics,
    /// The planned target (0, y_d, depth), mm.
    target: DVec3,
}

/// The simulated plant: needle, tissue, actuator and tracker (the truth).
struct Plant {
    needle: Needle,
    bevel: i8,
    roll: f64,
    /// The tip's roll, rad: the base's `roll` unless the shaft twists (`needle.torsion`).
    tip_roll: f64,
    rotation: Option<Rotation>,
    profile: TissueProfile,
    segment: usize,
    segment_end: f64,
    speed: f64,
    sensor: Tracker,
    pending: VecDeque<Pending>,
    arcs: ArcCache,
}

/// Simulated time and the event clocks: tracker slots, the speed schedule, sensing start.
struct Clock {
    time: f64,
    scheduled: bool,
    schedule_index: usize,
    clock_index: u64,
    at_clock: bool,
    sensing_since: Option<f64>,
}

/// What is measured of the run: the metric sums, the metrics, the end, warning latches.
struct Measurements {
    accumulator: MetricsAccumulator,
    metrics: TrialMetrics,
    finish: Option<Finish>,
    angle_warned: bool,
}

/// A running insertion: the simulated plant and the controller side ([`Steering`]) on one
/// simulated clock.
pub struct Session {
    cfg: Config,
    plant: Plant,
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
        let (profile, needle, bevel) = initial_plant(sc, draw, model);
        let segment = profile.index_at(0.0);
        let segment_end = profile.end_of(segment);
        let schedule = sc.insertion.schedule.clone();
        let initial_speed = sc.scheduled_speed(0.0);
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
                rotation_rate: sc.needle.rotation_speed.rad_per_s(),
                schedule,
                layer_names: sc.tissue.layers.iter().map(|l| l.name.clone()).collect(),
                layer_echogenicity: sc
                    .tissue
                    .layers
                    .iter()
                    .map(|l| crate::sensing::image::echogenicity(&l.name))
                    .collect(),
                plane_offset: sc.ultrasound.plane_offset,
                mech: Mechanics::for_scenario(sc),
                target: DVec3::new(0.0, sc.target.deflection, sc.insertion.depth),
            },
            plant: Plant {
                needle,
                bevel,
                roll: if bevel > 0 { 0.0 } else { std::f64::consts::PI },
                tip_roll: if bevel > 0 { 0.0 } else { std::f64::consts::PI },
                rotation: None,
                profile,
                segment,
                segment_end,
                speed: initial_speed,
                sensor: Tracker::new(sc, draw.sensor_seed),
                pending: VecDeque::with_capacity(
                    ((sc.sensing.latency * sc.sensing.rate).ceil() as usize) + 2,
                ),
                arcs: ArcCache::default(),
            },
            clock: Clock {
                time: 0.0,
                scheduled: true,
                schedule_index: 0,
                clock_index: 0,
                at_clock: false,
                sensing_since: None,
            },
            measured: Measurements {
                accumulator: MetricsAccumulator::default(),
                metrics: TrialMetrics {
                    trial: draw.index,
                    initial_angle_rad: draw.initial_angle,
                    curvature_scale: draw.curvature_scale,
                    ..TrialMetrics::default()
                },
                finish: None,
                angle_warned: false,
            },
            steer: Steering::for_scenario(sc),
        }
    }

    /// Run trial `index` of `sc` under master seed `seed` to the end and return its metrics.
    pub fn simulate(sc: &Scenario, seed: u64, index: u64) -> TrialMetrics {
        Session::new(sc, &TrialDraw::draw(sc, seed, index)).run_to_end(&mut ())
    }

    /// Run to the end with the scenario's speed schedule; returns the trial's metrics.
    pub fn run_to_end<O: Observer>(&mut self, obs: &mut O) -> TrialMetrics {
        self.clock.scheduled = true;
        while self.measured.finish.is_none() {
            let stop = self.cfg.max_time + self.cfg.period;
            self.advance_to(stop, obs);
        }
        self.metrics()
    }

    /// Advance by `dt` seconds at the commanded speed `speed` mm/s (the clinician's input);
    /// the scenario's schedule is ignored from now on.
    pub fn step<O: Observer>(&mut self, dt: f64, speed: f64, obs: &mut O) {
        self.clock.scheduled = false;
        self.plant.speed = if speed.is_finite() {
            speed.max(0.0)
        } else {
            0.0
        };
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
            if let Some(p) = self.plant.pending.front() {
                earlier(p.deliver_at);
            }
            if let Some(r) = &self.plant.rotation {
                earlier(r.end);
                if r.tip_start > self.clock.time {
                    earlier(r.tip_start);
                }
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
            if dt > 0.0 && self.plant.speed > 0.0 && !self.move_or_stop_at_boundary(dt, obs) {
                continue;
            }
            self.clock.time = t_next;
            if let Some(r) = self.plant.rotation
                && self.clock.time >= r.end
            {
                self.finish_rotation(obs);
            }
            if let Some(s) = next_step
                && self.clock.time >= s.at
            {
                self.plant.speed = s.speed;
                self.clock.schedule_index += 1;
            }
            if self.clock.time >= next_clock {
                self.clock.at_clock = true;
                self.clock.clock_index += 1;
                self.on_clock(obs);
            }
            while let Some(p) = self.plant.pending.front() {
                if p.deliver_at > self.clock.time {
                    break;
                }
                let p = self.plant.pending.pop_front().expect("front exists");
                self.deliver(p.reading, p.truth, obs);
            }
        }
    }

    /// Move `dt` s; returns false (having moved only up to it) if a boundary was met first.
    #[inline]
    fn move_or_stop_at_boundary<O: Observer>(&mut self, dt: f64, obs: &mut O) -> bool {
        let kappa = self.kappa_now();
        let base_rate = self.plant.rotation.map_or(0.0, |r| r.rate);
        let roll_rate = self.tip_roll_rate();
        let boundary = self.plant.segment_end.min(self.cfg.target_depth);
        let fits = if roll_rate == 0.0 {
            let k = match self.plant.needle {
                Needle::Planar(_) => kappa * self.plant.bevel as f64,
                Needle::Spatial(_) => kappa,
            };
            let arc = *self.plant.arcs.get(k, self.plant.speed * dt);
            let fits = self.plant.needle.z_after(&arc) < boundary;
            if fits {
                self.plant.needle.advance_arc(&arc);
            }
            fits
        } else {
            let mut next = self.plant.needle;
            next.advance(kappa, self.plant.bevel, self.plant.speed, roll_rate, dt);
            let fits = next.z() < boundary;
            if fits {
                self.plant.needle = next;
            }
            fits
        };
        if fits {
            self.plant.roll += base_rate * dt;
            self.plant.tip_roll += roll_rate * dt;
            self.measured
                .accumulator
                .pose_sample(self.plant.needle.tan_theta().abs(), self.plant.needle.x());
            return true;
        }
        let tb = self
            .plant
            .needle
            .time_to_depth(
                kappa,
                self.plant.bevel,
                self.plant.speed,
                roll_rate,
                dt,
                boundary,
            )
            .unwrap_or(dt);
        self.plant
            .needle
            .advance(kappa, self.plant.bevel, self.plant.speed, roll_rate, tb);
        self.plant.roll += base_rate * tb;
        self.plant.tip_roll += roll_rate * tb;
        self.clock.time += tb;
        self.measured
            .accumulator
            .pose_sample(self.plant.needle.tan_theta().abs(), self.plant.needle.x());
        if boundary >= self.cfg.target_depth {
            self.reach_target(obs);
        } else {
            let old_layer = self.plant.profile.segments()[self.plant.segment].layer;
            self.plant.segment += 1;
            self.plant.segment_end = self.plant.profile.end_of(self.plant.segment);
            let layer = self.plant.profile.segments()[self.plant.segment].layer;
            if layer != old_layer {
                obs.on_event(&Event::LayerEntered {
                    time: self.clock.time,
                    depth: self.plant.needle.z(),
                    layer: self.cfg.layer_names[layer].clone(),
                });
            }
        }
        false
    }

    /// The path curvature at the tip now, 1/mm: the tissue's, times the speed law if it is on.
    #[inline]
    pub(crate) fn kappa_now(&self) -> f64 {
        let kappa = self.plant.profile.segments()[self.plant.segment].curvature;
        self.cfg.mech.curvature(kappa, self.plant.speed)
    }

    /// The tip's roll rate now, rad/s: the base's once the tip turns, 0 while the shaft winds up.
    #[inline]
    fn tip_roll_rate(&self) -> f64 {
        match self.plant.rotation {
            Some(r) if self.clock.time >= r.tip_start => r.rate,
            _ => 0.0,
        }
    }

    /// What the Gaussian tracker looks at: the tip's deflection, or the shaft's
    /// `sensing.behind_tip` mm behind it.
    fn sensed_deflection(&self) -> f64 {
        let y = self.plant.needle.y();
        if self.cfg.mech.behind_tip.is_none() {
            return y;
        }
        self.cfg.mech.reading(
            y,
            self.plant.needle.theta(),
            self.kappa_now() * self.plant.tip_roll.cos(),
            self.plant.needle.z(),
        )
    }

    /// Where the target is now, mm: as planned, or pushed by the bevel's force on the tissue
    /// (`target.bevel_force`).
    pub fn target_position(&self) -> DVec3 {
        match &self.cfg.mech.push {
            Some(push) => {
                let side = self.tip_frame().y_axis;
                self.cfg.target
                    + push.target_shift(self.plant.needle.position(), side, self.cfg.target)
            }
            None => self.cfg.target,
        }
    }

    /// The physics beyond the kinematic model that this session runs.
    pub fn mechanics(&self) -> &Mechanics {
        &self.cfg.mech
    }

    /// Echogenicity of the tissue layer at the image plane (1 for the Gaussian tracker, which
    /// makes no image).
    fn echogenicity_at_the_plane(&self) -> f64 {
        if self.plant.sensor.image().is_none() {
            return 1.0;
        }
        let plane = (self.plant.needle.z() - self.cfg.plane_offset).max(0.0);
        let layer = self.plant.profile.segments()[self.plant.profile.index_at(plane)].layer;
        self.cfg.layer_echogenicity[layer]
    }

    fn truth(&self) -> CaptureTruth {
        CaptureTruth {
            z: self.plant.needle.z(),
            y: self.plant.needle.y(),
            tan_theta: self.plant.needle.tan_theta(),
            speed: self.plant.speed,
        }
    }

    fn on_clock<O: Observer>(&mut self, obs: &mut O) {
        self.plant.sensor.observe_tip(self.plant.needle.position());
        if self.clock.sensing_since.is_none() && self.plant.needle.z() >= self.cfg.pre_insertion {
            self.clock.sensing_since = Some(self.clock.time);
            obs.on_event(&Event::SensingStarted {
                time: self.clock.time,
                depth: self.plant.needle.z(),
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
        let reading = self
            .plant
            .sensor
            .measure(self.sensed_deflection(), self.cfg.period, echo);
        if self.cfg.latency > 0.0 {
            self.plant.pending.push_back(Pending {
                deliver_at: self.clock.time + self.cfg.latency,
                reading,
                truth,
            });
        } else {
            self.deliver(reading, truth, obs);
        }
    }

    /// Feed an externally supplied reading (e.g. a non-finite value from a faulty tracker) as
    /// if the tracker had delivered it now. Public for tests and for live tracker input.
    pub fn deliver_reading<O: Observer>(&mut self, reading: Option<f64>, obs: &mut O) {
        let truth = self.truth();
        let reading = match reading {
            Some(y) => Reading::Found { y, outlier: false },
            None => Reading::Missing,
        };
        self.deliver(reading, truth, obs);
    }

    fn deliver<O: Observer>(&mut self, reading: Reading, captured: CaptureTruth, obs: &mut O) {
        let since_sensing = self.clock.time - self.clock.sensing_since.unwrap_or(self.clock.time);
        let verdict = self.steer.on_reading(
            self.clock.time,
            since_sensing,
            self.plant.needle.z(),
            reading.value(),
            &captured,
            self.plant.rotation.is_some(),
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
        let e = self.plant.needle.y() - self.cfg.target_deflection;
        self.measured.accumulator.error_sample(e);
        self.check_angle(obs);
        if O::WANTS_TICKS {
            let tick = self.tick(verdict.measured, verdict.estimate, verdict.decision);
            obs.on_tick(&tick);
        }
    }

    fn tick(
        &self,
        measured: Option<f64>,
        estimate: Option<Estimate>,
        decision: Option<Decision>,
    ) -> Tick {
        Tick {
            time: self.clock.time,
            position: self.plant.needle.position(),
            theta: self.plant.needle.theta(),
            roll: self.plant.roll,
            tip_roll: Some(self.plant.tip_roll),
            bevel: self.plant.bevel,
            rotating: self.plant.rotation.is_some(),
            speed: self.plant.speed,
            error: Some(self.plant.needle.y() - self.cfg.target_deflection),
            sensed: self.clock.sensing_since.is_some(),
            measured,
            estimate,
            surface: decision.map(|d| d.s),
            reason: decision.map(|d| d.reason),
            flips: self.steer.flips(),
            target: self.cfg.mech.push.map(|_| self.target_position()),
            robot_depth: None,
        }
    }

    fn check_angle<O: Observer>(&mut self, obs: &mut O) {
        let tan = self.plant.needle.tan_theta().abs();
        if !self.measured.angle_warned && tan > self.cfg.tan_theta_max {
            self.measured.angle_warned = true;
            if !O::WANTS_EVENTS {
                return;
            }
            let theta = tan.atan();
            obs.on_event(&Event::Warning {
                time: self.clock.time,
                depth: self.plant.needle.z(),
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
        let rotating = self.plant.rotation.is_some();
        if let Some(order) =
            self.steer
                .apply(d, self.clock.time, self.plant.needle.z(), rotating, obs)
        {
            self.execute(order, obs);
        }
    }

    /// The actuator carries out a rotation the controller side ordered.
    fn execute<O: Observer>(&mut self, order: RollOrder, obs: &mut O) {
        let depth = self.plant.needle.z();
        let duration = order
            .spin_duration
            .unwrap_or(std::f64::consts::PI / self.cfg.rotation_rate);
        self.measured.metrics.rotations += order.half_turns;
        self.measured.metrics.flip_depths_mm.push(depth);
        self.measured.metrics.total_rotation_rad += order.angle.abs();
        self.plant.bevel = order.to_bevel;
        obs.on_event(&Event::FlipStarted {
            number: order.number,
            time: self.clock.time,
            depth,
            surface: order.decision.s,
            to_bevel: order.to_bevel,
            angle: order.angle,
            reason: order.decision.reason,
        });
        let slack = match &self.cfg.mech.torsion {
            Some(t) => Torsion::slack(
                self.plant.roll,
                self.plant.tip_roll,
                t.lag(depth),
                order.angle,
            ),
            None => 0.0,
        };
        if duration.is_finite() && duration > 0.0 {
            let rate = order.angle / duration;
            self.plant.rotation = Some(Rotation {
                number: order.number,
                start: self.clock.time,
                end: self.clock.time + duration,
                rate,
                tip_start: self.clock.time + (slack / rate.abs()).min(duration),
            });
        } else if self.cfg.mech.torsion.is_some() {
            let turn = (order.angle.abs() - slack).max(0.0) * order.angle.signum();
            self.plant.needle.roll_instantly(turn);
            self.plant.roll += order.angle;
            self.plant.tip_roll += turn;
            obs.on_event(&Event::FlipFinished {
                number: order.number,
                time: self.clock.time,
                depth,
            });
        } else {
            self.plant.needle.flip_instantly();
            self.plant.roll += order.angle;
            self.plant.tip_roll += order.angle;
            obs.on_event(&Event::FlipFinished {
                number: order.number,
                time: self.clock.time,
                depth,
            });
        }
    }

    fn finish_rotation<O: Observer>(&mut self, obs: &mut O) {
        if let Some(r) = self.plant.rotation.take() {
            obs.on_event(&Event::FlipFinished {
                number: r.number,
                time: self.clock.time,
                depth: self.plant.needle.z(),
            });
        }
    }

    fn reach_target<O: Observer>(&mut self, obs: &mut O) {
        self.measured.finish = Some(Finish::TargetReached);
        self.measured.metrics.reached = true;
        // The path's last sample is to y_d like the others; the targeting error is to where
        // the target is now (the same unless the tissue moved it).
        self.measured
            .accumulator
            .error_sample(self.plant.needle.y() - self.cfg.target_deflection);
        let error = self.plant.needle.y() - self.target_position().y;
        self.close_metrics();
        obs.on_event(&Event::TargetReached {
            time: self.clock.time,
            depth: self.plant.needle.z(),
            error,
            out_of_plane: self.plant.needle.x(),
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
            depth: self.plant.needle.z(),
            kind: WarningKind::TimedOut,
            message: format!(
                "insertion.max_time = {:.1} s ran out at {:.1} mm of {:.1} mm",
                self.cfg.max_time,
                self.plant.needle.z(),
                self.cfg.target_depth
            ),
        });
    }

    fn close_metrics(&mut self) {
        let target = self.target_position();
        self.measured.metrics.target_error_mm = self.plant.needle.y() - target.y;
        self.measured.metrics.target_out_of_plane_mm = self.plant.needle.x() - target.x;
        self.measured.metrics.duration_s = self.clock.time;
        self.measured.accumulator.fill(&mut self.measured.metrics);
    }

    /// The metrics so far (final once the run has finished).
    pub fn metrics(&self) -> TrialMetrics {
        let mut m = self.measured.metrics.clone();
        if self.measured.finish.is_none() {
            let target = self.target_position();
            m.target_error_mm = self.plant.needle.y() - target.y;
            m.target_out_of_plane_mm = self.plant.needle.x() - target.x;
            m.duration_s = self.clock.time;
            self.measured.accumulator.fill(&mut m);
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
        if self.measured.finish.is_some() || self.plant.rotation.is_some() {
            return None;
        }
        let (order, reaction) =
            self.steer
                .clinician_flip(self.clock.time, self.plant.needle.z(), obs)?;
        self.execute(order, obs);
        Some(reaction)
    }

    /// The controller side.
    pub fn steering(&self) -> &Steering {
        &self.steer
    }

    // ----- Read-only state for views -----

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.clock.time
    }
    /// The needle model and its pose.
    pub fn needle(&self) -> &Needle {
        &self.plant.needle
    }
    /// Tip position (x, y, z), mm.
    pub fn tip_position(&self) -> DVec3 {
        self.plant.needle.position()
    }
    /// Tip frame (columns x_b, y_b = bevel side, z_b = tangent).
    pub fn tip_frame(&self) -> DMat3 {
        self.plant.needle.frame(self.plant.bevel)
    }
    /// Bevel side the needle has or is rotating to.
    pub fn bevel(&self) -> i8 {
        self.plant.bevel
    }
    /// Axial roll of the base (what the motor turned), rad.
    pub fn roll(&self) -> f64 {
        self.plant.roll
    }
    /// Axial roll of the tip, rad: the base's roll unless the shaft twists (`needle.torsion`).
    pub fn tip_roll(&self) -> f64 {
        self.plant.tip_roll
    }
    /// The rotation in progress.
    pub fn rotation(&self) -> Option<Rotation> {
        self.plant.rotation
    }
    /// Commanded speed, mm/s.
    pub fn speed(&self) -> f64 {
        self.plant.speed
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
        &self.plant.profile
    }
    /// Index of the tissue layer at the tip.
    pub fn current_layer(&self) -> usize {
        self.plant.profile.segments()[self.plant.segment].layer
    }
    /// Curvature at the tip, 1/mm (with the speed law, if it is on, at the current speed).
    pub fn current_curvature(&self) -> f64 {
        self.kappa_now()
    }
    /// The tracker (the image tracker's frames, for the views).
    pub fn tracker(&self) -> &Tracker {
        &self.plant.sensor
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
