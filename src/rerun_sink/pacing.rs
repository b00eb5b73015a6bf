//! Pacing of a headless run: the commanded insertion speed over time (a speed profile given on
//! the command line, or the scenario's own `[[insertion.schedule]]`) and how simulated time maps
//! to wall-clock time (as fast as possible, or real time). Units: s, mm/s.

use std::time::{Duration, Instant};

use crate::scenario::{Scenario, SpeedStep};

/// The largest commanded speed a profile may ask for, mm/s (the scenario schema's limit).
pub const MAX_SPEED_MM_S: f64 = 50.0;
/// The latest time a profile entry may start at, s (the scenario schema's limit).
pub const MAX_TIME_S: f64 = 1e5;

/// A commanded insertion speed over time: from `at` seconds on, insert at `speed` mm/s.
/// Before the first entry the scenario's nominal `insertion.speed` applies.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedProfile {
    /// Entries in increasing time.
    pub steps: Vec<SpeedStep>,
}

impl SpeedProfile {
    /// Parse `"0:2,10:4,20:0.5"` (comma-separated `seconds:mm_per_s` pairs, times increasing).
    /// Errors name the flag, the entry and the allowed range.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut steps: Vec<SpeedStep> = Vec::new();
        for (i, raw) in text.split(',').enumerate() {
            let entry = raw.trim();
            let n = i + 1;
            let (t, v) = entry.split_once(':').ok_or_else(|| {
                format!("--speed-profile: entry {n} `{entry}` is not `seconds:mm_per_s` (e.g. \"0:2,10:4,20:0.5\")")
            })?;
            let at: f64 = t.trim().parse().map_err(|_| {
                format!(
                    "--speed-profile: entry {n} `{entry}`: time `{}` is not a number of seconds (entries are seconds:mm_per_s, separated by commas)",
                    t.trim()
                )
            })?;
            let speed: f64 = v.trim().parse().map_err(|_| {
                format!(
                    "--speed-profile: entry {n} `{entry}`: speed `{}` is not a number of mm/s (entries are seconds:mm_per_s, separated by commas)",
                    v.trim()
                )
            })?;
            if !(at.is_finite() && (0.0..=MAX_TIME_S).contains(&at)) {
                return Err(format!(
                    "--speed-profile: entry {n} `{entry}`: time is {at} s, allowed range [0, {MAX_TIME_S}] s"
                ));
            }
            if !(speed.is_finite() && (0.0..=MAX_SPEED_MM_S).contains(&speed)) {
                return Err(format!(
                    "--speed-profile: entry {n} `{entry}`: speed is {speed} mm/s, allowed range [0, {MAX_SPEED_MM_S}] mm/s"
                ));
            }
            if let Some(prev) = steps.last()
                && at <= prev.at
            {
                return Err(format!(
                    "--speed-profile: entry {n} `{entry}`: time {at} s does not come after the previous entry's {} s (times must increase)",
                    prev.at
                ));
            }
            steps.push(SpeedStep { at, speed });
        }
        Ok(Self { steps })
    }

    /// Commanded speed at time `t` (s), mm/s; `nominal` before the first entry.
    pub fn speed_at(&self, t: f64, nominal: f64) -> f64 {
        self.steps
            .iter()
            .take_while(|s| s.at <= t)
            .last()
            .map_or(nominal, |s| s.speed)
    }

    /// Time (s) at which an insertion following this profile has advanced `depth` mm along its
    /// axis, taking the path as straight (the tip angle stays small); `None` if it stops short.
    pub fn time_to_advance(&self, depth: f64, nominal: f64) -> Option<f64> {
        let mut t = 0.0;
        let mut z = 0.0;
        let mut v = self.speed_at(0.0, nominal);
        for step in self.steps.iter().filter(|s| s.at > 0.0) {
            let dz = v * (step.at - t);
            if z + dz >= depth {
                return Some(t + (depth - z) / v);
            }
            z += dz;
            t = step.at;
            v = step.speed;
        }
        (v > 0.0).then(|| t + (depth - z) / v)
    }

    /// Replace the scenario's speed schedule by this profile. The nominal `insertion.speed` (used
    /// for b_z = b·v and the depth window) is kept. Without an explicit `insertion.max_time`,
    /// the time limit is widened so that a slow profile can still reach the target depth.
    /// Fails, naming the flag, if the profile stops before the target depth.
    pub fn apply_to(&self, sc: &mut Scenario) -> Result<(), String> {
        let depth = sc.insertion.depth;
        let nominal = sc.insertion.speed;
        let Some(arrival) = self.time_to_advance(depth, nominal) else {
            let last = self.steps.last().map_or(0.0, |s| s.at);
            return Err(format!(
                "--speed-profile: the insertion stops (0 mm/s from {last} s on) before reaching the target depth of {depth} mm; end the profile with a speed above 0"
            ));
        };
        sc.insertion.schedule = self.steps.clone();
        if sc.insertion.max_time.is_none() {
            let default = sc.max_time();
            sc.insertion.max_time = Some(default.max(1.5 * arrival + 10.0).min(MAX_TIME_S));
        }
        Ok(())
    }
}

/// How simulated time maps to wall-clock time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// Simulate and log as fast as the machine and the sinks allow.
    AsFastAsPossible,
    /// Advance at wall-clock speed times `speedup` (1 = real time, as a clinician sees it).
    Realtime {
        /// Simulated seconds per wall-clock second (> 0).
        speedup: f64,
    },
}

/// Holds a run back to its [`Pacing`].
#[derive(Debug, Clone)]
pub struct Pacer {
    pacing: Pacing,
    start: Instant,
}

impl Pacer {
    /// A pacer whose simulated time 0 is now.
    pub fn start(pacing: Pacing) -> Self {
        Self {
            pacing,
            start: Instant::now(),
        }
    }

    /// The pacing.
    pub fn pacing(&self) -> Pacing {
        self.pacing
    }

    /// Block until wall-clock time has caught up with simulated time `t` (s); returns at once
    /// when running as fast as possible or when already late.
    pub fn wait_for(&self, t: f64) {
        if let Pacing::Realtime { speedup } = self.pacing {
            let due = Duration::from_secs_f64((t / speedup).clamp(0.0, MAX_TIME_S));
            if let Some(left) = due.checked_sub(self.start.elapsed()) {
                std::thread::sleep(left);
            }
        }
    }

    /// Wall-clock time since the start, s.
    pub fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_profile_and_looks_speeds_up() {
        let p = SpeedProfile::parse("0:2, 10:4,20:0.5").unwrap();
        assert_eq!(p.steps.len(), 3);
        assert_eq!(p.speed_at(0.0, 9.0), 2.0);
        assert_eq!(p.speed_at(9.99, 9.0), 2.0);
        assert_eq!(p.speed_at(10.0, 9.0), 4.0);
        assert_eq!(p.speed_at(100.0, 9.0), 0.5);
        let late = SpeedProfile::parse("5:1").unwrap();
        assert_eq!(late.speed_at(1.0, 3.0), 3.0);
    }

    #[test]
    fn bad_profiles_name_the_entry_and_range() {
        let e = SpeedProfile::parse("0:2,x:4").unwrap_err();
        assert!(
            e.contains("--speed-profile") && e.contains("entry 2"),
            "{e}"
        );
        let e = SpeedProfile::parse("0:2,10:60").unwrap_err();
        assert!(e.contains("allowed range [0, 50] mm/s"), "{e}");
        let e = SpeedProfile::parse("0:2,10:1,5:1").unwrap_err();
        assert!(e.contains("times must increase"), "{e}");
        let e = SpeedProfile::parse("0:2;10:1").unwrap_err();
        assert!(e.contains("seconds:mm_per_s"), "{e}");
        assert!(SpeedProfile::parse("-1:2").is_err());
    }

    #[test]
    fn time_to_advance_integrates_the_profile() {
        let p = SpeedProfile::parse("0:2,10:4,20:0").unwrap();
        assert_eq!(p.time_to_advance(10.0, 1.0), Some(5.0));
        assert_eq!(p.time_to_advance(40.0, 1.0), Some(15.0));
        assert_eq!(p.time_to_advance(61.0, 1.0), None);
        let late = SpeedProfile::parse("10:4").unwrap();
        assert_eq!(late.time_to_advance(30.0, 2.0), Some(12.5));
    }

    #[test]
    fn realtime_pacer_waits_and_fast_pacer_does_not() {
        let fast = Pacer::start(Pacing::AsFastAsPossible);
        fast.wait_for(1e4);
        assert!(fast.elapsed() < 5.0, "as fast as possible must not sleep");
        let rt = Pacer::start(Pacing::Realtime { speedup: 100.0 });
        rt.wait_for(2.0);
        assert!(rt.elapsed() >= 0.02);
    }
}
