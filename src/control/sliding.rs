//! The paper's sliding surface (eq. 5) and the Table I hysteresis rule.

use super::{Action, ControlInput, Decision, Reason};
use crate::scenario::{Scenario, SurfaceKind};

/// s = b·ė + c·e (time, b in s) or s = b_z·de/dz + c·e (depth, b_z in mm). s is in mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlidingSurface {
    /// Time or depth form.
    pub kind: SurfaceKind,
    /// b (s) for the time form, b_z (mm) for the depth form.
    pub b: f64,
    /// c (dimensionless).
    pub c: f64,
}

impl SlidingSurface {
    /// The surface configured in a scenario.
    pub fn for_scenario(sc: &Scenario) -> Self {
        let ctl = &sc.controller;
        match ctl.surface {
            SurfaceKind::Time => Self {
                kind: SurfaceKind::Time,
                b: ctl.b,
                c: ctl.c,
            },
            SurfaceKind::Depth => Self {
                kind: SurfaceKind::Depth,
                b: ctl.depth_b(sc.insertion.speed),
                c: ctl.c,
            },
        }
    }

    /// s at this input, mm.
    #[inline]
    pub fn value(&self, input: &ControlInput) -> f64 {
        match self.kind {
            SurfaceKind::Time => self.b * input.de_dt + self.c * input.e,
            SurfaceKind::Depth => self.b * input.de_dz + self.c * input.e,
        }
    }
}

/// Table I: s > s_s → mode 2 (k < 0); s < −s_s → mode 1 (k > 0); otherwise keep the mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlidingController {
    /// The surface.
    pub surface: SlidingSurface,
    /// s_s, mm.
    pub switching_threshold: f64,
    /// No flips for this long after sensing starts, s.
    pub holdoff: f64,
}

/// The mode Table I asks for at surface value `s`, or `None` inside the band.
#[inline]
pub fn table_one(s: f64, s_s: f64) -> Option<i8> {
    if s > s_s {
        Some(-1)
    } else if s < -s_s {
        Some(1)
    } else {
        None
    }
}

impl SlidingController {
    /// Decide at one sample.
    #[inline]
    pub fn decide(&self, input: &ControlInput) -> Decision {
        let s = self.surface.value(input);
        let (action, reason) = if input.since_sensing < self.holdoff {
            (Action::Keep, Reason::Holdoff)
        } else {
            match table_one(s, self.switching_threshold) {
                None => (Action::Keep, Reason::InBand),
                Some(mode) if mode == input.bevel => (Action::Keep, Reason::AlreadyInMode),
                Some(-1) => (Action::Flip, Reason::AboveUpper),
                Some(_) => (Action::Flip, Reason::BelowLower),
            }
        };
        Decision { action, reason, s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(e: f64, bevel: i8) -> ControlInput {
        ControlInput {
            time: 10.0,
            since_sensing: 10.0,
            e,
            de_dt: 0.0,
            de_dz: 0.0,
            bevel,
            lateral: None,
            roll: 0.0,
        }
    }

    #[test]
    fn table_one_on_a_hand_made_sequence() {
        let ctl = SlidingController {
            surface: SlidingSurface {
                kind: SurfaceKind::Time,
                b: 15.0,
                c: 1.0,
            },
            switching_threshold: 1.0,
            holdoff: 0.0,
        };
        // s = e here (ė = 0). Walk s up through +s_s and down through −s_s.
        let seq = [0.0, 0.5, 0.99, 1.0, 1.01, 0.5, -0.5, -1.0, -1.2, -0.3];
        let mut bevel = 1;
        let mut flips = Vec::new();
        for (i, s) in seq.iter().enumerate() {
            let d = ctl.decide(&input(*s, bevel));
            if d.action == Action::Flip {
                bevel = -bevel;
                flips.push((i, bevel));
            }
        }
        // Flip to mode 2 only once s > 1 (index 4), back to mode 1 only once s < −1 (index 8).
        assert_eq!(flips, vec![(4, -1), (8, 1)]);
    }

    #[test]
    fn holdoff_blocks_flips() {
        let ctl = SlidingController {
            surface: SlidingSurface {
                kind: SurfaceKind::Time,
                b: 15.0,
                c: 1.0,
            },
            switching_threshold: 0.5,
            holdoff: 2.0,
        };
        let mut i = input(5.0, 1);
        i.since_sensing = 1.0;
        assert_eq!(ctl.decide(&i).reason, Reason::Holdoff);
        i.since_sensing = 2.0;
        assert_eq!(ctl.decide(&i).action, Action::Flip);
    }
}
