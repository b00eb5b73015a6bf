//! `needlesteer simulate`: Monte Carlo trials of a scenario. The statistics stream (constant
//! memory whatever `--trials`); per-trial rows are kept only for `--json` without
//! `--summary-only` and for the table of a short run, and stream to disk with `--out`.

use std::time::Instant;

use anyhow::Result;
use clap::Args;
use serde_json::{Value, json};

use super::interrupt::{Interrupted, stop_on_ctrl_c};
use super::progress_bar;
use super::trial_args::{OutputArgs, TrialArgs, check_kept};
use crate::bench::output::{TrialCsvWriter, write_text};
use crate::montecarlo::for_each_chunk;
use crate::scenario;
use crate::stats::{TrialStats, TrialStatsBuilder};
use crate::trial_metrics::TrialMetrics;

/// Runs of at most this many trials print one line per trial.
const TABLE_TRIALS: u64 = 20;

/// Arguments of `simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario file, or a bundled name (see `needlesteer scenarios`).
    #[arg(long, short)]
    pub scenario: String,
    /// Trials, seed and threads.
    #[command(flatten)]
    pub run: TrialArgs,
    /// JSON and files.
    #[command(flatten)]
    pub output: OutputArgs,
    /// With --json, leave out the per-trial array: the run streams in constant memory.
    #[arg(long)]
    pub summary_only: bool,
}

/// Run `simulate`.
pub fn simulate(args: SimulateArgs) -> Result<()> {
    let loaded = scenario::load(&args.scenario)?;
    let sc = &loaded.scenario;
    if !sc.obstacles.is_empty()
        && let Err(why) = crate::planning::plan_scenario(sc)
    {
        eprintln!(
            "{}: no plan around the obstacles, the controller steers straight at the target: \
             {why}; to plan: {}",
            args.scenario,
            crate::planning::RefusalKeys::of(sc).remedy(&why)
        );
    }
    let trials = args.run.trials_or(sc.monte_carlo.trials)?;
    let seed = args.run.seed.unwrap_or(sc.monte_carlo.seed);
    let keep = if args.output.json {
        !args.summary_only
    } else {
        trials <= TABLE_TRIALS
    };
    if keep {
        check_kept(
            trials,
            1,
            "add --summary-only to stream the statistics in constant memory (and --out DIR for every trial on disk)",
        )?;
    }
    let pool = args.run.pool()?;
    let mut csv = args
        .output
        .out
        .as_deref()
        .map(TrialCsvWriter::create)
        .transpose()?;
    let id = loaded.id();
    let stop = stop_on_ctrl_c();
    let bar = progress_bar(trials, "trials");
    let started = Instant::now();
    let mut stats = TrialStatsBuilder::default();
    let mut kept: Vec<TrialMetrics> = Vec::new();
    let mut write_error = None;
    let done = pool.install(|| {
        for_each_chunk(sc, seed, trials, stop, |chunk| {
            stats.extend(chunk);
            if keep {
                kept.extend_from_slice(chunk);
            }
            if let Some(w) = csv.as_mut()
                && write_error.is_none()
            {
                write_error = w.write(&id, chunk).err();
            }
            bar.set_position(stats.trials());
        })
    });
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let summary = stats.finish();
    let rate = done as f64 / elapsed.max(1e-9);
    let threads = pool.current_num_threads();
    let out = json!({
        "scenario": { "name": sc.name, "origin": loaded.origin },
        "seed": seed,
        "trials_asked": trials,
        "threads": threads,
        "elapsed_s": elapsed,
        "trials_per_second": rate,
        "peak_rss_kib": crate::process_memory::peak_kib().map_or(Value::Null, Value::from),
        "summary": summary,
    });
    if args.output.json {
        let mut out = out.clone();
        if keep {
            out["trials"] = serde_json::to_value(&kept)?;
        }
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print_summary(&sc.name, seed, &summary);
        if keep {
            print_trials(&kept);
        }
        println!("\n{done} trials in {elapsed:.3} s: {rate:.0} trials/s on {threads} threads");
    }
    if let Some(e) = write_error {
        return Err(e);
    }
    if let (Some(w), Some(dir)) = (csv, &args.output.out) {
        let summary_path = dir.join("summary.json");
        write_text(&summary_path, &serde_json::to_string_pretty(&out)?)?;
        eprintln!("wrote {}", w.finish()?.display());
        eprintln!("wrote {}", summary_path.display());
    }
    if done < trials {
        return Err(Interrupted {
            done,
            asked: trials,
        }
        .into());
    }
    Ok(())
}

fn print_trials(trials: &[TrialMetrics]) {
    println!(
        "\n trial  rotations  e(L)         path mean |e|  RMSE    max |e|  max |θ|    max |x|   flip depths (mm)"
    );
    for t in trials {
        let depths: Vec<String> = t.flip_depths_mm.iter().map(|d| format!("{d:.1}")).collect();
        println!(
            "{:>6}  {:>9}  {:>+8.3} mm  {:>13.3}  {:>6.3}  {:>7.3}  {:>7.4}  {:>8.4}   {}",
            t.trial,
            t.rotations,
            t.target_error_mm,
            t.path_mean_abs_error_mm,
            t.path_rmse_mm,
            t.path_max_abs_error_mm,
            t.max_abs_angle_rad,
            t.max_lateral_mm,
            depths.join(" ")
        );
    }
}

fn print_summary(name: &str, seed: u64, s: &TrialStats) {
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
        "  |e(L)| at the target        mean {:.3} ± {:.3} mm, p95 {:.3} mm, max {:.3} mm (signed mean {:+.3} mm)",
        s.target_mean_abs_error_mm,
        s.target_std_abs_error_mm,
        s.target_p95_abs_error_mm,
        s.target_max_abs_error_mm,
        s.target_mean_error_mm
    );
    if let Some(d3) = &s.target_3d {
        println!(
            "  3D error at the target      mean {:.3} ± {:.3} mm, p95 {:.3} mm, max {:.3} mm (|x − x_d| {:.3}, |y − y_d| {:.3} mm; signed mean x {:+.3}, y {:+.3} mm)",
            d3.mean_error_mm,
            d3.std_error_mm,
            d3.p95_error_mm,
            d3.max_error_mm,
            d3.mean_abs_lateral_error_mm,
            d3.mean_abs_deflection_error_mm,
            d3.mean_lateral_error_mm,
            d3.mean_deflection_error_mm
        );
    }
    if let Some(o) = &s.obstacles {
        println!(
            "  clearance to the margins    least {:.3} mm, mean of each trial's least {:.3} mm; {} of {} trials in a margin; {:.2} re-plans per trial",
            o.min_clearance_mm, o.mean_clearance_mm, o.trials_in_a_margin, s.trials, o.mean_replans
        );
        if o.trials_stopped > 0 {
            println!(
                "  stopped before an obstacle  {} of {} trials (the path ahead entered a margin and no re-plan avoided it)",
                o.trials_stopped, s.trials
            );
        }
    }
    println!(
        "  |e| along the path (pooled) mean {:.3} ± {:.3} mm, RMSE {:.3} mm",
        s.path_mean_abs_error_mm, s.path_std_abs_error_mm, s.path_rmse_mm
    );
    println!(
        "  mean of each trial's max |e| {:.3} mm",
        s.mean_path_max_abs_error_mm
    );
    println!(
        "  max |θ|                     {:.4} rad",
        s.max_abs_angle_rad
    );
    println!("  max lateral |x|             {:.4} mm", s.max_lateral_mm);
    println!(
        "  mean total rotation         {:.1} rad",
        s.mean_total_rotation_rad
    );
}
