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

    /// The image tracker, if this is one.
    pub fn image(&self) -> Option<&ImageTracker> {
        match self {
            Self::Image(t) => Some(t),
            Self::Noise(_) => None,
        }
    }
}
