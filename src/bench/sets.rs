//! `bench --sets`: Monte Carlo over a list of scenarios (by default the six Table II sets), one
//! [`TrialStats`] row per set next to the paper's row. Trials run through
//! [`montecarlo::simulate_trials`](crate::montecarlo::simulate_trials), so results are
//! bit-identical for a seed whatever the thread count.

use super::paper::{paper_row, paper_set_names, physics_set_names};
use super::report::{BenchReport, SetResult};
use super::stats::BatchStats;
use super::trends::paper_trends;
use crate::montecarlo::simulate_trials;
use crate::scenario::{self, Scenario, ScenarioError};
use crate::stats::TrialStats;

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
        let id = loaded.id();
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

/// The six bundled Table II sets with the physics beyond the kinematic model, in order.
pub fn physics_sets() -> Result<Vec<BenchSet>, ScenarioError> {
    physics_set_names()
        .iter()
        .map(|n| BenchSet::load(n))
        .collect()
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
        let metrics = simulate_trials(sc, set_seed, trials, |d| progress(done + d));
        done += trials;
        let paper = paper_row(&set.id).copied();
        results.push(SetResult {
            id: set.id.clone(),
            name: sc.name.clone(),
            origin: set.origin.clone(),
            seed: set_seed,
            target_radius_mm: sc.target.radius,
            stats: TrialStats::from_trials(&metrics),
            batch: paper.and_then(|p| BatchStats::from_trials(&metrics, p.trials)),
            paper,
            trials: metrics,
        });
    }
    let trends = paper_trends(&results);
    BenchReport {
        trials_per_set: trials,
        seed_override: seed,
        sets: results,
        trends,
    }
}
