//! Stepping a simulated session tick by tick: the next instant it can emit a tick and one step
//! to it ([`Session::advance_one_tick`], what [`crate::insertion::Insertion`] steps a session by
//! at the schedule; the driver of runs is `insertion::drive`). The Monte Carlo fast path is
//! `Session::run_to_end`; the app steps by the clinician's frames through `Session::step`.
//! Units: mm, s.

use crate::events::Observer;
use crate::plant::TrialDraw;
use crate::scenario::Scenario;
use crate::session::Session;

/// The next instant after `t` (s) at which the session can emit a tick: a tracker clock slot
/// `k·period` or a delivery `k·period + latency`, computed exactly as the session does.
pub fn next_tick_time(t: f64, period: f64, latency: f64) -> f64 {
    let after = |offset: f64| {
        let mut k = ((t - offset) / period).floor().max(0.0) as u64;
        while k as f64 * period + offset <= t {
            k += 1;
        }
        k as f64 * period + offset
    };
    if latency > 0.0 {
        after(0.0).min(after(latency))
    } else {
        after(0.0)
    }
}

impl Session {
    /// Advance to the next instant the session can emit a tick (or to the end), exactly as
    /// [`run_to_end`](Self::run_to_end) steps; an error if time did not move (a bug, reported not hidden).
    pub fn advance_one_tick<O: Observer>(&mut self, obs: &mut O) -> Result<(), String> {
        let before = self.time();
        let stop = next_tick_time(before, self.sensor_period(), self.sensing_latency());
        self.advance_to(stop, obs);
        if self.time() <= before && !self.is_finished() {
            return Err(format!(
                "internal error: the session did not advance past t = {before} s"
            ));
        }
        Ok(())
    }
}

/// The end time (s) of a full run of trial 0 of `sc` under `seed`.
pub fn full_run_time(sc: &Scenario, seed: u64) -> f64 {
    let mut session = Session::new(sc, &TrialDraw::draw(sc, seed, 0));
    session.run_to_end(&mut ());
    session.time()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_tick_time_hits_clock_slots_and_deliveries_exactly() {
        let p = 1.0 / 20.0;
        assert_eq!(next_tick_time(0.0, p, 0.0), p);
        assert_eq!(next_tick_time(p, p, 0.0), 2.0 * p);
        assert_eq!(next_tick_time(0.5 * p, p, 0.0), p);
        for k in 0..10_000u64 {
            let t = k as f64 * p;
            assert_eq!(next_tick_time(t, p, 0.0), (k + 1) as f64 * p);
        }
        let l = 0.08;
        assert_eq!(next_tick_time(0.0, p, l), p);
        assert_eq!(next_tick_time(p, p, l), l);
        assert_eq!(next_tick_time(l, p, l), 2.0 * p);
        assert_eq!(next_tick_time(2.0 * p, p, l), p + l);
        assert_eq!(next_tick_time(p + l, p, l), 3.0 * p);
    }
}
