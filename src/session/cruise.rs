//! The session's fast paths for Monte Carlo: whole tracker periods in which nothing happens but
//! the arc, the reading, the estimate and the controller's decision. They do exactly what the
//! general loop in `mod.rs` does for such a period (same arithmetic in the same order; tested
//! bit-identical) with the per-period bookkeeping hoisted out, and hand back to the general loop
//! at the first period that needs more (a boundary, a flip, a schedule change, the stop time, a
//! dropout, an outlier, a warning, ticks wanted by the observer).
//!
//! The tightest one (sliding controller, time-domain fit, noise-only tracker) keeps the tip, the
//! generator and the metric sums in locals so they live in registers across the loop; the 3D
//! law's is in `cruise3d.rs`, the arrival law's in `cruise_arrival.rs`.

use rand_distr::{Distribution, StandardNormal};

use super::Session;
use crate::plant::Needle;

use crate::events::Observer;

use crate::control::{Action, ControlInput, Controller, Decision, SlidingController};
use crate::kinematics::{ArcStep, PlanarTip, SpatialTip};
use crate::scenario::SurfaceKind;
use crate::sensing::{CaptureTruth, Estimate};
use crate::steering::Authority;

/// The tip operations the fast loop needs, with exactly `Needle`'s arithmetic.
pub(super) trait Tip: Copy {
    fn z_after(&self, a: &ArcStep) -> f64;
    fn advance(&mut self, a: &ArcStep);
    fn y(&self) -> f64;
    fn x(&self) -> f64;
    fn z(&self) -> f64;
    fn tan_theta(&self) -> f64;
}

impl Tip for PlanarTip {
    #[inline(always)]
    fn z_after(&self, a: &ArcStep) -> f64 {
        self.z + (self.cos_theta * a.along - self.sin_theta * a.toward)
    }
    #[inline(always)]
    fn advance(&mut self, a: &ArcStep) {
        self.advance_with(a);
    }
    #[inline(always)]
    fn y(&self) -> f64 {
        self.y
    }
    #[inline(always)]
    fn x(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn z(&self) -> f64 {
        self.z
    }
    #[inline(always)]
    fn tan_theta(&self) -> f64 {
        self.sin_theta / self.cos_theta
    }
}

impl Tip for SpatialTip {
    #[inline(always)]
    fn z_after(&self, a: &ArcStep) -> f64 {
        self.position.z + (self.frame.z_axis.z * a.along + self.frame.y_axis.z * a.toward)
    }
    #[inline(always)]
    fn advance(&mut self, a: &ArcStep) {
        self.advance_with(a);
    }
    #[inline(always)]
    fn y(&self) -> f64 {
        self.position.y
    }
    #[inline(always)]
    fn x(&self) -> f64 {
        self.position.x
    }
    #[inline(always)]
    fn z(&self) -> f64 {
        self.position.z
    }
    #[inline(always)]
    fn tan_theta(&self) -> f64 {
        self.frame.z_axis.y / self.frame.z_axis.z
    }
}

/// One period on from `tip` along `arc` and the plain tracker's reading there (its noise
/// `noise` drawn from a copy of `rng`), exactly as the general loop makes them: the tip, the
/// true y, the reading and the generator after the draw; `None` for a reading that is not
/// finite (the general loop then takes the tick).
#[inline(always)]
pub(super) fn advanced_and_read<T: Tip>(
    tip: T,
    arc: &ArcStep,
    rng: &crate::sensing::rng::Xoshiro256pp,
    noise: f64,
) -> Option<(T, f64, f64, crate::sensing::rng::Xoshiro256pp)> {
    let mut moved = tip;
    moved.advance(arc);
    let y = moved.y();
    let mut measured = y;
    let mut drawn = rng.clone();
    if noise > 0.0 {
        let g: f64 = StandardNormal.sample(&mut drawn);
        measured += noise * g;
    }
    // Cannot be other than finite with validated noise.
    measured.is_finite().then_some((moved, y, measured, drawn))
}

/// Why a tight loop handed back.
pub(super) enum Exit {
    /// A limit, a boundary or a fit that is not in its steady state: nothing to do.
    Limit,
    /// The controller wants a rotation at the current tick; whether s was outside the band
    /// there (a rotation of the paper's sliding laws is asked only past it).
    Flip(Decision, bool),
    /// The angle warning fires at the current tick.
    AngleWarning,
}

/// What a tight loop needs that does not change during it.
pub(super) struct Span {
    /// No tick at or after this time (s): the stop, the time limit or a speed change.
    pub(super) limit: f64,
    /// No tick that would reach this depth (mm): the layer's end or the target.
    pub(super) boundary: f64,
    /// One period's arc.
    pub(super) arc: ArcStep,
    /// When sensing started (s).
    pub(super) sensing_since: f64,
}

impl Session {
    /// Run whole periods on a fast path up to `t_stop` (s); returns without doing anything
    /// when the preconditions do not hold.
    pub(super) fn cruise<O: Observer>(&mut self, t_stop: f64, obs: &mut O) {
        // Obstacles: every step's clearance is measured; a plan moves y_d with depth; a moving
        // target is tracked at every reading.
        if O::WANTS_TICKS
            || !self.measured.obstacles.is_empty()
            || self.steer.plan().is_some()
            || !self.cfg.motion.is_none()
        {
            return;
        }
        if self.clock.sensing_since.is_none() {
            return self.pre_sensing_cruise(t_stop);
        }
        let Some(span) = self.cruise_span(t_stop) else {
            return;
        };
        if self.steer.arrival_law().is_some() {
            self.arrival_cruise(&span, obs);
        } else if let Some(ctl) = self.steer.controller.as_sliding()
            && ctl.surface.kind == SurfaceKind::Time
        {
            match *self.plant.needle() {
                Needle::Planar(tip) => self.sliding_cruise(tip, ctl, &span, obs, Needle::Planar),
                Needle::Spatial(tip) => self.sliding_cruise(tip, ctl, &span, obs, Needle::Spatial),
            }
        } else if let Controller::Sliding3d(ctl) = self.steer.controller
            && ctl.surface.kind == SurfaceKind::Time
            && let Needle::Spatial(tip) = *self.plant.needle()
        {
            self.sliding3d_cruise(tip, ctl, &span, obs);
        } else {
            self.generic_cruise(&span, obs, false);
        }
    }

    /// Before the tracker sees the tip a period is only the arc and the pose sample: run whole
    /// periods up to the one that brings the tip to the pre-insertion depth (the general loop
    /// starts sensing there).
    fn pre_sensing_cruise(&mut self, t_stop: f64) {
        if !self.clock.at_clock
            || self.plant.is_rotating()
            || self.plant.speed() <= 0.0
            || !self.sensors.pending.is_empty()
            || self.sensors.tracker.image().is_some()
        {
            return;
        }
        let (limit, arc) = self.whole_periods(t_stop);
        let stop_depth = self
            .plant
            .segment_end()
            .min(self.cfg.target_depth)
            .min(self.cfg.pre_insertion);
        loop {
            let next_clock = self.clock.clock_index as f64 * self.cfg.period;
            if next_clock >= limit || self.plant.needle().z_after(&arc) >= stop_depth {
                return;
            }
            self.plant.needle_mut().advance_arc(&arc);
            self.clock.time = next_clock;
            self.clock.clock_index += 1;
            self.measured.accumulator.pose_sample(
                self.plant.needle().tan_theta().abs(),
                self.plant.needle().x(),
            );
        }
    }

    /// What stays fixed while whole periods run without events up to `t_stop`, if the session
    /// can run them now: at a clock slot, not rotating, no latency, automatic, moving, sensing
    /// with the Gaussian tracker at the tip.
    pub(super) fn cruise_span(&mut self, t_stop: f64) -> Option<Span> {
        if !self.clock.at_clock
            || self.plant.is_rotating()
            || self.cfg.latency > 0.0
            || self.steer.authority() != Authority::Automatic
            || self.plant.speed() <= 0.0
            || self.sensors.tracker.image().is_some()
            || self.plant.mechanics().behind_tip.is_some()
        {
            return None;
        }
        let sensing_since = self.clock.sensing_since?;
        let (limit, arc) = self.whole_periods(t_stop);
        Some(Span {
            limit,
            boundary: self.plant.segment_end().min(self.cfg.target_depth),
            arc,
            sensing_since,
        })
    }

    /// The time before which whole periods may run toward `t_stop` (the time limit and the next
    /// speed change cut it short), and one period's arc in the current layer.
    fn whole_periods(&mut self, t_stop: f64) -> (f64, ArcStep) {
        let mut limit = t_stop.min(self.cfg.max_time);
        if self.clock.scheduled
            && let Some(step) = self.cfg.schedule.get(self.clock.schedule_index)
        {
            limit = limit.min(step.at);
        }
        let kappa = self.kappa_now();
        let k = match *self.plant.needle() {
            Needle::Planar(_) => kappa * self.plant.bevel() as f64,
            Needle::Spatial(_) => kappa,
        };
        let arc = self.plant.arc(k, self.plant.speed() * self.cfg.period);
        (limit, arc)
    }

    /// What the general loop does after a tight loop's last tick: the flip it asked for (and
    /// that tick's error sample) or the angle warning.
    pub(super) fn finish_cruise<O: Observer>(&mut self, exit: Exit, obs: &mut O) {
        match exit {
            Exit::Limit => {}
            Exit::Flip(d, outside_band) => {
                self.apply(d, obs);
                let e = self.path_error();
                self.measured.accumulator.error_sample(e);
                self.measured
                    .accumulator
                    .band_sample(outside_band, self.cfg.period);
                self.check_angle(obs);
            }
            Exit::AngleWarning => self.check_angle(obs),
        }
    }

    /// The tight loop: sliding controller on the time surface, plain time-domain fit, noise-only
    /// tracker. Falls back to [`generic_cruise`](Self::generic_cruise) when any of that does not
    /// hold, or while the fit's window is still filling after the hold-off.
    fn sliding_cruise<T: Tip, O: Observer>(
        &mut self,
        mut tip: T,
        ctl: SlidingController,
        span: &Span,
        obs: &mut O,
        wrap: fn(T) -> Needle,
    ) {
        let speed = self.plant.speed();
        let period = self.cfg.period;
        let y_d = self.cfg.target_deflection;
        let tan_max = self.cfg.tan_theta_max;
        let bevel = self.steer.schedule.bevel;
        let mut acc = self.measured.accumulator.clone();
        let mut angle_warned = self.measured.angle_warned;
        let mut time = self.clock.time;
        let mut clock = self.clock.clock_index;
        let input = |time: f64, value: f64, slope: f64| {
            control_input(time, span.sensing_since, y_d, speed, bevel, value, slope)
        };
        // While the controller holds off it ignores the fit: a window still filling is then
        // updated without solving, and only the last tick's fit is solved, at the exit.
        let in_holdoff = |t: f64| t - span.sensing_since < ctl.holdoff;
        let mut last: Option<LastTick> = None;
        let exit;
        {
            let Some((noise, rng_slot)) = self.sensors.tracker.plain_noise() else {
                return self.generic_cruise(span, obs, false);
            };
            let Some(fit) = self.steer.estimation.estimator.plain_time_fit() else {
                return self.generic_cruise(span, obs, false);
            };
            if !fit.is_full() && !in_holdoff(clock as f64 * period) {
                return self.generic_cruise(span, obs, true);
            }
            let mut rng = rng_slot.clone();
            exit = loop {
                let next_clock = clock as f64 * period;
                if next_clock >= span.limit || tip.z_after(&span.arc) >= span.boundary {
                    break Exit::Limit;
                }
                let full = fit.is_full();
                if !full && !in_holdoff(next_clock) {
                    // The general loop solves the fit until the window is full.
                    break Exit::Limit;
                }
                let Some((moved, y, measured, drawn)) =
                    advanced_and_read(tip, &span.arc, &rng, noise)
                else {
                    break Exit::Limit;
                };
                (tip, rng) = (moved, drawn);
                time = next_clock;
                clock += 1;
                acc.pose_sample(tip.tan_theta().abs(), tip.x());
                if full {
                    let f = fit.push_full(measured);
                    let d = ctl.decide(&input(time, f.value, f.slope));
                    last = Some(LastTick::Decided(measured, f.value, f.slope, d));
                    if d.action != Action::Keep {
                        break Exit::Flip(d, true);
                    }
                    acc.band_sample(
                        !in_holdoff(time) && d.s.abs() > ctl.switching_threshold,
                        period,
                    );
                } else {
                    fit.push_partial(Some(measured));
                    last = Some(LastTick::HeldOff(measured));
                }
                acc.error_sample(y - y_d);
                let tan = tip.tan_theta().abs();
                if !angle_warned && tan > tan_max {
                    break Exit::AngleWarning;
                } else if tan < 0.9 * tan_max {
                    angle_warned = false;
                }
            };
            *rng_slot = rng;
            if let Some(LastTick::HeldOff(measured)) = last {
                // Exactly what the general path would have kept for this tick.
                let f = fit.current();
                self.steer.estimation.last_measured = Some(measured);
                self.steer.estimation.last_estimate = f.map(|f| estimate(f.value, f.slope, speed));
                self.steer.last_decision = f.map(|f| ctl.decide(&input(time, f.value, f.slope)));
            }
        }
        *self.plant.needle_mut() = wrap(tip);
        self.clock.time = time;
        self.clock.clock_index = clock;
        self.measured.accumulator = acc;
        self.measured.angle_warned = angle_warned;
        if let Some(LastTick::Decided(measured, value, slope, d)) = last {
            self.steer.estimation.last_measured = Some(measured);
            self.steer.estimation.last_estimate = Some(estimate(value, slope, speed));
            self.steer.last_decision = Some(d);
        }
        self.finish_cruise(exit, obs);
    }

    /// Any controller and estimator: the general per-period steps without the event selection.
    /// With `until_full` it hands back as soon as the time fit's window is full, for the tight
    /// loop to take over.
    pub(super) fn generic_cruise<O: Observer>(
        &mut self,
        span: &Span,
        obs: &mut O,
        until_full: bool,
    ) {
        loop {
            let next_clock = self.clock.clock_index as f64 * self.cfg.period;
            if next_clock >= span.limit || self.plant.needle().z_after(&span.arc) >= span.boundary {
                return;
            }
            self.plant.needle_mut().advance_arc(&span.arc);
            self.clock.time = next_clock;
            self.clock.clock_index += 1;
            self.measured.accumulator.pose_sample(
                self.plant.needle().tan_theta().abs(),
                self.plant.needle().x(),
            );
            let truth = CaptureTruth {
                z: self.plant.needle().z(),
                y: self.plant.needle().y(),
                tan_theta: self.plant.needle().tan_theta(),
                speed: self.plant.speed(),
            };
            // Only the Gaussian tracker cruises (the image tracker returns above): no frame timing.
            let reading = self.sensors.tracker.measure(truth.y, 0.0, 1.0);
            let lateral = self.lateral_reading(reading);
            let (bevel, flips) = (self.plant.bevel(), self.steer.flips());
            // Exactly what the general loop does with a reading.
            self.deliver(reading, truth, lateral, obs);
            // A flip (or a spin) changes the arc: hand back to the general loop.
            if self.plant.bevel() != bevel
                || self.steer.flips() != flips
                || self.plant.is_rotating()
            {
                return;
            }
            if until_full
                && self
                    .steer
                    .estimation
                    .estimator
                    .plain_time_fit()
                    .is_some_and(|f| f.is_full())
            {
                return;
            }
        }
    }
}

/// What the tight loop's last tick leaves for the session's display state.
enum LastTick {
    /// A full fit and the controller's decision on it: measured, value, slope, decision.
    Decided(f64, f64, f64, Decision),
    /// The controller held off: only the reading; the fit is solved at the exit.
    HeldOff(f64),
}

/// What the controller is given at `time` from a time fit's value and slope (as
/// `Steering::on_reading` builds it).
#[inline(always)]
pub(super) fn control_input(
    time: f64,
    sensing_since: f64,
    y_d: f64,
    speed: f64,
    bevel: i8,
    value: f64,
    slope: f64,
) -> ControlInput {
    ControlInput {
        time,
        since_sensing: time - sensing_since,
        e: value - y_d,
        de_dt: slope,
        de_dz: if speed > 1e-9 { slope / speed } else { 0.0 },
        bevel,
        // The fast paths serve the planar sliding law, which reads neither.
        lateral: None,
        roll: 0.0,
    }
}

/// The estimate the general path makes of a time fit's value and slope.
#[inline]
pub(super) fn estimate(value: f64, slope: f64, speed: f64) -> Estimate {
    Estimate {
        y: value,
        dy_dt: slope,
        dy_dz: if speed > 1e-9 { slope / speed } else { 0.0 },
    }
}
