//! The sliding law in 3D (`controller.kind = "sliding3d"`; Fallahi et al., CEP 2017, in the
//! form of `docs/steering3d.md`): the sliding vector s = b·ė + c·e in the transverse plane,
//! with e = (x − x_d, y − y_d). While |s| ≤ s_s the bevel holds. Past it, once the bending
//! direction is more than `reorient_threshold` from −s, the bevel is rolled so the curvature
//! points along −s, and held there until that happens again. With x ≡ 0 this is Table I: −s
//! is ±y and the bending direction ±y, 0 or π from it, so a roll is a half turn exactly when
//! the planar law flips.
//!
//! One threshold, not a second, tighter one for the moment |s| rises past s_s: re-aiming on
//! every rise rolled 19 times per insertion on paper-set1 with an off-plane target (x_d = 3,
//! y_d = 2 mm) for a mean 3D error of 0.49 mm; one threshold of π/3 rolled 9 times for 0.17 mm
//! (200 trials each, `docs/steering3d.md`).
//!
//! Roll convention: at roll 0 the bevel bends the needle toward +y; a roll φ, right-handed
//! about +z, turns the bending direction to (−sin φ, cos φ) in (x, y).

use super::{Action, ControlInput, Decision, Reason, SlidingSurface};

/// The 3D sliding controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sliding3d {
    /// The surface (applied per axis).
    pub surface: SlidingSurface,
    /// s_s, mm: the radius of the band |s| ≤ s_s.
    pub switching_threshold: f64,
    /// No rolls for this long after sensing starts, s.
    pub holdoff: f64,
    /// Past s_s, the angle between the bending direction and −s that rolls the bevel, rad.
    pub reorient_threshold: f64,
    /// Its cosine (compared with every tick's).
    cos_reorient: f64,
}

impl Sliding3d {
    /// The law with `surface`, the band s_s = `switching_threshold` (mm), no rolls for
    /// `holdoff` s after sensing starts, and the re-orientation angle `reorient_threshold`
    /// (rad).
    pub fn new(
        surface: SlidingSurface,
        switching_threshold: f64,
        holdoff: f64,
        reorient_threshold: f64,
    ) -> Self {
        Self {
            surface,
            switching_threshold,
            holdoff,
            reorient_threshold,
            cos_reorient: reorient_threshold.cos(),
        }
    }
}

/// The bending direction (x, y) of roll `phi`, rad.
#[inline]
pub fn bending_direction(phi: f64) -> (f64, f64) {
    let (s, c) = phi.sin_cos();
    (-s, c)
}

/// The roll (rad, in (−π, π]) whose bending direction is (`dx`, `dy`).
#[inline]
pub fn roll_toward(dx: f64, dy: f64) -> f64 {
    (-dx).atan2(dy)
}

/// `a` wrapped into (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

impl Sliding3d {
    /// The sliding vector (s_x, s_y) at this input, mm (s_x = 0 with no lateral channel).
    #[inline]
    pub fn vector(&self, input: &ControlInput) -> (f64, f64) {
        let s_y = self.surface.value(input);
        let s_x = input.lateral.map_or(0.0, |l| {
            self.surface.value(&ControlInput {
                e: l.e,
                de_dt: l.de_dt,
                de_dz: l.de_dz,
                ..*input
            })
        });
        (s_x, s_y)
    }

    /// Decide at one sample: keep, or roll by an angle in (−π, π] (a half turn's direction is
    /// the steering side's rotation policy).
    #[inline]
    pub fn decide(&self, input: &ControlInput) -> Decision {
        let (s_x, s_y) = self.vector(input);
        let keep = |reason| Decision {
            action: Action::Keep,
            reason,
            s: s_y,
        };
        if input.since_sensing < self.holdoff {
            return keep(Reason::Holdoff);
        }
        // Squares and a dot product on the hot path; the angle itself only for a roll.
        let squared = s_x * s_x + s_y * s_y;
        let s_s = self.switching_threshold;
        if squared <= s_s * s_s {
            return keep(Reason::InBand);
        }
        let magnitude = squared.sqrt();
        let (bx, by) = bending_direction(input.roll);
        // cos of the angle between the bending direction and −s.
        let cos_off = -(bx * s_x + by * s_y) / magnitude;
        if cos_off >= self.cos_reorient {
            return keep(Reason::AlreadyInMode);
        }
        let wanted = roll_toward(-s_x / magnitude, -s_y / magnitude);
        let angle = wrap_angle(wanted - input.roll);
        Decision {
            action: Action::Roll { angle },
            reason: Reason::Reorient,
            s: s_y,
        }
    }
}

/// The 3D spin baseline after Rucker et al., *Sliding mode control of steerable needles*
/// (IEEE T-RO 2013): the needle spins at a constant speed, its direction switching on the side
/// of the target in the tip frame, so the bending direction chatters about the direction that
/// turns the tangent toward the target (the rolls are continuous: they count in
/// `total_rotation_rad`, not as flips). In the transverse plane the line of sight to the target
/// leans off the tangent by −(e + de/dz·Δz)/Δz, Δz the depth to go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spin3d {
    /// The surface (only its error is used: the target's direction is −e).
    pub surface: SlidingSurface,
    /// No spinning for this long after sensing starts, s.
    pub holdoff: f64,
    /// One tracker period's roll at the actuator's speed, rad.
    pub step: f64,
}

impl Spin3d {
    /// One spin step toward the target's side, or keep before the hold-off ends or at the
    /// target.
    pub fn decide(&self, input: &ControlInput) -> Decision {
        // Where the line of sight to the target leans off the tangent, × the depth to go.
        let (lean_x, lean_y) = match input.lateral {
            Some(l) => (
                -(l.e + l.de_dz * l.to_go.max(1.0)),
                -(input.e + input.de_dz * l.to_go.max(1.0)),
            ),
            None => (0.0, -input.e),
        };
        let keep = |reason| Decision {
            action: Action::Keep,
            reason,
            s: input.e,
        };
        if input.since_sensing < self.holdoff {
            return keep(Reason::Holdoff);
        }
        if lean_x == 0.0 && lean_y == 0.0 {
            return keep(Reason::InBand);
        }
        let side = wrap_angle(roll_toward(lean_x, lean_y) - input.roll);
        Decision {
            action: Action::Roll {
                angle: self.step.copysign(side),
            },
            reason: Reason::SpinTowardTarget,
            s: input.e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{LateralInput, SlidingController};
    use crate::scenario::SurfaceKind;
    use std::f64::consts::PI;

    fn surface() -> SlidingSurface {
        SlidingSurface {
            kind: SurfaceKind::Time,
            b: 15.0,
            c: 1.0,
        }
    }

    fn input(e_x: Option<f64>, e_y: f64, roll: f64) -> ControlInput {
        ControlInput {
            time: 10.0,
            since_sensing: 10.0,
            e: e_y,
            de_dt: 0.0,
            de_dz: 0.0,
            bevel: if roll.cos() >= 0.0 { 1 } else { -1 },
            lateral: e_x.map(|e| LateralInput {
                e,
                de_dt: 0.0,
                de_dz: 0.0,
                to_go: 50.0,
            }),
            roll,
        }
    }

    #[test]
    fn the_roll_convention_turns_the_bending_direction_right_handed() {
        let (x, y) = bending_direction(0.0);
        assert!((x - 0.0).abs() < 1e-15 && (y - 1.0).abs() < 1e-15);
        // A quarter turn about +z takes +y to −x.
        let (x, y) = bending_direction(PI / 2.0);
        assert!((x + 1.0).abs() < 1e-15 && y.abs() < 1e-15);
        for phi in [-3.0, -1.0, 0.0, 0.5, 2.0, 3.1] {
            let (dx, dy) = bending_direction(phi);
            assert!((roll_toward(dx, dy) - phi).abs() < 1e-12);
        }
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn in_the_plane_it_flips_exactly_when_table_one_does() {
        let planar = SlidingController {
            surface: surface(),
            switching_threshold: 1.0,
            holdoff: 0.0,
        };
        let spatial = Sliding3d::new(surface(), 1.0, 0.0, PI / 3.0);
        let seq = [
            0.0, 0.5, 0.99, 1.0, 1.01, 1.5, 0.5, -0.5, -1.0, -1.2, -2.0, -0.3, 1.2, 0.2, 3.0,
        ];
        let (mut bevel, mut roll) = (1i8, 0.0f64);
        for e in seq {
            let p = planar.decide(&ControlInput {
                bevel,
                ..input(None, e, 0.0)
            });
            let s = spatial.decide(&input(Some(0.0), e, roll));
            match (p.action, s.action) {
                (Action::Flip, Action::Roll { angle }) => {
                    assert!((angle.abs() - PI).abs() < 1e-12, "{angle}");
                    bevel = -bevel;
                    roll += angle;
                }
                (Action::Keep, Action::Keep) => {}
                other => panic!("at e = {e}: {other:?}"),
            }
            assert_eq!(p.s, s.s);
        }
        assert_eq!(bevel, -1, "three flips");
    }

    #[test]
    fn the_spin_baseline_turns_toward_the_targets_side() {
        let c = Spin3d {
            surface: surface(),
            holdoff: 0.0,
            step: 0.7,
        };
        // The target toward −x from the tip (e_x > 0): bend toward −x, a positive roll from 0.
        let d = c.decide(&input(Some(2.0), 0.0, 0.0));
        assert_eq!(d.action, Action::Roll { angle: 0.7 });
        // Past it: back the other way.
        let d = c.decide(&input(Some(2.0), 0.0, 2.0));
        assert_eq!(d.action, Action::Roll { angle: -0.7 });
    }

    #[test]
    fn past_the_band_it_rolls_the_curvature_along_minus_s() {
        let c = Sliding3d::new(surface(), 1.0, 0.0, PI / 4.0);
        // e = (2, 0): the tip is off toward +x; −s points to −x, roll π/2.
        let d = c.decide(&input(Some(2.0), 0.0, 0.0));
        let Action::Roll { angle } = d.action else {
            panic!("{d:?}");
        };
        assert!((angle - PI / 2.0).abs() < 1e-12, "{angle}");
        // Still past the band and within the re-orientation threshold: hold.
        let d = c.decide(&input(Some(2.0), 0.5, PI / 2.0));
        assert_eq!(d.action, Action::Keep);
        // −s now 60° away: roll again.
        let d = c.decide(&input(Some(1.0), -1.8, PI / 2.0));
        assert!(matches!(d.action, Action::Roll { .. }), "{d:?}");
        // In the band: hold whatever the direction.
        let d = c.decide(&input(Some(0.2), -0.1, 0.0));
        assert_eq!((d.action, d.reason), (Action::Keep, Reason::InBand));
        // Past it by 20° off −s: within the threshold, hold.
        let d = c.decide(&input(Some(-0.4), -1.1, 0.0));
        assert_eq!((d.action, d.reason), (Action::Keep, Reason::AlreadyInMode));
    }
}
