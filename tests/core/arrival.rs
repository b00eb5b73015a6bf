//! The arrival law (`controller.law = "arrival"`, docs/arrival.md) against the paper's on the
//! same trials: it lands on the target where the paper's law lands beside it, in the plane, in
//! 3D and beside obstacles, with fewer rotations; and the design's predicted residual of the
//! paper's surface matches what a simulated run leaves.

use needlesteer::design::residual_for_scenario;
use needlesteer::montecarlo::simulate_trials;
use needlesteer::scenario::{self, ControllerKind, Scenario, SteeringLaw};
use needlesteer::session::TrialMetrics;

fn load(name: &str) -> Scenario {
    scenario::load(name).expect("bundled").scenario
}

/// Set 1 at 4 mm/s, hold-off 4 s, the 3D law, a target 3 mm off the plane.
fn set1_3d_fast() -> Scenario {
    let mut sc = load("paper-set1");
    sc.insertion.speed = 4.0;
    sc.controller.holdoff = 4.0;
    sc.controller.kind = ControllerKind::Sliding3d;
    sc.target.lateral = 3.0;
    sc
}

fn with_law(sc: &Scenario, law: SteeringLaw) -> Scenario {
    let mut sc = sc.clone();
    sc.controller.law = law;
    sc
}

/// (mean 3D error, mean signed x, mean signed y, mean rotations) over `trials`.
fn summary(trials: &[TrialMetrics]) -> (f64, f64, f64, f64) {
    let n = trials.len() as f64;
    let mean = |f: &dyn Fn(&TrialMetrics) -> f64| trials.iter().map(f).sum::<f64>() / n;
    (
        mean(&|t| t.target_error_mm.hypot(t.target_lateral_mm)),
        mean(&|t| t.target_lateral_mm),
        mean(&|t| t.target_error_mm),
        mean(&|t| f64::from(t.rotations)),
    )
}

#[test]
fn behind_the_tip_the_paper_law_lands_beside_the_target_and_the_arrival_law_on_it() {
    // The tracker reads the shaft 8 mm behind the tip: the paper's law treats that as the tip.
    let sc = load("paper-set1-physics");
    let paper = simulate_trials(&with_law(&sc, SteeringLaw::Paper), 1, 24, |_| {});
    let arrival = simulate_trials(&with_law(&sc, SteeringLaw::Arrival), 1, 24, |_| {});
    let (_, _, paper_y, paper_rot) = summary(&paper);
    let (_, _, arrival_y, arrival_rot) = summary(&arrival);
    assert!(paper_y > 0.4, "the paper's law's bias: {paper_y}");
    let abs = arrival.iter().map(|t| t.target_error_mm.abs()).sum::<f64>() / 24.0;
    assert!(
        abs < 0.1 && arrival_y.abs() < 0.05,
        "|e| {abs}, signed {arrival_y}"
    );
    assert!(arrival_rot <= paper_rot, "{arrival_rot} vs {paper_rot}");
}

#[test]
fn off_the_plane_at_4_mm_s_the_arrival_law_lands_on_the_target() {
    let sc = set1_3d_fast();
    let paper = simulate_trials(&with_law(&sc, SteeringLaw::Paper), 1, 16, |_| {});
    let arrival = simulate_trials(&with_law(&sc, SteeringLaw::Arrival), 1, 16, |_| {});
    let (paper_e, ..) = summary(&paper);
    let (e, x, y, rotations) = summary(&arrival);
    assert!(paper_e > 0.5, "{paper_e}");
    assert!(
        e < 0.1 && x.abs() < 0.05 && y.abs() < 0.05,
        "{e} ({x}, {y})"
    );
    assert!(rotations <= 4.0, "{rotations}");
}

#[test]
fn beside_obstacles_the_arrival_law_keeps_out_of_every_margin() {
    let sc = with_law(&load("avoid-obstacles"), SteeringLaw::Arrival);
    let trials = simulate_trials(&sc, 1, 12, |_| {});
    assert!(trials.iter().all(|t| !t.margin_entered && t.reached));
    let abs = trials.iter().map(|t| t.target_error_mm.abs()).sum::<f64>() / 12.0;
    assert!(abs < 0.1, "{abs}");
}

#[test]
fn the_designs_residual_is_what_the_paper_law_leaves_at_the_target() {
    // The x error of a target 3 mm off the plane decays on the surface over the 99 mm after the
    // hold-off with b·v/c = 60 mm: the design says 19 % of it is left. The y target is where
    // the needle is at the hold-off's end, so the decay is all there is to predict.
    let mut sc = set1_3d_fast();
    let z_h = sc.needle.pre_insertion + 4.0 * 4.0;
    sc.target.deflection = 0.5 * sc.needle.curvature * z_h * z_h;
    let predicted = residual_for_scenario(&sc);
    assert!(predicted.exceeds_bound(), "{predicted:?}");
    let trials = simulate_trials(&sc, 1, 24, |_| {});
    let (measured, ..) = summary(&trials);
    let off = (predicted.residual_mm - measured) / measured;
    assert!(
        off.abs() < 0.2,
        "predicted {predicted:?}, measured {measured}"
    );
}
