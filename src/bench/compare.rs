//! `bench --compare`: every controller kind on the SAME trials of one scenario (same master seed,
//! same trial indices, hence the same initial angle, curvature scale, tissue variation and
//! tracker noise), side by side: targeting error, rotations and total rotation angle.

use serde::Serialize;

use crate::montecarlo::simulate_trials;
use crate::scenario::{
    ControllerKind, RotationSpeed, Scenario, SteeringLaw, SurfaceKind, violations,
};
use crate::stats::TrialStats;

/// Rotation speed used for duty cycling when the scenario flips instantaneously, rad/s (5π,
/// the paper's rotation speed).
pub const DUTY_CYCLE_FALLBACK_RATE: f64 = 5.0 * std::f64::consts::PI;

/// The controllers compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Never rotate.
    None,
    /// Flip on every sign change of s.
    BangBang,
    /// Flip when |e| exceeds controller.deflection_threshold.
    Threshold,
    /// Duty-cycled spinning (eq. 22–23) for controller.duty_cycle_curvature.
    DutyCycle,
    /// The paper's controller, s = b·ė + c·e.
    SlidingTime,
    /// The sliding controller on the depth surface s = b_z·de/dz + c·e.
    SlidingDepth,
    /// The sliding law in 3D (s in the transverse plane, rolls of any angle).
    Sliding3d,
    /// The 3D spin baseline after Rucker et al. 2013.
    Spin3d,
    /// The 3D duty-cycled proportional baseline after Minhas et al. 2007.
    Duty3d,
    /// The sliding controller's flips decided by the arrival law (`controller.law =
    /// "arrival"`): the predicted landing, not the surface.
    Arrival,
    /// The 3D sliding controller's rolls decided by the arrival law.
    Arrival3d,
}

impl Variant {
    /// All variants, in table order.
    pub const ALL: [Variant; 11] = [
        Variant::None,
        Variant::BangBang,
        Variant::Threshold,
        Variant::DutyCycle,
        Variant::SlidingTime,
        Variant::SlidingDepth,
        Variant::Sliding3d,
        Variant::Spin3d,
        Variant::Duty3d,
        Variant::Arrival,
        Variant::Arrival3d,
    ];

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Variant::None => "none",
            Variant::BangBang => "bang-bang",
            Variant::Threshold => "threshold",
            Variant::DutyCycle => "duty-cycle",
            Variant::SlidingTime => "sliding (time-based)",
            Variant::SlidingDepth => "sliding (depth-based)",
            Variant::Sliding3d => "sliding3d",
            Variant::Spin3d => "spin3d (Rucker-style spin)",
            Variant::Duty3d => "duty3d (duty-cycled, proportional)",
            Variant::Arrival => "arrival (flips to the predicted landing)",
            Variant::Arrival3d => "arrival3d (rolls to the predicted landing)",
        }
    }
}

/// How the flip budget (controller.max_rotations) is treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BudgetPolicy {
    /// No budget for any controller: each shows its natural number of rotations (duty cycling
    /// is never limited by the budget, so this is the only like-for-like choice); the table
    /// reports how many trials would have overrun the scenario's budget.
    Unlimited,
    /// Keep the scenario's budget for the flip controllers (duty-cycle spins are not limited).
    Scenario,
}

/// One controller's row.
#[derive(Debug, Clone, Serialize)]
pub struct CompareRow {
    /// Which controller.
    pub variant: Variant,
    /// Display name.
    pub controller: &'static str,
    /// Statistics over the trials.
    #[serde(flatten)]
    pub stats: TrialStats,
    /// Fraction of trials with more rotations than the scenario's controller.max_rotations.
    pub over_budget_fraction: f64,
    /// Per-trial |targeting error|, mm (for paired comparisons and figures).
    #[serde(skip)]
    pub targeting_errors_mm: Vec<f64>,
}

/// The comparison.
#[derive(Debug, Clone, Serialize)]
pub struct CompareResult {
    /// Scenario title.
    pub scenario_name: String,
    /// Trials per controller.
    pub trials: u64,
    /// Master seed.
    pub seed: u64,
    /// The budget policy.
    pub budget: BudgetPolicy,
    /// The budget policy in words.
    pub budget_note: String,
    /// Rows in [`Variant::ALL`] order.
    pub rows: Vec<CompareRow>,
    /// Whether the depth-based surface beat the time-based one, in words.
    pub depth_vs_time: Option<String>,
    /// Fraction of trials in which the depth-based surface had the smaller |targeting error|.
    pub depth_better_fraction: f64,
    /// Adjustments made to the scenario for some controllers.
    pub notes: Vec<String>,
}

/// The scenario `base` with its controller replaced by `variant`; notes say what was adjusted.
pub fn variant_scenario(
    base: &Scenario,
    variant: Variant,
    budget: BudgetPolicy,
    notes: &mut Vec<String>,
) -> Scenario {
    let mut sc = base.clone();
    let ctl = &mut sc.controller;
    if budget == BudgetPolicy::Unlimited {
        ctl.max_rotations = u32::MAX;
    }
    // The paper's law unless the row is the arrival law's.
    ctl.law = SteeringLaw::Paper;
    match variant {
        Variant::None => ctl.kind = ControllerKind::None,
        Variant::BangBang => ctl.kind = ControllerKind::BangBang,
        Variant::Threshold => ctl.kind = ControllerKind::Threshold,
        Variant::DutyCycle => {
            ctl.kind = ControllerKind::DutyCycle;
            spin_at_a_finite_rate(&mut sc, "duty cycling", "the duty-cycle row", notes);
            let k = sc.needle.curvature;
            if sc.controller.duty_cycle_curvature.abs() > k {
                sc.controller.duty_cycle_curvature =
                    sc.controller.duty_cycle_curvature.clamp(-k, k);
                notes.push(format!(
                    "controller.duty_cycle_curvature clamped to ±needle.curvature = {k} 1/mm."
                ));
            }
        }
        Variant::SlidingTime => {
            ctl.kind = ControllerKind::Sliding;
            ctl.surface = SurfaceKind::Time;
        }
        Variant::SlidingDepth => {
            ctl.kind = ControllerKind::Sliding;
            ctl.surface = SurfaceKind::Depth;
        }
        Variant::Sliding3d => ctl.kind = ControllerKind::Sliding3d,
        Variant::Arrival => {
            ctl.kind = ControllerKind::Sliding;
            ctl.law = SteeringLaw::Arrival;
        }
        Variant::Arrival3d => {
            ctl.kind = ControllerKind::Sliding3d;
            ctl.law = SteeringLaw::Arrival;
        }
        Variant::Spin3d => {
            ctl.kind = ControllerKind::Spin3d;
            spin_at_a_finite_rate(&mut sc, "the spin baseline", "its row", notes);
        }
        Variant::Duty3d => {
            ctl.kind = ControllerKind::Duty3d;
            spin_at_a_finite_rate(&mut sc, "the duty-cycled 3D baseline", "its row", notes);
        }
    }
    sc
}

/// A controller that spins the needle needs a finite rotation speed: with "inf", `who` (in
/// `row`) uses the paper's 5π rad/s, and a note says so.
fn spin_at_a_finite_rate(sc: &mut Scenario, who: &str, row: &str, notes: &mut Vec<String>) {
    if sc.needle.rotation_speed == RotationSpeed::Instantaneous {
        sc.needle.rotation_speed = RotationSpeed::Finite(DUTY_CYCLE_FALLBACK_RATE);
        notes.push(format!(
            "needle.rotation_speed is \"inf\"; {who} spins the needle and needs a finite rate, so {row} uses \
             {DUTY_CYCLE_FALLBACK_RATE:.3} rad/s (5π, the paper's)."
        ));
    }
}

/// Run every controller on trials 0..`trials` of `base` under master seed `seed`.
/// `progress` gets the total trials done (out of [`Variant::ALL`]`.len()` × `trials`).
pub fn compare_controllers<F: FnMut(u64)>(
    base: &Scenario,
    trials: u64,
    seed: u64,
    budget: BudgetPolicy,
    mut progress: F,
) -> Result<CompareResult, String> {
    let mut notes = Vec::new();
    let mut rows = Vec::with_capacity(Variant::ALL.len());
    let mut done = 0;
    for variant in Variant::ALL {
        let sc = variant_scenario(base, variant, budget, &mut notes);
        let bad = violations(&sc);
        if !bad.is_empty() {
            let list: Vec<String> = bad
                .iter()
                .map(|v| format!("`{}` {}", v.key, v.message))
                .collect();
            return Err(format!(
                "controller {}: {}",
                variant.name(),
                list.join("; ")
            ));
        }
        let metrics = simulate_trials(&sc, seed, trials, |d| progress(done + d));
        done += trials;
        let budget_limit = base.controller.max_rotations;
        let over = metrics
            .iter()
            .filter(|t| t.rotations > budget_limit)
            .count() as f64
            / metrics.len().max(1) as f64;
        rows.push(CompareRow {
            variant,
            controller: variant.name(),
            stats: TrialStats::from_trials(&metrics),
            over_budget_fraction: over,
            targeting_errors_mm: metrics.iter().map(|t| t.target_error_mm.abs()).collect(),
        });
    }
    let (depth_vs_time, depth_better_fraction) = depth_vs_time(&rows);
    let budget_note = match budget {
        BudgetPolicy::Unlimited => format!(
            "lifted for every controller (duty-cycle spins never count against it), so each shows its natural number of \
             rotations; 'over budget' is the share of trials that would have overrun the scenario's max_rotations = {}.",
            base.controller.max_rotations
        ),
        BudgetPolicy::Scenario => format!(
            "the scenario's max_rotations = {} for the flip controllers (once spent, no more flips); duty-cycle spins \
             are not limited by it.",
            base.controller.max_rotations
        ),
    };
    notes.dedup();
    Ok(CompareResult {
        scenario_name: base.name.clone(),
        trials,
        seed,
        budget,
        budget_note,
        rows,
        depth_vs_time,
        depth_better_fraction,
        notes,
    })
}

fn depth_vs_time(rows: &[CompareRow]) -> (Option<String>, f64) {
    let time = rows.iter().find(|r| r.variant == Variant::SlidingTime);
    let depth = rows.iter().find(|r| r.variant == Variant::SlidingDepth);
    let (Some(t), Some(d)) = (time, depth) else {
        return (None, 0.0);
    };
    let n = t.targeting_errors_mm.len().min(d.targeting_errors_mm.len());
    let better = (0..n)
        .filter(|&i| d.targeting_errors_mm[i] < t.targeting_errors_mm[i])
        .count();
    let ties = (0..n)
        .filter(|&i| d.targeting_errors_mm[i] == t.targeting_errors_mm[i])
        .count();
    let frac = better as f64 / n.max(1) as f64;
    let (ts, ds) = (&t.stats, &d.stats);
    // Paired difference of |targeting error| (time − depth) over the same trials, and its
    // standard error: "beats" only when the mean difference exceeds two standard errors.
    let diffs: Vec<f64> = (0..n)
        .map(|i| t.targeting_errors_mm[i] - d.targeting_errors_mm[i])
        .collect();
    let nf = n.max(1) as f64;
    let mean = diffs.iter().sum::<f64>() / nf;
    let var = diffs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (nf - 1.0).max(1.0);
    let se = (var / nf).sqrt();
    let verdict = if mean > 2.0 * se {
        "the depth-based surface BEATS the time-based one"
    } else if mean < -2.0 * se {
        "the depth-based surface is WORSE than the time-based one"
    } else {
        "no significant difference between the depth- and time-based surfaces"
    };
    let text = format!(
        "{verdict} on targeting error: mean {:.3} vs {:.3} mm (paired difference {:+.3} ± {:.3} mm, 2 standard errors \
         decide); mean abs error along the path {:.3} vs {:.3} mm; mean rotations {:.2} vs {:.2}; the depth-based error \
         is smaller in {:.1} % of the same trials ({} ties).",
        ds.target_mean_abs_error_mm,
        ts.target_mean_abs_error_mm,
        mean,
        2.0 * se,
        ds.path_mean_abs_error_mm,
        ts.path_mean_abs_error_mm,
        ds.mean_rotations,
        ts.mean_rotations,
        100.0 * frac,
        ties
    );
    (Some(text), frac)
}
