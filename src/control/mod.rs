//! Bevel-flip controllers behind one interface: the paper's sliding surface with Table I
//! hysteresis, and the baselines (none, bang-bang, threshold, duty-cycle). A controller only
//! decides; the session turns a decision into an axial rotation.
//!
//! Bevel convention: `+1` = mode 1 (k > 0, curves toward +y), `−1` = mode 2 (k < 0).

mod baselines;
mod duty3d;
mod duty_cycle;
mod sliding;
pub mod sliding3d;

pub use baselines::{BangBang, Threshold};
pub use duty_cycle::DutyCycle;
pub use duty3d::Duty3d;
pub use sliding::{SlidingController, SlidingSurface};
pub use sliding3d::{Sliding3d, Spin3d};

use serde::{Deserialize, Serialize};

use crate::scenario::{ControllerKind, Scenario};

/// What a controller sees at one tracker sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlInput {
    /// Simulated time, s.
    pub time: f64,
    /// Time since the tracker first saw the tip, s.
    pub since_sensing: f64,
    /// Estimated deflection error e = y − y_d, mm.
    pub e: f64,
    /// Estimated de/dt, mm/s.
    pub de_dt: f64,
    /// Estimated de/dz (dimensionless).
    pub de_dz: f64,
    /// The bevel side the needle has, or is rotating to (+1 / −1).
    pub bevel: i8,
    /// The lateral channel (x), for the 3D controller; `None` where it is not measured.
    pub lateral: Option<LateralInput>,
    /// The roll the controller side believes the bevel has (or is rolling to), rad: 0 bends
    /// toward +y, and a roll φ right-handed about +z bends toward (−sin φ, cos φ).
    pub roll: f64,
}

/// The estimated lateral error at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralInput {
    /// e_x = x − x_d, mm.
    pub e: f64,
    /// de_x/dt, mm/s.
    pub de_dt: f64,
    /// de_x/dz (dimensionless).
    pub de_dz: f64,
    /// Depth still to go to the target, mm.
    pub to_go: f64,
}

/// What the session should do.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "action")]
pub enum Action {
    /// Keep the bevel where it is.
    Keep,
    /// Rotate the needle 180°.
    Flip,
    /// Roll the bevel by this angle, rad, in (−π, π] (the 3D controller; a half turn's
    /// direction is the rotation policy's).
    Roll {
        /// The roll to add, rad.
        angle: f64,
    },
    /// Spin the needle for this many seconds (whole turns), then hold (duty cycling).
    Spin {
        /// Duration, s.
        duration: f64,
        /// Number of full 360° turns.
        turns: u32,
    },
}

/// Why a controller decided what it did (shown in the UI and in event logs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum Reason {
    /// Within the hold-off after sensing started.
    Holdoff,
    /// −s_s ≤ s ≤ s_s: no mode change (Table I).
    InBand,
    /// s > s_s: mode 2 (k < 0) wanted.
    AboveUpper,
    /// s < −s_s: mode 1 (k > 0) wanted.
    BelowLower,
    /// The wanted mode is the current one.
    AlreadyInMode,
    /// s changed sign (bang-bang).
    SignChange,
    /// |e| exceeded the deflection threshold while the bevel drives it further.
    ThresholdExceeded,
    /// |e| within the deflection threshold.
    WithinThreshold,
    /// This controller never flips.
    Never,
    /// Duty-cycle rotation phase starts.
    DutyCycleSpin,
    /// Duty-cycle insertion phase.
    DutyCycleInsert,
    /// |s| past s_s with the bending direction away from −s (3D).
    Reorient,
    /// A constant-speed spin step toward the side the target is on (the 3D spin baseline).
    SpinTowardTarget,
    /// The arrival law: the tip's predicted arrival with the bevel kept is within
    /// `controller.arrival_tolerance` of the target.
    ArrivalWithinTolerance,
    /// The arrival law: a rotation now would overshoot the target; a later one lands on it.
    ArrivalRotateLater,
    /// The arrival law: no rotation lands closer than keeping the bevel does.
    ArrivalKeepIsBest,
    /// The arrival law: a later rotation could no longer reach the target, this one lands on
    /// it.
    ArrivalRotateNow,
}

/// A controller's output at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// What to do.
    pub action: Action,
    /// Why.
    pub reason: Reason,
    /// The sliding-surface value s (mm) at this sample.
    pub s: f64,
}

/// The share of a tracker period a spin step of the 3D spin baseline takes at the actuator's
/// speed: just under one, so each step has ended when the next sample comes.
pub const SPIN_STEP_SHARE: f64 = 0.999;

/// Every controller kind behind one enum (static dispatch on the hot path).
#[derive(Debug, Clone)]
pub enum Controller {
    /// The paper's controller.
    Sliding(SlidingController),
    /// Never flip (shows the uncontrolled arc).
    None(SlidingSurface),
    /// Flip on every sign change of s.
    BangBang(BangBang),
    /// Flip when |e| exceeds a threshold.
    Threshold(Threshold),
    /// Duty-cycled spinning.
    DutyCycle(DutyCycle),
    /// The sliding law in 3D.
    Sliding3d(Sliding3d),
    /// The 3D spin baseline.
    Spin3d(Spin3d),
    /// The 3D duty-cycled proportional baseline.
    Duty3d(Duty3d),
}

impl Controller {
    /// The controller a scenario asks for.
    pub fn for_scenario(sc: &Scenario) -> Self {
        let surface = SlidingSurface::for_scenario(sc);
        let holdoff = sc.controller.holdoff;
        match sc.controller.kind {
            ControllerKind::Sliding => Controller::Sliding(SlidingController {
                surface,
                switching_threshold: sc.controller.switching_threshold,
                holdoff,
            }),
            ControllerKind::None => Controller::None(surface),
            ControllerKind::BangBang => Controller::BangBang(BangBang { surface, holdoff }),
            ControllerKind::Threshold => Controller::Threshold(Threshold {
                surface,
                threshold: sc.controller.deflection_threshold,
                holdoff,
            }),
            ControllerKind::DutyCycle => Controller::DutyCycle(DutyCycle::new(
                surface,
                sc.controller.duty_cycle_curvature,
                sc.needle.curvature,
                sc.controller.duty_cycle_period,
                sc.needle.rotation_speed.rad_per_s(),
            )),
            ControllerKind::Sliding3d => Controller::Sliding3d(Sliding3d::new(
                surface,
                sc.controller.switching_threshold,
                holdoff,
                sc.controller.reorient_threshold,
            )),
            ControllerKind::Spin3d => Controller::Spin3d(Spin3d {
                surface,
                holdoff,
                step: sc.needle.rotation_speed.rad_per_s() / sc.sensing.rate * SPIN_STEP_SHARE,
            }),
            ControllerKind::Duty3d => Controller::Duty3d(Duty3d::new(
                surface,
                holdoff,
                sc.needle.curvature,
                sc.controller.duty_cycle_period,
                sc.needle.rotation_speed.rad_per_s(),
                sc.sensing.rate,
            )),
        }
    }

    /// Decide at one tracker sample.
    #[inline(always)]
    pub fn decide(&mut self, input: &ControlInput) -> Decision {
        match self {
            Controller::Sliding(c) => c.decide(input),
            Controller::None(surface) => Decision {
                action: Action::Keep,
                reason: Reason::Never,
                s: surface.value(input),
            },
            Controller::BangBang(c) => c.decide(input),
            Controller::Threshold(c) => c.decide(input),
            Controller::DutyCycle(c) => c.decide(input),
            Controller::Sliding3d(c) => c.decide(input),
            Controller::Spin3d(c) => c.decide(input),
            Controller::Duty3d(c) => c.decide(input),
        }
    }

    /// The value s (mm) that [`decide`](Self::decide) would report at `input`, without its
    /// decision: the pure sliding laws compute only their surface; a law with a state of its
    /// own decides (so its state moves as it would).
    #[inline]
    pub fn surface_value(&mut self, input: &ControlInput) -> f64 {
        match self {
            Controller::Sliding(c) => c.surface.value(input),
            Controller::Sliding3d(c) => c.vector(input).1,
            other => other.decide(input).s,
        }
    }

    /// How long after the tracker first sees the tip the controller only keeps, s: no
    /// decision of its needs an estimate before then.
    pub fn holdoff(&self) -> f64 {
        match self {
            Controller::Sliding(c) => c.holdoff,
            Controller::BangBang(c) => c.holdoff,
            Controller::Threshold(c) => c.holdoff,
            Controller::Sliding3d(c) => c.holdoff,
            Controller::Spin3d(c) => c.holdoff,
            Controller::Duty3d(c) => c.holdoff,
            Controller::None(_) | Controller::DutyCycle(_) => 0.0,
        }
    }

    /// Whether the surface at `input` (its value `s`, mm; in 3D the sliding vector's length)
    /// is past the Table I band s_s; false for a controller without one.
    #[inline]
    pub fn outside_band(&self, input: &ControlInput, s: f64) -> bool {
        match self {
            Controller::Sliding(c) => s.abs() > c.switching_threshold,
            Controller::Sliding3d(c) => {
                let (sx, sy) = c.vector(input);
                sx * sx + sy * sy > c.switching_threshold * c.switching_threshold
            }
            _ => false,
        }
    }

    /// The Table I switching threshold s_s (mm) if this controller has one.
    pub fn switching_threshold(&self) -> Option<f64> {
        match self {
            Controller::Sliding(c) => Some(c.switching_threshold),
            Controller::Sliding3d(c) => Some(c.switching_threshold),
            _ => None,
        }
    }

    /// The sliding controller's parameters, if this is one.
    pub fn as_sliding(&self) -> Option<SlidingController> {
        match self {
            Controller::Sliding(c) => Some(*c),
            _ => None,
        }
    }

    /// True for the controllers that steer out of the plane (they need the lateral channel).
    pub fn is_3d(&self) -> bool {
        matches!(
            self,
            Controller::Sliding3d(_) | Controller::Spin3d(_) | Controller::Duty3d(_)
        )
    }

    /// True for controllers whose rotations are not 180° flips limited by the flip budget.
    pub fn spins(&self) -> bool {
        matches!(
            self,
            Controller::DutyCycle(_) | Controller::Spin3d(_) | Controller::Duty3d(_)
        )
    }
}
