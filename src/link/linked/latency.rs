//! The tracker's latency measured from its timestamps when the clocks are synced
//! (`link.clock_synced`): the median of arrival − acquisition over the first samples.

use super::{LATENCY_PLAUSIBLE, LATENCY_SAMPLES, LinkedRun};
use crate::link::client::TrackerSample;

impl LinkedRun {
    /// With synced clocks, the latency from the first samples' stamps, then compensated once.
    pub(super) fn measure_latency(&mut self, s: &TrackerSample, t: f64) {
        let Some(v) = self.latency_samples.as_mut() else {
            return;
        };
        let Some(acquired) = s.acquired else {
            self.latency_samples = None;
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
        self.latency_samples = None;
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
