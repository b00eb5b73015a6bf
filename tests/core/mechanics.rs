//! The physics beyond the kinematic model (`needlesteer::mechanics`) inside a session: each
//! model against its closed form, and every model off reproducing the kinematic model's
//! results bit for bit (golden summaries recorded before the models existed).

use std::process::Command;

use needlesteer::events::{Event, Trace};
use needlesteer::mechanics::{TissuePush, Torsion};
use needlesteer::plant::TrialDraw;
use needlesteer::scenario::{self, ControllerKind, DerivativeKind, RotationSpeed, Scenario};
use needlesteer::session::Session;

fn ideal_set1() -> Scenario {
    let mut sc = scenario::load("paper-set1").expect("bundled").scenario;
    sc.sensing.noise = 0.0;
    sc.sensing.derivative = DerivativeKind::Exact;
    sc.monte_carlo.initial_angle_std = 0.0;
    sc.monte_carlo.curvature_std = 0.0;
    sc
}

fn run(sc: &Scenario) -> (Session, Trace) {
    assert!(
        scenario::violations(sc).is_empty(),
        "{:?}",
        scenario::violations(sc)
    );
    let mut s = Session::new(sc, &TrialDraw::draw(sc, 1, 0));
    let mut trace = Trace::default();
    s.run_to_end(&mut trace);
    (s, trace)
}

/// The uncontrolled arc from (0, 0) with θ = 0: y at depth z for curvature k.
fn arc_deflection(k: f64, z: f64) -> f64 {
    (1.0 - (1.0 - (k * z).powi(2)).sqrt()) / k
}

const BUNDLED: [&str; 8] = [
    "paper-set1",
    "paper-set2",
    "paper-set3",
    "paper-set4",
    "paper-set5",
    "paper-set6",
    "teaching",
    "clinician-varying-speed",
];

#[test]
fn every_model_off_reproduces_the_kinematic_model_bit_for_bit() {
    for name in BUNDLED {
        let sc = scenario::load(name).unwrap().scenario;
        assert!(
            needlesteer::mechanics::Mechanics::for_scenario(&sc).is_off(),
            "{name} turns a model on"
        );
        let out = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
            .args(["simulate", "--scenario", name, "--trials", "100"])
            .args(["--summary-only", "--json"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let path = format!(
            "{}/tests/fixtures/kinematic/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let golden: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(
            got["summary"], golden,
            "{name}: the summary moved from {path}"
        );
    }
}

fn torsion_set1(friction: f64, rotation: RotationSpeed) -> (Scenario, Torsion) {
    let mut sc = ideal_set1();
    sc.needle.torsion.friction = friction;
    sc.needle.rotation_speed = rotation;
    let t = Torsion::for_scenario(&sc).expect("on");
    (sc, t)
}

fn first_flip(trace: &Trace) -> (f64, f64, f64) {
    let (start, depth) = trace
        .events
        .iter()
        .find_map(|e| match e {
            Event::FlipStarted { time, depth, .. } => Some((*time, *depth)),
            _ => None,
        })
        .expect("a flip");
    let end = trace
        .events
        .iter()
        .find_map(|e| match e {
            Event::FlipFinished { time, .. } => Some(*time),
            _ => None,
        })
        .expect("the flip ends");
    (start, depth, end)
}

#[test]
fn a_flip_from_rest_leaves_the_tip_behind_by_the_steady_lag() {
    for rotation in [
        RotationSpeed::Finite(5.0 * std::f64::consts::PI),
        RotationSpeed::Instantaneous,
    ] {
        let (sc, torsion) = torsion_set1(1.8, rotation);
        let (_, trace) = run(&sc);
        let (_, depth, end) = first_flip(&trace);
        let lag = torsion.lag(depth);
        assert!(lag > 0.1 && lag < 1.0, "{lag}");
        let after = trace
            .ticks
            .iter()
            .find(|t| t.time > end + 1e-9 && !t.rotating)
            .expect("a tick after the flip");
        let tip = after.tip_roll.expect("simulated");
        // The base turned π (balanced: the first flip is +π), the tip π − Δ.
        assert!(
            (after.roll - std::f64::consts::PI).abs() < 1e-12,
            "{}",
            after.roll
        );
        assert!(
            (after.roll - tip - lag).abs() < 1e-9,
            "{rotation:?}: {} vs {lag}",
            after.roll - tip
        );
    }
}

#[test]
fn the_bevel_points_where_the_tip_roll_says() {
    let (sc, torsion) = torsion_set1(1.8, RotationSpeed::Finite(5.0 * std::f64::consts::PI));
    let mut s = Session::new(&sc, &TrialDraw::draw(&sc, 1, 0));
    let mut trace = Trace::default();
    while s.flips() == 0 || s.rotation().is_some() {
        s.advance_one_tick(&mut trace).unwrap();
    }
    let (_, depth, _) = first_flip(&trace);
    let lag = torsion.lag(depth);
    // y_b after a roll of π − Δ from +y: (−sin(π − Δ), cos(π − Δ)·cos θ) in (x, y).
    let yb = s.tip_frame().y_axis;
    let theta = s.needle().theta();
    assert!(
        (yb.x + (std::f64::consts::PI - lag).sin()).abs() < 1e-3,
        "{yb}"
    );
    assert!(
        (yb.y - (std::f64::consts::PI - lag).cos() * theta.cos()).abs() < 1e-3,
        "{yb}"
    );
}

#[test]
fn a_lag_beyond_half_a_turn_leaves_the_bevel_where_it_was() {
    let (sc, torsion) = torsion_set1(40.0, RotationSpeed::Finite(5.0 * std::f64::consts::PI));
    let (s, trace) = run(&sc);
    let (_, depth, _) = first_flip(&trace);
    assert!(torsion.lag(depth) > std::f64::consts::PI);
    let first_tip_turn = trace
        .ticks
        .iter()
        .map(|t| t.tip_roll.unwrap())
        .find(|r| *r != 0.0);
    // Every flip winds the shaft (the slack only grows with depth) and the tip never turns.
    assert_eq!(first_tip_turn, None, "{:?}", s.tip_roll());
    assert!(
        s.metrics().target_error_mm > 10.0,
        "{}",
        s.metrics().target_error_mm
    );
}

#[test]
fn speed_law_scales_the_arc() {
    let mut sc = ideal_set1();
    sc.controller.kind = ControllerKind::None;
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    sc.insertion.speed = 4.0;
    sc.tissue.speed_exponent = 0.5;
    sc.tissue.reference_speed = 2.0;
    let (s, _) = run(&sc);
    let k = sc.needle.curvature * 0.5f64.sqrt();
    let expected = arc_deflection(k, sc.insertion.depth);
    let got = s.metrics().target_error_mm;
    assert!((got - expected).abs() < 1e-9, "{got} vs {expected}");
    // Off, the same run curves with the stated curvature.
    sc.tissue.speed_exponent = 0.0;
    let (s, _) = run(&sc);
    let expected = arc_deflection(sc.needle.curvature, sc.insertion.depth);
    assert!((s.metrics().target_error_mm - expected).abs() < 1e-9);
}

#[test]
fn the_bevel_pushes_the_target_away_by_kelvins_displacement() {
    let mut sc = ideal_set1();
    sc.controller.kind = ControllerKind::None;
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    let k = sc.needle.curvature;
    let depth = sc.insertion.depth;
    // The target where the uncontrolled tip arrives: the push is then the largest, at the tip.
    sc.target.deflection = arc_deflection(k, depth);
    sc.target.bevel_force = 0.05;
    sc.tissue.shear_modulus = 8.0;
    sc.tissue.poisson_ratio = 0.45;
    let push = TissuePush::for_scenario(&sc).unwrap();
    let u = 0.05 * (3.0 - 1.8) / (16.0 * std::f64::consts::PI * 8e-3 * 0.55 * sc.needle.radius);
    assert!((push.shift_at_the_tip() - u).abs() < 1e-15);
    let (s, trace) = run(&sc);
    // Bevel +1 pushes the tip toward +y, so the tissue (and the target) toward −y, along
    // y_b = (0, cos θ, −sin θ).
    let theta = (k * depth).asin();
    let shift = s.target_position().y - sc.target.deflection;
    assert!(
        (shift + u * theta.cos()).abs() < 1e-6,
        "{shift} vs {}",
        -u * theta.cos()
    );
    assert!((s.metrics().target_error_mm - u * theta.cos()).abs() < 1e-6);
    // Far from the tip the target hardly moves: 1/r.
    let early = trace.ticks.iter().find(|t| t.position.z > 20.0).unwrap();
    let moved = early.target.expect("moving target").y - sc.target.deflection;
    assert!(moved.abs() < u * 0.01, "{moved}");
    // Off, nothing moves and the ticks carry no target.
    sc.target.bevel_force = 0.0;
    let (s, trace) = run(&sc);
    assert_eq!(s.target_position().y, sc.target.deflection);
    assert!(trace.ticks.iter().all(|t| t.target.is_none()));
}

#[test]
fn a_tracker_behind_the_tip_reads_the_shaft_where_the_tip_was() {
    let mut sc = ideal_set1();
    sc.controller.kind = ControllerKind::None;
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    sc.sensing.behind_tip = 8.0;
    let (_, trace) = run(&sc);
    let k = sc.needle.curvature;
    let mut checked = 0;
    for t in trace.ticks.iter().filter(|t| t.measured.is_some()) {
        let s = (k * t.position.z).asin() / k;
        let back = (s - 8.0).max(0.0);
        let expected = (1.0 - (k * back).cos()) / k;
        let got = t.measured.unwrap();
        assert!(
            (got - expected).abs() < 1e-9,
            "z {}: {got} vs {expected}",
            t.position.z
        );
        checked += 1;
    }
    assert!(checked > 1000, "{checked}");
}

#[test]
fn bad_mechanics_keys_are_refused_with_their_range() {
    let mut sc = ideal_set1();
    sc.needle.torsion.inner_diameter = 1.5;
    sc.needle.torsion.friction = -1.0;
    sc.tissue.poisson_ratio = 0.6;
    sc.target.bevel_force = f64::NAN;
    sc.sensing.behind_tip = 100.0;
    let v = scenario::violations(&sc);
    let keys: Vec<&str> = v.iter().map(|v| v.key.as_str()).collect();
    for key in [
        "needle.torsion.inner_diameter",
        "needle.torsion.friction",
        "tissue.poisson_ratio",
        "target.bevel_force",
        "sensing.behind_tip",
    ] {
        assert!(keys.contains(&key), "{key} not refused: {v:?}");
    }
    let friction = v
        .iter()
        .find(|v| v.key == "needle.torsion.friction")
        .unwrap();
    assert!(
        friction.message.contains("allowed range [0, 100]"),
        "{}",
        friction.message
    );
}
