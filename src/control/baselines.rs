//! Baseline controllers for the bench and for teaching: bang-bang and deflection threshold.

use super::{Action, ControlInput, Decision, Reason, SlidingSurface};

/// Flip whenever sign(s) asks for the other mode: the chattering Table I's hysteresis avoids.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangBang {
    /// The surface.
    pub surface: SlidingSurface,
    /// No flips for this long after sensing starts, s.
    pub holdoff: f64,
}

impl BangBang {
    /// Decide at one sample.
    pub fn decide(&self, input: &ControlInput) -> Decision {
        let s = self.surface.value(input);
        let wanted = if s > 0.0 {
            -1
        } else if s < 0.0 {
            1
        } else {
            input.bevel
        };
        let (action, reason) = if input.since_sensing < self.holdoff {
            (Action::Keep, Reason::Holdoff)
        } else if wanted != input.bevel {
            (Action::Flip, Reason::SignChange)
        } else {
            (Action::Keep, Reason::AlreadyInMode)
        };
        Decision { action, reason, s }
    }
}

/// Flip when |e| exceeds `threshold` mm while the bevel drives e further away (ref. [15]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    /// Surface, for display only.
    pub surface: SlidingSurface,
    /// Deflection threshold, mm.
    pub threshold: f64,
    /// No flips for this long after sensing starts, s.
    pub holdoff: f64,
}

impl Threshold {
    /// Decide at one sample.
    pub fn decide(&self, input: &ControlInput) -> Decision {
        let s = self.surface.value(input);
        let (action, reason) = if input.since_sensing < self.holdoff {
            (Action::Keep, Reason::Holdoff)
        } else if input.e.abs() <= self.threshold {
            (Action::Keep, Reason::WithinThreshold)
        } else if (input.e > 0.0) == (input.bevel > 0) {
            (Action::Flip, Reason::ThresholdExceeded)
        } else {
            (Action::Keep, Reason::AlreadyInMode)
        };
        Decision { action, reason, s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::SurfaceKind;

    const SURF: SlidingSurface = SlidingSurface {
        kind: SurfaceKind::Time,
        b: 1.0,
        c: 1.0,
    };

    fn input(e: f64, bevel: i8) -> ControlInput {
        ControlInput {
            time: 5.0,
            since_sensing: 5.0,
            e,
            de_dt: 0.0,
            de_dz: 0.0,
            bevel,
            lateral: None,
            roll: 0.0,
        }
    }

    #[test]
    fn bang_bang_flips_on_every_sign_change() {
        let c = BangBang {
            surface: SURF,
            holdoff: 0.0,
        };
        let mut bevel = 1;
        let mut flips = 0;
        for s in [0.1, -0.1, 0.1, -0.1, 0.1] {
            if c.decide(&input(s, bevel)).action == Action::Flip {
                bevel = -bevel;
                flips += 1;
            }
        }
        assert_eq!(flips, 5);
    }

    #[test]
    fn threshold_flips_only_beyond_and_when_diverging() {
        let c = Threshold {
            surface: SURF,
            threshold: 1.0,
            holdoff: 0.0,
        };
        assert_eq!(c.decide(&input(0.9, 1)).action, Action::Keep);
        assert_eq!(c.decide(&input(1.1, 1)).action, Action::Flip);
        assert_eq!(c.decide(&input(1.1, -1)).action, Action::Keep);
        assert_eq!(c.decide(&input(-1.1, -1)).action, Action::Flip);
    }
}
