//! The score of an attempt (docs/metrics.md, "Teaching scores"), kept from the run's ticks by
//! [`ScoreKeeper`] and closed with the session's metrics. The same keeper scores the trainee
//! and the controller's ghost, so the two are comparable number for number.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::events::{Event, Observer, Tick};
use crate::trial_metrics::TrialMetrics;

/// One scored quantity: its key (the database's and the report's), its label, its unit and
/// whether less is better.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricInfo {
    /// Key in the history and the CSV export.
    pub key: &'static str,
    /// What the result card and the report call it.
    pub label: &'static str,
    /// Its unit.
    pub unit: &'static str,
}

/// The scored quantities, in the order the result card and the report show them.
pub const METRICS: &[MetricInfo] = &[
    MetricInfo {
        key: "error_mm",
        label: "targeting error |e|",
        unit: "mm",
    },
    MetricInfo {
        key: "elapsed_s",
        label: "elapsed time",
        unit: "s",
    },
    MetricInfo {
        key: "path_length_mm",
        label: "path length in tissue",
        unit: "mm",
    },
    MetricInfo {
        key: "tissue_damage_mm2",
        label: "tissue damage",
        unit: "mm²",
    },
    MetricInfo {
        key: "path_inefficiency_pct",
        label: "path inefficiency",
        unit: "%",
    },
    MetricInfo {
        key: "rotations",
        label: "rotations",
        unit: "",
    },
    MetricInfo {
        key: "speed_corrections",
        label: "speed corrections",
        unit: "",
    },
    MetricInfo {
        key: "mean_reaction_s",
        label: "mean reaction to advice",
        unit: "s",
    },
    MetricInfo {
        key: "min_clearance_mm",
        label: "least clearance to a margin",
        unit: "mm",
    },
];

/// The score of one attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// The tip reached the target depth.
    pub reached: bool,
    /// Targeting error at the target depth, mm (signed: y − y_d; lateral folded in for a
    /// 3D target as the distance).
    pub error_mm: f64,
    /// Whether |error| is within the exercise's tolerance.
    pub hit: bool,
    /// From the first motion to the end, s.
    pub elapsed_s: f64,
    /// Length of the tip's path inside the tissue, mm.
    pub path_length_mm: f64,
    /// The area the shaft (entry point to tip) swept inside the tissue, mm².
    pub tissue_damage_mm2: f64,
    /// How much longer the path is than the straight line from entry to target, %.
    pub path_inefficiency_pct: f64,
    /// Rotations (flips).
    pub rotations: u32,
    /// Stops and restarts of the insertion after the first start.
    pub speed_corrections: u32,
    /// Mean reaction time to the controller's advice, s (advisory and manual modes).
    pub mean_reaction_s: Option<f64>,
    /// Least clearance of the tip to an obstacle's margin, mm (with obstacles).
    pub min_clearance_mm: Option<f64>,
    /// The tip entered an obstacle's margin.
    pub margin_entered: bool,
}

impl Score {
    /// `(key, value)` of every metric that has a value, in [`METRICS`] order.
    pub fn values(&self) -> Vec<(&'static str, f64)> {
        let all = [
            Some(self.error_mm.abs()),
            Some(self.elapsed_s),
            Some(self.path_length_mm),
            Some(self.tissue_damage_mm2),
            Some(self.path_inefficiency_pct),
            Some(f64::from(self.rotations)),
            Some(f64::from(self.speed_corrections)),
            self.mean_reaction_s,
            self.min_clearance_mm,
        ];
        METRICS
            .iter()
            .zip(all)
            .filter_map(|(m, v)| v.filter(|v| v.is_finite()).map(|v| (m.key, v)))
            .collect()
    }

    /// The value of metric `key`, if it has one.
    pub fn value(&self, key: &str) -> Option<f64> {
        self.values()
            .into_iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| v)
    }
}

/// Keeps what the score needs from a run's ticks: the tip's path in the tissue, the shaft's
/// swept area and the insertion's stops and restarts. An [`Observer`]: pass it (or fan out to
/// it) while the run goes.
#[derive(Debug, Clone)]
pub struct ScoreKeeper {
    entry: DVec3,
    last: Option<DVec3>,
    path_length: f64,
    damage: f64,
    moving: bool,
    started_at: Option<f64>,
    last_time: f64,
    corrections: u32,
}

impl Default for ScoreKeeper {
    fn default() -> Self {
        Self::new(DVec3::ZERO)
    }
}

impl ScoreKeeper {
    /// A keeper for a needle that enters the tissue at `entry`, mm.
    pub fn new(entry: DVec3) -> Self {
        Self {
            entry,
            last: Some(entry),
            path_length: 0.0,
            damage: 0.0,
            moving: false,
            started_at: None,
            last_time: 0.0,
            corrections: 0,
        }
    }

    /// Take one tip position at `time` s with the insertion at `speed` mm/s.
    pub fn sample(&mut self, time: f64, tip: DVec3, speed: f64) {
        let moving = speed > 0.0;
        match (self.started_at, moving != self.moving) {
            (None, _) if moving => self.started_at = Some(time),
            (Some(_), true) => self.corrections += 1,
            _ => {}
        }
        self.moving = moving;
        self.last_time = time;
        if tip.z > self.entry.z {
            if let Some(last) = self.last {
                // (At the first sample inside, `last` is the entry point: no area.)
                self.path_length += (tip - last).length();
                // The triangle the shaft (entry → tip) sweeps from the last pose to this one.
                self.damage += 0.5 * (last - self.entry).cross(tip - self.entry).length();
            }
            self.last = Some(tip);
        }
    }

    /// The score, with the tip where the run ended (mm: past the last tick), the session's
    /// `metrics`, the `target` (mm), the exercise's `tolerance` (mm) and the reaction times to
    /// advice (s).
    pub fn score(
        &self,
        end_tip: DVec3,
        metrics: &TrialMetrics,
        target: DVec3,
        tolerance: f64,
        reactions: &[f64],
    ) -> Score {
        let mut closed = self.clone();
        closed.sample(
            closed.last_time,
            end_tip,
            if self.moving { 1.0 } else { 0.0 },
        );
        closed.finish(metrics, target, tolerance, reactions)
    }

    fn finish(
        &self,
        metrics: &TrialMetrics,
        target: DVec3,
        tolerance: f64,
        reactions: &[f64],
    ) -> Score {
        let straight = (target - self.entry).length();
        let error = if metrics.three_d {
            metrics
                .target_error_mm
                .hypot(metrics.target_lateral_mm)
                .copysign(metrics.target_error_mm)
        } else {
            metrics.target_error_mm
        };
        // A stop at the end (the insertion finished) is not a correction.
        let corrections = if self.moving {
            self.corrections
        } else {
            self.corrections.saturating_sub(1)
        };
        Score {
            reached: metrics.reached,
            error_mm: error,
            hit: metrics.reached && error.abs() <= tolerance,
            elapsed_s: self.started_at.map_or(0.0, |t| {
                (metrics.duration_s.max(self.last_time) - t).max(0.0)
            }),
            path_length_mm: self.path_length,
            tissue_damage_mm2: self.damage,
            path_inefficiency_pct: if straight > 0.0 && self.path_length > 0.0 {
                // A path is never shorter than the straight line: what is left is rounding.
                (100.0 * (self.path_length / straight - 1.0)).max(0.0)
            } else {
                0.0
            },
            rotations: metrics.rotations,
            speed_corrections: corrections,
            mean_reaction_s: (!reactions.is_empty())
                .then(|| reactions.iter().sum::<f64>() / reactions.len() as f64),
            min_clearance_mm: metrics.min_clearance_mm,
            margin_entered: metrics.margin_entered,
        }
    }
}

impl Observer for ScoreKeeper {
    const WANTS_EVENTS: bool = false;

    fn on_tick(&mut self, tick: &Tick) {
        self.sample(tick.time, tick.position, tick.speed);
    }

    fn on_event(&mut self, _event: &Event) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_insertion_sweeps_nothing_and_a_bent_one_its_triangles() {
        let mut k = ScoreKeeper::new(DVec3::ZERO);
        for i in 0..=100 {
            k.sample(f64::from(i), DVec3::new(0.0, 0.0, f64::from(i)), 1.0);
        }
        let m = TrialMetrics {
            reached: true,
            duration_s: 100.0,
            ..TrialMetrics::default()
        };
        let s = k.score(
            DVec3::new(0.0, 0.0, 100.0),
            &m,
            DVec3::new(0.0, 0.0, 100.0),
            1.0,
            &[],
        );
        assert!((s.path_length_mm - 100.0).abs() < 1e-9);
        assert!(s.tissue_damage_mm2.abs() < 1e-12 && s.path_inefficiency_pct.abs() < 1e-9);
        assert_eq!((s.speed_corrections, s.elapsed_s), (0, 100.0));
        // Straight to (0, 0, 10), then a kink to (0, 2, 20): the chord sweeps the triangle
        // (0,0,0), (0,0,10), (0,2,20) = ½·|10 × 20·…| = 10 mm².
        let mut k = ScoreKeeper::new(DVec3::ZERO);
        k.sample(0.0, DVec3::new(0.0, 0.0, 10.0), 1.0);
        k.sample(1.0, DVec3::new(0.0, 2.0, 20.0), 1.0);
        let s = k.score(
            DVec3::new(0.0, 2.0, 20.0),
            &m,
            DVec3::new(0.0, 0.0, 20.0),
            1.0,
            &[],
        );
        assert!(
            (s.tissue_damage_mm2 - 10.0).abs() < 1e-9,
            "{}",
            s.tissue_damage_mm2
        );
        let len = 10.0 + 104f64.sqrt();
        assert!((s.path_inefficiency_pct - 100.0 * (len / 20.0 - 1.0)).abs() < 1e-9);
    }

    #[test]
    fn stops_and_restarts_are_counted_but_not_the_first_start_or_the_last_stop() {
        let mut k = ScoreKeeper::new(DVec3::ZERO);
        let speeds = [0.0, 0.0, 2.0, 2.0, 0.0, 0.0, 2.0, 0.0, 3.0, 3.0, 0.0];
        for (i, v) in speeds.iter().enumerate() {
            k.sample(i as f64, DVec3::new(0.0, 0.0, i as f64), *v);
        }
        let m = TrialMetrics {
            reached: true,
            ..TrialMetrics::default()
        };
        let s = k.score(
            DVec3::new(0.0, 0.0, 10.0),
            &m,
            DVec3::new(0.0, 0.0, 10.0),
            1.0,
            &[0.5, 1.5],
        );
        // Stops at 4 and 7, restarts at 6 and 8; the stop at 10 ends the insertion.
        assert_eq!(s.speed_corrections, 4);
        assert_eq!(s.elapsed_s, 8.0);
        assert_eq!(s.mean_reaction_s, Some(1.0));
        assert_eq!(s.value("rotations"), Some(0.0));
        assert_eq!(s.value("min_clearance_mm"), None);
    }
}
