//! The session's fast path for Monte Carlo: whole tracker periods in which nothing happens but
//! the arc, the reading, the estimate and the controller's decision. It does exactly what the
//! general loop in `mod.rs` does for such a period (same arithmetic in the same order), with the
//! per-period bookkeeping hoisted out; it hands back to the general loop at the first period
//! that needs more (a boundary, a flip, a schedule change, the stop time, a dropout, an outlier,
//! ticks wanted by the observer).

use super::{Authority, Needle, Observer, Session};
use crate::control::{Action, ControlInput};
use crate::sensing::{CaptureTruth, Reading};

impl Session {
    /// Run whole periods on the fast path up to `t_stop` (s); returns without doing anything
    /// when its preconditions do not hold.
    pub(super) fn cruise<O: Observer>(&mut self, t_stop: f64, obs: &mut O) {
        if O::WANTS_TICKS
            || !self.at_clock
            || self.rotation.is_some()
            || self.latency > 0.0
            || self.authority != Authority::Automatic
            || self.speed <= 0.0
        {
            return;
        }
        let Some(sensing_since) = self.sensing_since else {
            return;
        };
        let mut limit = t_stop.min(self.max_time);
        if self.scheduled
            && let Some(step) = self.schedule.get(self.schedule_index)
        {
            limit = limit.min(step.at);
        }
        let kappa = self.profile.segments()[self.segment].curvature;
        let boundary = self.segment_end.min(self.target_depth);
        let k = match self.needle {
            Needle::Planar(_) => kappa * self.bevel as f64,
            Needle::Spatial(_) => kappa,
        };
        let arc = *self.arcs.get(k, self.speed * self.period);
        loop {
            let next_clock = self.clock_index as f64 * self.period;
            // The general loop would stop this period early: leave it to the general loop.
            if next_clock >= limit || self.needle.z_after(&arc) >= boundary {
                return;
            }
            self.needle.advance_arc(&arc);
            self.time = next_clock;
            self.clock_index += 1;
            self.accumulator
                .pose_sample(self.needle.tan_theta().abs(), self.needle.x());
            let truth = CaptureTruth {
                z: self.needle.z(),
                y: self.needle.y(),
                tan_theta: self.needle.tan_theta(),
                speed: self.speed,
            };
            let reading = self.sensor.measure(truth.y);
            let Reading::Found { y: value, .. } = reading else {
                self.deliver(reading, truth, obs);
                return;
            };
            let out = self.estimator.push(Some(value), &truth);
            if out.rejected || !value.is_finite() {
                // Rare: let the general path record the event. Undo nothing: the estimator has
                // seen the reading exactly as `deliver` would have shown it.
                self.deliver_pushed(value, out, obs);
                return;
            }
            self.last_measured = Some(value);
            self.last_estimate = out.estimate;
            let decision = out.estimate.map(|est| {
                self.controller.decide(&ControlInput {
                    time: self.time,
                    since_sensing: self.time - sensing_since,
                    e: est.y - self.target_deflection,
                    de_dt: est.dy_dt,
                    de_dz: est.dy_dz,
                    bevel: self.bevel,
                })
            });
            self.last_decision = decision;
            let acted = match decision {
                Some(d) if d.action != Action::Keep => {
                    self.apply(d, obs);
                    true
                }
                _ => false,
            };
            self.accumulator
                .error_sample(self.needle.y() - self.target_deflection);
            self.check_angle(obs);
            if acted {
                return;
            }
        }
    }
}
