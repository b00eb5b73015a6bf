//! `needlesteer plan`: the path a scenario's planner finds around its obstacles, arc by arc,
//! or why there is none.

use anyhow::Result;
use clap::Args;
use serde_json::json;

use crate::planning::{self, Plan};
use crate::scenario;

/// Arguments of `plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Scenario file, or a bundled name (see `needlesteer scenarios`).
    #[arg(long, short)]
    pub scenario: String,
    /// The planner's seed (default: `planner.seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Run `plan`: exit non-zero when there is no plan, with the reason.
pub fn plan(args: PlanArgs) -> Result<()> {
    let mut sc = scenario::load(&args.scenario)?.scenario;
    if let Some(seed) = args.seed {
        sc.planner.seed = seed;
    }
    anyhow::ensure!(
        !sc.obstacles.is_empty(),
        "{}: the scenario has no [[obstacles]]: the controller steers straight at the target",
        args.scenario
    );
    let planned = planning::plan_scenario(&sc).map_err(|e| {
        anyhow::anyhow!(
            "no plan: {e}\n  to plan: {}",
            planning::RefusalKeys::of(&sc).remedy(&e)
        )
    })?;
    let p = &planned.plan;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "arcs": p.arcs.iter().map(|a| json!({
                    "start": a.start.to_array(),
                    "end": a.end().to_array(),
                    "curvature_per_mm": a.kappa,
                    "length_mm": a.length,
                    "roll_rad": a.roll(),
                })).collect::<Vec<_>>(),
                "length_mm": p.length(),
                "rolls": p.rolls(),
                "max_curvature_per_mm": p.max_curvature(),
                "curvature_bound_per_mm": p.kappa_max,
                "clearance_mm": p.clearance,
                "clearance_kept_mm": sc.planner.clearance,
                "nodes": planned.nodes,
                "seconds": planned.seconds,
            }))?
        );
        return Ok(());
    }
    println!("{}", describe(p, &sc));
    println!(
        "found in {:.1} ms ({} nodes)",
        planned.seconds * 1e3,
        planned.nodes
    );
    Ok(())
}

fn describe(p: &Plan, sc: &scenario::Scenario) -> String {
    let mut out = format!(
        "plan: {} arcs, {:.1} mm, {} rolls, κ ≤ {:.5} 1/mm (bound {:.5}), clearance ≥ {:.2} mm \
         beyond each margin and the {:.1} mm kept for following\n",
        p.arcs.len(),
        p.length(),
        p.rolls(),
        p.max_curvature(),
        p.kappa_max,
        p.clearance,
        sc.planner.clearance
    );
    for (i, a) in p.arcs.iter().enumerate() {
        let (s, e) = (a.start, a.end());
        out += &format!(
            "  {:>2}: ({:6.2}, {:6.2}, {:6.1}) → ({:6.2}, {:6.2}, {:6.1}) mm, κ {:.5} 1/mm, roll \
             {:+.0}°\n",
            i + 1,
            s.x,
            s.y,
            s.z,
            e.x,
            e.y,
            e.z,
            a.kappa,
            a.roll().to_degrees() + 0.0
        );
    }
    out.trim_end().to_string()
}
