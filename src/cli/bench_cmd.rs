//! `needlesteer bench`: the paper's Table II as Monte Carlo (`--sets paper`), or every
//! controller on the same trials of one scenario (`--compare FILE`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;

use super::progress_bar;
use super::trial_args::{FigureArgs, OutputArgs, TrialArgs, check_kept};
use crate::bench::accuracy;
use crate::bench::compare::{self, BudgetPolicy};
use crate::bench::{BenchSet, output, paper_sets, physics_sets, run_sets, table};
use crate::scenario;

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// A comma-separated list of scenario files or bundled names; `paper` stands for the six
    /// bundled Table II sets, `paper-physics` for the same sets with the physics the kinematic
    /// model lacks (`paper,paper-physics`: both), `3d` for the 3D steering grid (targets off the
    /// plane, planar and 3D law on the same trials), `accuracy` for where the needle lands
    /// in the cases a clinician meets, the paper's law next to the arrival law.
    #[arg(
        long,
        conflicts_with = "compare",
        value_name = "paper|paper-physics|3d|accuracy|LIST"
    )]
    pub sets: Option<String>,
    /// Run every controller kind (none, bang-bang, threshold, duty-cycle, sliding time- and
    /// depth-based) on the same trials of this scenario (file or bundled name).
    #[arg(long, value_name = "FILE")]
    pub compare: Option<String>,
    /// Characterise the image tracker (`sensing.kind = "image"`) on this scenario against the
    /// truth: bias, σ, lag, outliers, dropouts (default 50 trials).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["sets", "compare"])]
    pub tracker_stats: Option<String>,
    /// What a tracker latency of 0, 50, 100 and 200 ms costs on the same trials of this
    /// scenario, with and without predicting the estimate forward by it.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["sets", "compare", "tracker_stats"])]
    pub latency: Option<String>,
    /// The planner and the controller over random obstacle fields (1, 5, 10 and 20 spheres
    /// and capsules) drawn into this scenario, next to steering straight at the target;
    /// `--trials` is per field (default 20).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["sets", "compare", "tracker_stats", "latency"])]
    pub obstacles: Option<String>,
    /// With --obstacles, random fields per obstacle count.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub fields: u64,
    /// With --obstacles, run the planned trials again with a moving target: a 5 mm sine (20 s
    /// period) and a step of 2–5 mm.
    #[arg(long, requires = "obstacles")]
    pub target_motion: bool,
    /// Trials, seed and threads.
    #[command(flatten)]
    pub run: TrialArgs,
    /// JSON and files.
    #[command(flatten)]
    pub output: OutputArgs,
    /// Figures.
    #[command(flatten)]
    pub figures: FigureArgs,
    /// With --compare, keep the scenario's flip budget (default: lifted for every controller).
    #[arg(long)]
    pub keep_budget: bool,
}

/// Trials of `--tracker-stats` when `--trials` is not given (image trials are costly).
const DEFAULT_TRACKER_TRIALS: u64 = 50;

/// Trials per field of `--obstacles` when `--trials` is not given.
const DEFAULT_FIELD_TRIALS: u64 = 20;

/// Trials per set or per controller when `--trials` is not given.
const DEFAULT_TRIALS: u64 = 1000;

/// How to bench more trials than are kept: the bench keeps every trial for its files and figures.
const KEPT_HINT: &str = "the bench keeps every trial for its files and figures; for the statistics of a longer run use `simulate --summary-only` per set";

/// Run `bench`.
pub fn bench(args: BenchArgs) -> Result<()> {
    let pool = args.run.pool()?;
    if let Some(file) = &args.tracker_stats {
        let trials = args.run.trials_or(DEFAULT_TRACKER_TRIALS)?;
        return pool.install(|| run_tracker_stats_cmd(&args, trials, file));
    }
    if let Some(file) = &args.obstacles {
        let trials = args.run.trials_or(DEFAULT_FIELD_TRIALS)?;
        return pool.install(|| run_obstacles_cmd(&args, trials, file));
    }
    let trials = args.run.trials_or(DEFAULT_TRIALS)?;
    if let Some(file) = &args.latency {
        return pool.install(|| run_latency_cmd(&args, trials, file));
    }
    match (&args.sets, &args.compare) {
        (Some(sets), None) => pool.install(|| run_sets_cmd(&args, trials, sets)),
        (None, Some(file)) => pool.install(|| run_compare_cmd(&args, trials, file)),
        _ => bail!(
            "give --sets paper (the six Table II sets), --compare FILE (every controller on one scenario), --tracker-stats FILE (the image tracker against the truth) or --latency FILE (what a tracker latency costs, with and without compensation)"
        ),
    }
}

fn load_sets(spec: &str) -> Result<Vec<BenchSet>> {
    let list: Vec<&str> = spec
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if list.is_empty() {
        bail!(
            "--sets is empty: give `paper`, `paper-physics` or a comma-separated list of scenarios"
        );
    }
    let mut sets = Vec::new();
    for s in list {
        match s {
            "paper" => sets.extend(paper_sets()?),
            "paper-physics" => sets.extend(physics_sets()?),
            "3d" => sets.extend(crate::bench::grid3d::grid_3d_sets()?),
            _ => sets.push(BenchSet::load(s).with_context(|| format!("--sets {s}"))?),
        }
    }
    Ok(sets)
}

fn run_sets_cmd(args: &BenchArgs, trials: u64, spec: &str) -> Result<()> {
    if spec.trim() == "accuracy" {
        return run_accuracy_cmd(args, trials);
    }
    let sets = load_sets(spec)?;
    let grid_3d = spec.trim() == "3d";
    check_kept(trials, sets.len() as u64, KEPT_HINT)?;
    let total = trials * sets.len() as u64;
    let bar = progress_bar(total, "bench");
    let started = Instant::now();
    let report = run_sets(&sets, trials, args.run.seed, |done| bar.set_position(done));
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if args.output.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&output::bench_json(&report, elapsed))?
        );
    } else {
        if grid_3d {
            print!("{}", crate::bench::grid3d::markdown(&report, &sets));
        } else {
            print!("{}", table::markdown(&report));
        }
        println!(
            "\n{} sets × {} trials = {total} trials in {elapsed:.3} s ({:.0} trials/s on {} threads)",
            sets.len(),
            trials,
            total as f64 / elapsed.max(1e-9),
            rayon::current_num_threads()
        );
    }
    if let Some(dir) = &args.output.out {
        let mut files = output::write_bench(dir, &report, elapsed)?;
        if !args.figures.no_figures {
            files.extend(figures_for_sets(dir, &sets, &report, grid_3d)?);
        }
        for f in files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(())
}

/// `--sets accuracy`: both laws on the same trials of every case.
fn run_accuracy_cmd(args: &BenchArgs, trials: u64) -> Result<()> {
    let cases = accuracy::accuracy_cases()?;
    check_kept(trials, 2, KEPT_HINT)?;
    let total = 2 * trials * cases.len() as u64;
    let bar = progress_bar(total, "accuracy");
    let started = Instant::now();
    let rows = accuracy::run_accuracy(&cases, trials, args.run.seed, |done| bar.set_position(done));
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let met = cases
        .iter()
        .zip(rows.chunks(2))
        .filter(|(_, pair)| matches!(pair, [paper, arrival] if arrival.meets_goal(paper)))
        .count();
    let json = serde_json::json!({
        "trials_per_case_and_law": trials,
        "goal": {
            "mean_error_mm": accuracy::GOAL_MEAN_ERROR,
            "signed_mean_mm": accuracy::GOAL_SIGNED_MEAN,
            "rotation_ratio": accuracy::GOAL_ROTATION_RATIO,
        },
        "cases_meeting_the_goal": met,
        "cases": cases.len(),
        "rows": rows,
        "elapsed_s": elapsed,
    });
    let table = accuracy::markdown(&cases, &rows);
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        print!("{table}");
        println!(
            "\nerror: |y − y_d| for a planar law (its lateral x, which it does not steer, in \
             brackets), |(x − x_d, y − y_d)| for a 3D law.\nthe arrival law meets the goal \
             (mean ≤ {} mm, |signed mean| ≤ {} mm per steered axis, rotations ≤ {}× the paper \
             law's, no margin entered) in {met} of {} cases; {total} trials in {elapsed:.1} s",
            accuracy::GOAL_MEAN_ERROR,
            accuracy::GOAL_SIGNED_MEAN,
            accuracy::GOAL_ROTATION_RATIO,
            cases.len()
        );
    }
    if let Some(dir) = &args.output.out {
        output::create_dir(dir)?;
        let mut files = vec![
            dir.join("accuracy.csv"),
            dir.join("accuracy.json"),
            dir.join("accuracy.md"),
        ];
        output::write_csv(&files[0], &rows)?;
        output::write_text(&files[1], &serde_json::to_string_pretty(&json)?)?;
        output::write_text(&files[2], &table)?;
        if !args.figures.no_figures {
            files.extend(accuracy_figure(dir, &cases, &rows)?);
        }
        for f in files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(())
}

#[cfg(feature = "figures")]
fn accuracy_figure(
    dir: &std::path::Path,
    cases: &[accuracy::AccuracyCase],
    rows: &[accuracy::AccuracyRow],
) -> Result<Vec<PathBuf>> {
    Ok(vec![crate::bench::figures::accuracy_figure(
        &dir.join("figures"),
        cases,
        rows,
    )?])
}

#[cfg(not(feature = "figures"))]
fn accuracy_figure(
    _: &std::path::Path,
    _: &[accuracy::AccuracyCase],
    _: &[accuracy::AccuracyRow],
) -> Result<Vec<PathBuf>> {
    eprintln!("note: built without the `figures` feature: no PNG figures");
    Ok(Vec::new())
}

#[cfg(feature = "figures")]
fn figures_for_sets(
    dir: &std::path::Path,
    sets: &[BenchSet],
    report: &crate::bench::BenchReport,
    grid_3d: bool,
) -> Result<Vec<PathBuf>> {
    let started = Instant::now();
    let dir = dir.join("figures");
    let files = if grid_3d {
        vec![crate::bench::figures::grid3d_figure(&dir, sets, report)?]
    } else {
        crate::bench::figures::bench_figures(&dir, sets, report)?
    };
    eprintln!("figures drawn in {:.2} s", started.elapsed().as_secs_f64());
    Ok(files)
}

#[cfg(not(feature = "figures"))]
fn figures_for_sets(
    _: &std::path::Path,
    _: &[BenchSet],
    _: &crate::bench::BenchReport,
    _: bool,
) -> Result<Vec<PathBuf>> {
    eprintln!("note: built without the `figures` feature: no PNG figures");
    Ok(Vec::new())
}

fn run_compare_cmd(args: &BenchArgs, trials: u64, file: &str) -> Result<()> {
    let variants = compare::Variant::ALL.len() as u64;
    check_kept(trials, variants, KEPT_HINT)?;
    let loaded = scenario::load(file).context("--compare")?;
    let sc = &loaded.scenario;
    let seed = args.run.seed.unwrap_or(sc.monte_carlo.seed);
    let budget = if args.keep_budget {
        BudgetPolicy::Scenario
    } else {
        BudgetPolicy::Unlimited
    };
    let bar = progress_bar(trials * variants, "compare");
    let started = Instant::now();
    let result = compare::compare_controllers(sc, trials, seed, budget, |d| bar.set_position(d))
        .map_err(|e| anyhow::anyhow!("--compare {file}: {e}"))?;
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print!("{}", table::compare_markdown(&result));
        println!(
            "\n{} controllers × {} trials in {elapsed:.3} s",
            result.rows.len(),
            trials
        );
    }
    if let Some(dir) = &args.output.out {
        let mut files = output::write_compare(dir, &result)?;
        if !args.figures.no_figures {
            files.extend(compare_figure(dir, &result)?);
        }
        for f in files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(())
}

#[cfg(feature = "figures")]
fn compare_figure(dir: &std::path::Path, result: &compare::CompareResult) -> Result<Vec<PathBuf>> {
    Ok(vec![crate::bench::figures::compare_figure(dir, result)?])
}

#[cfg(not(feature = "figures"))]
fn compare_figure(_: &std::path::Path, _: &compare::CompareResult) -> Result<Vec<PathBuf>> {
    eprintln!("note: built without the `figures` feature: no PNG figures");
    Ok(Vec::new())
}

fn run_latency_cmd(args: &BenchArgs, trials: u64, file: &str) -> Result<()> {
    use crate::bench::latency;
    let loaded = scenario::load(file).context("--latency")?;
    let sc = &loaded.scenario;
    let seed = args.run.seed.unwrap_or(sc.monte_carlo.seed);
    let rows = (2 * latency::LATENCIES.len() - 1) as u64;
    let bar = progress_bar(trials * rows, "latency");
    let started = Instant::now();
    let result = latency::compare_latencies(sc, &latency::LATENCIES, trials, seed, |d| {
        bar.set_position(d)
    })
    .map_err(|e| anyhow::anyhow!("--latency {file}: {e}"))?;
    bar.finish_and_clear();
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print!("{}", latency::latency_markdown(&result));
        println!(
            "\n{rows} rows × {trials} trials in {:.2} s",
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn run_obstacles_cmd(args: &BenchArgs, trials: u64, file: &str) -> Result<()> {
    use crate::bench::obstacles;
    let loaded = scenario::load(file).context("--obstacles")?;
    let sc = &loaded.scenario;
    let seed = args.run.seed.unwrap_or(sc.monte_carlo.seed);
    let started = Instant::now();
    let result =
        obstacles::bench_obstacles(sc, args.fields as usize, trials, seed, args.target_motion)
            .map_err(|e| anyhow::anyhow!("--obstacles {file}: {e}"))?;
    let elapsed = started.elapsed().as_secs_f64();
    let markdown = obstacles::obstacles_markdown(&result);
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print!("{markdown}");
        println!("\nin {elapsed:.2} s");
    }
    if let Some(dir) = &args.output.out {
        std::fs::create_dir_all(dir).with_context(|| format!("--out {}", dir.display()))?;
        output::write_text(&dir.join("obstacles.md"), &markdown)?;
        output::write_text(
            &dir.join("obstacles.json"),
            &serde_json::to_string_pretty(&result)?,
        )?;
        if !args.figures.no_figures
            && let Some((count, index)) = result.figure_field
        {
            let field = obstacles::field_scenario(sc, count, seed, index);
            if let Some(f) = field_figure(&dir.join("figures"), &field, seed, trials.min(40))? {
                eprintln!("wrote {}", f.display());
            }
        }
    }
    Ok(())
}

#[cfg(feature = "figures")]
fn field_figure(
    dir: &std::path::Path,
    field: &crate::scenario::Scenario,
    seed: u64,
    trials: u64,
) -> Result<Option<PathBuf>> {
    crate::bench::figures::field_figure(dir, field, seed, trials).map(Some)
}

#[cfg(not(feature = "figures"))]
fn field_figure(
    _: &std::path::Path,
    _: &crate::scenario::Scenario,
    _: u64,
    _: u64,
) -> Result<Option<PathBuf>> {
    eprintln!("note: built without the `figures` feature: no PNG figures");
    Ok(None)
}

fn run_tracker_stats_cmd(args: &BenchArgs, trials: u64, file: &str) -> Result<()> {
    let loaded = scenario::load(file).context("--tracker-stats")?;
    let sc = &loaded.scenario;
    let seed = args.run.seed.unwrap_or(sc.monte_carlo.seed);
    let started = Instant::now();
    let stats = crate::bench::tracker_stats::tracker_stats(sc, trials, seed);
    let elapsed = started.elapsed().as_secs_f64();
    if args.output.json {
        let v = serde_json::json!({
            "scenario": { "name": sc.name, "origin": loaded.origin },
            "seed": seed,
            "elapsed_s": elapsed,
            "trials_per_second": trials as f64 / elapsed.max(1e-9),
            "stats": stats,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!(
        "image tracker on {} ({} trials, seed {seed}): reading − true tip deflection",
        sc.name, stats.trials
    );
    println!(
        "  frames / readings       {} / {}",
        stats.frames, stats.readings
    );
    println!(
        "  dropouts                {:.2} % of frames",
        100.0 * stats.dropout_rate
    );
    println!("  bias                    {:+.4} mm", stats.bias_mm);
    println!(
        "  σ (robust) / std        {:.4} / {:.4} mm",
        stats.sigma_mm, stats.std_mm
    );
    println!("  lag behind the tip      {:.3} s", stats.lag_s);
    println!(
        "  outliers (> {} σ)        {:.2} % of readings, max |error| {:.3} mm",
        crate::bench::tracker_stats::OUTLIER_SIGMAS,
        100.0 * stats.outlier_rate,
        stats.max_abs_error_mm
    );
    println!(
        "  as a Gaussian tracker   sensing.noise = {:.3}, dropout = {:.3}, outlier_rate = {:.3} \
         (the scenario's: noise = {}, dropout = {})",
        stats.sigma_mm,
        stats.dropout_rate,
        stats.outlier_rate,
        sc.sensing.noise,
        sc.sensing.dropout
    );
    println!(
        "\n{trials} trials in {elapsed:.2} s ({:.1} trials/s on {} threads)",
        trials as f64 / elapsed.max(1e-9),
        rayon::current_num_threads()
    );
    Ok(())
}
