//! The session's fast paths for Monte Carlo: whole tracker periods in which nothing happens but
//! the arc, the reading, the estimate and the controller's decision. They do exactly what the
//! general loop in `mod.rs` does for such a period (same arithmetic in the same order; tested
//! bit-identical) with the per-period bookkeeping hoisted out, and hand back to the general loop
//! at the first period that needs more (a boundary, a flip, a schedule change, the stop time, a
//! dropout, an outlier, a warning, ticks wanted by the observer).
//!
//! The tightest one (sliding controller, time-domain fit, noise-only tracker) keeps the tip, the
//! generator and the metric sums in locals so they live in registers across the loop.

use rand_distr::{Distribution, StandardNormal};

use super::{Authority, Needle, Observer, Session};
use crate::control::{Action, ControlInput, Decision, SlidingController};
use crate::kinematics::{ArcStep, PlanarTip, SpatialTip};
use crate::scenario::SurfaceKind;
use crate::sensing::{CaptureTruth, Estimate};

/// The tip operations the fast loop needs, with exactly `Needle`'s arithmetic.
trait Tip: Copy {
    fn z_after(&self, a: &ArcStep) -> f64;
    fn advance(&mut self, a: &ArcStep);
    fn y(&self) -> f64;
    fn x(&self) -> f64;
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
    fn tan_theta(&self) -> f64 {
        self.frame.z_axis.y / self.frame.z_axis.z
    }
}

/// Why the tight loop handed back.
enum Exit {
    /// A limit, a boundary or a fit that is not in its steady state: nothing to do.
    Limit,
    /// The controller wants a flip at the current tick.
    Flip(Decision),
    /// The angle warning fires at the current tick.
    AngleWarning,
}

/// What the tight loop needs that does not change during it.
struct Span {
    limit: f64,
    boundary: f64,
    arc: ArcStep,
    sensing_since: f64,
}

impl Session {
    /// Run whole periods on a fast path up to `t_stop` (s); returns without doing anything
    /// when the preconditions do not hold.
    pub(super) fn cruise<O: Observer>(&mut self, t_stop: f64, obs: &mut O) {
        if O::WANTS_TICKS
            || !self.clock.at_clock
            || self.plant.rotation.is_some()
            || self.cfg.latency > 0.0
            || self.steer.authority() != Authority::Automatic
            || self.plant.speed <= 0.0
            || self.plant.sensor.image().is_some()
        {
            return;
        }
        let Some(sensing_since) = self.clock.sensing_since else {
            return;
        };
        let mut limit = t_stop.min(self.cfg.max_time);
        if self.clock.scheduled
            && let Some(step) = self.cfg.schedule.get(self.clock.schedule_index)
        {
            limit = limit.min(step.at);
        }
        let kappa = self.plant.profile.segments()[self.plant.segment].curvature;
        let k = match self.plant.needle {
            Needle::Planar(_) => kappa * self.plant.bevel as f64,
            Needle::Spatial(_) => kappa,
        };
        let span = Span {
            limit,
            boundary: self.plant.segment_end.min(self.cfg.target_depth),
            arc: *self.plant.arcs.get(k, self.plant.speed * self.cfg.period),
            sensing_since,
        };
        if let Some(ctl) = self.steer.controller.as_sliding()
            && ctl.surface.kind == SurfaceKind::Time
        {
            match self.plant.needle {
                Needle::Planar(tip) => self.sliding_cruise(tip, ctl, &span, obs, Needle::Planar),
                Needle::Spatial(tip) => self.sliding_cruise(tip, ctl, &span, obs, Needle::Spatial),
            }
        } else {
            self.generic_cruise(&span, obs);
        }
    }

    /// The tight loop: sliding controller on the time surface, plain time-domain fit in its
    /// steady state, noise-only tracker. Falls back to [`generic_cruise`](Self::generic_cruise)
    /// when any of that does not hold.
    fn sliding_cruise<T: Tip, O: Observer>(
        &mut self,
        mut tip: T,
        ctl: SlidingController,
        span: &Span,
        obs: &mut O,
        wrap: fn(T) -> Needle,
    ) {
        let speed = self.plant.speed;
        let period = self.cfg.period;
        let y_d = self.cfg.target_deflection;
        let tan_max = self.cfg.tan_theta_max;
        let mut acc = self.record.accumulator.clone();
        let mut angle_warned = self.record.angle_warned;
        let mut time = self.clock.time;
        let mut clock = self.clock.clock_index;
        let mut last: Option<(f64, f64, f64, Decision)> = None;
        let exit;
        {
            let Some((noise, rng_slot)) = self.plant.sensor.plain_noise() else {
                return self.generic_cruise(span, obs);
            };
            let Some(fit) = self
                .steer
                .estimator
                .plain_time_fit()
                .filter(|f| f.is_full())
            else {
                return self.generic_cruise(span, obs);
            };
            let mut rng = rng_slot.clone();
            exit = loop {
                let next_clock = clock as f64 * period;
                if next_clock >= span.limit || tip.z_after(&span.arc) >= span.boundary {
                    break Exit::Limit;
                }
                tip.advance(&span.arc);
                time = next_clock;
                clock += 1;
                acc.pose_sample(tip.tan_theta().abs(), tip.x());
                let y = tip.y();
                let mut measured = y;
                if noise > 0.0 {
                    let g: f64 = StandardNormal.sample(&mut rng);
                    measured += noise * g;
                }
                if !measured.is_finite() {
                    // Cannot happen with validated noise; let the general path handle it.
                    break Exit::Limit;
                }
                let f = fit.push_full(measured);
                let d = ctl.decide(&ControlInput {
                    time,
                    since_sensing: time - span.sensing_since,
                    e: f.value - y_d,
                    de_dt: f.slope,
                    de_dz: if speed > 1e-9 { f.slope / speed } else { 0.0 },
                    bevel: self.steer.bevel,
                });
                last = Some((measured, f.value, f.slope, d));
                if d.action != Action::Keep {
                    break Exit::Flip(d);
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
        }
        self.plant.needle = wrap(tip);
        self.clock.time = time;
        self.clock.clock_index = clock;
        self.record.accumulator = acc;
        self.record.angle_warned = angle_warned;
        if let Some((measured, value, slope, d)) = last {
            self.steer.last_measured = Some(measured);
            self.steer.last_estimate = Some(Estimate {
                y: value,
                dy_dt: slope,
                dy_dz: if speed > 1e-9 { slope / speed } else { 0.0 },
            });
            self.steer.last_decision = Some(d);
        }
        match exit {
            Exit::Limit => {}
            Exit::Flip(d) => {
                self.apply(d, obs);
                self.record
                    .accumulator
                    .error_sample(self.plant.needle.y() - y_d);
                self.check_angle(obs);
            }
            Exit::AngleWarning => self.check_angle(obs),
        }
    }

    /// Any controller and estimator: the general per-period steps without the event selection.
    fn generic_cruise<O: Observer>(&mut self, span: &Span, obs: &mut O) {
        loop {
            let next_clock = self.clock.clock_index as f64 * self.cfg.period;
            if next_clock >= span.limit || self.plant.needle.z_after(&span.arc) >= span.boundary {
                return;
            }
            self.plant.needle.advance_arc(&span.arc);
            self.clock.time = next_clock;
            self.clock.clock_index += 1;
            self.record
                .accumulator
                .pose_sample(self.plant.needle.tan_theta().abs(), self.plant.needle.x());
            let truth = CaptureTruth {
                z: self.plant.needle.z(),
                y: self.plant.needle.y(),
                tan_theta: self.plant.needle.tan_theta(),
                speed: self.plant.speed,
            };
            // Only the Gaussian tracker cruises (the image tracker returns above): no frame timing.
            let reading = self.plant.sensor.measure(truth.y, 0.0, 1.0);
            let (bevel, flips) = (self.plant.bevel, self.steer.flips());
            // Exactly what the general loop does with a reading.
            self.deliver(reading, truth, obs);
            // A flip (or a spin) changes the arc: hand back to the general loop.
            if self.plant.bevel != bevel
                || self.steer.flips() != flips
                || self.plant.rotation.is_some()
            {
                return;
            }
        }
    }
}
