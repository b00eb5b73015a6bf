//! `bench --latency FILE`: what a tracker latency costs, and what predicting the estimate
//! forward by it buys back. The same trials of one scenario (same master seed and trial
//! indices) at each latency, with the compensation off and on (`sensing.compensate_latency`:
//! the controller decides on y + ẏ·latency). Core code, no UI.

use serde::Serialize;

use crate::montecarlo::simulate_trials;
use crate::scenario::{Scenario, violations};
use crate::stats::TrialStats;

/// The latencies benched, s: none, and the 50, 100 and 200 ms of a slow ultrasound pipeline.
pub const LATENCIES: [f64; 4] = [0.0, 0.05, 0.1, 0.2];

/// One latency with the compensation off or on.
#[derive(Debug, Clone, Serialize)]
pub struct LatencyRow {
    /// The tracker latency, s.
    pub latency_s: f64,
    /// Whether the controller compensated it.
    pub compensated: bool,
    /// Statistics over the trials.
    #[serde(flatten)]
    pub stats: TrialStats,
}

/// The whole comparison.
#[derive(Debug, Clone, Serialize)]
pub struct LatencyResult {
    /// Scenario name.
    pub scenario: String,
    /// Trials per row.
    pub trials: u64,
    /// Master seed.
    pub seed: u64,
    /// One row per latency and compensation, latency first.
    pub rows: Vec<LatencyRow>,
}

/// `sc` with a tracker latency of `latency` s, compensated or not; an error names the key
/// that the result would violate.
pub fn latency_scenario(
    sc: &Scenario,
    latency: f64,
    compensated: bool,
) -> Result<Scenario, String> {
    let mut s = sc.clone();
    s.sensing.latency = latency;
    s.sensing.compensate_latency = compensated;
    if let Some(v) = violations(&s).first() {
        return Err(format!("`{}` {}", v.key, v.message));
    }
    Ok(s)
}

/// Run `trials` trials of `sc` at each of `latencies` (s), without and with the compensation
/// (at latency 0 once: there is nothing to compensate). `progress` gets the trials done.
pub fn compare_latencies<F: FnMut(u64)>(
    sc: &Scenario,
    latencies: &[f64],
    trials: u64,
    seed: u64,
    mut progress: F,
) -> Result<LatencyResult, String> {
    let mut rows = Vec::new();
    let mut done = 0;
    for &latency in latencies {
        let modes: &[bool] = if latency > 0.0 {
            &[false, true]
        } else {
            &[false]
        };
        for &compensated in modes {
            let s = latency_scenario(sc, latency, compensated)?;
            let metrics = simulate_trials(&s, seed, trials, |d| progress(done + d));
            done += trials;
            rows.push(LatencyRow {
                latency_s: latency,
                compensated,
                stats: TrialStats::from_trials(&metrics),
            });
        }
    }
    Ok(LatencyResult {
        scenario: sc.name.clone(),
        trials,
        seed,
        rows,
    })
}

/// The result as a Markdown table.
pub fn latency_markdown(r: &LatencyResult) -> String {
    let mut out = format!(
        "tracker latency on {} ({} trials per row, seed {})\n\n\
         | latency | compensated | reached | mean |e| at target, mm | p95 |e|, mm | mean signed e, mm | rotations (mean) | path RMSE, mm |\n\
         |---:|:---:|---:|---:|---:|---:|---:|---:|\n",
        r.scenario, r.trials, r.seed
    );
    for row in &r.rows {
        let s = &row.stats;
        out.push_str(&format!(
            "| {:.0} ms | {} | {:.1} % | {:.3} ± {:.3} | {:.3} | {:+.3} | {:.2} | {:.3} |\n",
            row.latency_s * 1e3,
            if row.compensated { "yes" } else { "no" },
            100.0 * s.reached as f64 / s.trials.max(1) as f64,
            s.target_mean_abs_error_mm,
            s.target_std_abs_error_mm,
            s.target_p95_abs_error_mm,
            s.target_mean_error_mm,
            s.mean_rotations,
            s.path_rmse_mm,
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predicting_forward_wins_back_part_of_what_200_ms_of_latency_cost_the_path() {
        // The speed-varying scenario, where latency matters most (paper-set1 at 2 mm/s barely
        // notices 200 ms: docs/link.md, "Latency").
        let sc = crate::scenario::load("clinician-varying-speed")
            .expect("bundled")
            .scenario;
        let r = compare_latencies(&sc, &[0.0, 0.2], 200, 7, |_| {}).expect("runs");
        let rmse = |i: usize| r.rows[i].stats.path_rmse_mm;
        let (none, late, compensated) = (0, 1, 2);
        assert!(!r.rows[late].compensated && r.rows[compensated].compensated);
        let all: Vec<f64> = (0..3).map(rmse).collect();
        assert!(rmse(late) > rmse(none) * 1.05, "200 ms costs: {all:?}");
        assert!(
            rmse(compensated) < rmse(late),
            "compensation helps: {all:?}"
        );
        assert!(
            r.rows
                .iter()
                .all(|row| row.stats.reached == row.stats.trials)
        );
    }

    #[test]
    fn zero_latency_is_benched_once() {
        let sc = crate::scenario::load("paper-set1")
            .expect("bundled")
            .scenario;
        let r = compare_latencies(&sc, &LATENCIES, 2, 1, |_| {}).expect("runs");
        let shape: Vec<(f64, bool)> = r
            .rows
            .iter()
            .map(|row| (row.latency_s, row.compensated))
            .collect();
        assert_eq!(
            shape,
            [
                (0.0, false),
                (0.05, false),
                (0.05, true),
                (0.1, false),
                (0.1, true),
                (0.2, false),
                (0.2, true)
            ]
        );
        assert!(latency_markdown(&r).contains("| 200 ms | yes |"));
    }
}
