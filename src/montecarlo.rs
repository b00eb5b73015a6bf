//! Monte Carlo over a scenario's randomness: trials in parallel with rayon, each from its own
//! generators (master seed + trial index), delivered in trial order, so a run is bit-identical
//! whatever the thread count; they run in lock-step lanes where the scenario allows
//! ([`lanes`]). Trials run in chunks: a caller that only needs the statistics
//! ([`summarize_trials`]) holds one chunk at a time, whatever the number of trials.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::scenario::Scenario;
use crate::session::{TrialMetrics, lanes};
use crate::stats::{TrialStats, TrialStatsBuilder};

/// Trials per chunk: large enough that the wait for a chunk's last block and the reporting cost
/// little (a chunk of paper-set1 takes about 90 ms on two cores), small enough that a chunk's
/// metrics take about 2 MB.
pub const CHUNK: u64 = 8192;

/// Trials per parallel task at most: each runs in lock-step lanes ([`lanes::simulate_range`]);
/// the last few of a block run alone, so a block is long, yet a chunk still has 32 blocks to
/// share out.
pub const BLOCK: u64 = 256;

/// Trials per parallel task for a chunk of `n` trials: [`BLOCK`], or fewer so every thread
/// gets about four tasks (a run of a few hundred slow trials, the image tracker's, would
/// otherwise be one block on one core).
pub fn block_size(n: u64) -> u64 {
    let threads = rayon::current_num_threads().max(1) as u64;
    n.div_ceil(4 * threads).clamp(1, BLOCK)
}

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
        let block = block_size(end - start);
        let blocks = (end - start).div_ceil(block);
        chunk.par_extend((0..blocks).into_par_iter().flat_map_iter(|b| {
            let from = start + b * block;
            lanes::simulate_range(sc, seed, from..(from + block).min(end))
        }));
        on_chunk(&chunk);
        start = end;
    }
    start
}

/// Run `trials` trials of `sc` with master seed `seed`, in parallel, and keep every trial, in
/// order. `progress` is called with the number of trials done after each chunk.
pub fn simulate_trials<F: FnMut(u64)>(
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
/// statistics cover the trials run so far (`TrialStats::trials` says how many).
pub fn summarize_trials<F: FnMut(u64)>(
    sc: &Scenario,
    seed: u64,
    trials: u64,
    stop: &AtomicBool,
    mut progress: F,
) -> TrialStats {
    let mut stats = TrialStatsBuilder::default();
    for_each_chunk(sc, seed, trials, stop, |chunk| {
        stats.extend(chunk);
        progress(stats.trials());
    });
    stats.finish()
}
