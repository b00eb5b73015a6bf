//! The bench's table columns on hand-made trial results: each column's definition.

use needlesteer::bench::stats::{BatchStats, SetStats, median, percentile};
use needlesteer::session::TrialMetrics;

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
        final_error_mm: final_error,
        samples,
        mean_abs_error_mm: mean_abs,
        rmse_mm: rmse,
        max_abs_error_mm: max_abs,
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
    let s = SetStats::from_trials(&two());
    assert_eq!((s.min_rotations, s.max_rotations), (3, 6));
    assert_eq!(s.mean_rotations, 4.5);
    assert!((s.mean_total_rotation_rad - 4.5 * std::f64::consts::PI).abs() < 1e-12);
}

#[test]
fn error_columns_are_pooled_over_ticks() {
    let s = SetStats::from_trials(&two());
    // Pooled ticks: |e| = 1,1,1,1,0,2 → mean 1; e² = 1,1,1,1,0,4 → mean 8/6.
    assert!((s.mean_abs_error_mm - 1.0).abs() < 1e-12);
    assert!((s.rmse_mm - (8.0f64 / 6.0).sqrt()).abs() < 1e-12);
    // σ of |e| over the same ticks: sqrt(mean(|e|²) − mean(|e|)²) = sqrt(8/6 − 1).
    assert!((s.std_abs_error_mm - (8.0f64 / 6.0 - 1.0).sqrt()).abs() < 1e-12);
    // RMSE² = mean² + σ².
    assert!(
        (s.rmse_mm.powi(2) - s.mean_abs_error_mm.powi(2) - s.std_abs_error_mm.powi(2)).abs()
            < 1e-12
    );
}

#[test]
fn max_and_targeting_columns() {
    let s = SetStats::from_trials(&two());
    assert!(
        (s.mean_max_error_mm - 1.5).abs() < 1e-12,
        "mean over trials of max |e|"
    );
    assert_eq!(s.max_targeting_error_mm, 1.5, "largest |e(L)|");
    assert!(
        (s.mean_final_error_mm - 0.5).abs() < 1e-12,
        "signed mean of e(L)"
    );
    assert!(
        (s.mean_abs_final_error_mm - 1.0).abs() < 1e-12,
        "mean |e(L)|"
    );
    assert!((s.std_abs_final_error_mm - 0.5).abs() < 1e-12);
    assert_eq!(s.p95_targeting_error_mm, 1.5);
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
    let s = SetStats::from_trials(&t);
    assert!((s.mean_abs_error_mm - 2.5).abs() < 1e-12);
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
    assert!((b.median_max_targeting_error_mm - 0.4).abs() < 1e-12);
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
    assert_eq!(SetStats::from_trials(&[]), SetStats::default());
}
