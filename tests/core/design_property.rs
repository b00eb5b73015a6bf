//! Property test of the paper's stability analysis in the ideal model (true curvature = k0,
//! exact derivative, no noise, instantaneous flips, homogeneous tissue, θ(0) = 0).

use needlesteer::design::{DesignInput, design};
use needlesteer::events::{Event, Trace};
use needlesteer::plant::TrialDraw;
use needlesteer::scenario::{self, DerivativeKind, RotationSpeed};
use needlesteer::session::Session;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    /// Parameters satisfying eq. 11, 20 and 21: |θ| stays within θ* until the first flip (the
    /// interval eq. 21 is derived for) and the error converges into the switching band.
    /// (After the first flip the paper's analysis gives no angle bound; see
    /// `steady_cycle_angle_matches_the_formula` for what the angle does then.)
    #[test]
    fn eq_11_20_21_keep_the_angle_and_the_error_bounded(
        theta_max in 0.02f64..0.08,
        k0 in 0.0008f64..0.003,
        v in 1.0f64..5.0,
        margin in 1.02f64..1.6,
        threshold_fraction in 0.2f64..0.95,
        yd in -1.5f64..1.5,
    ) {
        let c = 1.0;
        let b = margin * c * theta_max.tan() / (k0 * v);
        let input = DesignInput { theta_max, curvature: k0, speed: v, b, c, target_deflection: yd, initial_deflection: 0.0 };
        let report = design(input);
        prop_assume!(report.eq11_holds && report.eq20_holds && report.switching_threshold_max > 0.05);
        let s_s = threshold_fraction * report.switching_threshold_max;

        let mut sc = scenario::load("paper-set1").unwrap().scenario;
        sc.needle.curvature = k0;
        sc.needle.rotation_speed = RotationSpeed::Instantaneous;
        sc.needle.pre_insertion = 0.0;
        sc.insertion.speed = v;
        sc.insertion.depth = 200.0;
        sc.target.deflection = yd;
        sc.controller.b = b;
        sc.controller.c = c;
        sc.controller.switching_threshold = s_s;
        sc.controller.holdoff = 0.0;
        sc.controller.max_rotations = 1000;
        sc.sensing.noise = 0.0;
        sc.sensing.derivative = DerivativeKind::Exact;
        sc.design.theta_max = theta_max;
        sc.design.curvature_estimate = k0;
        sc.monte_carlo.initial_angle_std = 0.0;
        sc.monte_carlo.curvature_std = 0.0;
        // Start with the bevel that s(0) = c·e(0) selects (Table I's rule at t = 0).
        sc.needle.initial_bevel = if c * (0.0 - yd) > 0.0 { -1 } else { 1 };

        let mut trace = Trace::default();
        let m = Session::new(&sc, &TrialDraw::draw(&sc, 1, 0)).run_to_end(&mut trace);
        prop_assert!(m.reached);
        // One tracker period of overshoot at most: the flip happens at the next tick.
        let tick_slack = k0 * v / sc.sensing.rate;
        let first_flip = trace.events.iter().find_map(|e| match e { Event::FlipStarted { time, .. } => Some(*time), _ => None });
        let before: f64 = trace.ticks.iter().filter(|t| first_flip.is_none_or(|f| t.time <= f)).map(|t| t.theta.abs()).fold(0.0, f64::max);
        prop_assert!(before <= theta_max + tick_slack, "first interval |θ| {before} > θ* {theta_max}");
        // Convergence: in the last quarter of the run |e| stays within the band |s| ≤ s_s allows,
        // |e| ≤ (s_s + b·v·sin θ_a)/c ≤ 2 s_s / c (plus the sampling slack).
        let late: f64 = trace.ticks.iter().filter(|t| t.position.z > 150.0).map(|t| t.error.unwrap_or(0.0).abs()).fold(0.0, f64::max);
        prop_assert!(late <= 2.0 * s_s / c + 0.05, "late |e| {late} vs band {}", 2.0 * s_s / c);
        prop_assert!(m.target_error_mm.abs() <= 2.0 * s_s / c + 0.05);
    }
}

/// Beyond the paper: in the steady switching cycle the tip angle swings to ±asin(s_s/(b·v)),
/// which exceeds θ* when s_s > b·v·sin θ* (paper set 1: asin(1/30) = 0.0333 > 0.03).
#[test]
fn steady_cycle_angle_matches_the_formula() {
    let mut sc = scenario::load("paper-set1").unwrap().scenario;
    sc.needle.curvature = 1e-3;
    sc.needle.rotation_speed = RotationSpeed::Instantaneous;
    sc.insertion.depth = 600.0;
    sc.controller.max_rotations = 1000;
    sc.sensing.noise = 0.0;
    sc.sensing.derivative = DerivativeKind::Exact;
    sc.monte_carlo.initial_angle_std = 0.0;
    sc.monte_carlo.curvature_std = 0.0;
    let mut trace = Trace::default();
    Session::new(&sc, &TrialDraw::draw(&sc, 1, 0)).run_to_end(&mut trace);
    let late = trace
        .ticks
        .iter()
        .filter(|t| t.position.z > 300.0)
        .map(|t| t.theta.abs())
        .fold(0.0, f64::max);
    let predicted = needlesteer::design::cycle_angle(1.0, 15.0, 2.0);
    assert!(
        (late / predicted - 1.0).abs() < 0.03,
        "late |θ| {late} vs asin(s_s/(b v)) = {predicted}"
    );
    assert!(late > sc.design.theta_max);
}
