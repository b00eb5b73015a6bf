//! The lock-step lanes are only faster: every trial's metrics are `Session::simulate`'s, bit
//! for bit, for the scenarios they cover and (trial by trial) for those they do not.

use needlesteer::montecarlo;
use needlesteer::scenario::{self, RotationSpeed, Scenario, SteeringLaw, SurfaceKind};
use needlesteer::session::{Session, TrialMetrics, lanes};

fn one_by_one(sc: &Scenario, seed: u64, n: u64) -> Vec<TrialMetrics> {
    (0..n).map(|i| Session::simulate(sc, seed, i)).collect()
}

#[test]
fn lanes_give_every_trial_of_simulate_bit_for_bit() {
    for name in [
        "paper-set1",
        "paper-set2",
        "paper-set3",
        "paper-set4",
        "paper-set5",
        "paper-set6",
        "teaching",
    ] {
        let sc = scenario::load(name).unwrap().scenario;
        // 23 trials: five full lane batches and a tail of three.
        let n = 23;
        assert_eq!(
            lanes::simulate_range(&sc, 5, 0..n),
            one_by_one(&sc, 5, n),
            "{name}"
        );
        if name.starts_with("paper") {
            assert!(lanes::covers(&sc), "{name} should run in lanes");
        }
    }
}

#[test]
fn lanes_cover_the_kernels_edge_cases() {
    let base = scenario::load("paper-set1").unwrap().scenario;
    let mut cases: Vec<(&str, Scenario)> = Vec::new();
    // No noise: no draws at all.
    let mut sc = base.clone();
    sc.sensing.noise = 0.0;
    cases.push(("no noise", sc));
    // Heavy noise: many ziggurat rejections (the tail and wedge go back to rand_distr) and
    // many flips.
    let mut sc = base.clone();
    sc.sensing.noise = 3.0;
    cases.push(("heavy noise", sc));
    // The controller acts while the window still fills (no hold-off), a small budget, a low
    // angle limit (the latch sets and clears in the lanes), a short window (the fit's
    // periodic recomputation comes every 16 windows).
    let mut sc = base.clone();
    sc.controller.holdoff = 0.0;
    sc.controller.max_rotations = 3;
    sc.design.theta_max = 0.01;
    sc.sensing.window = 0.5;
    cases.push(("edge", sc));
    // A speed schedule with a pause (the lanes stop at each step) on the time surface, and a
    // time limit that ends the trials early.
    let mut sc = scenario::load("clinician-varying-speed").unwrap().scenario;
    sc.controller.surface = SurfaceKind::Time;
    sc.insertion.max_time = Some(30.0);
    cases.push(("schedule and time-out", sc));
    for (what, sc) in cases {
        assert!(lanes::covers(&sc), "{what}");
        let n = 18;
        assert_eq!(
            lanes::simulate_range(&sc, 11, 0..n),
            one_by_one(&sc, 11, n),
            "{what}"
        );
    }
}

#[test]
fn the_arrival_laws_lanes_give_every_trial_of_simulate_bit_for_bit() {
    let arrival = |name: &str| {
        let mut sc = scenario::load(name).unwrap().scenario;
        sc.controller.law = SteeringLaw::Arrival;
        sc
    };
    let mut cases: Vec<(String, Scenario)> = ["paper-set1", "paper-set3", "paper-set5"]
        .into_iter()
        .map(|n| (n.to_string(), arrival(n)))
        .collect();
    // Two tissue layers: each lane leaves at the boundary, and the law's scale changes there.
    cases.push(("teaching (two layers)".into(), arrival("teaching")));
    // No noise: no draws; heavy noise: the filter's gate refuses readings (the general loop
    // takes them), many ziggurat rejections.
    let mut sc = arrival("paper-set1");
    sc.sensing.noise = 0.0;
    cases.push(("no noise".into(), sc));
    let mut sc = arrival("paper-set1");
    sc.sensing.noise = 3.0;
    cases.push(("heavy noise".into(), sc));
    // No hold-off, a small budget (rotations the schedule refuses), a low angle limit.
    let mut sc = arrival("paper-set1");
    sc.controller.holdoff = 0.0;
    sc.controller.max_rotations = 1;
    sc.design.theta_max = 0.01;
    cases.push(("edge".into(), sc));
    // A speed schedule with a pause, and a time limit that ends the trials early.
    let mut sc = arrival("clinician-varying-speed");
    sc.controller.surface = SurfaceKind::Time;
    sc.insertion.max_time = Some(30.0);
    cases.push(("schedule and time-out".into(), sc));
    for (what, sc) in cases {
        assert!(lanes::covers(&sc), "{what}");
        let n = 18;
        assert_eq!(
            lanes::simulate_range(&sc, 7, 0..n),
            one_by_one(&sc, 7, n),
            "{what}"
        );
    }
}

#[test]
fn scenarios_the_lanes_do_not_cover_run_trial_by_trial() {
    let mut sc = scenario::load("paper-set1").unwrap().scenario;
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    sc.sensing.dropout = 0.05;
    assert!(!lanes::covers(&sc));
    assert_eq!(
        lanes::simulate_range(&sc, 2, 3..9),
        (3..9)
            .map(|i| Session::simulate(&sc, 2, i))
            .collect::<Vec<_>>()
    );
}

#[test]
fn monte_carlo_runs_through_the_lanes_in_trial_order() {
    let sc = scenario::load("paper-set1").unwrap().scenario;
    let all = montecarlo::simulate_trials(&sc, 3, 300, |_| {});
    assert_eq!(all, one_by_one(&sc, 3, 300));
}
