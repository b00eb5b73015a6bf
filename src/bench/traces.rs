//! Data behind the Fig. 5-like figures, computed by re-running trials with an observer (the
//! observer does not change a trial: the same draw gives the same metrics). Units: mm, s.

use rayon::prelude::*;
use serde::Serialize;

use crate::events::{Event, Observer, Tick};
use crate::plant::TrialDraw;
use crate::scenario::Scenario;
use crate::session::{Session, TrialMetrics};
use crate::stats::percentile;

/// One point of a traced trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TracePoint {
    /// Depth z, mm.
    pub depth: f64,
    /// True deflection y, mm.
    pub y: f64,
    /// Tracker reading, mm (None before sensing, on dropouts and rejected outliers).
    pub measured: Option<f64>,
    /// Bevel side: +1 (mode 1, k > 0) or −1.
    pub bevel: i8,
}

/// A flip of a traced trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlipPoint {
    /// Depth at the flip's start, mm.
    pub depth: f64,
    /// Deflection there, mm.
    pub y: f64,
    /// Bevel side after the flip.
    pub to_bevel: i8,
}

/// One trial, tick by tick (Fig. 5 (a), (c), …: deflection, flips and bevel pattern).
#[derive(Debug, Clone, Serialize)]
pub struct TrialTrace {
    /// Trial index.
    pub trial: u64,
    /// Desired deflection y_d, mm.
    pub target_deflection: f64,
    /// Target depth, mm.
    pub target_depth: f64,
    /// Every controller clock slot.
    pub points: Vec<TracePoint>,
    /// Every flip.
    pub flips: Vec<FlipPoint>,
    /// The trial's metrics (equal to `Session::simulate` for the same seed and index).
    pub metrics: TrialMetrics,
}

#[derive(Default)]
struct TraceCollector {
    points: Vec<TracePoint>,
    flips: Vec<FlipPoint>,
    last_y: f64,
}

impl Observer for TraceCollector {
    fn on_tick(&mut self, t: &Tick) {
        self.last_y = t.position.y;
        self.points.push(TracePoint {
            depth: t.position.z,
            y: t.position.y,
            measured: t.measured,
            bevel: t.bevel,
        });
    }
    fn on_event(&mut self, e: &Event) {
        if let Event::FlipStarted {
            depth, to_bevel, ..
        } = e
        {
            self.flips.push(FlipPoint {
                depth: *depth,
                y: self.last_y,
                to_bevel: *to_bevel,
            });
        }
    }
}

/// Trace trial `index` of `sc` under master seed `seed`.
pub fn trace_trial(sc: &Scenario, seed: u64, index: u64) -> TrialTrace {
    let mut rec = TraceCollector::default();
    let mut session = Session::new(sc, &TrialDraw::draw(sc, seed, index));
    let metrics = session.run_to_end(&mut rec);
    let end = session.tip_position();
    rec.points.push(TracePoint {
        depth: end.z,
        y: end.y,
        measured: None,
        bevel: session.bevel(),
    });
    TrialTrace {
        trial: index,
        target_deflection: sc.target.deflection,
        target_depth: sc.insertion.depth,
        points: rec.points,
        flips: rec.flips,
        metrics,
    }
}

/// The spread of e = y − y_d over trials as a function of depth (Fig. 5 (b), (d), …).
#[derive(Debug, Clone, Serialize)]
pub struct ErrorEnvelope {
    /// Bin centres, mm.
    pub depth: Vec<f64>,
    /// 5th percentile of e per bin, mm.
    pub p05: Vec<f64>,
    /// Median of e per bin, mm.
    pub p50: Vec<f64>,
    /// 95th percentile of e per bin, mm.
    pub p95: Vec<f64>,
    /// The first few trials' e against depth, mm (drawn as lines, like the paper's six trials).
    pub examples: Vec<Vec<(f64, f64)>>,
    /// Trials used.
    pub trials: u64,
}

#[derive(Default)]
struct ErrorCollector {
    samples: Vec<(f64, f64)>,
}

impl Observer for ErrorCollector {
    fn on_tick(&mut self, t: &Tick) {
        if t.sensed {
            self.samples
                .push((t.position.z, t.error.unwrap_or(f64::NAN)));
        }
    }
}

/// Envelope of e over trials 0..`trials` in depth bins of `bin` mm; keeps `examples` traces.
pub fn error_envelope(
    sc: &Scenario,
    seed: u64,
    trials: u64,
    bin: f64,
    examples: usize,
) -> ErrorEnvelope {
    let runs: Vec<Vec<(f64, f64)>> = (0..trials)
        .into_par_iter()
        .map(|i| {
            let mut rec = ErrorCollector::default();
            Session::new(sc, &TrialDraw::draw(sc, seed, i)).run_to_end(&mut rec);
            rec.samples
        })
        .collect();
    let bins = (sc.insertion.depth / bin).ceil().max(1.0) as usize;
    let mut per_bin: Vec<Vec<f64>> = vec![Vec::new(); bins];
    for run in &runs {
        for &(z, e) in run {
            let k = ((z / bin) as usize).min(bins - 1);
            per_bin[k].push(e);
        }
    }
    let mut env = ErrorEnvelope {
        depth: vec![],
        p05: vec![],
        p50: vec![],
        p95: vec![],
        examples: vec![],
        trials,
    };
    for (k, values) in per_bin.iter().enumerate() {
        if values.is_empty() {
            continue;
        }
        env.depth.push((k as f64 + 0.5) * bin);
        env.p05.push(percentile(values, 0.05));
        env.p50.push(percentile(values, 0.5));
        env.p95.push(percentile(values, 0.95));
    }
    env.examples = runs.into_iter().take(examples).collect();
    env
}
