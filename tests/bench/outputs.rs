//! The bench end to end on few trials: deterministic for a seed, CSV and JSON parse back, the
//! controller comparison uses the same trials, figures are written and non-empty.

use needlesteer::bench::compare::{self, BudgetPolicy, Variant};
use needlesteer::bench::output::{self, TrialRow};
use needlesteer::bench::{paper_sets, run_sets, traces};
use needlesteer::scenario;
use needlesteer::session::Session;

#[test]
fn bench_is_deterministic_and_matches_simulate() {
    let sets = paper_sets().expect("bundled sets");
    let a = run_sets(&sets, 12, Some(5), |_| {});
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let b = pool.install(|| run_sets(&sets, 12, Some(5), |_| {}));
    assert_eq!(a.sets.len(), 6);
    for (x, y) in a.sets.iter().zip(&b.sets) {
        assert_eq!(x.trials, y.trials);
        assert_eq!(x.stats, y.stats);
        assert!(x.paper.is_some());
    }
    let direct = Session::simulate(&sets[2].scenario, 5, 7);
    assert_eq!(a.sets[2].trials[7], direct);
}

#[test]
fn csv_and_json_parse_back() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sets = paper_sets().expect("bundled sets");
    let report = run_sets(&sets[..2], 8, None, |_| {});
    output::write_bench(dir.path(), &report, 0.0).expect("writes");
    let mut rd = csv::Reader::from_path(dir.path().join("trials.csv")).expect("csv");
    let rows: Vec<TrialRow> = rd
        .deserialize()
        .collect::<Result<_, _>>()
        .expect("rows parse");
    assert_eq!(rows.len(), 16);
    for (row, t) in rows.iter().zip(
        report
            .sets
            .iter()
            .flat_map(|s| s.trials.iter().map(move |t| (s, t))),
    ) {
        assert_eq!(*row, TrialRow::new(&t.0.id, t.1), "exact round trip");
    }
    let table: Vec<output::TableRow> = csv::Reader::from_path(dir.path().join("table.csv"))
        .expect("csv")
        .deserialize()
        .collect::<Result<_, _>>()
        .expect("table parses");
    assert_eq!(table.len(), 4, "paper + simulated per set");
    assert_eq!(
        table[1].path_mean_abs_error_mm,
        report.sets[0].stats.path_mean_abs_error_mm
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("table.json")).expect("read"),
    )
    .expect("json");
    let sets_json = json["sets"].as_array().expect("sets array");
    assert_eq!(sets_json.len(), 2);
    for key in [
        "id",
        "trials",
        "min_rotations",
        "max_rotations",
        "mean_rotations",
        "path_mean_abs_error_mm",
        "path_std_abs_error_mm",
        "path_rmse_mm",
        "mean_path_max_abs_error_mm",
        "target_max_abs_error_mm",
        "target_mean_error_mm",
    ] {
        assert!(sets_json[0].get(key).is_some(), "missing {key}");
    }
    assert_eq!(
        sets_json[0]["path_rmse_mm"].as_f64(),
        Some(report.sets[0].stats.path_rmse_mm)
    );
    let trials_json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("trials.json")).expect("read"),
    )
    .expect("json");
    assert_eq!(
        trials_json["paper-set1"].as_array().map(|a| a.len()),
        Some(8)
    );
    assert!(
        std::fs::read_to_string(dir.path().join("table.md"))
            .expect("md")
            .contains("paper (Table II)")
    );
}

#[test]
fn compare_runs_every_controller_on_the_same_trials() {
    let sc = scenario::load("clinician-varying-speed")
        .expect("bundled")
        .scenario;
    let r =
        compare::compare_controllers(&sc, 10, 3, BudgetPolicy::Unlimited, |_| {}).expect("runs");
    assert_eq!(r.rows.len(), Variant::ALL.len());
    let none = &r.rows[0];
    assert_eq!(none.stats.max_rotations, 0);
    let duty = r
        .rows
        .iter()
        .find(|x| x.variant == Variant::DutyCycle)
        .expect("duty-cycle row");
    assert!(
        duty.stats.mean_rotations > 20.0,
        "continuous spinning for k_des = 0"
    );
    assert!(r.depth_vs_time.is_some());
    // Instantaneous flips: duty cycling falls back to a finite rate and says so.
    let mut inst = sc.clone();
    inst.needle.rotation_speed = scenario::RotationSpeed::Instantaneous;
    let r2 =
        compare::compare_controllers(&inst, 2, 3, BudgetPolicy::Scenario, |_| {}).expect("runs");
    assert!(r2.notes.iter().any(|n| n.contains("finite")));
}

#[test]
fn traced_trial_equals_simulate() {
    let sc = scenario::load("paper-set1").expect("bundled").scenario;
    let t = traces::trace_trial(&sc, 9, 4);
    assert_eq!(t.metrics, Session::simulate(&sc, 9, 4));
    assert_eq!(t.flips.len() as u32, t.metrics.rotations);
}

#[cfg(feature = "figures")]
#[test]
fn figures_are_written_and_non_empty() {
    use needlesteer::bench::figures;
    use needlesteer::bench::sweep::{self, Grid};
    let dir = tempfile::tempdir().expect("tempdir");
    let sets = paper_sets().expect("bundled sets");
    let report = run_sets(&sets[..2], 8, None, |_| {});
    let files = figures::bench_figures(dir.path(), &sets[..2], &report).expect("draws");
    assert_eq!(files.len(), 3);
    let sc = &sets[0].scenario;
    let g = Grid::parse(sc, &["s_s=0.5,1.0".to_string(), "b=10,15".to_string()]).expect("grid");
    let r = sweep::sweep_grid(sc, &g, 4, 1).expect("runs");
    let mut more = figures::sweep_figures(dir.path(), &r).expect("draws");
    assert_eq!(more.len(), 3, "trade-off and two heat maps");
    let c = compare::compare_controllers(sc, 3, 1, BudgetPolicy::Unlimited, |_| {}).expect("runs");
    more.push(figures::compare_figure(dir.path(), &c).expect("draws"));
    for f in files.iter().chain(&more) {
        let bytes = std::fs::read(f).expect("exists");
        assert!(
            bytes.len() > 5000,
            "{} is {} bytes",
            f.display(),
            bytes.len()
        );
        assert_eq!(&bytes[1..4], b"PNG");
    }
}

#[test]
fn a_trial_row_has_a_column_for_every_trial_metric() {
    // trials.csv cannot flatten TrialMetrics (the csv crate writes no maps), so TrialRow spells
    // its columns out: a metric added to TrialMetrics must get its column too.
    let metrics =
        serde_json::to_value(needlesteer::session::TrialMetrics::default()).expect("json");
    let row = serde_json::to_value(TrialRow::new("set", &Default::default())).expect("json");
    let columns: Vec<&String> = row.as_object().expect("object").keys().collect();
    for key in metrics.as_object().expect("object").keys() {
        assert!(columns.contains(&key), "trials.csv has no column {key}");
    }
}
