//! Monte Carlo over a scenario's randomness: trials in parallel with rayon, each from its own
//! generators (master seed + trial index), delivered in trial order, so a run is bit-identical
//! whatever the thread count. Trials run in chunks: a caller that only needs the statistics
//! ([`summarize_trials`]) holds one chunk at a time, whatever the number of trials.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::scenario::Scenario;
use crate::session::{Session, TrialMetrics};
use crate::stats::{RunStats, RunStatsBuilder};

/// Trials per chunk: large enough to keep every core busy and reporting costs nothing, small
/// enough that a chunk's metrics take well under a megabyte.
pub const CHUNK: u64 = 2048;

/// Run trials `0..trials` of `sc` with master seed `seed` in parallel chunks, handing each
/// chunk to `on_chunk` in trial order. Stops early, between chunks, once `stop` is set.
/// Returns the number of trials run.
pub fn for_each_chunk<F: FnMut(&[TrialMetrics])>(
    sc: &Scenario,
    seed: u64,
    trials: u64,
    stop: &AtomicBool,
    mut on_chunk: F,
) -> u64 {
    let mut chunk = Vec::with_capacity(CHUNK.min(trials) as usize);
    let mut start = 0;
    while start < trials && !stop.load(Ordering::Relaxed) {
        let end = (start + CHUNK).min(trials);
        chunk.clear();
        chunk.par_extend(
            (start..end)
                .into_par_iter()
                .map(|i| Session::simulate(sc, seed, i)),
        );
        on_chunk(&chunk);
        start = end;
    }
    start
}

/// Run `trials` trials of `sc` with master seed `seed`, in parallel, and keep every trial, in
/// order. `progress` is called with the number of trials done after each chunk.
pub fn run_trials<F: FnMut(u64)>(
    sc: &Scenario,
    seed: u64,
    trials: u64,
    mut progress: F,
) -> Vec<TrialMetrics> {
    let mut out = Vec::with_capacity(trials as usize);
    let never = AtomicBool::new(false);
    for_each_chunk(sc, seed, trials, &never, |chunk| {
        out.extend_from_slice(chunk);
        progress(out.len() as u64);
    });
    out
}

/// The statistics of `trials` trials in constant memory (no trial is kept). `progress` gets the
/// trials done after each chunk; once `stop` is set the run ends after the current chunk and the
/// statistics cover the trials run so far (`RunStats::trials` says how many).
pub fn summarize_trials<F: FnMut(u64)>(
    sc: &Scenario,
    seed: u64,
    trials: u64,
    stop: &AtomicBool,
    mut progress: F,
) -> RunStats {
    let mut stats = RunStatsBuilder::default();
    for_each_chunk(sc, seed, trials, stop, |chunk| {
        stats.extend(chunk);
        progress(stats.trials());
    });
    stats.finish()
}
