//! The Gaussian tracker (`sensing.kind = "noise"`): what the controller is given instead of
//! the truth. Samples the tip deflection on a fixed clock with Gaussian noise, dropouts and
//! rare outliers (mm). The image tracker (`sensing.kind = "image"`) is `sensing::image`.

use super::rng::Xoshiro256pp;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::scenario::SensingSpec;

/// One tracker reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// The tip was found at this deflection (mm); `outlier` marks a gross tracking error.
    Found {
        /// Measured deflection, mm.
        y: f64,
        /// True when this reading was corrupted by an outlier.
        outlier: bool,
    },
    /// The tip was not found in this frame.
    Missing,
}

impl Reading {
    /// The measured value, if any.
    pub fn value(&self) -> Option<f64> {
        match self {
            Reading::Found { y, .. } => Some(*y),
            Reading::Missing => None,
        }
    }
}

/// Noise model of the tracker.
#[derive(Debug, Clone)]
pub struct GaussianTracker {
    noise: f64,
    dropout: f64,
    outlier_rate: f64,
    outlier_magnitude: f64,
    rng: Xoshiro256pp,
}

impl GaussianTracker {
    /// A tracker with the noise model of `spec`, drawing from `rng`.
    pub fn new(spec: &SensingSpec, rng: Xoshiro256pp) -> Self {
        Self {
            noise: spec.noise,
            dropout: spec.dropout,
            outlier_rate: spec.outlier_rate,
            outlier_magnitude: spec.outlier_magnitude,
            rng,
        }
    }

    /// For noise-only trackers (no dropouts, no outliers): the noise std (mm) and the generator,
    /// so a hot loop can draw `y_true + noise·N(0, 1)` exactly as [`measure`](Self::measure) does.
    pub(crate) fn plain_noise(&mut self) -> Option<(f64, &mut Xoshiro256pp)> {
        (self.dropout == 0.0 && self.outlier_rate == 0.0).then_some((self.noise, &mut self.rng))
    }

    /// Image the tip at true deflection `y_true` (mm).
    #[inline]
    pub fn measure(&mut self, y_true: f64) -> Reading {
        if self.dropout > 0.0 && self.rng.random::<f64>() < self.dropout {
            return Reading::Missing;
        }
        let mut y = y_true;
        if self.noise > 0.0 {
            let g: f64 = StandardNormal.sample(&mut self.rng);
            y += self.noise * g;
        }
        let mut outlier = false;
        if self.outlier_rate > 0.0 && self.rng.random::<f64>() < self.outlier_rate {
            y += self.outlier_magnitude * (2.0 * self.rng.random::<f64>() - 1.0);
            outlier = true;
        }
        Reading::Found { y, outlier }
    }
}
