//! The tracker a session samples: the Gaussian model or the image-guided one
//! (`sensing.kind`). The controller side sees only its readings.

use glam::DVec3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::gaussian::{GaussianTracker, Reading};
use super::image::ImageTracker;
use super::rng::Xoshiro256pp;
use crate::scenario::{Scenario, SensingKind};

/// One trial's tracker.
#[derive(Debug, Clone)]
pub enum Tracker {
    /// The truth plus noise.
    Noise(GaussianTracker),
    /// Images, detection and the shape fit.
    Image(Box<ImageTracker>),
}

/// The Gaussian tracker's lateral axis: its noise std (mm) and its own generator, so the
/// in-plane readings are drawn exactly as without it.
#[derive(Debug, Clone)]
pub struct LateralNoise {
    noise: f64,
    rng: Xoshiro256pp,
}

impl LateralNoise {
    /// The x axis of `sc`'s Gaussian tracker (`sensing.noise_x`, default `sensing.noise`), for
    /// the trial whose tracker seed is `seed`.
    pub fn new(sc: &Scenario, seed: u64) -> Self {
        Self {
            noise: sc.sensing.noise_x.unwrap_or(sc.sensing.noise),
            rng: Xoshiro256pp::seed_from_u64(seed ^ 0x5851_F42D_4C95_7F2D),
        }
    }

    /// The noise σ (mm) and the generator, for a fast path that draws exactly as
    /// [`measure`](Self::measure) does.
    #[inline]
    pub(crate) fn plain(&mut self) -> (f64, &mut Xoshiro256pp) {
        (self.noise, &mut self.rng)
    }

    /// A reading of the true x, mm.
    pub fn measure(&mut self, x_true: f64) -> f64 {
        if self.noise > 0.0 {
            let g: f64 =
                rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut self.rng);
            x_true + self.noise * g
        } else {
            x_true
        }
    }
}

impl Tracker {
    /// The tracker `sc.sensing.kind` asks for, drawing from a xoshiro256++ generator seeded
    /// with `seed`.
    pub fn new(sc: &Scenario, seed: u64) -> Self {
        match sc.sensing.kind {
            SensingKind::Noise => Self::Noise(GaussianTracker::new(
                &sc.sensing,
                Xoshiro256pp::seed_from_u64(seed),
            )),
            SensingKind::Image => Self::Image(Box::new(ImageTracker::new(
                sc.ultrasound.clone(),
                Xoshiro256PlusPlus::seed_from_u64(seed),
            ))),
        }
    }

    /// The noise std and generator of a noise-only Gaussian tracker (the fast path's draw).
    pub(crate) fn plain_noise(&mut self) -> Option<(f64, &mut Xoshiro256pp)> {
        match self {
            Self::Noise(u) => u.plain_noise(),
            Self::Image(_) => None,
        }
    }

    /// The actuator's record of where the tip went (used by the image tracker's shaft).
    #[inline]
    pub fn observe_tip(&mut self, tip: DVec3) {
        if let Self::Image(t) = self {
            t.observe_tip(tip);
        }
    }

    /// One reading: of the true deflection `y_true` (noise), or of a frame taken `dt` s after
    /// the last in tissue of `echogenicity` (image).
    #[inline]
    pub fn measure(&mut self, y_true: f64, dt: f64, echogenicity: f64) -> Reading {
        match self {
            Self::Noise(u) => u.measure(y_true),
            Self::Image(t) => match t.measure(dt, echogenicity).estimate {
                Some(e) => Reading::Found {
                    y: e.y,
                    outlier: false,
                },
                None => Reading::Missing,
            },
        }
    }

    /// The lateral coordinate of the reading [`measure`](Self::measure) just took, mm:
    /// the Gaussian model's x with `lateral`'s noise, or the image's shape fit of x(z)
    /// extrapolated to the tip, as its y is (the same frame's fit). `None`: not found.
    pub fn measure_lateral(&mut self, x_true: f64, lateral: &mut LateralNoise) -> Option<f64> {
        match self {
            Self::Noise(_) => Some(lateral.measure(x_true)),
            Self::Image(t) => t.last_outcome()?.estimate.map(|e| e.x),
        }
    }

    /// The image tracker, if this is one.
    pub fn image(&self) -> Option<&ImageTracker> {
        match self {
            Self::Image(t) => Some(t),
            Self::Noise(_) => None,
        }
    }
}
