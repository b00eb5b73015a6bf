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
    /// Beyond the paper: in the steady switching cycle (y_d constant) the tip angle swings to
    /// ±asin(s_s / (b·v)), so keeping |θ| ≤ θ* for the whole insertion, not only the first
    /// interval that eq. 21 covers, needs s_s ≤ b·v·sin θ* (mm).
    pub switching_threshold_max_cycle: f64,
    /// Speed band where eq. 11 and 20 hold for these b, c, k0, θ*: lower end, mm/s.
    pub speed_min: f64,
    /// Upper end of that band, mm/s.
    pub speed_max: f64,
}

/// The tip-angle amplitude (rad) of the steady switching cycle for threshold `s_s` (mm):
/// over a half cycle y returns to its start, so Δs = b·Δẏ = −2·b·v·sin θ_a = −2·s_s.
pub fn cycle_angle(switching_threshold: f64, b: f64, speed: f64) -> f64 {
    (switching_threshold / (b * speed)).clamp(-1.0, 1.0).asin()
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
        switching_threshold_max_cycle: input.b * input.speed * input.theta_max.sin(),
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

/// What the sliding surface leaves at the target (beyond the paper). On the surface s = 0 the
/// error decays as exp(−(c/b)·t), so over depth with the constant b·v/c mm (the depth surface:
/// b_z/c); it starts when the hold-off ends, so the error then is still
/// exp(−(depth to go)/(b·v/c)) of itself at the target. The band |s| ≤ s_s and the tracker add
/// to it; the decay is what the choice of b decides.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Residual {
    /// The error when the controller first acts (the hold-off's end), mm.
    pub initial_error_mm: f64,
    /// The depth constant of the decay, mm.
    pub depth_constant_mm: f64,
    /// Depth from the hold-off's end to the target, mm.
    pub depth_to_go_mm: f64,
    /// The share of the initial error left at the target.
    pub fraction_left: f64,
    /// The predicted residual error at the target, mm.
    pub residual_mm: f64,
    /// Half the target's radius, mm: a residual past it is warned about.
    pub bound_mm: f64,
    /// The largest b (s) whose residual stays within the bound at this speed and c (`None`:
    /// the initial error is within it already).
    pub b_max_for_bound: Option<f64>,
}

impl Residual {
    /// Whether the residual exceeds half the target's radius.
    pub fn exceeds_bound(&self) -> bool {
        self.residual_mm > self.bound_mm
    }
}

/// The residual left by a surface whose decay has the depth constant `depth_constant` mm
/// (b·v/c) from an error `initial_error` mm with `depth_to_go` mm to go, warned about past
/// `bound` mm; `per_b` converts b (s) into the depth constant (v/c).
pub fn residual(
    initial_error: f64,
    depth_constant: f64,
    depth_to_go: f64,
    bound: f64,
    per_b: f64,
) -> Residual {
    let fraction_left = (-depth_to_go.max(0.0) / depth_constant.max(1e-12)).exp();
    let e0 = initial_error.abs();
    Residual {
        initial_error_mm: e0,
        depth_constant_mm: depth_constant,
        depth_to_go_mm: depth_to_go.max(0.0),
        fraction_left,
        residual_mm: e0 * fraction_left,
        bound_mm: bound,
        b_max_for_bound: (e0 > bound && per_b > 0.0)
            .then(|| depth_to_go.max(0.0) / ((e0 / bound).ln() * per_b)),
    }
}

/// What the residual at a scenario's target depends on besides b, c, v and y_d: where the
/// controller first acts and how far the needle has bent by then.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResidualInput {
    /// Depth at which the tracker first sees the tip, mm.
    pub pre_insertion: f64,
    /// The hold-off, s.
    pub holdoff: f64,
    /// The target's depth, mm.
    pub depth: f64,
    /// The needle's nominal curvature, 1/mm, signed by its initial bevel.
    pub bending: f64,
    /// The initial tip angle, rad.
    pub initial_angle: f64,
    /// x_d for a 3D law (0 in the plane), mm.
    pub lateral: f64,
    /// The target's radius, mm.
    pub target_radius: f64,
    /// The depth surface's b_z, mm, when the controller uses it.
    pub b_depth: Option<f64>,
}

impl ResidualInput {
    /// A scenario's.
    pub fn from_scenario(sc: &Scenario) -> Self {
        let bevel = if sc.needle.initial_bevel >= 0 {
            1.0
        } else {
            -1.0
        };
        Self {
            pre_insertion: sc.needle.pre_insertion,
            holdoff: sc.controller.holdoff,
            depth: sc.insertion.depth,
            bending: bevel * sc.needle.curvature,
            initial_angle: sc.needle.initial_angle,
            lateral: if sc.controller.kind_is_3d() {
                sc.target.lateral
            } else {
                0.0
            },
            target_radius: sc.target.radius,
            b_depth: (sc.controller.surface == crate::scenario::SurfaceKind::Depth)
                .then(|| sc.controller.depth_b(sc.insertion.speed)),
        }
    }

    /// The residual with these b (s), c, speed (mm/s) and y_d (mm): the error at the hold-off's
    /// end of a needle bending from the entry with its initial bevel, in y and (3D) x, decayed
    /// over the depth still to go.
    pub fn residual(&self, b: f64, c: f64, speed: f64, target_deflection: f64) -> Residual {
        let z_h = (self.pre_insertion + speed * self.holdoff).min(self.depth);
        let y_h = self.initial_angle.tan() * z_h + 0.5 * self.bending * z_h * z_h;
        let e0 = self.lateral.hypot(y_h - target_deflection);
        let depth_constant = match self.b_depth {
            Some(bz) => bz / c,
            None => b * speed / c,
        };
        residual(
            e0,
            depth_constant,
            self.depth - z_h,
            0.5 * self.target_radius,
            speed / c,
        )
    }
}

/// The residual a scenario's surface leaves at its target ([`ResidualInput::residual`] at its
/// b, c, speed and y_d).
pub fn residual_for_scenario(sc: &Scenario) -> Residual {
    ResidualInput::from_scenario(sc).residual(
        sc.controller.b,
        sc.controller.c,
        sc.insertion.speed,
        sc.target.deflection,
    )
}

/// The θ* (rad) whose smallest b by eq. 11 (b = c·tan θ*/(k0·v)) is `b`.
pub fn theta_max_for_b(b: f64, curvature: f64, speed: f64, c: f64) -> f64 {
    (b * curvature * speed / c).atan()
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
    fn the_residual_is_the_decay_over_the_depth_to_go() {
        // b/c = 15 s at 4 mm/s: a 60 mm depth constant; 99 mm to go leave e^(−1.65) = 19 %.
        let r = residual(3.0, 60.0, 99.0, 0.5, 4.0);
        assert!((r.fraction_left - (-1.65f64).exp()).abs() < 1e-12);
        assert!((r.residual_mm - 3.0 * (-1.65f64).exp()).abs() < 1e-12);
        assert!(r.exceeds_bound());
        // The largest b leaving r/2: 3·exp(−99/(4b)) = 0.5.
        let b = r.b_max_for_bound.expect("a bound");
        assert!((3.0 * (-99.0 / (4.0 * b)).exp() - 0.5).abs() < 1e-9, "{b}");
        assert_eq!(residual(0.3, 60.0, 99.0, 0.5, 4.0).b_max_for_bound, None);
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
