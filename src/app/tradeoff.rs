//! The design assistant's trade-off view: mean |targeting error| against mean rotations over a
//! range of s_s around the current value, from Monte Carlo trials of the bench's sweep
//! ([`crate::bench::sweep`]), computed on a background thread so the UI never waits.
//! Units: mm.

use std::sync::mpsc::{Receiver, channel};
use std::time::Instant;

use crate::bench::sweep::{self, Axis, Grid};
use crate::scenario::Scenario;

/// Trials per s_s value.
pub const TRIALS_PER_POINT: u64 = 100;

/// One s_s value's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TradeoffPoint {
    /// Switching threshold, mm.
    pub switching_threshold: f64,
    /// Mean number of rotations.
    pub mean_rotations: f64,
    /// Mean |final (targeting) error|, mm.
    pub mean_abs_targeting_error: f64,
    /// On the Pareto front of (rotations, targeting error).
    pub pareto: bool,
}

/// A finished computation.
#[derive(Debug, Clone)]
pub struct Tradeoff {
    /// Points by increasing s_s.
    pub points: Vec<TradeoffPoint>,
    /// The s_s the scenario uses, mm.
    pub current: f64,
    /// Wall-clock time the sweep took, s.
    pub seconds: f64,
    /// Trials in all.
    pub trials: u64,
}

/// The s_s values tried around `current` (×0.25 … ×3, always positive).
pub fn thresholds(current: f64) -> Vec<f64> {
    let base = if current.is_finite() && current > 0.0 {
        current
    } else {
        1.0
    };
    [0.25, 0.4, 0.55, 0.7, 0.85, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0]
        .iter()
        .map(|f| f * base)
        .collect()
}

/// Run the sweep now (blocking): `TRIALS_PER_POINT` trials at each of [`thresholds`].
pub fn compute(sc: &Scenario) -> Result<Tradeoff, String> {
    let t0 = Instant::now();
    let current = sc.controller.switching_threshold;
    let grid = Grid {
        axes: vec![Axis::new(sc, "s_s", thresholds(current))?],
    };
    let r = sweep::sweep_grid(sc, &grid, TRIALS_PER_POINT, sc.monte_carlo.seed)?;
    let points = r
        .points
        .iter()
        .map(|p| TradeoffPoint {
            switching_threshold: p.values[0],
            mean_rotations: p.stats.mean_rotations,
            mean_abs_targeting_error: p.stats.target_mean_abs_error_mm,
            pareto: p.pareto,
        })
        .collect::<Vec<_>>();
    Ok(Tradeoff {
        trials: TRIALS_PER_POINT * points.len() as u64,
        points,
        current,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The view's state: the last result and a computation in flight.
#[derive(Default)]
pub struct TradeoffView {
    /// The last finished result.
    pub result: Option<Result<Tradeoff, String>>,
    pending: Option<Receiver<Result<Tradeoff, String>>>,
}

impl TradeoffView {
    /// Start computing for `sc` on a background thread (a running one is superseded).
    pub fn start(&mut self, sc: Scenario) {
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            let _ = tx.send(compute(&sc));
        });
        self.pending = Some(rx);
    }

    /// True while a computation runs.
    pub fn busy(&self) -> bool {
        self.pending.is_some()
    }

    /// Take a finished result, if one arrived.
    pub fn poll(&mut self) {
        if let Some(rx) = &self.pending {
            match rx.try_recv() {
                Ok(r) => {
                    self.result = Some(r);
                    self.pending = None;
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => {}
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    self.result = Some(Err("the trade-off computation stopped".into()));
                    self.pending = None;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_larger_threshold_flips_less_and_the_current_value_is_swept() {
        let sc = crate::scenario::load("paper-set1").unwrap().scenario;
        let t = compute(&sc).unwrap();
        assert_eq!(t.points.len(), thresholds(1.0).len());
        assert!(
            t.points
                .iter()
                .any(|p| (p.switching_threshold - t.current).abs() < 1e-12)
        );
        let first = t.points.first().unwrap();
        let last = t.points.last().unwrap();
        assert!(
            first.mean_rotations > last.mean_rotations,
            "s_s {} gives {} rotations, s_s {} gives {}",
            first.switching_threshold,
            first.mean_rotations,
            last.switching_threshold,
            last.mean_rotations
        );
        assert!(t.points.iter().any(|p| p.pareto));
        assert_eq!(t.trials, TRIALS_PER_POINT * t.points.len() as u64);
    }
}
