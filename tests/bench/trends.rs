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
