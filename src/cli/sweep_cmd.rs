//! `needlesteer sweep`: a grid over scenario parameters, the same trials at every point, the
//! error/rotation trade-off with its Pareto front (CSV, JSON and PNG figures).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, anyhow};
use clap::Args;

use super::progress_bar;
use super::trial_args::{FigureArgs, OutputArgs, TrialArgs};
use crate::bench::{Grid, output, sweep};
use crate::scenario;

/// Arguments of `sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Scenario file, or a bundled name.
    #[arg(long, short)]
    pub scenario: String,
    /// NAME=START:STOP:STEP (inclusive) or NAME=V1,V2,…; repeat for a multi-dimensional grid.
    /// NAME is a dotted scenario key (controller.b), its unique last part (b,
    /// switching_threshold) or an alias (s_s, k0, v, y_d, theta_star).
    #[arg(long = "param", required = true, value_name = "NAME=RANGE")]
    pub params: Vec<String>,
    /// Trials (the same trials at every point), seed and threads.
    #[command(flatten)]
    pub run: TrialArgs,
    /// JSON and files.
    #[command(flatten)]
    pub output: OutputArgs,
    /// Figures.
    #[command(flatten)]
    pub figures: FigureArgs,
}
/// Trials per grid point when `--trials` is not given.
const DEFAULT_TRIALS: u64 = 200;

/// Run `sweep`.
pub fn sweep(args: SweepArgs) -> Result<()> {
    let trials = args.run.trials_or(DEFAULT_TRIALS)?;
    let loaded = scenario::load(&args.scenario).context("--scenario")?;
    let sc = &loaded.scenario;
    let grid = Grid::parse(sc, &args.params).map_err(|e| anyhow!("--param: {e}"))?;
    let seed = args.run.seed.unwrap_or(sc.monte_carlo.seed);
    let pool = args.run.pool()?;
    let total = (grid.len() as u64).saturating_mul(trials);
    let bar = progress_bar(total, "sweep");
    let started = Instant::now();
    let result = pool
        .install(|| {
            sweep::sweep_grid_with_progress(sc, &grid, trials, seed, |d| bar.set_position(d))
        })
        .map_err(|e| anyhow!("--param: {e}"))?;
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        let keys: Vec<String> = grid
            .axes
            .iter()
            .map(|a| format!("{:>12}", a.name))
            .collect();
        println!(
            "{} ({} points × {} trials, seed {seed})",
            sc.name,
            grid.len(),
            trials
        );
        println!(
            "{}  mean rot  mean |e(L)|  p95 |e(L)|  max |e(L)|  mean |e|  total rot [rad]  Pareto",
            keys.join(" ")
        );
        for p in &result.points {
            let vals: Vec<String> = p.values.iter().map(|v| format!("{v:>12}")).collect();
            let s = &p.stats;
            println!(
                "{}  {:>8.2}  {:>11.3}  {:>10.3}  {:>10.3}  {:>8.3}  {:>15.1}  {}",
                vals.join(" "),
                s.mean_rotations,
                s.target_mean_abs_error_mm,
                s.target_p95_abs_error_mm,
                s.target_max_abs_error_mm,
                s.path_mean_abs_error_mm,
                s.mean_total_rotation_rad,
                if p.pareto { "*" } else { "" }
            );
        }
        println!(
            "\n{total} trials in {elapsed:.3} s ({:.0} trials/s, {:.2} µs per trial, {} threads)",
            total as f64 / elapsed.max(1e-9),
            1e6 * elapsed / total.max(1) as f64,
            pool.current_num_threads()
        );
    }
    if let Some(dir) = &args.output.out {
        let mut files = output::write_sweep(dir, &result)?;
        if !args.figures.no_figures {
            files.extend(sweep_figures(dir, &result)?);
        }
        for f in files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(())
}

#[cfg(feature = "figures")]
fn sweep_figures(dir: &std::path::Path, result: &sweep::SweepResult) -> Result<Vec<PathBuf>> {
    crate::bench::figures::sweep_figures(dir, result)
}

#[cfg(not(feature = "figures"))]
fn sweep_figures(_: &std::path::Path, _: &sweep::SweepResult) -> Result<Vec<PathBuf>> {
    eprintln!("note: built without the `figures` feature: no PNG figures");
    Ok(Vec::new())
}
