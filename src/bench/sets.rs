//! `bench --sets`: Monte Carlo over a list of scenarios (by default the six Table II sets), one
//! [`SetStats`] row per set next to the paper's row. Trials run through
//! [`montecarlo::run_trials`], so results are bit-identical for a seed whatever the thread count.

use serde::Serialize;

use super::paper::{PaperRow, paper_row, paper_set_names};
use super::stats::{BatchStats, SetStats};
use super::trends::{Trend, paper_trends};
use crate::montecarlo::run_trials;
use crate::scenario::{self, Scenario, ScenarioError};
use crate::session::TrialMetrics;

/// A scenario to bench, with a short id (the bundled name or the file stem).
#[derive(Debug, Clone)]
pub struct BenchSet {
    /// Short id, e.g. `paper-set1`.
    pub id: String,
    /// A path or `bundled:<name>`.
    pub origin: String,
    /// The scenario.
    pub scenario: Scenario,
}

impl BenchSet {
    /// Load a set from a path or a bundled name.
    pub fn load(spec: &str) -> Result<Self, ScenarioError> {
        let loaded = scenario::load(spec)?;
        let id = match loaded.origin.strip_prefix("bundled:") {
            Some(name) => name.to_string(),
            None => std::path::Path::new(spec)
                .file_stem()
                .map_or_else(|| spec.to_string(), |s| s.to_string_lossy().into_owned()),
        };
        Ok(Self {
            id,
            origin: loaded.origin,
            scenario: loaded.scenario,
        })
    }
}

/// The six bundled Table II sets, in order.
pub fn paper_sets() -> Result<Vec<BenchSet>, ScenarioError> {
    paper_set_names().into_iter().map(BenchSet::load).collect()
}

/// One set's results.
#[derive(Debug, Clone, Serialize)]
pub struct SetResult {
    /// Short id.
    pub id: String,
    /// Scenario title.
    pub name: String,
    /// A path or `bundled:<name>`.
    pub origin: String,
    /// Master seed used.
    pub seed: u64,
    /// The table's columns over all trials.
    #[serde(flatten)]
    pub stats: SetStats,
    /// Extremes over batches of the paper's size (paper sets only).
    pub batch: Option<BatchStats>,
    /// The paper's own row (paper sets only).
    pub paper: Option<PaperRow>,
    /// Every trial, in order (not serialised here: written to trials.csv / trials.json).
    #[serde(skip)]
    pub trials: Vec<TrialMetrics>,
}

/// The whole bench run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Trials per set.
    pub trials_per_set: u64,
    /// The master seed given on the command line (None: each set's monte_carlo.seed).
    pub seed_override: Option<u64>,
    /// Per-set results, in the order asked.
    pub sets: Vec<SetResult>,
    /// The paper's trends, checked on the simulated sets (those present).
    pub trends: Vec<Trend>,
}

/// Run `trials` trials of every set. `seed`: one master seed for every set (common random
/// numbers: trial i of each set draws the same initial angle, curvature scale and noise), or
/// `None` for each scenario's own `monte_carlo.seed`. `progress` gets the total trials done.
pub fn run_sets<F: FnMut(u64)>(
    sets: &[BenchSet],
    trials: u64,
    seed: Option<u64>,
    mut progress: F,
) -> BenchReport {
    let mut results = Vec::with_capacity(sets.len());
    let mut done = 0;
    for set in sets {
        let sc = &set.scenario;
        let set_seed = seed.unwrap_or(sc.monte_carlo.seed);
        let metrics = run_trials(sc, set_seed, trials, |d| progress(done + d));
        done += trials;
        let paper = paper_row(&set.id).copied();
        results.push(SetResult {
            id: set.id.clone(),
            name: sc.name.clone(),
            origin: set.origin.clone(),
            seed: set_seed,
            stats: SetStats::from_trials(&metrics),
            batch: paper.and_then(|p| BatchStats::from_trials(&metrics, p.trials)),
            paper,
            trials: metrics,
        });
    }
    let trends = paper_trends(sets, &results);
    BenchReport {
        trials_per_set: trials,
        seed_override: seed,
        sets: results,
        trends,
    }
}
