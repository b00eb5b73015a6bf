//! The metrics of a run of trials, under one set of names, computed by one type for
//! `simulate`, `bench`, `sweep`, `bench --compare` and the app's trade-off view. Every key is
//! defined once, in `docs/metrics.md`; the prefixes say what a number is taken over:
//!
//! - `path_…`: the true error e = y − y_d at every controller tick from the moment the tracker
//!   sees the tip to the target depth, **pooled over the ticks of all trials**;
//! - `target_…`: e at the target depth, e(L), one value per trial;
//! - `mean_…` / `max_…` without a prefix: over trials.
//!
//! [`TrialStatsBuilder`] takes trials one at a time, in order, in constant memory (the p95 is exact
//! up to 65 536 trials, then within 0.1 %), so a summary of any number of trials can
//! stream; the result is bit-identical for the same trials in the same order.

mod order;
mod quantile;

use serde::{Deserialize, Serialize};

pub use order::{median, percentile};
pub use quantile::{EXACT_LIMIT, RELATIVE_WIDTH, StreamQuantile};

use crate::trial_metrics::TrialMetrics;

/// The metrics of a run of trials (errors in mm, angles in rad). Key definitions: docs/metrics.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TrialStats {
    /// Number of trials.
    pub trials: u64,
    /// Trials that reached the target depth.
    pub reached: u64,
    /// Fewest rotations in a trial.
    pub min_rotations: u32,
    /// Most rotations in a trial.
    pub max_rotations: u32,
    /// Mean rotations per trial.
    pub mean_rotations: f64,
    /// Controller ticks pooled into the `path_` statistics.
    pub path_ticks: u64,
    /// Mean of |e| over all ticks of all trials (pooled; the paper's "mean absolute error"), mm.
    pub path_mean_abs_error_mm: f64,
    /// Population σ of the pooled |e| samples, mm.
    pub path_std_abs_error_mm: f64,
    /// RMS of the pooled e samples (so RMSE² = mean² + σ²), mm.
    pub path_rmse_mm: f64,
    /// Mean over trials of each trial's largest |e| along the path, mm.
    pub mean_path_max_abs_error_mm: f64,
    /// Mean over trials of |e(L)| (the mean targeting error), mm.
    pub target_mean_abs_error_mm: f64,
    /// Population σ over trials of |e(L)|, mm.
    pub target_std_abs_error_mm: f64,
    /// 95th percentile (nearest rank) over trials of |e(L)|, mm.
    pub target_p95_abs_error_mm: f64,
    /// Largest |e(L)| over trials (the max targeting error), mm.
    pub target_max_abs_error_mm: f64,
    /// Signed mean over trials of e(L) (a bias), mm.
    pub target_mean_error_mm: f64,
    /// Mean over trials of the total axial rotation angle (a proxy for tissue trauma), rad.
    pub mean_total_rotation_rad: f64,
    /// Largest |θ| over all trials, rad.
    pub max_abs_angle_rad: f64,
    /// Largest lateral |x| over all trials, mm.
    #[serde(alias = "max_out_of_plane_mm")]
    pub max_lateral_mm: f64,
    /// For trials steered in 3D: the targeting error in the transverse plane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_3d: Option<Target3dStats>,
    /// For trials among obstacles: their clearance and re-plans.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<ObstacleStats>,
}

/// The clearance of trials among obstacles (`docs/planning.md`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct ObstacleStats {
    /// Trials whose tip entered an obstacle's margin.
    pub trials_in_a_margin: u64,
    /// Trials the guard stopped before an obstacle's margin (no re-plan avoided it).
    #[serde(default)]
    pub trials_stopped: u64,
    /// The least clearance to a margin over all trials, mm.
    pub min_clearance_mm: f64,
    /// The mean over trials of each trial's least clearance, mm.
    pub mean_clearance_mm: f64,
    /// Mean re-plans per trial.
    pub mean_replans: f64,
}

/// The targeting error of 3D trials: |e(L)| = |(x − x_d, y − y_d)| at the target depth, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Target3dStats {
    /// Mean over trials of the 3D error, mm.
    pub mean_error_mm: f64,
    /// Population σ over trials of the 3D error, mm.
    pub std_error_mm: f64,
    /// Largest 3D error, mm.
    pub max_error_mm: f64,
    /// Mean over trials of |x − x_d|, mm.
    pub mean_abs_lateral_error_mm: f64,
    /// Mean over trials of |y − y_d|, mm.
    pub mean_abs_deflection_error_mm: f64,
    /// Mean over trials of x − x_d (signed: a bias to one side), mm.
    #[serde(default)]
    pub mean_lateral_error_mm: f64,
    /// Mean over trials of y − y_d (signed), mm.
    #[serde(default)]
    pub mean_deflection_error_mm: f64,
    /// 95th percentile of the 3D error, mm.
    #[serde(default)]
    pub p95_error_mm: f64,
}

/// Running sums behind [`TrialStats`]: push trials in order, then [`TrialStatsBuilder::finish`].
#[derive(Debug, Clone, Default)]
pub struct TrialStatsBuilder {
    trials: u64,
    reached: u64,
    min_rotations: u32,
    max_rotations: u32,
    sum_rotations: f64,
    path_ticks: f64,
    path_sum_abs: f64,
    path_sum_sq: f64,
    sum_path_max: f64,
    sum_target: f64,
    // Welford's running mean and squared deviations of |e(L)|.
    target_abs_mean: f64,
    target_abs_m2: f64,
    target_abs: StreamQuantile,
    target_max_abs: f64,
    sum_total_rotation: f64,
    max_abs_angle: f64,
    max_lateral: f64,
    three_d: ThreeDSums,
    obstacles: ObstacleSums,
}

/// Running sums behind [`ObstacleStats`].
#[derive(Debug, Clone, Default)]
struct ObstacleSums {
    n: u64,
    in_a_margin: u64,
    stopped: u64,
    min: f64,
    sum: f64,
    replans: f64,
}

/// The 3D trials' sums (Welford for the error's spread).
#[derive(Debug, Clone, Default)]
struct ThreeDSums {
    n: u64,
    mean: f64,
    m2: f64,
    max: f64,
    sum_abs_x: f64,
    sum_abs_y: f64,
    sum_x: f64,
    sum_y: f64,
    errors: StreamQuantile,
}

impl TrialStatsBuilder {
    /// Add one trial (trials must come in a fixed order for reproducible sums).
    pub fn push(&mut self, t: &TrialMetrics) {
        self.trials += 1;
        self.min_rotations = if self.trials == 1 {
            t.rotations
        } else {
            self.min_rotations.min(t.rotations)
        };
        self.max_rotations = self.max_rotations.max(t.rotations);
        self.reached += u64::from(t.reached);
        self.sum_rotations += t.rotations as f64;
        // Pooled over ticks, rebuilt from the trial's per-tick mean and RMS.
        let k = t.samples as f64;
        self.path_ticks += k;
        self.path_sum_abs += k * t.path_mean_abs_error_mm;
        self.path_sum_sq += k * t.path_rmse_mm * t.path_rmse_mm;
        self.sum_path_max += t.path_max_abs_error_mm;
        self.sum_target += t.target_error_mm;
        let a = t.target_error_mm.abs();
        let d = a - self.target_abs_mean;
        self.target_abs_mean += d / self.trials as f64;
        self.target_abs_m2 += d * (a - self.target_abs_mean);
        self.target_abs.push(a);
        self.target_max_abs = self.target_max_abs.max(a);
        self.sum_total_rotation += t.total_rotation_rad;
        self.max_abs_angle = self.max_abs_angle.max(t.max_abs_angle_rad);
        self.max_lateral = self.max_lateral.max(t.max_lateral_mm);
        if let Some(c) = t.min_clearance_mm {
            let o = &mut self.obstacles;
            o.min = if o.n == 0 { c } else { o.min.min(c) };
            o.n += 1;
            o.in_a_margin += u64::from(t.margin_entered);
            o.stopped += u64::from(t.obstacle_stops > 0);
            o.sum += c;
            o.replans += t.replans as f64;
        }
        if t.three_d {
            let d3 = &mut self.three_d;
            let e = t.target_error_mm.hypot(t.target_lateral_mm);
            d3.n += 1;
            let d = e - d3.mean;
            d3.mean += d / d3.n as f64;
            d3.m2 += d * (e - d3.mean);
            d3.max = d3.max.max(e);
            d3.sum_abs_x += t.target_lateral_mm.abs();
            d3.sum_abs_y += t.target_error_mm.abs();
            d3.sum_x += t.target_lateral_mm;
            d3.sum_y += t.target_error_mm;
            d3.errors.push(e);
        }
    }

    /// Add trials in order.
    pub fn extend<'a>(&mut self, trials: impl IntoIterator<Item = &'a TrialMetrics>) {
        for t in trials {
            self.push(t);
        }
    }

    /// Trials pushed so far.
    pub fn trials(&self) -> u64 {
        self.trials
    }

    /// The statistics of the trials pushed so far (all zero for none).
    pub fn finish(&self) -> TrialStats {
        if self.trials == 0 {
            return TrialStats::default();
        }
        let n = self.trials as f64;
        let ticks = self.path_ticks.max(1.0);
        let mean_abs = self.path_sum_abs / ticks;
        let mean_sq = self.path_sum_sq / ticks;
        TrialStats {
            trials: self.trials,
            reached: self.reached,
            min_rotations: self.min_rotations,
            max_rotations: self.max_rotations,
            mean_rotations: self.sum_rotations / n,
            path_ticks: self.path_ticks as u64,
            path_mean_abs_error_mm: mean_abs,
            path_std_abs_error_mm: (mean_sq - mean_abs * mean_abs).max(0.0).sqrt(),
            path_rmse_mm: mean_sq.sqrt(),
            mean_path_max_abs_error_mm: self.sum_path_max / n,
            target_mean_abs_error_mm: self.target_abs_mean,
            target_std_abs_error_mm: (self.target_abs_m2 / n).max(0.0).sqrt(),
            target_p95_abs_error_mm: self.target_abs.quantile(0.95),
            target_max_abs_error_mm: self.target_max_abs,
            target_mean_error_mm: self.sum_target / n,
            mean_total_rotation_rad: self.sum_total_rotation / n,
            max_abs_angle_rad: self.max_abs_angle,
            max_lateral_mm: self.max_lateral,
            target_3d: (self.three_d.n > 0).then(|| {
                let d3 = &self.three_d;
                let n = d3.n as f64;
                Target3dStats {
                    mean_error_mm: d3.mean,
                    std_error_mm: (d3.m2 / n).max(0.0).sqrt(),
                    max_error_mm: d3.max,
                    mean_abs_lateral_error_mm: d3.sum_abs_x / n,
                    mean_abs_deflection_error_mm: d3.sum_abs_y / n,
                    mean_lateral_error_mm: d3.sum_x / n,
                    mean_deflection_error_mm: d3.sum_y / n,
                    p95_error_mm: d3.errors.quantile(0.95),
                }
            }),
            obstacles: (self.obstacles.n > 0).then(|| {
                let o = &self.obstacles;
                ObstacleStats {
                    trials_in_a_margin: o.in_a_margin,
                    trials_stopped: o.stopped,
                    min_clearance_mm: o.min,
                    mean_clearance_mm: o.sum / o.n as f64,
                    mean_replans: o.replans / o.n as f64,
                }
            }),
        }
    }
}

impl TrialStats {
    /// The statistics of `trials`, in their order.
    pub fn from_trials(trials: &[TrialMetrics]) -> Self {
        let mut b = TrialStatsBuilder::default();
        b.extend(trials);
        b.finish()
    }
}
