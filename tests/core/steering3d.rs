//! Steering in 3D (`controller.kind = "sliding3d"`): in the plane it is the paper's law, off
//! it the tip reaches a target the planar law cannot, and the x channel is estimated as y is.

use needlesteer::events::{Event, Trace};
use needlesteer::plant::{NeedleModel, TrialDraw};
use needlesteer::scenario::{self, ControllerKind, RotationSpeed, Scenario};
use needlesteer::session::Session;

fn set1() -> Scenario {
    scenario::load("paper-set1").expect("bundled").scenario
}

/// The flips (time, depth, angle) of trial `index`, on the spatial model.
fn flips(sc: &Scenario, index: u64) -> (Vec<(f64, f64, f64)>, f64) {
    let draw = TrialDraw::draw(sc, 1, index);
    let mut s = Session::with_model(sc, &draw, NeedleModel::Spatial);
    let mut trace = Trace::default();
    let m = s.run_to_end(&mut trace);
    let flips = trace
        .events
        .iter()
        .filter_map(|e| match e {
            Event::FlipStarted {
                time, depth, angle, ..
            } => Some((*time, *depth, *angle)),
            _ => None,
        })
        .collect();
    (flips, m.target_error_mm)
}

#[test]
fn with_x_held_at_zero_its_flips_are_the_planar_laws() {
    // Instantaneous flips keep the tip in the plane exactly, and a noiseless x channel reads
    // that 0: −s is ±y, and every roll must be the planar law's flip, at the same tick.
    let mut planar = set1();
    planar.needle.rotation_speed = RotationSpeed::Instantaneous;
    let mut spatial = planar.clone();
    spatial.controller.kind = ControllerKind::Sliding3d;
    spatial.sensing.noise_x = Some(0.0);
    for index in 0..5 {
        let (want, e_want) = flips(&planar, index);
        let (got, e_got) = flips(&spatial, index);
        assert!(want.len() >= 2, "trial {index}: {} flips", want.len());
        assert_eq!(got, want, "trial {index}");
        assert_eq!(e_got, e_want, "trial {index}");
    }
}

#[test]
fn it_reaches_a_target_off_the_plane_that_the_planar_law_misses() {
    let mut sc = set1();
    sc.controller.kind = ControllerKind::Sliding3d;
    sc.target.lateral = 3.0;
    sc.target.deflection = 2.0;
    let mut planar = sc.clone();
    planar.controller.kind = ControllerKind::Sliding;
    let (mut sum_3d, mut sum_planar, n) = (0.0, 0.0, 40);
    for index in 0..n {
        let m = Session::simulate(&sc, 7, index);
        assert!(m.reached && m.three_d);
        sum_3d += m.target_error_mm.hypot(m.target_lateral_mm);
        let p = Session::simulate(&planar, 7, index);
        sum_planar += p.target_error_mm.hypot(p.target_lateral_mm);
    }
    let (mean_3d, mean_planar) = (sum_3d / n as f64, sum_planar / n as f64);
    // Measured: 0.15 mm against 3.0 (the planar law leaves x where the drift puts it).
    assert!(mean_3d < 0.4, "sliding3d: mean 3D error {mean_3d} mm");
    assert!(mean_planar > 2.5, "sliding: {mean_planar} mm");
}

#[test]
fn the_x_estimate_follows_the_tip_across_the_plane() {
    let mut sc = set1();
    sc.controller.kind = ControllerKind::Sliding3d;
    sc.target.lateral = 4.0;
    sc.target.deflection = 0.0;
    let mut s = Session::new(&sc, &TrialDraw::draw(&sc, 1, 0));
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    while !s.is_finished() {
        s.advance_to(s.time() + 1.0, &mut ());
        let lateral = s
            .steering()
            .lateral()
            .expect("a 3D controller has the x channel");
        if let Some(est) = lateral.last_estimate() {
            worst = worst.max((est.y - s.tip_position().x).abs());
            checked += 1;
        }
        assert_eq!(lateral.target(), 4.0);
    }
    // The fit over 5 s of readings with σ = 0.08 mm: within a few σ of the true x.
    assert!(checked > 40, "{checked} estimates");
    assert!(worst < 0.3, "x estimate off by {worst} mm");
    assert!(
        (s.tip_position().x - 4.0).abs() < 0.5,
        "{:?}",
        s.tip_position()
    );
}

#[test]
fn an_entry_pose_off_the_plane_is_drawn_per_trial() {
    let mut sc = set1();
    sc.controller.kind = ControllerKind::Sliding3d;
    sc.needle.initial_lateral = 1.0;
    sc.monte_carlo.initial_lateral_std = 0.5;
    sc.monte_carlo.initial_yaw_std = 0.01;
    sc.monte_carlo.initial_roll_std = 0.2;
    let a = TrialDraw::draw(&sc, 1, 0);
    let b = TrialDraw::draw(&sc, 1, 1);
    assert_ne!(a.initial_lateral, b.initial_lateral);
    assert_ne!(a.initial_roll, b.initial_roll);
    // The in-plane draws do not move when the 3D ones are added.
    let plain = TrialDraw::draw(&set1(), 1, 0);
    assert_eq!(
        (
            a.initial_angle,
            a.curvature_scale,
            a.tissue_seed,
            a.sensor_seed
        ),
        (
            plain.initial_angle,
            plain.curvature_scale,
            plain.tissue_seed,
            plain.sensor_seed
        )
    );
    let s = Session::new(&sc, &a);
    assert!((s.tip_position().x - a.initial_lateral).abs() < 1e-12);
    // Rolled by the error, right-handed: the bending direction is (−sin φ, cos φ).
    let y_b = s.tip_frame().y_axis;
    let phi = a.initial_roll;
    assert!(
        (y_b.x + phi.sin() * a.initial_yaw.cos()).abs() < 0.02,
        "{y_b:?}"
    );
    let m = Session::simulate(&sc, 1, 0);
    assert!(m.reached);
}

/// The mean 3D error (mm) and total roll (rad) of `n` trials of `sc`.
fn mean_error_and_roll(sc: &Scenario, n: u64) -> (f64, f64) {
    let (mut sum, mut roll) = (0.0, 0.0);
    for index in 0..n {
        let m = Session::simulate(sc, 7, index);
        assert!(m.reached && m.three_d);
        sum += m.target_error_mm.hypot(m.target_lateral_mm);
        roll += m.total_rotation_rad;
    }
    (sum / n as f64, roll / n as f64)
}

/// `sc` off the plane at (3, 2) mm with the spinning 3D baseline `kind`: its mean 3D error and
/// total roll over 20 trials (its continuous rolls are not flips), after checking that it is
/// refused at an infinite rotation speed, naming `name`.
fn spinning_baseline(kind: ControllerKind, name: &str) -> (f64, f64) {
    let mut sc = set1();
    sc.controller.kind = kind;
    sc.target.lateral = 3.0;
    sc.target.deflection = 2.0;
    let mut instant = sc.clone();
    instant.needle.rotation_speed = RotationSpeed::Instantaneous;
    let refused = needlesteer::scenario::violations(&instant);
    assert!(
        refused
            .iter()
            .any(|v| v.key == "needle.rotation_speed" && v.message.contains(name)),
        "{refused:?}"
    );
    for index in 0..3 {
        assert_eq!(Session::simulate(&sc, 7, index).rotations, 0, "{name}");
    }
    mean_error_and_roll(&sc, 20)
}

#[test]
fn the_spin_baseline_reaches_an_off_plane_target_by_spinning_all_the_way() {
    let (mean, roll) = spinning_baseline(ControllerKind::Spin3d, "spin3d");
    // Measured: 0.025 mm for 777 rad of roll (124 turns) in 120 mm.
    assert!(mean < 0.1, "spin3d: mean 3D error {mean} mm");
    assert!(roll > 500.0, "spin3d: {roll} rad of roll");
}

#[test]
fn the_duty_cycled_baseline_reaches_an_off_plane_target_in_proportion() {
    let (mean, roll) = spinning_baseline(ControllerKind::Duty3d, "duty3d");
    // Measured: 0.051 mm for 403 rad of roll in 120 mm, about half the spin's.
    assert!(mean < 0.2, "duty3d: mean 3D error {mean} mm");
    assert!((50.0..600.0).contains(&roll), "duty3d: {roll} rad of roll");
}

#[test]
fn with_a_tracker_behind_the_tip_the_shaft_is_carried_to_the_tip_by_the_ordered_bending() {
    // Set 1 with the physics, the target 5 mm off the plane: reading the shaft 8 mm behind the
    // tip, the fitted slope lags the tip's by κ·L, and aimed by it the rolls overshoot in x.
    let mut sc = scenario::load("paper-set1-physics")
        .expect("bundled")
        .scenario;
    sc.controller.kind = ControllerKind::Sliding3d;
    sc.target.lateral = 5.0;
    sc.target.deflection = 2.0;
    let (carried, _) = mean_error_and_roll(&sc, 20);
    let mut uncarried = sc.clone();
    uncarried.sensing.shaft_curvature = Some(0.0);
    let (lagging, _) = mean_error_and_roll(&uncarried, 20);
    // Measured on these 20 trials: 0.17 mm carried by the bending, 1.49 mm carried along the
    // fitted slope alone (200 trials, bench --sets 3d: 0.19 mm carried).
    assert!(carried < 0.4, "carried by the bending: {carried} mm");
    assert!(lagging > 2.0 * carried, "{lagging} mm against {carried} mm");
}
