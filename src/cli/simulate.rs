//! `needlesteer simulate`: Monte Carlo trials of a scenario.

use std::time::Instant;

use anyhow::Result;
use clap::Args;
use serde_json::json;

use super::progress_bar;
use crate::montecarlo::{Summary, run_trials, summarize};
use crate::scenario;

/// Arguments of `simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario file, or a bundled name (see `needlesteer scenarios`).
    #[arg(long, short)]
    pub scenario: String,
    /// Number of trials (default: the scenario's monte_carlo.trials).
    #[arg(long, short = 'n', allow_negative_numbers = true)]
    pub trials: Option<u64>,
    /// Master seed (default: the scenario's monte_carlo.seed).
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// With --json, leave out the per-trial array (for very large runs).
    #[arg(long)]
    pub summary_only: bool,
    /// Worker threads (default: all cores).
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<usize>,
}

/// Run `simulate`.
pub fn run(args: SimulateArgs) -> Result<()> {
    let loaded = scenario::load(&args.scenario)?;
    let sc = &loaded.scenario;
    let trials = args.trials.unwrap_or(sc.monte_carlo.trials);
    anyhow::ensure!(trials >= 1, "--trials must be at least 1");
    let seed = args.seed.unwrap_or(sc.monte_carlo.seed);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()?;
    let bar = progress_bar(trials, "trials");
    let started = Instant::now();
    let results = pool.install(|| run_trials(sc, seed, trials, |done| bar.set_position(done)));
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let summary = summarize(&results);
    let rate = trials as f64 / elapsed.max(1e-9);
    if args.json {
        let mut out = json!({
            "scenario": { "name": sc.name, "origin": loaded.origin },
            "seed": seed,
            "threads": pool.current_num_threads(),
            "elapsed_s": elapsed,
            "trials_per_second": rate,
            "summary": summary,
        });
        if !args.summary_only {
            out["trials"] = serde_json::to_value(&results)?;
        }
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print_summary(&sc.name, seed, &summary);
        if trials <= 20 {
            println!(
                "\n trial  rotations  final error  mean |e|   RMSE    max |e|  max |θ|    max |x|   flip depths (mm)"
            );
            for t in &results {
                let depths: Vec<String> =
                    t.flip_depths_mm.iter().map(|d| format!("{d:.1}")).collect();
                println!(
                    "{:>6}  {:>9}  {:>+8.3} mm  {:>6.3}  {:>6.3}  {:>7.3}  {:>7.4}  {:>8.4}   {}",
                    t.trial,
                    t.rotations,
                    t.final_error_mm,
                    t.mean_abs_error_mm,
                    t.rmse_mm,
                    t.max_abs_error_mm,
                    t.max_abs_angle_rad,
                    t.max_out_of_plane_mm,
                    depths.join(" ")
                );
            }
        }
        println!(
            "\n{trials} trials in {elapsed:.3} s: {rate:.0} trials/s on {} threads",
            pool.current_num_threads()
        );
    }
    Ok(())
}

fn print_summary(name: &str, seed: u64, s: &Summary) {
    println!("{name} (seed {seed})");
    println!(
        "  trials                      {} ({} reached the target depth)",
        s.trials, s.reached
    );
    println!(
        "  rotations min / mean / max  {} / {:.2} / {}",
        s.min_rotations, s.mean_rotations, s.max_rotations
    );
    println!(
        "  |targeting error|           mean {:.3} ± {:.3} mm, max {:.3} mm (signed mean {:+.3} mm)",
        s.mean_abs_final_error_mm,
        s.std_abs_final_error_mm,
        s.max_targeting_error_mm,
        s.mean_final_error_mm
    );
    println!(
        "  mean |e| along the path     {:.3} mm (RMSE {:.3} mm)",
        s.mean_abs_error_mm, s.mean_rmse_mm
    );
    println!(
        "  mean of max |e|             {:.3} mm",
        s.mean_max_error_mm
    );
    println!(
        "  max |θ|                     {:.4} rad",
        s.max_abs_angle_rad
    );
    println!(
        "  max out-of-plane |x|        {:.4} mm",
        s.max_out_of_plane_mm
    );
    println!(
        "  mean total rotation         {:.1} rad",
        s.mean_total_rotation_rad
    );
}
