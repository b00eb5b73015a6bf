//! The physics the paper's kinematic model leaves out, each a switchable model with its source
//! and a closed form (mm, s, rad, N):
//!
//! - [`torsion`]: the shaft twists against friction along the inserted length, so the tip's
//!   roll lags the base's (Reed et al., IEEE TBME 2011).
//! - [`speed`]: the path curvature depends on the insertion speed.
//! - [`kelvin`]: the bevel's lateral force displaces the tissue around the tip and the target
//!   with it (Kelvin's solution for a point force in an elastic solid).
//! - [`lookback`]: a tracker that measures the shaft a little behind the tip.
//!
//! [`Mechanics`] holds the models a scenario turns on; with every key at its default it is
//! empty and a session runs exactly as the kinematic model alone.

pub mod kelvin;
pub mod lookback;
pub mod speed;
pub mod torsion;

use crate::scenario::Scenario;

pub use kelvin::TissuePush;
pub use speed::SpeedCurvature;
pub use torsion::Torsion;

/// The models a scenario turns on (`None` = off).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Mechanics {
    /// Torsional lag of the tip behind the base.
    pub torsion: Option<Torsion>,
    /// Speed-dependent curvature.
    pub speed: Option<SpeedCurvature>,
    /// Tissue (and target) displacement by the bevel's force.
    pub push: Option<TissuePush>,
    /// How far behind the tip the Gaussian tracker measures, mm.
    pub behind_tip: Option<f64>,
}

impl Mechanics {
    /// The models `sc` turns on.
    pub fn for_scenario(sc: &Scenario) -> Self {
        Self {
            torsion: Torsion::for_scenario(sc),
            speed: SpeedCurvature::for_scenario(sc),
            push: TissuePush::for_scenario(sc),
            behind_tip: (sc.sensing.behind_tip > 0.0).then_some(sc.sensing.behind_tip),
        }
    }

    /// True when no model is on: the kinematic model alone.
    pub fn is_off(&self) -> bool {
        *self == Self::default()
    }

    /// The path curvature (1/mm) of a tissue curvature `kappa` at insertion speed `speed`
    /// (mm/s): `kappa` itself unless the speed law is on.
    #[inline]
    pub fn curvature(&self, kappa: f64, speed: f64) -> f64 {
        match &self.speed {
            Some(law) => kappa * law.factor(speed),
            None => kappa,
        }
    }

    /// The deflection the Gaussian tracker reads (mm) of a tip at deflection `y` (mm), angle
    /// `theta` (rad) and depth `depth` (mm) on an arc of signed in-plane curvature `k` (1/mm):
    /// `y` itself unless the tracker reads behind the tip.
    pub fn reading(&self, y: f64, theta: f64, k: f64, depth: f64) -> f64 {
        match self.behind_tip {
            Some(back) => lookback::deflection_behind(y, theta, k, back.min(depth.max(0.0))),
            None => y,
        }
    }
}
