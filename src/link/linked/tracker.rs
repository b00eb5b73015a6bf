//! The tracker's samples: placed on the tracker's clock slots, gaps read as dropouts, each
//! sample a reading of the controller side and a tick; with synced clocks, the latency measured
//! from their timestamps.

use std::time::Instant;

use glam::DVec3;

use super::LinkedRun;
use crate::events::{Event, Observer, Tick};
use crate::link::client::TrackerSample;
use crate::link::journal::LinkRecord;
use crate::sensing::CaptureTruth;

/// Samples whose arrival − acquisition times give the measured latency (link.clock_synced).
pub(super) const LATENCY_SAMPLES: usize = 20;

/// A measured latency outside [0, this] s means the clocks are not synchronised after all.
pub(super) const LATENCY_PLAUSIBLE: f64 = 2.0;

/// The tracker's clock: samples are placed on slots of the scenario's tracker period by their
/// acquisition timestamps (differences only), so the fit sees the real spacing.
#[derive(Debug, Clone, Default)]
pub(super) struct TrackerClock {
    pub(super) origin: Option<f64>,
    pub(super) last_slot: Option<u64>,
    pub(super) last_arrival: Option<Instant>,
    pub(super) last: Option<TrackerSample>,
    pub(super) first_at: Option<f64>,
    /// With `link.clock_synced`, arrival − acquisition of the first samples until measured.
    pub(super) latency_samples: Option<Vec<f64>>,
}

impl LinkedRun {
    /// A tracker sample, journaled (after the run ended it only keeps the newest for the view).
    pub(super) fn take_tracker<O: Observer>(&mut self, s: TrackerSample, obs: &mut O) {
        self.record(|run| LinkRecord::Tracker {
            at_ns: run.ns(s.arrival),
            acquired: s.acquired,
            position: s.position.to_array(),
            direction: s.direction.map(|d| d.to_array()),
        });
        if self.ending.finish.is_some() {
            self.tracker.last_arrival = Some(s.arrival);
            self.tracker.last = Some(s);
        } else {
            self.on_tracker(s, obs);
        }
    }

    /// The tracker clock slot of a sample: by its acquisition time, re-anchored on its arrival
    /// when the timestamps jump by more than 1 s against the arrival times (a tracker restart,
    /// a clock step), so one bad timestamp cannot stall the run.
    pub(super) fn slot_of(&mut self, s: &TrackerSample, t: f64) -> u64 {
        let acquired = s.acquired.unwrap_or(t);
        let origin = *self.tracker.origin.get_or_insert(acquired);
        let slot = ((acquired - origin) / self.cfg.period).round();
        if let (Some(last), Some(last_arrival)) =
            (self.tracker.last_slot, self.tracker.last_arrival)
        {
            let expected = last as f64
                + (s.arrival
                    .saturating_duration_since(last_arrival)
                    .as_secs_f64()
                    / self.cfg.period)
                    .round()
                    .max(1.0);
            if !slot.is_finite() || (slot - expected).abs() * self.cfg.period > 1.0 {
                self.stats.tracker_resyncs += 1;
                self.tracker.origin = Some(acquired - expected * self.cfg.period);
                return expected as u64;
            }
        }
        slot.max(0.0) as u64
    }

    pub(super) fn on_tracker<O: Observer>(&mut self, s: TrackerSample, obs: &mut O) {
        let t = self.secs(s.arrival);
        self.measure_latency(&s, t);
        let slot = self.slot_of(&s, t);
        if self.tracker.last_slot.is_some_and(|l| slot <= l) {
            self.stats.tracker_late += 1;
            return;
        }
        let first = self.tracker.first_at.is_none();
        if first {
            self.tracker.first_at = Some(t);
            obs.on_event(&Event::SensingStarted {
                time: t,
                depth: s.position.z,
            });
        }
        let since = t - self.tracker.first_at.unwrap_or(t);
        let speed = self.cmd.last_sent.map_or(0.0, |(_, v, _)| v);
        // Slots skipped between two samples are dropouts for the fit; a gap longer than the fit's
        // window clears it.
        let gaps = self.tracker.last_slot.map_or(0, |l| slot - l - 1);
        self.stats.tracker_gaps += gaps;
        let rotating = self.rotating();
        let gaps = if gaps >= self.steer.estimate_window_slots() {
            self.steer.reset_estimate();
            0
        } else {
            gaps
        };
        for _ in 0..gaps {
            let capture = CaptureTruth {
                z: s.position.z,
                y: f64::NAN,
                tan_theta: 0.0,
                speed,
            };
            self.steer.on_lateral_reading(None, &capture);
            self.steer
                .on_reading(t, since, s.position.z, None, &capture, true, obs);
        }
        self.tracker.last_slot = Some(slot);
        self.tracker.last_arrival = Some(s.arrival);
        self.tracker.last = Some(s);
        self.stats.tracker_samples += 1;
        // The tracked tangent's slope along depth, of y or of x (0 without a usable tangent).
        let slope = |of: fn(DVec3) -> f64| {
            s.direction
                .filter(|d| d.z > 1e-6)
                .map_or(0.0, |d| of(d) / d.z)
        };
        let tan_theta = slope(|d| d.y);
        let capture = CaptureTruth {
            z: s.position.z,
            y: s.position.y,
            tan_theta,
            speed,
        };
        // The pose's x is the cross-section's other coordinate: a 3D controller's x channel.
        if self.steer.wants_lateral() {
            let capture_x = CaptureTruth {
                y: s.position.x,
                tan_theta: slope(|d| d.x),
                ..capture
            };
            self.steer
                .on_lateral_reading(Some(s.position.x), &capture_x);
        }
        // No rotation starts on data the guard does not trust, nor while one is under way.
        let trusted = self.speed_guard.last.is_some_and(|g| g.alarm.is_none()) || first;
        let hold = rotating || !trusted;
        let verdict = self.steer.on_reading(
            t,
            since,
            s.position.z,
            Some(s.position.y),
            &capture,
            hold,
            obs,
        );
        if let Some(order) = verdict.order {
            self.execute(order, t, s.position.z, obs);
        }
        if O::WANTS_TICKS {
            self.tick(&s, t, speed, tan_theta, &verdict, obs);
        }
        if let Some(est) = verdict.estimate {
            let tip = DVec3::new(s.position.x, est.y, s.position.z);
            let dir = DVec3::new(0.0, est.dy_dz, 1.0).normalize();
            if let Some(c) = &self.client {
                c.publish(tip, dir, self.target(), self.cfg.target_radius);
            }
        }
        self.publish_plan(s.arrival);
    }

    /// The tick of sample `s` at `t` s: the reconstructed path (the fitted deflection where the
    /// fit has one) and what the controller side made of it.
    pub(super) fn tick<O: Observer>(
        &self,
        s: &TrackerSample,
        t: f64,
        speed: f64,
        tan_theta: f64,
        verdict: &crate::steering::Verdict,
        obs: &mut O,
    ) {
        let theta = verdict.estimate.map_or(tan_theta, |e| e.dy_dz).atan();
        // The reconstructed path: the fitted deflection where the fit has one.
        let mut position = s.position;
        if let Some(e) = verdict.estimate {
            position.y = e.y;
        }
        obs.on_tick(&Tick {
            time: t,
            position,
            theta,
            roll: self.robot.roll.unwrap_or(self.cmd.roll_target),
            tip_roll: None,
            bevel: self.steer.bevel(),
            rotating: self.rotating(),
            speed,
            error: None,
            sensed: true,
            measured: verdict.measured,
            estimate: verdict.estimate,
            surface: verdict.decision.map(|d| d.s),
            reason: verdict.decision.map(|d| d.reason),
            flips: self.steer.flips(),
            target: self.steer.tracked_target(),
            robot_depth: self.robot.depth,
            transverse: self.steer.transverse_plane(),
            arrival_kept: self.steer.arrival_prediction().map(|a| a.kept.to_array()),
        });
    }

    /// The newest tracker sample.
    pub fn last_sample(&self) -> Option<TrackerSample> {
        self.tracker.last
    }

    /// Age of the newest tracker sample, s.
    pub fn sample_age(&self) -> Option<f64> {
        self.tracker
            .last_arrival
            .map(|a| self.now().saturating_duration_since(a).as_secs_f64())
    }
}

impl LinkedRun {
    /// With synced clocks, the latency from the first samples' stamps, then compensated once.
    pub(super) fn measure_latency(&mut self, s: &TrackerSample, t: f64) {
        let Some(v) = self.tracker.latency_samples.as_mut() else {
            return;
        };
        let Some(acquired) = s.acquired else {
            self.tracker.latency_samples = None;
            self.stats.latency_problem = Some(
                "the tracker sends no timestamps (0): the latency cannot be measured; not compensated"
                    .into(),
            );
            return;
        };
        v.push(self.clock.started_wall + t - acquired);
        if v.len() < LATENCY_SAMPLES {
            return;
        }
        let median = crate::stats::median(v);
        self.tracker.latency_samples = None;
        self.stats.latency_measured_s = Some(median);
        if (0.0..=LATENCY_PLAUSIBLE).contains(&median) {
            self.steer.set_latency_compensation(median);
            self.stats.latency_compensated_s = median;
        } else {
            self.stats.latency_problem = Some(format!(
                "measured latency {median:.3} s is outside [0, {LATENCY_PLAUSIBLE}] s: the clocks are not synchronised; not compensated"
            ));
        }
    }
}
