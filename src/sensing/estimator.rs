//! Estimators of the deflection and its derivatives from tracker readings: `exact` (the truth,
//! for verification) and `polyfit` (the paper's least-squares filter, in time for the time
//! surface, in depth for the depth surface), with an optional outlier gate.

use super::depthfit::DepthPolyfit;
use super::polyfit::TimePolyfit;
use crate::scenario::{DerivativeKind, Scenario, SurfaceKind};

/// Estimated deflection and derivatives at the newest sample.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// Deflection y, mm.
    pub y: f64,
    /// dy/dt, mm/s.
    pub dy_dt: f64,
    /// dy/dz (dimensionless).
    pub dy_dz: f64,
}

/// The truth at the moment a frame was captured, for the `exact` estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaptureTruth {
    /// Depth, mm.
    pub z: f64,
    /// Deflection, mm.
    pub y: f64,
    /// tan θ of the tip angle θ.
    pub tan_theta: f64,
    /// Insertion speed, mm/s.
    pub speed: f64,
}

/// What became of one reading in the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorOutput {
    /// The estimate after this reading, if the estimator has enough data.
    pub estimate: Option<Estimate>,
    /// True when the outlier gate refused the reading.
    pub rejected: bool,
}

#[derive(Debug, Clone)]
enum Kind {
    Exact,
    Time(Box<TimePolyfit>),
    Depth(DepthPolyfit),
}

/// A deflection/derivative estimator.
#[derive(Debug, Clone)]
pub struct Estimator {
    kind: Kind,
    gate: f64,
    rejected_in_a_row: u32,
    last: Option<(f64, Estimate)>,
}

/// After this many consecutive rejections the gate re-locks on the new readings.
const MAX_REJECTS_IN_A_ROW: u32 = 3;

impl Estimator {
    /// The estimator a scenario asks for.
    pub fn for_scenario(sc: &Scenario) -> Self {
        let s = &sc.sensing;
        let samples = ((s.window * s.rate).round() as usize).max(s.degree as usize + 2);
        let kind =
            match (s.derivative, sc.controller.surface) {
                (DerivativeKind::Exact, _) => Kind::Exact,
                (DerivativeKind::Polyfit, SurfaceKind::Time) => Kind::Time(Box::new(
                    TimePolyfit::new(s.degree as usize, samples, 1.0 / s.rate),
                )),
                (DerivativeKind::Polyfit, SurfaceKind::Depth) => Kind::Depth(DepthPolyfit::new(
                    s.degree as usize,
                    s.window * sc.insertion.speed,
                    samples * 4,
                )),
            };
        Self {
            kind,
            gate: s.outlier_gate,
            rejected_in_a_row: 0,
            last: None,
        }
    }

    /// Feed one clock slot like [`push`](Self::push) for a caller that does not need the
    /// estimate now (a controller in its hold-off with nobody watching): the time-domain fit
    /// without an outlier gate takes the reading without solving for the fit, which leaves it
    /// exactly where `push` would (the fit is a function of the moments alone).
    #[inline]
    pub fn push_unsolved(&mut self, reading: Option<f64>, truth: &CaptureTruth) -> EstimatorOutput {
        if self.gate == 0.0
            && let Kind::Time(fit) = &mut self.kind
        {
            fit.push_unsolved(reading);
            return EstimatorOutput {
                estimate: None,
                rejected: false,
            };
        }
        self.push(reading, truth)
    }

    /// Feed one clock slot: the reading (None if missing or non-finite) and the truth at capture.
    #[inline]
    pub fn push(&mut self, reading: Option<f64>, truth: &CaptureTruth) -> EstimatorOutput {
        // The common case on its own: the time-domain fit without an outlier gate.
        if self.gate == 0.0
            && let Kind::Time(fit) = &mut self.kind
        {
            let estimate = fit.push(reading).map(|f| Estimate {
                y: f.value,
                dy_dt: f.slope,
                dy_dz: if truth.speed > 1e-9 {
                    f.slope / truth.speed
                } else {
                    0.0
                },
            });
            return EstimatorOutput {
                estimate,
                rejected: false,
            };
        }
        let mut reading = reading.filter(|v| v.is_finite());
        let mut rejected = false;
        if let (Some(y), true) = (reading, self.gate > 0.0)
            && let Some(pred) = self.predict(truth.z)
        {
            if (y - pred).abs() > self.gate && self.rejected_in_a_row < MAX_REJECTS_IN_A_ROW {
                rejected = true;
                reading = None;
                self.rejected_in_a_row += 1;
            } else {
                self.rejected_in_a_row = 0;
            }
        }
        let speed = truth.speed;
        let estimate = match &mut self.kind {
            Kind::Exact => reading.map(|_| Estimate {
                y: truth.y,
                dy_dt: speed * truth.tan_theta / (1.0 + truth.tan_theta * truth.tan_theta).sqrt(),
                dy_dz: truth.tan_theta,
            }),
            Kind::Time(fit) => fit.push(reading).map(|f| Estimate {
                y: f.value,
                dy_dt: f.slope,
                dy_dz: if speed > 1e-9 { f.slope / speed } else { 0.0 },
            }),
            Kind::Depth(fit) => fit.push(truth.z, reading).map(|f| Estimate {
                y: f.value,
                dy_dt: f.slope * speed,
                dy_dz: f.slope,
            }),
        };
        if let Some(e) = estimate {
            self.last = Some((truth.z, e));
        }
        EstimatorOutput { estimate, rejected }
    }

    /// Forget every sample (after a gap longer than the fit's window).
    pub fn reset(&mut self) {
        match &mut self.kind {
            Kind::Exact => {}
            Kind::Time(fit) => fit.reset(),
            Kind::Depth(fit) => fit.reset(),
        }
        self.rejected_in_a_row = 0;
        self.last = None;
    }

    /// How many clock slots of dropouts clear the fit (its window in samples).
    pub fn window_slots(&self) -> u64 {
        match &self.kind {
            Kind::Exact => 1,
            Kind::Time(fit) => fit.window_samples() as u64,
            Kind::Depth(_) => u64::MAX,
        }
    }

    /// The time-domain fit when it is used without an outlier gate (the common Monte Carlo case).
    pub(crate) fn plain_time_fit(&mut self) -> Option<&mut TimePolyfit> {
        match &mut self.kind {
            Kind::Time(fit) if self.gate == 0.0 => Some(fit),
            _ => None,
        }
    }

    fn predict(&self, z: f64) -> Option<f64> {
        match &self.kind {
            Kind::Time(fit) => fit.predict_next(),
            _ => self.last.map(|(z0, e)| e.y + e.dy_dz * (z - z0)),
        }
    }
}
