//! `needlesteer design`: eq. 11, 20, 21 for given or scenario parameters.

use anyhow::Result;
use clap::Args;

use crate::design::{DesignInput, Residual, Verdict, design, suggest};
use crate::scenario;

/// Arguments of `design`. Explicit flags override the scenario's values.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// Take the inputs from this scenario ([design], insertion.speed, controller.b/c, target).
    #[arg(long, short)]
    pub scenario: Option<String>,
    /// θ*, maximum tip angle, rad.
    #[arg(long, allow_negative_numbers = true)]
    pub theta_max: Option<f64>,
    /// k0, conservative curvature estimate, 1/mm.
    #[arg(long, allow_negative_numbers = true)]
    pub curvature: Option<f64>,
    /// v, insertion speed, mm/s.
    #[arg(long, allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// b, s.
    #[arg(long, allow_negative_numbers = true)]
    pub b: Option<f64>,
    /// c.
    #[arg(long, allow_negative_numbers = true)]
    pub c: Option<f64>,
    /// y_d, mm.
    #[arg(long, allow_negative_numbers = true)]
    pub target_deflection: Option<f64>,
    /// y(0), mm.
    #[arg(long, allow_negative_numbers = true)]
    pub initial_deflection: Option<f64>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn check(name: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    anyhow::ensure!(
        value.is_finite() && value > lo && value < hi,
        "--{name} = {value}: allowed range ({lo}, {hi}) {unit}"
    );
    Ok(())
}

/// Run `design`.
pub fn run(args: DesignArgs) -> Result<()> {
    let loaded = match &args.scenario {
        Some(spec) => Some(scenario::load(spec)?.scenario),
        None => None,
    };
    let input = input_of(&args, loaded.as_ref())?;
    let outcome = Outcome::of(input, loaded.as_ref());
    if args.json {
        println!("{}", serde_json::to_string_pretty(&outcome.json()?)?);
    } else {
        outcome.print();
    }
    Ok(())
}

/// The inputs: the scenario's (or the defaults), each flag given taking its place, checked.
fn input_of(args: &DesignArgs, loaded: Option<&scenario::Scenario>) -> Result<DesignInput> {
    let mut input = match loaded {
        Some(sc) => DesignInput::from_scenario(sc),
        None => DesignInput {
            theta_max: 0.03,
            curvature: 1e-3,
            speed: 2.0,
            b: 15.0,
            c: 1.0,
            target_deflection: 0.0,
            initial_deflection: 0.0,
        },
    };
    macro_rules! set {
        ($field:ident) => {
            if let Some(v) = args.$field {
                input.$field = v;
            }
        };
    }
    set!(theta_max);
    set!(curvature);
    set!(speed);
    set!(b);
    set!(c);
    set!(target_deflection);
    set!(initial_deflection);
    check(
        "theta-max",
        input.theta_max,
        0.0,
        std::f64::consts::FRAC_PI_4,
        "rad",
    )?;
    check("curvature", input.curvature, 0.0, 1.0, "1/mm")?;
    check("speed", input.speed, 0.0, 1000.0, "mm/s")?;
    check("b", input.b, 0.0, 1e6, "s")?;
    check("c", input.c, 0.0, 1e6, "")?;
    check(
        "target-deflection",
        input.target_deflection,
        -1e3,
        1e3,
        "mm",
    )?;
    check(
        "initial-deflection",
        input.initial_deflection,
        -1e3,
        1e3,
        "mm",
    )?;

    Ok(input)
}

/// What `design` says of its inputs: the report, the suggestion and, with a scenario, the
/// reach and the residuals.
struct Outcome<'a> {
    input: DesignInput,
    report: crate::design::DesignReport,
    suggestion: Option<crate::design::Suggestion>,
    reach: Option<(scenario::Reach, scenario::Reach, &'a scenario::Scenario)>,
    /// The residual for the chosen b and c, and for the suggested ones.
    residuals: Option<(Residual, Option<Residual>)>,
}

impl<'a> Outcome<'a> {
    fn of(input: DesignInput, loaded: Option<&'a scenario::Scenario>) -> Self {
        let report = design(input);
        let suggestion = suggest(
            input.theta_max,
            input.curvature,
            input.speed,
            input.target_deflection,
            input.initial_deflection,
        );
        let reach = loaded.map(|sc| {
            (
                scenario::reach(sc, input.curvature),
                scenario::reach(sc, sc.needle.curvature),
                sc,
            )
        });
        // The residual at the target for the scenario with these b, c and v, and for the
        // suggested b.
        let residuals = loaded.map(|sc| {
            let basis = crate::design::ResidualInput::from_scenario(sc);
            let at = |b: f64, c: f64| basis.residual(b, c, input.speed, input.target_deflection);
            (at(input.b, input.c), suggestion.map(|s| at(s.b, s.c)))
        });
        Self {
            input,
            report,
            suggestion,
            reach,
            residuals,
        }
    }

    /// The JSON object of `design --json`.
    fn json(&self) -> Result<serde_json::Value> {
        let (report, suggestion, residuals, reach) =
            (self.report, self.suggestion, &self.residuals, &self.reach);
        let mut v = serde_json::to_value(report)?;
        v["suggested"] = serde_json::to_value(suggestion)?;
        if let Some((chosen, suggested)) = &residuals {
            v["residual"] = serde_json::to_value(chosen)?;
            if let Some(sug) = &mut v.get_mut("suggested").filter(|s| !s.is_null()) {
                sug["residual"] = serde_json::to_value(suggested)?;
            }
        }
        if let Some((guaranteed, possible, sc)) = &reach {
            v["reach"] = serde_json::json!({
                "offset_mm": guaranteed.offset,
                "with_design_curvature": {
                    "curvature": guaranteed.available_curvature,
                    "needed_curvature": guaranteed.needed_curvature,
                    "reach_mm": guaranteed.reach,
                    "margin_mm": guaranteed.margin(),
                    "reachable": guaranteed.reachable(),
                },
                "with_needle_curvature": {
                    "curvature": possible.available_curvature,
                    "reach_mm": possible.reach,
                    "margin_mm": possible.margin(),
                    "reachable": possible.reachable(),
                },
                "reorient_threshold": (sc.controller.kind == scenario::ControllerKind::Sliding3d)
                    .then_some(sc.controller.reorient_threshold),
            });
        }
        Ok(v)
    }

    /// The report as text.
    fn print(&self) {
        let (input, report, suggestion, residuals, reach) = (
            self.input,
            &self.report,
            self.suggestion,
            &self.residuals,
            &self.reach,
        );
        let r = report;
        println!(
            "Design for θ* = {} rad, k0 = {} 1/mm, v = {} mm/s, b = {} s, c = {}, y_d = {} mm, y(0) = {} mm",
            input.theta_max,
            input.curvature,
            input.speed,
            input.b,
            input.c,
            input.target_deflection,
            input.initial_deflection
        );
        println!("  ratio b·k0·v/c           {:.5}", r.ratio);
        let eq11 = match r.eq11 {
            Verdict::Holds => "holds".to_string(),
            Verdict::Marginal => format!(
                "MARGINAL: fails by {:.3} % (holds in the small-angle form ratio ≥ θ*, as the paper's choice does)",
                100.0 * (1.0 - r.ratio / r.tan_theta_max)
            ),
            Verdict::Violated => format!(
                "VIOLATED: need b > {:.3} s",
                r.tan_theta_max * input.c / (input.curvature * input.speed)
            ),
        };
        println!("  eq. 11  ratio > tan θ* = {:.5}   {eq11}", r.tan_theta_max);
        println!(
            "  eq. 20  ratio < 1                 {}",
            if r.eq20_holds {
                "holds".to_string()
            } else {
                format!(
                    "VIOLATED: need b < {:.3} s",
                    input.c / (input.curvature * input.speed)
                )
            }
        );
        println!(
            "  s(0) = c·(y(0) − y_d)             {:+.4} mm",
            r.initial_surface
        );
        if r.switching_threshold_max > 0.0 {
            println!("  eq. 21  s_s ≤ {:.4} mm", r.switching_threshold_max);
        } else {
            println!(
                "  eq. 21  no s_s > 0 keeps |θ| ≤ θ*: |s(0)| is {:.4} mm too large (start closer or raise θ*)",
                -r.switching_threshold_max
            );
        }
        println!(
            "  whole-run angle bound             s_s ≤ b·v·sin θ* = {:.4} mm (the steady switching cycle swings |θ| to asin(s_s/(b·v)); eq. 21 covers only the first interval)",
            r.switching_threshold_max_cycle
        );
        println!(
            "  safe speed band (eq. 11 and 20)   [{:.4}, {:.4}] mm/s",
            r.speed_min, r.speed_max
        );
        if let Some((guaranteed, possible, sc)) = &reach {
            print_reach(guaranteed, possible, sc, r.ratio, r.tan_theta_max);
        }
        if let Some((chosen, _)) = &residuals {
            print_residual("residual", input.b, chosen);
        }
        match suggestion {
            Some(s) => {
                println!(
                    "  suggested for θ* = {}:  b = {:.3} s, c = {}, s_s = {:.3} mm (eq. 21 bound {:.3} mm)",
                    input.theta_max, s.b, s.c, s.switching_threshold, s.switching_threshold_max
                );
                if let Some((_, Some(r))) = &residuals {
                    print_residual("its residual", s.b, r);
                    // The suggested b is eq. 11's smallest: a smaller one needs a larger θ*.
                    if let Some(b) = r.b_max_for_bound.filter(|b| *b < s.b) {
                        println!(
                            "          b ≤ {b:.3} s would leave r/2, and eq. 11 allows it from θ* = {:.4} rad; \
                             or steer with controller.law = \"arrival\" (docs/arrival.md)",
                            crate::design::theta_max_for_b(
                                b * 1.02,
                                input.curvature,
                                input.speed,
                                s.c
                            )
                        );
                    }
                }
            }
            None => {
                println!(
                    "  no (b, c, s_s) satisfies eq. 11, 20 and 21 for this θ*, k0, v and target"
                )
            }
        }
    }
}

/// The residual line: the error at the hold-off's end decayed over the depth to go with `b`.
fn print_residual(label: &str, b: f64, r: &Residual) {
    let warning = if r.exceeds_bound() {
        match r.b_max_for_bound {
            Some(bound) => format!(
                "   WARNING: more than half the target's radius ({:.2} mm); b ≤ {bound:.3} s leaves at most that",
                r.bound_mm
            ),
            None => format!(
                "   WARNING: more than half the target's radius ({:.2} mm)",
                r.bound_mm
            ),
        }
    } else {
        format!("   within half the target's radius ({:.2} mm)", r.bound_mm)
    };
    println!(
        "  {label:<24} b = {b:.3} s: e = {:.3} mm at the hold-off's end decays with the depth constant {:.1} mm over the {:.1} mm to go: {:.3} mm left at the target ({:.1} %){warning}",
        r.initial_error_mm,
        r.depth_constant_mm,
        r.depth_to_go_mm,
        r.residual_mm,
        100.0 * r.fraction_left
    );
}

/// The target's reach from the entry pose, and the 3D law's reading of eq. 11.
fn print_reach(
    guaranteed: &scenario::Reach,
    possible: &scenario::Reach,
    sc: &scenario::Scenario,
    ratio: f64,
    tan_theta_max: f64,
) {
    let verdict = if guaranteed.reachable() {
        format!("reachable, margin {:.2} mm", guaranteed.margin())
    } else if possible.reachable() {
        format!(
            "NOT guaranteed: short by {:.2} mm at k0; reachable at the needle's κ = {} 1/mm (margin {:.2} mm)",
            -guaranteed.margin(),
            possible.available_curvature,
            possible.margin()
        )
    } else {
        format!(
            "UNREACHABLE: short by {:.2} mm even at the needle's κ",
            -possible.margin()
        )
    };
    println!(
        "  reach   target (x_d, y_d) = ({}, {}) mm, {:.2} mm off the entry axis at {:.1} mm; one arc with k0 gets {:.2} mm off: {verdict}",
        sc.target.lateral,
        sc.target.deflection,
        guaranteed.offset,
        guaranteed.along,
        guaranteed.reach
    );
    if sc.controller.kind == scenario::ControllerKind::Sliding3d {
        let alpha = sc.controller.reorient_threshold;
        let r3 = ratio * alpha.cos();
        println!(
            "  3D law  bending within α = {alpha:.3} rad of −s: eq. 11 with k0·cos α: {r3:.5} > tan θ* = {tan_theta_max:.5}   {}; eq. 20 and 21 as above, with |s| and |s(0)| = c·|e(0)| (docs/steering3d.md)",
            if r3 > tan_theta_max {
                "holds"
            } else {
                "VIOLATED: lower α or raise b"
            }
        );
    }
}
