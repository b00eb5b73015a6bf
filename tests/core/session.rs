//! Session-level checks of the simulation core: exact arcs, target crossing, the planar reduction
//! of the spatial model, determinism, sensing faults.

use needlesteer::events::{Event, Trace, WarningKind};
use needlesteer::kinematics::PlanarTip;
use needlesteer::plant::{NeedleModel, TrialDraw};
use needlesteer::scenario::{
    self, ControllerKind, DerivativeKind, RotationDirection, RotationSpeed, Scenario, SpeedStep,
};
use needlesteer::session::Session;

fn paper_set1() -> Scenario {
    scenario::load("paper-set1")
        .expect("bundled scenario")
        .scenario
}

/// Set 1 without any randomness: no noise, exact derivative, nominal draws.
fn ideal(mut sc: Scenario) -> Scenario {
    sc.sensing.noise = 0.0;
    sc.sensing.derivative = DerivativeKind::Exact;
    sc.monte_carlo.initial_angle_std = 0.0;
    sc.monte_carlo.curvature_std = 0.0;
    sc.tissue.variation_std = 0.0;
    sc
}

fn run_trace(
    sc: &Scenario,
    draw: &TrialDraw,
    model: NeedleModel,
) -> (Trace, needlesteer::session::TrialMetrics) {
    let mut trace = Trace::default();
    let mut s = Session::with_model(sc, draw, model);
    let m = s.run_to_end(&mut trace);
    (trace, m)
}

#[test]
fn run_stops_exactly_at_the_target_depth() {
    let sc = paper_set1();
    let mut trace = Trace::default();
    let mut s = Session::new(&sc, &TrialDraw::draw(&sc, 3, 0));
    let m = s.run_to_end(&mut trace);
    assert!(m.reached);
    assert!(
        (s.tip_position().z - sc.insertion.depth).abs() < 1e-9,
        "{}",
        s.tip_position().z
    );
    match trace.events.last() {
        Some(Event::TargetReached { depth, error, .. }) => {
            assert!((depth - 120.0).abs() < 1e-9);
            assert_eq!(*error, m.target_error_mm);
        }
        other => panic!("last event {other:?}"),
    }
    // No tick beyond the target depth.
    assert!(trace.ticks.iter().all(|t| t.position.z <= 120.0 + 1e-9));
}

#[test]
fn uncontrolled_needle_follows_the_closed_form_arc() {
    let mut sc = ideal(paper_set1());
    sc.controller.kind = ControllerKind::None;
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    let draw = TrialDraw::draw(&sc, 1, 0);
    let (trace, m) = run_trace(&sc, &draw, NeedleModel::Planar);
    let k = sc.needle.curvature;
    // Eq. 13–14 from θ0 = 0 at the depth z: sin θ = k z, y = (1 − cos θ)/k.
    let theta = (k * 120.0f64).asin();
    let y = (1.0 - theta.cos()) / k;
    assert!(
        (m.target_error_mm - y).abs() < 1e-9,
        "{} vs {y}",
        m.target_error_mm
    );
    for t in &trace.ticks {
        let th = (k * t.position.z).asin();
        assert!((t.position.y - (1.0 - th.cos()) / k).abs() < 1e-9);
    }
}

#[test]
fn flipping_path_matches_fine_numerical_integration_of_eq_1_to_3() {
    let mut sc = ideal(paper_set1());
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    let draw = TrialDraw::draw(&sc, 1, 0);
    let (trace, m) = run_trace(&sc, &draw, NeedleModel::Planar);
    assert!(m.rotations >= 2);
    let flips: Vec<f64> = trace
        .events
        .iter()
        .filter_map(|e| match e {
            Event::FlipStarted { time, .. } => Some(*time),
            _ => None,
        })
        .collect();
    // RK4 on (z, y, θ) with the same flip times and speed, tiny steps.
    let (v, k0) = (sc.insertion.speed, sc.needle.curvature);
    let f = |th: f64, k: f64| (v * th.cos(), v * th.sin(), k * v);
    let (mut z, mut y, mut th, mut t) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let h: f64 = 1e-3;
    let mut k = k0;
    let mut next_flip = 0;
    while t < m.duration_s - 1e-12 {
        let mut step = h.min(m.duration_s - t);
        if next_flip < flips.len() && t + step > flips[next_flip] {
            step = flips[next_flip] - t;
        }
        let (a1, b1, c1) = f(th, k);
        let (a2, b2, c2) = f(th + 0.5 * step * c1, k);
        let (a3, b3, c3) = f(th + 0.5 * step * c2, k);
        let (a4, b4, c4) = f(th + step * c3, k);
        z += step / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        y += step / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        th += step / 6.0 * (c1 + 2.0 * c2 + 2.0 * c3 + c4);
        t += step;
        if next_flip < flips.len() && (t - flips[next_flip]).abs() < 1e-12 {
            k = -k;
            next_flip += 1;
        }
    }
    assert!((z - 120.0).abs() < 1e-8, "z {z}");
    assert!(
        (y - m.target_error_mm).abs() < 1e-8,
        "rk4 {y} vs exact {}",
        m.target_error_mm
    );
    let mut tip = PlanarTip::new(0.0, 0.0, 0.0);
    tip.advance(k0, 1.0);
    assert!(tip.z > 0.0);
}

#[test]
fn spatial_model_with_instantaneous_flips_reduces_exactly_to_planar() {
    let mut sc = paper_set1();
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    let draw = TrialDraw::draw(&sc, 11, 4);
    let (tp, mp) = run_trace(&sc, &draw, NeedleModel::Planar);
    let (ts, ms) = run_trace(&sc, &draw, NeedleModel::Spatial);
    assert_eq!(mp.rotations, ms.rotations);
    assert_eq!(mp.flip_depths_mm.len(), ms.flip_depths_mm.len());
    for (a, b) in mp.flip_depths_mm.iter().zip(&ms.flip_depths_mm) {
        assert!((a - b).abs() < 1e-9);
    }
    assert!((mp.target_error_mm - ms.target_error_mm).abs() < 1e-9);
    assert_eq!(ms.max_lateral_mm, 0.0);
    assert_eq!(tp.ticks.len(), ts.ticks.len());
    for (a, b) in tp.ticks.iter().zip(&ts.ticks) {
        assert!((a.position - b.position).length() < 1e-9);
    }
}

#[test]
fn finite_rotation_drifts_out_of_plane_and_direction_policy_matters() {
    let mut sc = ideal(paper_set1());
    sc.needle.rotation_speed = RotationSpeed::Finite(std::f64::consts::PI); // 1 s per flip
    sc.controller.switching_threshold = 0.5;
    let draw = TrialDraw::draw(&sc, 1, 0);
    let mut run = |dir| {
        sc.needle.rotation_direction = dir;
        let mut s = Session::new(&sc, &draw);
        let m = s.run_to_end(&mut ());
        (m, s.roll())
    };
    let (same, same_roll) = run(RotationDirection::Same);
    let (alt, alt_roll) = run(RotationDirection::Alternate);
    let (bal, bal_roll) = run(RotationDirection::Balanced);
    assert!(same.rotations >= 4, "{}", same.rotations);
    // Every policy drifts during a flip; alternating sweeps the same side each time and
    // accumulates, same-way and balanced cancel pairwise.
    assert!(alt.max_lateral_mm > 0.05, "{}", alt.max_lateral_mm);
    assert!(
        same.max_lateral_mm < alt.max_lateral_mm,
        "{} vs {}",
        same.max_lateral_mm,
        alt.max_lateral_mm
    );
    assert!(
        bal.max_lateral_mm < alt.max_lateral_mm,
        "{} vs {}",
        bal.max_lateral_mm,
        alt.max_lateral_mm
    );
    // Cable wind-up: same-way winds up half a turn per flip; the others stay within one turn.
    let pi = std::f64::consts::PI;
    assert!((same_roll - pi * same.rotations as f64).abs() < 1e-6);
    assert!(
        alt_roll.abs() <= pi + 1e-9 && bal_roll.abs() <= 2.0 * pi + 1e-9,
        "{alt_roll} {bal_roll}"
    );
    // Faster rotation converges to the planar result.
    sc.needle.rotation_speed = RotationSpeed::Finite(1e5);
    let fast = Session::new(&sc, &draw).run_to_end(&mut ());
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    let planar = Session::new(&sc, &draw).run_to_end(&mut ());
    assert_eq!(fast.rotations, planar.rotations);
    assert!((fast.target_error_mm - planar.target_error_mm).abs() < 1e-3);
}

#[test]
fn same_seed_is_bit_identical_whatever_the_thread_count() {
    let sc = paper_set1();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| needlesteer::montecarlo::simulate_trials(&sc, 42, 300, |_| {}))
    };
    let one = run(1);
    let four = run(4);
    assert_eq!(one, four);
    let other_seed = needlesteer::montecarlo::simulate_trials(&sc, 43, 300, |_| {});
    assert_ne!(one, other_seed);
}

#[test]
fn dropouts_and_non_finite_readings_never_reach_the_controller() {
    let mut sc = paper_set1();
    sc.sensing.dropout = 0.3;
    let mut trace = Trace::default();
    let m = Session::new(&sc, &TrialDraw::draw(&sc, 5, 0)).run_to_end(&mut trace);
    let dropouts = trace
        .events
        .iter()
        .filter(|e| matches!(e, Event::Dropout { .. }))
        .count();
    assert_eq!(dropouts as u32, m.dropouts);
    assert!(m.dropouts > 200, "{}", m.dropouts);
    assert!(m.reached);
    // A NaN reading: recorded as non-finite, the mode is kept.
    let mut s = Session::new(&sc, &TrialDraw::draw(&sc, 5, 0));
    s.step(20.0, 2.0, &mut ());
    let bevel = s.bevel();
    let flips = s.flips();
    let mut trace = Trace::default();
    s.deliver_reading(Some(f64::NAN), &mut trace);
    assert!(matches!(
        trace.events.first(),
        Some(Event::Dropout {
            non_finite: true,
            ..
        })
    ));
    assert_eq!(trace.ticks.last().and_then(|t| t.measured), None);
    assert_eq!((s.bevel(), s.flips()), (bevel, flips));
}

#[test]
fn flip_budget_is_enforced_with_one_warning() {
    let mut sc = paper_set1();
    sc.controller.kind = ControllerKind::BangBang;
    sc.controller.max_rotations = 3;
    let mut trace = Trace::default();
    let m = Session::new(&sc, &TrialDraw::draw(&sc, 1, 0)).run_to_end(&mut trace);
    assert_eq!(m.rotations, 3);
    let warnings = trace
        .events
        .iter()
        .filter(|e| {
            matches!(
                e,
                Event::Warning {
                    kind: WarningKind::BudgetSpent,
                    ..
                }
            )
        })
        .count();
    assert_eq!(warnings, 1);
}

#[test]
fn latency_delays_the_decisions() {
    let mut sc = ideal(paper_set1());
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    // No hold-off, so the first flip is decided by s reaching s_s, not by the hold-off ending.
    sc.controller.holdoff = 0.0;
    let draw = TrialDraw::draw(&sc, 1, 0);
    let base = Session::new(&sc, &draw).run_to_end(&mut ());
    sc.sensing.latency = 0.5;
    let late = Session::new(&sc, &draw).run_to_end(&mut ());
    assert!(
        late.flip_depths_mm[0] > base.flip_depths_mm[0] + 0.5,
        "{:?} vs {:?}",
        late.flip_depths_mm,
        base.flip_depths_mm
    );
}

#[test]
fn speed_schedule_and_clinician_steps_agree() {
    let mut sc = ideal(paper_set1());
    sc.insertion.schedule = vec![
        SpeedStep {
            at: 10.0,
            speed: 4.0,
        },
        SpeedStep {
            at: 20.0,
            speed: 0.0,
        },
        SpeedStep {
            at: 25.0,
            speed: 2.0,
        },
    ];
    let draw = TrialDraw::draw(&sc, 1, 0);
    let scheduled = Session::new(&sc, &draw).run_to_end(&mut ());
    // The same speeds commanded step by step (as the app does, at 60 Hz).
    let mut s = Session::new(&sc, &draw);
    let dt = 1.0 / 64.0;
    while !s.is_finished() {
        let t = s.time();
        s.step(dt, sc.scheduled_speed(t), &mut ());
    }
    let stepped = s.metrics();
    assert_eq!(stepped.rotations, scheduled.rotations);
    assert!((stepped.target_error_mm - scheduled.target_error_mm).abs() < 1e-9);
    assert!((stepped.duration_s - scheduled.duration_s).abs() < 1e-9);
}

#[test]
fn fast_path_gives_bit_identical_results_to_the_general_path() {
    // `()` wants no ticks, so Monte Carlo runs take the fast path; a Trace forces the general
    // loop. Both must agree to the last bit, with and without sensing faults; in 3D for each
    // controller (the sliding law has a tight loop of its own, the baselines the generic one).
    let load = |name: &str| scenario::load(name).unwrap().scenario;
    let mut cases: Vec<(String, Scenario)> = [
        "paper-set1",
        "paper-set3",
        "paper-set6",
        "clinician-varying-speed",
        "steer-3d",
    ]
    .into_iter()
    .map(|name| (name.to_string(), load(name)))
    .collect();
    for kind in [ControllerKind::Spin3d, ControllerKind::Duty3d] {
        let mut sc = load("steer-3d");
        sc.controller.kind = kind;
        cases.push((format!("steer-3d {kind:?}"), sc));
    }
    for name in ["paper-set1", "steer-3d"] {
        let mut sc = load(name);
        sc.controller.law = scenario::SteeringLaw::Arrival;
        cases.push((format!("{name} arrival law"), sc));
    }
    for (name, mut sc) in cases {
        for (dropout, outliers, gate) in [(0.0, 0.0, 0.0), (0.1, 0.02, 1.0)] {
            sc.sensing.dropout = dropout;
            sc.sensing.outlier_rate = outliers;
            sc.sensing.outlier_gate = gate;
            for trial in 0..5 {
                let draw = TrialDraw::draw(&sc, 9, trial);
                let fast = Session::new(&sc, &draw).run_to_end(&mut ());
                let general = Session::new(&sc, &draw).run_to_end(&mut Trace::default());
                assert_eq!(fast, general, "{name} trial {trial} dropout {dropout}");
            }
        }
    }
}

#[test]
fn fast_path_leaves_the_general_paths_state_at_every_stop() {
    // Stopping inside the hold-off (window still filling: the fast path skips the solves and
    // makes the last one at its exit), just after it, and later: the estimate, the decision,
    // the reading and the pose must be the general loop's, bit for bit.
    for name in ["paper-set1", "paper-set6", "steer-3d"] {
        let mut sc = scenario::load(name).unwrap().scenario;
        for holdoff in [sc.controller.holdoff, 2.0, 0.0] {
            sc.controller.holdoff = holdoff;
            let draw = TrialDraw::draw(&sc, 3, 1);
            let mut fast = Session::new(&sc, &draw);
            let mut general = Session::new(&sc, &draw);
            let mut trace = Trace::default();
            for stop in [2.6, 4.0, 5.55, 7.0, 9.8, 10.45, 11.0, 30.0, 45.3] {
                fast.advance_to(stop, &mut ());
                general.advance_to(stop, &mut trace);
                let at = format!("{name} holdoff {holdoff} stop {stop}");
                assert_eq!(fast.last_estimate(), general.last_estimate(), "{at}");
                assert_eq!(fast.last_decision(), general.last_decision(), "{at}");
                assert_eq!(fast.last_measured(), general.last_measured(), "{at}");
                assert_eq!(fast.time(), general.time(), "{at}");
                assert_eq!(fast.metrics(), general.metrics(), "{at}");
                assert_eq!(fast.roll(), general.roll(), "{at}");
                let x = |s: &Session| {
                    s.steering()
                        .lateral()
                        .map(|l| (l.last_estimate(), l.last_measured()))
                };
                assert_eq!(x(&fast), x(&general), "{at}");
            }
            assert!(fast.last_estimate().is_some());
        }
    }
}

#[test]
fn stepping_tick_by_tick_equals_run() {
    let sc = paper_set1();
    let draw = TrialDraw::draw(&sc, sc.monte_carlo.seed, 0);
    let mut whole = Trace::default();
    let m1 = Session::new(&sc, &draw).run_to_end(&mut whole);
    let mut stepped = Trace::default();
    let mut s = Session::new(&sc, &draw);
    let period = s.sensor_period();
    while !s.is_finished() {
        let mut k = (s.time() / period).floor() as u64;
        while k as f64 * period <= s.time() {
            k += 1;
        }
        s.advance_to(k as f64 * period, &mut stepped);
    }
    let m2 = s.metrics();
    let count = |t: &Trace| t.ticks.iter().filter(|t| t.surface.is_some()).count();
    assert_eq!(count(&whole), count(&stepped));
    assert_eq!(whole.ticks.len(), stepped.ticks.len());
    assert_eq!(m1, m2);
}

#[test]
fn a_session_through_the_run_interface_gives_simulate_bit_for_bit() {
    use needlesteer::insertion::{self, Insertion};
    for name in ["paper-set1", "paper-set1-physics", "teaching"] {
        let sc = needlesteer::scenario::load(name).expect("bundled").scenario;
        for trial in 0..3 {
            let mut session = Session::new(&sc, &TrialDraw::draw(&sc, 7, trial));
            let mut trace = Trace::default();
            insertion::run_to_end(&mut session, &mut trace).expect("it advances");
            assert!(Insertion::is_finished(&session));
            let through = Insertion::metrics(&session, &trace.events);
            let direct = Session::simulate(&sc, 7, trial);
            assert_eq!(
                format!("{through:?}"),
                format!("{direct:?}"),
                "{name} trial {trial}"
            );
        }
    }
}
