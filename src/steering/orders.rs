//! What the controller side hands the plant and the clinician: who flips, pending advice and
//! the rotations to carry out.

use crate::control::Decision;

/// Who executes the controller's flips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Authority {
    /// The controller flips.
    #[default]
    Automatic,
    /// The controller advises; the clinician confirms each flip.
    Advisory,
    /// The clinician flips; the controller's advice is only shown.
    Manual,
}

impl Authority {
    /// Its name as scenario files, recordings and the history spell it.
    pub fn name(self) -> &'static str {
        match self {
            Authority::Automatic => "automatic",
            Authority::Advisory => "advisory",
            Authority::Manual => "manual",
        }
    }
}

/// A flip the controller asked for that waits for the clinician (advisory/manual modes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Advice {
    /// When the controller first asked, s.
    pub since: f64,
    /// The decision.
    pub decision: Decision,
}

/// An axial rotation the plant is to carry out now: a 180° flip or a duty-cycle spin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollOrder {
    /// 1-based rotation number.
    pub number: u32,
    /// Signed roll angle to add, rad (±π for a flip, 2π·turns for a spin).
    pub angle: f64,
    /// Half turns it counts for in the metrics (a flip is one).
    pub half_turns: u32,
    /// The bevel side after it: +1 (mode 1) or −1.
    pub to_bevel: i8,
    /// A spin's duration, s (`None` for a flip: the actuator's rotation speed decides).
    pub spin_duration: Option<f64>,
    /// The decision behind it.
    pub decision: Decision,
}
