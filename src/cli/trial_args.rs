//! The arguments `simulate`, `bench` and `sweep` share (flattened into each, as rerun's
//! `RerunArgs` is into a host's parser): the trials, the seed, the thread pool, the outputs, and
//! the one limit on trials kept in memory.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

/// Most trials a command keeps in memory at once (their per-trial rows, for files, tables and
/// figures). `simulate --summary-only` keeps none and has no limit.
pub const MAX_KEPT_TRIALS: u64 = 10_000_000;

/// Most worker threads.
pub const MAX_THREADS: usize = 1024;

/// Bytes one kept trial takes, for the message (the metrics and a few flip depths).
const BYTES_PER_KEPT_TRIAL: u64 = 256;

/// How many trials, from which seed, on how many threads.
#[derive(Debug, Clone, Args)]
pub struct TrialArgs {
    /// Number of trials: in all for simulate (default: the scenario's monte_carlo.trials), per
    /// set or per controller for bench (default 1000), per grid point for sweep (default 200).
    #[arg(long, short = 'n', allow_negative_numbers = true)]
    pub trials: Option<u64>,
    /// Master seed (default: the scenario's monte_carlo.seed).
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores; results do not depend on it).
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<usize>,
}

impl TrialArgs {
    /// The trial count, `default` when not given; at least 1.
    pub fn trials_or(&self, default: u64) -> Result<u64> {
        let n = self.trials.unwrap_or(default);
        if n == 0 {
            bail!("--trials is 0, allowed range [1, {}]", u64::MAX);
        }
        Ok(n)
    }

    /// The worker pool: `--threads` workers, or one per core.
    pub fn pool(&self) -> Result<rayon::ThreadPool> {
        if let Some(t) = self.threads
            && !(1..=MAX_THREADS).contains(&t)
        {
            bail!("--threads is {t}, allowed range [1, {MAX_THREADS}]");
        }
        Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads.unwrap_or(0))
            .build()?)
    }
}

/// Refuse up front a run that would keep more than [`MAX_KEPT_TRIALS`] trials: `trials` per
/// unit times `units` (sets, controllers). `hint` says how to run it in bounded memory.
pub fn check_kept(trials: u64, units: u64, hint: &str) -> Result<()> {
    let kept = trials.saturating_mul(units.max(1));
    if kept > MAX_KEPT_TRIALS {
        let gb = kept as f64 * BYTES_PER_KEPT_TRIAL as f64 / 1e9;
        let per = if units > 1 {
            format!(" × {units}")
        } else {
            String::new()
        };
        bail!(
            "--trials {trials}{per} keeps {kept} trials in memory (about {gb:.1} GB); at most \
             {MAX_KEPT_TRIALS} trials are kept, allowed --trials range [1, {}]; {hint}",
            MAX_KEPT_TRIALS / units.max(1)
        );
    }
    Ok(())
}

/// Where results go.
#[derive(Debug, Clone, Args)]
pub struct OutputArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write the results (CSV, JSON; bench and sweep add Markdown and PNG figures) into
    /// this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Whether to draw figures.
#[derive(Debug, Clone, Args)]
pub struct FigureArgs {
    /// With --out, do not draw the PNG figures.
    #[arg(long)]
    pub no_figures: bool,
}
