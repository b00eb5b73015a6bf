//! `bench --sets accuracy`: both laws on the same trials of every case, its table, its goal
//! and its figure.

use needlesteer::bench::accuracy::{self, AccuracyRow};

#[test]
fn the_accuracy_bench_runs_both_laws_on_the_same_trials_of_every_case() {
    let cases = accuracy::accuracy_cases().expect("every case is a valid scenario");
    // Two trials a case and law: the table's shape, the laws' order, the same draws.
    let rows = accuracy::run_accuracy(&cases, 2, Some(5), |_| {});
    assert_eq!(rows.len(), 2 * cases.len());
    for (case, pair) in cases.iter().zip(rows.chunks(2)) {
        let [paper, arrival] = pair else {
            panic!("two rows a case")
        };
        assert_eq!((paper.law, arrival.law), ("paper", "arrival"));
        assert_eq!((&paper.case, &arrival.case), (&case.id, &case.id));
        assert_eq!(paper.three_d, arrival.three_d, "{}", case.id);
        assert!(arrival.mean_error_mm.is_finite() && arrival.in_a_margin == 0);
    }
    let table = accuracy::markdown(&cases, &rows);
    assert_eq!(table.lines().count(), 2 + rows.len());
    // The 3D cases report x as steered, the planar ones in brackets.
    assert!(table.contains("sliding3d, x_d = 3 | paper |"), "{table}");
    #[cfg(feature = "figures")]
    {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = needlesteer::bench::figures::accuracy_figure(dir.path(), &cases, &rows)
            .expect("the figure");
        assert!(std::fs::metadata(&path).expect("written").len() > 10_000);
    }
}

#[test]
fn the_goal_asks_each_steered_axis_and_the_rotations_against_the_paper_law() {
    let row =
        |law: &'static str, three_d: bool, mean: f64, x: f64, y: f64, rotations: f64| AccuracyRow {
            case: "c".into(),
            law,
            trials: 10,
            three_d,
            mean_error_mm: mean,
            p95_error_mm: mean,
            signed_x_mm: x,
            signed_y_mm: y,
            rotations,
            total_roll_rad: 0.0,
            outside_band_s: 0.0,
            in_a_margin: 0,
        };
    let paper = row("paper", true, 0.7, 0.4, 0.4, 4.0);
    assert!(row("arrival", true, 0.2, 0.04, -0.04, 6.0).meets_goal(&paper));
    assert!(
        !row("arrival", true, 0.2, 0.06, 0.0, 6.0).meets_goal(&paper),
        "x biased"
    );
    assert!(
        !row("arrival", true, 0.2, 0.0, 0.0, 6.1).meets_goal(&paper),
        "rotations"
    );
    assert!(
        !row("arrival", true, 0.26, 0.0, 0.0, 2.0).meets_goal(&paper),
        "mean"
    );
    // A planar law does not steer x: its drift there is reported, not asked.
    assert!(row("arrival", false, 0.2, 0.08, 0.01, 2.0).meets_goal(&paper));
    let mut margin = row("arrival", false, 0.1, 0.0, 0.0, 2.0);
    margin.in_a_margin = 1;
    assert!(!margin.meets_goal(&paper));
}
