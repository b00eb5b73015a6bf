//! What `bench --sets` produces: one [`SetResult`] per set and the [`BenchReport`] around them
//! (kept apart from the runner so the trends and the outputs read results without the runner).

use serde::Serialize;

use super::paper::PaperRow;
use super::stats::BatchStats;
use crate::session::TrialMetrics;
use crate::stats::TrialStats;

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
    /// The scenario's target radius, mm (the trends count the trials that land within it).
    pub target_radius_mm: f64,
    /// The table's columns over all trials.
    #[serde(flatten)]
    pub stats: TrialStats,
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

/// One of the paper's trends and whether the simulation shows it.
#[derive(Debug, Clone, Serialize)]
pub struct Trend {
    /// Short id, e.g. `set2-vs-set1`.
    pub id: &'static str,
    /// Which sets show it: `kinematic` (`paper-setN`) or `physics` (`paper-setN-physics`).
    pub model: &'static str,
    /// The paper's claim.
    pub claim: &'static str,
    /// What the paper's Table II shows for it.
    pub paper: String,
    /// What the simulation shows.
    pub simulated: String,
    /// True when the simulation shows the trend.
    pub reproduced: bool,
}
