//! The calibration and the paper's robust trends, on a fixed seed with wide margins (a change
//! in the core that moves set 1 out of the paper's ranges should fail here). Trends that sit
//! within a few per cent of their threshold (see docs/bench.md) are deliberately not asserted.

use needlesteer::bench::{BenchSet, run_sets};

fn sets(names: &[&str]) -> Vec<BenchSet> {
    names
        .iter()
        .map(|n| BenchSet::load(n).expect("bundled"))
        .collect()
}

#[test]
fn calibrated_set1_lands_in_the_papers_ranges() {
    let r = run_sets(&sets(&["paper-set1"]), 120, Some(1), |_| {});
    let s = &r.sets[0].stats;
    assert!(
        (3.0..=7.0).contains(&s.mean_rotations),
        "mean rotations {}",
        s.mean_rotations
    );
    assert!(
        (0.45..=0.80).contains(&s.path_mean_abs_error_mm),
        "mean abs error {}",
        s.path_mean_abs_error_mm
    );
    assert!(
        (1.1..=1.7).contains(&s.mean_path_max_abs_error_mm),
        "mean max error {}",
        s.mean_path_max_abs_error_mm
    );
    assert!(s.target_max_abs_error_mm < 2.0);
}

#[test]
fn robust_trends_hold() {
    let r = run_sets(
        &sets(&["paper-set1", "paper-set2", "paper-set6"]),
        120,
        Some(1),
        |_| {},
    );
    let (s1, s2, s6) = (&r.sets[0].stats, &r.sets[1].stats, &r.sets[2].stats);
    // Smaller s_s: clearly more rotations (≈ 10 vs 5) and a smaller targeting error (≈ 0.10 vs 0.14 mm).
    assert!(
        s2.mean_rotations > s1.mean_rotations + 2.0,
        "{} vs {}",
        s2.mean_rotations,
        s1.mean_rotations
    );
    assert!(s2.target_mean_abs_error_mm < s1.target_mean_abs_error_mm);
    // Two-layer tissue stays far under 2 mm (≈ 0.5 mm max).
    assert!(
        s6.target_max_abs_error_mm < 2.0,
        "{}",
        s6.target_max_abs_error_mm
    );
    let ids: Vec<&str> = r.trends.iter().map(|t| t.id).collect();
    assert!(ids.contains(&"set2-vs-set1-target") && ids.contains(&"set6-under-2mm"));
}

#[test]
fn the_physics_sets_raise_the_targeting_error_toward_the_papers_and_keep_the_robust_trends() {
    let r = run_sets(
        &sets(&[
            "paper-set1",
            "paper-set1-physics",
            "paper-set2-physics",
            "paper-set4-physics",
        ]),
        120,
        Some(1),
        |_| {},
    );
    let (k1, p1, p2, p4) = (
        &r.sets[0].stats,
        &r.sets[1].stats,
        &r.sets[2].stats,
        &r.sets[3].stats,
    );
    // Set 1: the along-path error stays in the paper's range while the targeting error, which the
    // kinematic model leaves at ≈ 0.14 mm (mean), rises to ≈ 0.7 mm (batch max ≈ 0.95 vs the
    // paper's 1.23).
    assert!(
        (0.45..=0.80).contains(&p1.path_mean_abs_error_mm),
        "{}",
        p1.path_mean_abs_error_mm
    );
    assert!(
        p1.target_mean_abs_error_mm > 3.0 * k1.target_mean_abs_error_mm,
        "{} vs {}",
        p1.target_mean_abs_error_mm,
        k1.target_mean_abs_error_mm
    );
    let batch = r.sets[1].batch.as_ref().expect("a paper set");
    assert!(
        (0.6..=1.5).contains(&batch.median_target_max_abs_error_mm),
        "{}",
        batch.median_target_max_abs_error_mm
    );
    let [lo, hi] = batch.target_max_abs_error_spread_mm;
    assert!(
        lo <= batch.median_target_max_abs_error_mm && batch.median_target_max_abs_error_mm <= hi
    );
    // Smaller s_s: more rotations and less error along the path and at the target (≈ 10 vs 4.4
    // rotations, 0.54 vs 0.63 mm, 0.47 vs 0.71 mm over 1000 trials).
    assert!(p2.mean_rotations > p1.mean_rotations + 2.0);
    assert!(p2.target_mean_abs_error_mm < p1.target_mean_abs_error_mm);
    // Stiffer gel: more rotations (≈ 7.1 vs 4.4).
    assert!(p4.mean_rotations > p1.mean_rotations + 1.0);
    let physics: Vec<&str> = r
        .trends
        .iter()
        .filter(|t| t.model == "physics")
        .map(|t| t.id)
        .collect();
    assert!(physics.contains(&"set2-vs-set1-target"), "{physics:?}");
    assert!(physics.contains(&"set4-vs-set1"), "{physics:?}");
}
