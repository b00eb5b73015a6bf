//! The arrival law's tight loop: a law in the plane, noise-only tracker, no plan, no moving target
//! (the caller's preconditions). Each period is what the general loop does with a reading (the
//! arc, the reading, the controller side's [`Steering::on_arrival_reading`], the metric
//! samples), in the same order with the same arithmetic, with the tip, the generator and the
//! sums in locals; it hands back at the first rotation, the angle warning or a limit.
//!
//! [`Steering::on_arrival_reading`]: crate::steering::Steering::on_arrival_reading

use super::Session;
use super::cruise::{Exit, Span, Tip, advanced_and_read};
use crate::events::Observer;
use crate::plant::Needle;
use crate::sensing::CaptureTruth;

impl Session {
    /// Run whole periods of the arrival law up to `span`'s limits; anything the loop does not
    /// cover goes to the generic fast path.
    pub(super) fn arrival_cruise<O: Observer>(&mut self, span: &Span, obs: &mut O) {
        match *self.plant.needle() {
            Needle::Planar(tip) => self.arrival_cruise_with(tip, span, obs, Needle::Planar),
            Needle::Spatial(tip) => self.arrival_cruise_with(tip, span, obs, Needle::Spatial),
        }
    }

    /// [`arrival_cruise`](Self::arrival_cruise) on `tip`, the needle's state (`wrap` puts it
    /// back).
    fn arrival_cruise_with<T: Tip, O: Observer>(
        &mut self,
        mut tip: T,
        span: &Span,
        obs: &mut O,
        wrap: fn(T) -> Needle,
    ) {
        if self.steer.wants_lateral() || self.sensors.lateral.is_some() {
            return self.generic_cruise(span, obs, false);
        }
        let speed = self.plant.speed();
        let period = self.cfg.period;
        let y_d = self.cfg.target_deflection;
        let tan_max = self.cfg.tan_theta_max;
        let mut acc = self.measured.accumulator.clone();
        let mut angle_warned = self.measured.angle_warned;
        let mut rejected = 0;
        let mut time = self.clock.time;
        let mut clock = self.clock.clock_index;
        let exit;
        {
            let Some((noise, rng_slot)) = self.sensors.tracker.plain_noise() else {
                return self.generic_cruise(span, obs, false);
            };
            let mut rng = rng_slot.clone();
            exit = loop {
                let next_clock = clock as f64 * period;
                if next_clock >= span.limit || tip.z_after(&span.arc) >= span.boundary {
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
                acc.pose_sample(Tip::tan_theta(&tip).abs(), Tip::x(&tip));
                let capture = CaptureTruth {
                    z: Tip::z(&tip),
                    y,
                    tan_theta: Tip::tan_theta(&tip),
                    speed,
                };
                let step = self.steer.on_arrival_reading(
                    time,
                    time - span.sensing_since,
                    measured,
                    &capture,
                    obs,
                );
                rejected += u32::from(step.refused);
                if step.acts
                    && let Some(d) = self.steer.last_decision()
                {
                    break Exit::Flip(d, step.outside_band);
                }
                acc.error_sample(y - y_d);
                acc.band_sample(step.outside_band, period);
                let tan = Tip::tan_theta(&tip).abs();
                if !angle_warned && tan > tan_max {
                    break Exit::AngleWarning;
                } else if tan < 0.9 * tan_max {
                    angle_warned = false;
                }
            };
            *rng_slot = rng;
        }
        *self.plant.needle_mut() = wrap(tip);
        self.clock.time = time;
        self.clock.clock_index = clock;
        self.measured.accumulator = acc;
        self.measured.angle_warned = angle_warned;
        self.measured.metrics.outliers_rejected += rejected;
        self.finish_cruise(exit, obs);
    }
}
