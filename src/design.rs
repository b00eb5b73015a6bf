//! Parameter design from the paper's stability analysis (eq. 11, 20, 21).
//!
//! Units: θ* rad, k0 1/mm, v mm/s, b s, c dimensionless, y mm, s_s mm.

use serde::{Deserialize, Serialize};

use crate::scenario::Scenario;

/// Inputs of the design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DesignInput {
    /// θ*, the largest allowed tip angle, rad (0 < θ* < π/4).
    pub theta_max: f64,
    /// Conservative curvature estimate k0, 1/mm.
    pub curvature: f64,
    /// Insertion speed v, mm/s.
    pub speed: f64,
    /// b, s.
    pub b: f64,
    /// c.
    pub c: f64,
    /// Desired deflection y_d, mm.
    pub target_deflection: f64,
    /// Initial deflection y(0), mm.
    pub initial_deflection: f64,
}

/// How a bound is met.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The inequality holds strictly.
    Holds,
    /// It fails by less than 0.1 % (e.g. the paper's choice b = θ*·c/(k0 v), which satisfies the
    /// small-angle form ratio ≥ θ* but not ratio > tan θ*).
    Marginal,
    /// It fails.
    Violated,
}

/// The design report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DesignReport {
    /// The inputs.
    pub input: DesignInput,
    /// b·k0·v / c.
    pub ratio: f64,
    /// tan θ*.
    pub tan_theta_max: f64,
    /// Eq. 11: ratio > tan θ* (strict).
    pub eq11_holds: bool,
    /// Eq. 11 verdict, allowing the 0.1 % small-angle margin.
    pub eq11: Verdict,
    /// Eq. 20: ratio < 1.
    pub eq20_holds: bool,
    /// s(0) = c·e(0) = c·(y(0) − y_d), mm.
    pub initial_surface: f64,
    /// Eq. 21 bound: s_s ≤ this (mm). Negative means no s_s keeps |θ| ≤ θ*: |s(0)| is too large.
    pub switching_threshold_max: f64,
    /// Speed band where eq. 11 and 20 hold for these b, c, k0, θ*: lower end, mm/s.
    pub speed_min: f64,
    /// Upper end of that band, mm/s.
    pub speed_max: f64,
}

/// Eq. 21's right-hand side minus s(0) taken sign-aware: the largest change of s over a
/// switching interval that starts at θ = 0 and ends at |θ| = θ* is
/// `D = (c/k0)(1 − cos θ*) + b v sin θ*`; s starts at s(0) and must meet the threshold on the
/// side it is driven to before |θ| reaches θ*, so `s_s ≤ D − |s(0)|`.
pub fn switching_threshold_bound(input: &DesignInput) -> f64 {
    let DesignInput {
        theta_max,
        curvature,
        speed,
        b,
        c,
        ..
    } = *input;
    let (sin_t, cos_t) = theta_max.sin_cos();
    // m1 = −c/k, m2 = b v for θ(t0) = 0 (eq. 16, 17), taken for the mode s(0) selects.
    let swing = (c / curvature) * (1.0 - cos_t) + b * speed * sin_t;
    let s0 = c * (input.initial_deflection - input.target_deflection);
    swing - s0.abs()
}

/// The full design report for these inputs.
pub fn design(input: DesignInput) -> DesignReport {
    let ratio = input.b * input.curvature * input.speed / input.c;
    let tan_t = input.theta_max.tan();
    let eq11_holds = ratio > tan_t;
    let eq11 = if eq11_holds {
        Verdict::Holds
    } else if ratio >= tan_t * (1.0 - 1e-3) {
        Verdict::Marginal
    } else {
        Verdict::Violated
    };
    let per_speed = input.b * input.curvature / input.c;
    DesignReport {
        input,
        ratio,
        tan_theta_max: tan_t,
        eq11_holds,
        eq11,
        eq20_holds: ratio < 1.0,
        initial_surface: input.c * (input.initial_deflection - input.target_deflection),
        switching_threshold_max: switching_threshold_bound(&input),
        speed_min: tan_t / per_speed,
        speed_max: 1.0 / per_speed,
    }
}

/// Suggested parameters for a chosen θ*.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Suggestion {
    /// b, s.
    pub b: f64,
    /// c.
    pub c: f64,
    /// s_s, mm.
    pub switching_threshold: f64,
    /// The eq. 21 bound for this b and c, mm.
    pub switching_threshold_max: f64,
}

/// Suggest (b, c, s_s) for θ*: c = 1, the smallest b with 2 % margin over eq. 11 (the fastest
/// error dynamics the bound allows, as the paper recommends), capped below eq. 20, and s_s at
/// 75 % of the eq. 21 bound (the paper picked 1.0 of 1.34). `None` if no b satisfies both.
pub fn suggest(
    theta_max: f64,
    curvature: f64,
    speed: f64,
    target_deflection: f64,
    initial_deflection: f64,
) -> Option<Suggestion> {
    let c = 1.0;
    let b_min = c * theta_max.tan() / (curvature * speed);
    let b_max = c / (curvature * speed);
    let b = (b_min * 1.02).min(0.5 * (b_min + b_max));
    if !(b > b_min && b < b_max) {
        return None;
    }
    let bound = switching_threshold_bound(&DesignInput {
        theta_max,
        curvature,
        speed,
        b,
        c,
        target_deflection,
        initial_deflection,
    });
    (bound > 0.0).then_some(Suggestion {
        b,
        c,
        switching_threshold: 0.75 * bound,
        switching_threshold_max: bound,
    })
}

impl DesignInput {
    /// The design inputs of a scenario (its `[design]` k0 and θ*, nominal speed, b, c, y_d, y(0) = 0).
    pub fn from_scenario(sc: &Scenario) -> Self {
        Self {
            theta_max: sc.design.theta_max,
            curvature: sc.design.curvature_estimate,
            speed: sc.insertion.speed,
            b: sc.controller.b,
            c: sc.controller.c,
            target_deflection: sc.target.deflection,
            initial_deflection: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper(theta_max: f64, b: f64, yd: f64) -> DesignInput {
        DesignInput {
            theta_max,
            curvature: 1e-3,
            speed: 2.0,
            b,
            c: 1.0,
            target_deflection: yd,
            initial_deflection: 0.0,
        }
    }

    #[test]
    fn paper_bound_1_34() {
        let r = design(paper(0.03, 15.0, 0.0));
        // The paper quotes s_s < 1.34; the exact value is 1.3498 (the paper truncates).
        assert!(
            (r.switching_threshold_max - 1.3498).abs() < 1e-4,
            "{}",
            r.switching_threshold_max
        );
        assert_eq!((r.switching_threshold_max * 100.0).floor() / 100.0, 1.34);
    }

    #[test]
    fn paper_bound_1_74() {
        let r = design(paper(0.05, 25.0, -2.0));
        assert!(
            (r.switching_threshold_max - 1.7487).abs() < 1e-4,
            "{}",
            r.switching_threshold_max
        );
        assert_eq!((r.switching_threshold_max * 100.0).floor() / 100.0, 1.74);
    }

    #[test]
    fn paper_choice_is_marginal_for_eq_11() {
        let r = design(paper(0.03, 15.0, 0.0));
        assert!((r.ratio - 0.03).abs() < 1e-12);
        assert!(!r.eq11_holds);
        assert_eq!(r.eq11, Verdict::Marginal);
        assert!(r.eq20_holds);
        assert!((r.speed_min - 0.03f64.tan() / 0.015).abs() < 1e-12);
        assert!((r.speed_max - 1.0 / 0.015).abs() < 1e-9);
    }

    #[test]
    fn clear_violation_is_flagged() {
        let r = design(paper(0.03, 5.0, 0.0));
        assert_eq!(r.eq11, Verdict::Violated);
        let r = design(paper(0.03, 600.0, 0.0));
        assert!(!r.eq20_holds);
    }

    #[test]
    fn suggestion_satisfies_all_bounds() {
        let s = suggest(0.03, 1e-3, 2.0, 0.0, 0.0).unwrap();
        let r = design(DesignInput {
            b: s.b,
            c: s.c,
            ..paper(0.03, 0.0, 0.0)
        });
        assert!(r.eq11_holds && r.eq20_holds);
        assert!(s.switching_threshold < r.switching_threshold_max);
    }
}
