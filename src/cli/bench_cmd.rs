//! `needlesteer bench`: the paper's Table II as Monte Carlo (`--sets paper`), or every
//! controller on the same trials of one scenario (`--compare FILE`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;

use super::progress_bar;
use crate::bench::compare::{self, BudgetPolicy};
use crate::bench::{BenchSet, output, paper_sets, run_sets, table};
use crate::scenario;

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// `paper` for the six bundled Table II sets, or a comma-separated list of scenario files or
    /// bundled names.
    #[arg(long, conflicts_with = "compare", value_name = "paper|LIST")]
    pub sets: Option<String>,
    /// Run every controller kind (none, bang-bang, threshold, duty-cycle, sliding time- and
    /// depth-based) on the same trials of this scenario (file or bundled name).
    #[arg(long, value_name = "FILE")]
    pub compare: Option<String>,
    /// Trials per set (or per controller).
    #[arg(
        long,
        short = 'n',
        default_value_t = 1000,
        allow_negative_numbers = true
    )]
    pub trials: u64,
    /// Master seed for every set (default: each scenario's monte_carlo.seed).
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Write CSV, JSON, the Markdown table and PNG figures into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of the Markdown table.
    #[arg(long)]
    pub json: bool,
    /// With --out, do not draw the PNG figures.
    #[arg(long)]
    pub no_figures: bool,
    /// With --compare, keep the scenario's flip budget (default: lifted for every controller).
    #[arg(long)]
    pub keep_budget: bool,
    /// Worker threads (default: all cores; results do not depend on it).
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<usize>,
}

/// Run `bench`.
pub fn run(args: BenchArgs) -> Result<()> {
    if args.trials == 0 {
        bail!("--trials must be at least 1");
    }
    if args.trials > 10_000_000 {
        bail!("--trials is {}, allowed range [1, 10000000]", args.trials);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()?;
    match (&args.sets, &args.compare) {
        (Some(sets), None) => pool.install(|| run_sets_cmd(&args, sets)),
        (None, Some(file)) => pool.install(|| run_compare_cmd(&args, file)),
        _ => bail!(
            "give --sets paper (the six Table II sets) or --compare FILE (every controller on one scenario)"
        ),
    }
}

fn load_sets(spec: &str) -> Result<Vec<BenchSet>> {
    if spec.trim() == "paper" {
        return Ok(paper_sets()?);
    }
    let list: Vec<&str> = spec
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if list.is_empty() {
        bail!("--sets is empty: give `paper` or a comma-separated list of scenarios");
    }
    list.into_iter()
        .map(|s| BenchSet::load(s).with_context(|| format!("--sets {s}")))
        .collect()
}

fn run_sets_cmd(args: &BenchArgs, spec: &str) -> Result<()> {
    let sets = load_sets(spec)?;
    let total = args.trials * sets.len() as u64;
    let bar = progress_bar(total, "bench");
    let started = Instant::now();
    let report = run_sets(&sets, args.trials, args.seed, |done| bar.set_position(done));
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&output::bench_json(&report, elapsed))?
        );
    } else {
        print!("{}", table::markdown(&report));
        println!(
            "\n{} sets × {} trials = {total} trials in {elapsed:.3} s ({:.0} trials/s on {} threads)",
            sets.len(),
            args.trials,
            total as f64 / elapsed.max(1e-9),
            rayon::current_num_threads()
        );
    }
    if let Some(dir) = &args.out {
        let mut files = output::write_bench(dir, &report, elapsed)?;
        if !args.no_figures {
            files.extend(figures_for_sets(dir, &sets, &report)?);
        }
        for f in files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(())
}

#[cfg(feature = "figures")]
fn figures_for_sets(
    dir: &std::path::Path,
    sets: &[BenchSet],
    report: &crate::bench::BenchReport,
) -> Result<Vec<PathBuf>> {
    let started = Instant::now();
    let files = crate::bench::figures::bench_figures(&dir.join("figures"), sets, report)?;
    eprintln!("figures drawn in {:.2} s", started.elapsed().as_secs_f64());
    Ok(files)
}

#[cfg(not(feature = "figures"))]
fn figures_for_sets(
    _: &std::path::Path,
    _: &[BenchSet],
    _: &crate::bench::BenchReport,
) -> Result<Vec<PathBuf>> {
    eprintln!("note: built without the `figures` feature: no PNG figures");
    Ok(Vec::new())
}

fn run_compare_cmd(args: &BenchArgs, file: &str) -> Result<()> {
    let loaded = scenario::load(file).context("--compare")?;
    let sc = &loaded.scenario;
    let seed = args.seed.unwrap_or(sc.monte_carlo.seed);
    let budget = if args.keep_budget {
        BudgetPolicy::Scenario
    } else {
        BudgetPolicy::Unlimited
    };
    let bar = progress_bar(args.trials * compare::Variant::ALL.len() as u64, "compare");
    let started = Instant::now();
    let result = compare::run(sc, args.trials, seed, budget, |d| bar.set_position(d))
        .map_err(|e| anyhow::anyhow!("--compare {file}: {e}"))?;
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else {
        print!("{}", table::compare_markdown(&result));
        println!(
            "\n{} controllers × {} trials in {elapsed:.3} s",
            result.rows.len(),
            args.trials
        );
    }
    if let Some(dir) = &args.out {
        let mut files = output::write_compare(dir, &result)?;
        if !args.no_figures {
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
