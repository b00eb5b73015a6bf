//! The metrics of a run ([`TrialStats`]) on hand-made trial results: each key's definition, and the
//! bounded-memory quantile behind the p95.

use needlesteer::bench::stats::BatchStats;
use needlesteer::session::TrialMetrics;
use needlesteer::stats::TrialStats;
use needlesteer::stats::{median, percentile};

fn trial(
    i: u64,
    rotations: u32,
    final_error: f64,
    samples: u32,
    mean_abs: f64,
    rmse: f64,
    max_abs: f64,
) -> TrialMetrics {
    TrialMetrics {
        trial: i,
        reached: true,
        rotations,
        target_error_mm: final_error,
        samples,
        path_mean_abs_error_mm: mean_abs,
        path_rmse_mm: rmse,
        path_max_abs_error_mm: max_abs,
        total_rotation_rad: rotations as f64 * std::f64::consts::PI,
        ..TrialMetrics::default()
    }
}

/// Two trials whose ticks are known: trial A has errors {1, −1, 1, −1} (mean |e| 1, RMS 1),
/// trial B has {0, 2} (mean |e| 1, RMS √2).
fn two() -> Vec<TrialMetrics> {
    vec![
        trial(0, 3, -0.5, 4, 1.0, 1.0, 1.0),
        trial(1, 6, 1.5, 2, 1.0, 2f64.sqrt(), 2.0),
    ]
}

#[test]
fn rotations_columns() {
    let s = TrialStats::from_trials(&two());
    assert_eq!((s.min_rotations, s.max_rotations), (3, 6));
    assert_eq!(s.mean_rotations, 4.5);
    assert!((s.mean_total_rotation_rad - 4.5 * std::f64::consts::PI).abs() < 1e-12);
}

#[test]
fn error_columns_are_pooled_over_ticks() {
    let s = TrialStats::from_trials(&two());
    // Pooled ticks: |e| = 1,1,1,1,0,2 → mean 1; e² = 1,1,1,1,0,4 → mean 8/6.
    assert!((s.path_mean_abs_error_mm - 1.0).abs() < 1e-12);
    assert!((s.path_rmse_mm - (8.0f64 / 6.0).sqrt()).abs() < 1e-12);
    // σ of |e| over the same ticks: sqrt(mean(|e|²) − mean(|e|)²) = sqrt(8/6 − 1).
    assert!((s.path_std_abs_error_mm - (8.0f64 / 6.0 - 1.0).sqrt()).abs() < 1e-12);
    // RMSE² = mean² + σ².
    assert!(
        (s.path_rmse_mm.powi(2)
            - s.path_mean_abs_error_mm.powi(2)
            - s.path_std_abs_error_mm.powi(2))
        .abs()
            < 1e-12
    );
}

#[test]
fn max_and_targeting_columns() {
    let s = TrialStats::from_trials(&two());
    assert!(
        (s.mean_path_max_abs_error_mm - 1.5).abs() < 1e-12,
        "mean over trials of max |e|"
    );
    assert_eq!(s.target_max_abs_error_mm, 1.5, "largest |e(L)|");
    assert!(
        (s.target_mean_error_mm - 0.5).abs() < 1e-12,
        "signed mean of e(L)"
    );
    assert!(
        (s.target_mean_abs_error_mm - 1.0).abs() < 1e-12,
        "mean |e(L)|"
    );
    assert!((s.target_std_abs_error_mm - 0.5).abs() < 1e-12);
    assert_eq!(s.target_p95_abs_error_mm, 1.5);
    assert_eq!(s.trials, 2);
    assert_eq!(s.reached, 2);
}

#[test]
fn unequal_sample_counts_weight_by_ticks_not_trials() {
    // A trial with 3 ticks of |e| = 3 and one with 1 tick of |e| = 1: pooled mean 10/4, not 2.
    let t = vec![
        trial(0, 1, 0.0, 3, 3.0, 3.0, 3.0),
        trial(1, 1, 0.0, 1, 1.0, 1.0, 1.0),
    ];
    let s = TrialStats::from_trials(&t);
    assert!((s.path_mean_abs_error_mm - 2.5).abs() < 1e-12);
}

#[test]
fn batch_medians_of_extremes() {
    // Batches of 2: rotations (1, 5), (2, 3), (4, 4) → mins 1, 2, 4 → median 2; maxes 5, 3, 4 → 4.
    let rot = [1, 5, 2, 3, 4, 4, 9];
    let t: Vec<TrialMetrics> = rot
        .iter()
        .enumerate()
        .map(|(i, r)| trial(i as u64, *r, *r as f64 * 0.1, 1, 0.0, 0.0, 0.0))
        .collect();
    let b = BatchStats::from_trials(&t, 2).expect("three whole batches");
    assert_eq!(b.batches, 3, "the trailing partial batch is ignored");
    assert_eq!(b.median_min_rotations, 2.0);
    assert_eq!(b.median_max_rotations, 4.0);
    assert!((b.median_target_max_abs_error_mm - 0.4).abs() < 1e-12);
    assert!(BatchStats::from_trials(&t[..1], 2).is_none());
}

#[test]
fn percentile_and_median() {
    let v = [5.0, 1.0, 4.0, 2.0, 3.0];
    assert_eq!(median(&v), 3.0);
    assert_eq!(median(&[1.0, 2.0]), 1.5);
    assert_eq!(percentile(&v, 0.95), 5.0);
    assert_eq!(percentile(&v, 0.2), 1.0);
    assert_eq!(percentile(&[], 0.5), 0.0);
}

#[test]
fn empty_input_gives_zeros() {
    assert_eq!(TrialStats::from_trials(&[]), TrialStats::default());
}

#[test]
fn streamed_quantile_is_exact_then_within_its_bin_width() {
    use needlesteer::stats::{EXACT_LIMIT, RELATIVE_WIDTH, StreamQuantile};
    // A deterministic spread of values over five decades.
    let value = |i: usize| 1e-3 * 10f64.powf(5.0 * ((i * 7919) % 100_003) as f64 / 100_003.0);
    let mut q = StreamQuantile::default();
    let small: Vec<f64> = (0..1000).map(value).collect();
    for &v in &small {
        q.push(v);
    }
    assert!(q.is_exact());
    assert_eq!(q.quantile(0.95), percentile(&small, 0.95));
    let n = EXACT_LIMIT + 50_000;
    let mut q = StreamQuantile::default();
    let all: Vec<f64> = (0..n).map(value).collect();
    for &v in &all {
        q.push(v);
    }
    assert!(
        !q.is_exact(),
        "past {EXACT_LIMIT} values the quantile is binned"
    );
    for p in [0.05, 0.5, 0.95, 1.0] {
        let exact = percentile(&all, p);
        let got = q.quantile(p);
        assert!(
            (got - exact).abs() <= 1.01 * RELATIVE_WIDTH * exact,
            "q{p}: {got} vs exact {exact}"
        );
    }
}

#[test]
fn streamed_statistics_equal_the_slice_statistics_in_any_chunking() {
    use needlesteer::stats::TrialStatsBuilder;
    let trials: Vec<TrialMetrics> = (0..50)
        .map(|i| {
            let e = ((i * 37) % 11) as f64 / 7.0 - 0.7;
            trial(
                i,
                (i % 5) as u32,
                e,
                10 + i as u32,
                e.abs() + 0.1,
                e.abs() + 0.2,
                2.0,
            )
        })
        .collect();
    let whole = TrialStats::from_trials(&trials);
    let mut b = TrialStatsBuilder::default();
    for chunk in trials.chunks(7) {
        b.extend(chunk);
    }
    assert_eq!(b.finish(), whole);
    let mean_abs: f64 = trials.iter().map(|t| t.target_error_mm.abs()).sum::<f64>() / 50.0;
    assert!((whole.target_mean_abs_error_mm - mean_abs).abs() < 1e-12);
    let var: f64 = trials
        .iter()
        .map(|t| (t.target_error_mm.abs() - mean_abs).powi(2))
        .sum::<f64>()
        / 50.0;
    assert!((whole.target_std_abs_error_mm - var.sqrt()).abs() < 1e-12);
    assert_eq!(
        whole.path_ticks,
        trials.iter().map(|t| t.samples as u64).sum::<u64>()
    );
}
