//! Sweeps: grid parsing, errors naming the allowed parameters, a 1-point sweep equal to
//! `simulate`, determinism and the Pareto front.

use needlesteer::bench::sweep::{self, Grid, pareto_front, parse_values};
use needlesteer::scenario;
use needlesteer::session::Session;
use needlesteer::stats::TrialStats;

fn set1() -> scenario::Scenario {
    scenario::load("paper-set1").expect("bundled").scenario
}

#[test]
fn ranges_are_inclusive_and_clean() {
    let v = parse_values("0.2:2.0:0.1").expect("range");
    assert_eq!(v.len(), 19);
    assert_eq!(v[3], 0.5);
    assert_eq!(*v.last().expect("non-empty"), 2.0);
    assert_eq!(
        parse_values("5:40:5").expect("range"),
        vec![5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0]
    );
    assert_eq!(parse_values("1,2.5").expect("list"), vec![1.0, 2.5]);
}

#[test]
fn bad_ranges_and_names_are_refused_clearly() {
    let sc = set1();
    for bad in ["0.2:2.0:0", "2:1:0.1", "1:2", "x:2:1", "1:inf:1"] {
        assert!(parse_values(bad).is_err(), "{bad}");
    }
    let e = Grid::parse(&sc, &["nonsense=1:2:1".to_string()]).expect_err("unknown");
    assert!(
        e.contains("unknown parameter `nonsense`") && e.contains("controller.switching_threshold"),
        "{e}"
    );
    let e = Grid::parse(&sc, &["switching_threshold".to_string()]).expect_err("no range");
    assert!(e.contains("NAME=START:STOP:STEP"), "{e}");
    // A value the scenario validation refuses names the point and the key.
    let g = Grid::parse(&sc, &["b=0,15".to_string()]).expect("parses");
    let e = sweep::sweep_grid(&sc, &g, 2, 1).expect_err("b = 0 is out of range");
    assert!(e.contains("b = 0") && e.contains("controller.b"), "{e}");
    // Integer keys take whole numbers only.
    assert!(Grid::parse(&sc, &["max_rotations=1.5,2".to_string()]).is_err());
}

#[test]
fn names_resolve_by_key_leaf_and_alias() {
    let sc = set1();
    for (name, key) in [
        ("switching_threshold", "controller.switching_threshold"),
        ("s_s", "controller.switching_threshold"),
        ("b", "controller.b"),
        ("controller.b", "controller.b"),
        ("noise", "sensing.noise"),
        ("k0", "needle.curvature"),
        (
            "tissue.layers[0].curvature_scale",
            "tissue.layers[0].curvature_scale",
        ),
        ("b_depth", "controller.b_depth"),
    ] {
        let g = Grid::parse(&sc, &[format!("{name}=1")]).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(g.axes[0].key, key);
    }
}

#[test]
fn one_point_sweep_equals_simulate() {
    let sc = set1();
    let trials = 24;
    let seed = 11;
    let g = Grid::parse(
        &sc,
        &[format!(
            "switching_threshold={}",
            sc.controller.switching_threshold
        )],
    )
    .expect("grid");
    let r = sweep::sweep_grid(&sc, &g, trials, seed).expect("runs");
    let direct: Vec<_> = (0..trials)
        .map(|i| Session::simulate(&sc, seed, i))
        .collect();
    assert_eq!(r.points.len(), 1);
    assert_eq!(r.points[0].stats, TrialStats::from_trials(&direct));
}

#[test]
fn sweep_changes_the_parameter_and_is_deterministic() {
    let sc = set1();
    let g = Grid::parse(&sc, &["s_s=0.5,1.0".to_string(), "b=10,15".to_string()]).expect("grid");
    assert_eq!(g.len(), 4);
    assert_eq!(g.point(1), vec![0.5, 15.0]);
    let a = sweep::sweep_grid(&sc, &g, 16, 3).expect("runs");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let b = pool.install(|| sweep::sweep_grid(&sc, &g, 16, 3).expect("runs"));
    for (p, q) in a.points.iter().zip(&b.points) {
        assert_eq!(p.stats, q.stats, "bit-identical whatever the thread count");
    }
    // The point with s_s = 0.5, b = 15 is the scenario with that threshold, run directly.
    let mut sc2 = sc.clone();
    sc2.controller.switching_threshold = 0.5;
    let direct: Vec<_> = (0..16).map(|i| Session::simulate(&sc2, 3, i)).collect();
    assert_eq!(a.points[1].stats, TrialStats::from_trials(&direct));
    assert!(!a.pareto_front.is_empty());
}

#[test]
fn pareto_front_on_hand_made_points() {
    let p = |r: f64, e: f64| TrialStats {
        mean_rotations: r,
        target_mean_abs_error_mm: e,
        ..TrialStats::default()
    };
    // (2, 1.0) and (4, 0.5) and (8, 0.2) are optimal; (4, 0.9) and (9, 0.2) are dominated.
    let pts = vec![
        p(4.0, 0.9),
        p(8.0, 0.2),
        p(2.0, 1.0),
        p(9.0, 0.2),
        p(4.0, 0.5),
    ];
    assert_eq!(pareto_front(&pts), vec![2, 4, 1]);
}
