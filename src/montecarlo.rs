//! Monte Carlo over a scenario's randomness: trials in parallel with rayon, each from its own
//! generators (master seed + trial index), results in trial order, so a run is bit-identical
//! whatever the thread count.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::scenario::Scenario;
use crate::session::{Session, TrialMetrics};

/// Summary statistics over trials (errors in mm, angles in rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Summary {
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
    /// Mean over trials of |final error|, mm.
    pub mean_abs_final_error_mm: f64,
    /// Std over trials of |final error|, mm.
    pub std_abs_final_error_mm: f64,
    /// Mean over trials of the signed final error, mm.
    pub mean_final_error_mm: f64,
    /// Largest |final error| over trials, mm.
    pub max_targeting_error_mm: f64,
    /// Mean over trials of each trial's mean |e| along the insertion, mm.
    pub mean_abs_error_mm: f64,
    /// Mean over trials of each trial's RMSE along the insertion, mm.
    pub mean_rmse_mm: f64,
    /// Mean over trials of each trial's max |e|, mm.
    pub mean_max_error_mm: f64,
    /// Largest |θ| over all trials, rad.
    pub max_abs_angle_rad: f64,
    /// Largest |x| over all trials, mm.
    pub max_out_of_plane_mm: f64,
    /// Mean total rotation angle per trial, rad.
    pub mean_total_rotation_rad: f64,
}

/// Trials per progress report: large enough that reporting costs nothing.
const CHUNK: u64 = 2048;

/// Run `trials` trials of `sc` with master seed `seed`, in parallel, results in trial order.
/// `progress` is called with the number of trials done after each chunk.
pub fn run_trials<F: FnMut(u64)>(
    sc: &Scenario,
    seed: u64,
    trials: u64,
    mut progress: F,
) -> Vec<TrialMetrics> {
    let mut out = Vec::with_capacity(trials as usize);
    let mut start = 0;
    while start < trials {
        let end = (start + CHUNK).min(trials);
        out.par_extend(
            (start..end)
                .into_par_iter()
                .map(|i| Session::simulate(sc, seed, i)),
        );
        progress(end);
        start = end;
    }
    out
}

/// Summarise trials (in their order, so sums are reproducible).
pub fn summarize(trials: &[TrialMetrics]) -> Summary {
    let n = trials.len();
    if n == 0 {
        return Summary::default();
    }
    let nf = n as f64;
    let mean = |f: &dyn Fn(&TrialMetrics) -> f64| trials.iter().map(f).sum::<f64>() / nf;
    let mean_abs_final = mean(&|t| t.final_error_mm.abs());
    let var = trials
        .iter()
        .map(|t| (t.final_error_mm.abs() - mean_abs_final).powi(2))
        .sum::<f64>()
        / nf;
    Summary {
        trials: n as u64,
        reached: trials.iter().filter(|t| t.reached).count() as u64,
        min_rotations: trials.iter().map(|t| t.rotations).min().unwrap_or(0),
        max_rotations: trials.iter().map(|t| t.rotations).max().unwrap_or(0),
        mean_rotations: mean(&|t| t.rotations as f64),
        mean_abs_final_error_mm: mean_abs_final,
        std_abs_final_error_mm: var.sqrt(),
        mean_final_error_mm: mean(&|t| t.final_error_mm),
        max_targeting_error_mm: trials
            .iter()
            .map(|t| t.final_error_mm.abs())
            .fold(0.0, f64::max),
        mean_abs_error_mm: mean(&|t| t.mean_abs_error_mm),
        mean_rmse_mm: mean(&|t| t.rmse_mm),
        mean_max_error_mm: mean(&|t| t.max_abs_error_mm),
        max_abs_angle_rad: trials
            .iter()
            .map(|t| t.max_abs_angle_rad)
            .fold(0.0, f64::max),
        max_out_of_plane_mm: trials
            .iter()
            .map(|t| t.max_out_of_plane_mm)
            .fold(0.0, f64::max),
        mean_total_rotation_rad: mean(&|t| t.total_rotation_rad),
    }
}
