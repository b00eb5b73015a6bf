//! How the bench reads the paper's Table II columns ([`COLUMNS`]), the extremes of paper-sized
//! batches, and small order statistics. The metrics themselves are
//! [`crate::stats::TrialStats`]. Errors are the true deflection error e = y − y_d in mm, sampled
//! at every controller tick (20 Hz) from the moment the tracker sees the tip to the target
//! depth, plus one sample exactly at the target depth.

use serde::{Deserialize, Serialize};

use crate::stats::{median, percentile};
use crate::trial_metrics::TrialMetrics;

/// How each column is computed, and why (printed under the bench's table and stored in its JSON).
pub const COLUMNS: &[(&str, &str)] = &[
    (
        "min / max rotations",
        "fewest and most 180° axial rotations in one trial (a duty-cycle turn counts as two).",
    ),
    (
        "mean abs error",
        "mean of |e| over every controller tick of every trial, pooled (the paper's 'Mean Absolute Error'). \
         It is an error ALONG the insertion, not at the target: in set 5 the paper's mean abs error (0.67 mm) \
         exceeds its max targeting error (0.58 mm), which is impossible for a mean of targeting errors.",
    ),
    (
        "σ",
        "standard deviation of those same pooled |e| samples (population σ). Pooled, not across trial means: \
         the paper's set 5 has σ = 0.75 mm > mean 0.67 mm, the spread of |e| along a path that starts 2 mm \
         off target; six per-trial means would scatter far less.",
    ),
    (
        "RMSE",
        "root mean square of the same pooled e samples, so RMSE² = mean² + σ² (within the sampling). The paper's \
         printed RMSE (0.0005–0.05 mm) cannot be an RMS of the deflection error, which is never smaller than \
         the mean |e| (0.37–0.67 mm in the same rows), nor any monotone function of the other columns (set 1 \
         has larger errors but smaller 'RMSE' than set 2). We implement the textbook RMSE and show the paper's \
         value beside it for completeness only: the two are not comparable.",
    ),
    (
        "mean max error",
        "mean over trials of each trial's largest |e| along the insertion (set 5: ≈ the 2 mm initial offset, \
         as in the paper's 2.1 mm).",
    ),
    (
        "max targeting error",
        "largest |e| at the target depth over all trials (the error at 120 mm, where the seed is dropped).",
    ),
    (
        "mean final error",
        "target_mean_error_mm is the SIGNED mean of e at the target depth (a bias); target_mean_abs_error_mm is \
         the mean targeting error |e(L)| used by the comparison and the sweeps.",
    ),
    (
        "6-trial batches",
        "min/max rotations and the max targeting error are extremes: they grow with the number of trials. \
         The 'sim, batches of n' row splits the trials into consecutive batches of the paper's size \
         (6, or 10 for set 6) and gives the median over batches of each batch's extreme, which is what \
         the paper's single batch should be compared with.",
    ),
];

/// The extremes of a paper-sized batch, as medians over consecutive batches of `size` trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct BatchStats {
    /// Trials per batch (the paper's count for this set).
    pub size: u32,
    /// Number of whole batches.
    pub batches: u64,
    /// Median over batches of the batch's fewest rotations.
    pub median_min_rotations: f64,
    /// Median over batches of the batch's most rotations.
    pub median_max_rotations: f64,
    /// Median over batches of the batch's largest |targeting error|, mm.
    pub median_target_max_abs_error_mm: f64,
    /// 5th and 95th percentile over batches of the batch's largest |targeting error|, mm: the
    /// spread a paper-sized batch has.
    #[serde(default)]
    pub target_max_abs_error_spread_mm: [f64; 2],
    /// Median over batches of the batch's mean |e| along the path (its ticks pooled), mm.
    #[serde(default)]
    pub median_path_mean_abs_error_mm: f64,
    /// 5th and 95th percentile over batches of that mean, mm.
    #[serde(default)]
    pub path_mean_abs_error_spread_mm: [f64; 2],
}

/// The 5th–95th percentile band of `values`.
fn spread(values: &[f64]) -> [f64; 2] {
    [percentile(values, 0.05), percentile(values, 0.95)]
}

/// A batch's mean |e| along the path with its trials' ticks pooled, mm.
fn pooled_path_mean(batch: &[TrialMetrics]) -> f64 {
    let n: f64 = batch.iter().map(|t| f64::from(t.samples)).sum();
    let sum: f64 = batch
        .iter()
        .map(|t| t.path_mean_abs_error_mm * f64::from(t.samples))
        .sum();
    if n > 0.0 { sum / n } else { 0.0 }
}

impl BatchStats {
    /// Medians of the per-batch extremes over consecutive batches of `size` trials (a trailing
    /// partial batch is ignored); `None` when there is not one whole batch.
    pub fn from_trials(trials: &[TrialMetrics], size: u32) -> Option<Self> {
        let size_usize = size.max(1) as usize;
        let batches: Vec<&[TrialMetrics]> = trials.chunks_exact(size_usize).collect();
        if batches.is_empty() {
            return None;
        }
        let med = |f: &dyn Fn(&[TrialMetrics]) -> f64| {
            median(&batches.iter().map(|b| f(b)).collect::<Vec<_>>())
        };
        let target_max: Vec<f64> = batches
            .iter()
            .map(|b| {
                b.iter()
                    .map(|t| t.target_error_mm.abs())
                    .fold(0.0, f64::max)
            })
            .collect();
        let path_mean: Vec<f64> = batches.iter().map(|b| pooled_path_mean(b)).collect();
        Some(Self {
            size,
            batches: batches.len() as u64,
            median_min_rotations: med(&|b| b.iter().map(|t| t.rotations).min().unwrap_or(0) as f64),
            median_max_rotations: med(&|b| b.iter().map(|t| t.rotations).max().unwrap_or(0) as f64),
            median_target_max_abs_error_mm: median(&target_max),
            target_max_abs_error_spread_mm: spread(&target_max),
            median_path_mean_abs_error_mm: median(&path_mean),
            path_mean_abs_error_spread_mm: spread(&path_mean),
        })
    }
}
