//! `[target.motion]`: how the true target moves during the insertion (breathing, a shift when
//! the needle pushes past a depth). The plant moves it; the controller side sees it only as a
//! tracked target (`docs/planning.md`).

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// What the target does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum MotionKind {
    /// It stays where it was planned (or where the bevel's push moves it,
    /// `target.bevel_force`).
    #[default]
    None,
    /// `amplitude` · sin(2π t / `period`) per axis: breathing.
    Sine,
    /// A jump by `by` once the tip passes `at_depth`.
    Step,
}

/// The `[target.motion]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TargetMotionSpec {
    /// None, sine or step.
    pub kind: MotionKind,
    /// A sine's amplitude per axis (x, y, z), mm.
    pub amplitude: [f64; 3],
    /// A sine's period, s.
    pub period: f64,
    /// The tip depth at which a step happens, mm.
    pub at_depth: f64,
    /// A step's jump (x, y, z), mm.
    pub by: [f64; 3],
}

impl TargetMotionSpec {
    /// Whether the target stays put.
    pub fn is_none(&self) -> bool {
        self.kind == MotionKind::None
    }

    /// How far the target has moved from its planned place at `time` s with the tip at
    /// `depth` mm.
    #[inline]
    pub fn offset(&self, time: f64, depth: f64) -> DVec3 {
        match self.kind {
            MotionKind::None => DVec3::ZERO,
            MotionKind::Sine => {
                DVec3::from_array(self.amplitude)
                    * (std::f64::consts::TAU * time / self.period).sin()
            }
            MotionKind::Step if depth >= self.at_depth => DVec3::from_array(self.by),
            MotionKind::Step => DVec3::ZERO,
        }
    }
}
