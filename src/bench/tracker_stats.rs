//! How far the image tracker's readings are from the truth: bias, spread, lag behind the tip,
//! outliers and dropouts, over the readings of many trials of a scenario run with
//! `sensing.kind = "image"`. The figures say how to set the Gaussian tracker
//! (`sensing.noise`, `sensing.dropout`, …) so that it behaves like the image tracker. A reading
//! is compared with the tip at the tick it reaches the controller: with `sensing.latency` the
//! latency shows up as lag.

use rayon::prelude::*;
use serde::Serialize;

use crate::events::{Observer, Tick};
use crate::plant::TrialDraw;
use crate::scenario::{Scenario, SensingKind};
use crate::session::Session;

/// Readings further than this many robust σ from the bias count as outliers.
pub const OUTLIER_SIGMAS: f64 = 5.0;

/// The image tracker's error statistics (reading − true tip deflection), mm and s.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackerStats {
    /// Trials run.
    pub trials: u64,
    /// Tracker frames after the tip entered the images.
    pub frames: u64,
    /// Frames with a reading.
    pub readings: u64,
    /// Fraction of frames without a reading (the needle not found).
    pub dropout_rate: f64,
    /// Mean error, mm.
    pub bias_mm: f64,
    /// Robust σ of the error (1.4826 × MAD), mm: the Gaussian tracker's `sensing.noise`.
    pub sigma_mm: f64,
    /// Plain standard deviation of the error (outliers included), mm.
    pub std_mm: f64,
    /// Lag behind the tip: the error's regression on the true ẏ is −lag·ẏ, s.
    pub lag_s: f64,
    /// Fraction of readings further than [`OUTLIER_SIGMAS`] robust σ from the bias.
    pub outlier_rate: f64,
    /// Largest |error|, mm.
    pub max_abs_error_mm: f64,
}

#[derive(Default)]
struct Collect {
    errors: Vec<(f64, f64)>,
    frames: u64,
}

impl Observer for Collect {
    fn on_tick(&mut self, t: &Tick) {
        if !t.sensed {
            return;
        }
        self.frames += 1;
        if let Some(m) = t.measured {
            let rate = t.speed * t.theta.tan();
            self.errors.push((m - t.position.y, rate));
        }
    }
}

/// Characterise the image tracker on `trials` trials of `sc` (forced to `sensing.kind =
/// "image"`) under master seed `seed`; results do not depend on the thread count.
pub fn tracker_stats(sc: &Scenario, trials: u64, seed: u64) -> TrackerStats {
    let mut sc = sc.clone();
    sc.sensing.kind = SensingKind::Image;
    let per_trial: Vec<Collect> = (0..trials)
        .into_par_iter()
        .map(|i| {
            let mut c = Collect::default();
            Session::new(&sc, &TrialDraw::draw(&sc, seed, i)).run_to_end(&mut c);
            c
        })
        .collect();
    let frames: u64 = per_trial.iter().map(|c| c.frames).sum();
    let all: Vec<(f64, f64)> = per_trial.into_iter().flat_map(|c| c.errors).collect();
    summarize(trials, frames, &all)
}

/// The statistics of `(error, true ẏ)` pairs from `frames` frames of `trials` trials.
pub fn summarize(trials: u64, frames: u64, all: &[(f64, f64)]) -> TrackerStats {
    let n = all.len();
    let nf = n.max(1) as f64;
    let mean = all.iter().map(|e| e.0).sum::<f64>() / nf;
    let std = (all.iter().map(|e| (e.0 - mean).powi(2)).sum::<f64>() / nf).sqrt();
    let mut dev: Vec<f64> = all.iter().map(|e| e.0).collect();
    let median = crate::stats::median(&dev);
    for d in &mut dev {
        *d = (*d - median).abs();
    }
    let sigma = 1.4826 * crate::stats::median(&dev);
    let inliers: Vec<&(f64, f64)> = all
        .iter()
        .filter(|e| (e.0 - median).abs() <= OUTLIER_SIGMAS * sigma.max(1e-9))
        .collect();
    // Least squares of error = a + b·ẏ over the inliers: lag = −b.
    let ni = inliers.len().max(1) as f64;
    let (mx, my) = (
        inliers.iter().map(|e| e.1).sum::<f64>() / ni,
        inliers.iter().map(|e| e.0).sum::<f64>() / ni,
    );
    let sxx: f64 = inliers.iter().map(|e| (e.1 - mx).powi(2)).sum();
    let sxy: f64 = inliers.iter().map(|e| (e.1 - mx) * (e.0 - my)).sum();
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    TrackerStats {
        trials,
        frames,
        readings: n as u64,
        dropout_rate: if frames > 0 {
            1.0 - n as f64 / frames as f64
        } else {
            0.0
        },
        bias_mm: mean,
        sigma_mm: sigma,
        std_mm: std,
        lag_s: -slope,
        outlier_rate: (n - inliers.len()) as f64 / nf,
        max_abs_error_mm: all.iter().map(|e| e.0.abs()).fold(0.0, f64::max),
    }
}
