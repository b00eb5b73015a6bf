//! Webster et al.'s nonholonomic bevel-tip model on SE(3): the tip frame moves along its own
//! z axis at the insertion speed, bends toward its y axis (the bevel side) with curvature κ, and
//! rolls about its z axis when the needle base is rotated. Between events the body twist is
//! constant, so the motion is the exact exponential of that twist.
//!
//! World axes: x lateral (mm), y deflection (mm), z insertion depth (mm).

use glam::{DMat3, DVec3};

use super::arc::{ArcStep, arc_displacement, arc_length_to_depth_gain};

/// Spatial tip pose: position (mm) and orientation (columns: x_b, y_b = bevel/bending side,
/// z_b = needle tangent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialTip {
    /// Tip position, mm.
    pub position: DVec3,
    /// Tip orientation; its columns are the body axes expressed in world coordinates.
    pub frame: DMat3,
}

impl SpatialTip {
    /// A tip at `position` (mm) in the y–z plane with tip angle `theta` (rad, toward +y) and the
    /// bevel toward +y when `bevel > 0` (mode 1) or toward −y otherwise (mode 2).
    pub fn new(position: DVec3, theta: f64, bevel: i8) -> Self {
        let (s, c) = theta.sin_cos();
        let z_b = DVec3::new(0.0, s, c);
        let sign = if bevel >= 0 { 1.0 } else { -1.0 };
        let y_b = DVec3::new(0.0, c, -s) * sign;
        let x_b = y_b.cross(z_b);
        Self {
            position,
            frame: DMat3::from_cols(x_b, y_b, z_b),
        }
    }

    /// The planar tip angle θ (rad): the tangent's angle from z in the y–z plane.
    pub fn theta(&self) -> f64 {
        self.frame.z_axis.y.atan2(self.frame.z_axis.z)
    }

    /// Advance an arc of length `s` (mm) with curvature `kappa` (1/mm, ≥ 0) toward the bevel side
    /// and no axial rotation. Exact.
    #[inline]
    pub fn advance_arc(&mut self, kappa: f64, s: f64) {
        self.advance_with(&arc_displacement(kappa, s));
    }

    /// Advance along a precomputed arc toward the bevel side (`arc_displacement(κ, s)`).
    #[inline]
    pub fn advance_with(&mut self, a: &ArcStep) {
        let y_b = self.frame.y_axis;
        let z_b = self.frame.z_axis;
        self.position += z_b * a.along + y_b * a.toward;
        self.frame.z_axis = z_b * a.cos_phi + y_b * a.sin_phi;
        self.frame.y_axis = y_b * a.cos_phi - z_b * a.sin_phi;
    }

    /// Arc length (mm) until the tip reaches depth `z_target` (mm) bending with `kappa` (1/mm)
    /// and no roll, if it does.
    pub fn arc_length_to_depth(&self, kappa: f64, z_target: f64) -> Option<f64> {
        arc_length_to_depth_gain(
            self.frame.z_axis.z,
            self.frame.y_axis.z,
            kappa,
            z_target - self.position.z,
        )
    }

    /// Instantaneous 180° axial rotation: the bevel side flips, the tangent is unchanged.
    pub fn flip_instantly(&mut self) {
        self.frame.x_axis = -self.frame.x_axis;
        self.frame.y_axis = -self.frame.y_axis;
    }

    /// Instantaneous axial rotation by `angle` rad about the tangent (positive as a positive
    /// roll rate turns it): the tangent is unchanged.
    pub fn roll_by(&mut self, angle: f64) {
        let (sin, cos) = angle.sin_cos();
        let (x, y) = (self.frame.x_axis, self.frame.y_axis);
        self.frame.x_axis = x * cos + y * sin;
        self.frame.y_axis = y * cos - x * sin;
    }

    /// Advance for `dt` seconds with insertion speed `v` (mm/s), curvature `kappa` (1/mm) and
    /// axial roll rate `roll_rate` (rad/s): the exact exponential of the constant body twist.
    pub fn advance_twist(&mut self, kappa: f64, v: f64, roll_rate: f64, dt: f64) {
        if roll_rate == 0.0 {
            self.advance_arc(kappa, v * dt);
            return;
        }
        let (r_rel, p_rel) = twist_exponential(kappa, v, roll_rate, dt);
        self.position += self.frame * p_rel;
        self.frame *= r_rel;
    }

    /// The pose after `dt` seconds of [`advance_twist`](Self::advance_twist), without changing self.
    pub fn after_twist(&self, kappa: f64, v: f64, roll_rate: f64, dt: f64) -> Self {
        let mut next = *self;
        next.advance_twist(kappa, v, roll_rate, dt);
        next
    }
}

/// exp(ξ̂ t) for the body twist ω = (−κ v, 0, roll_rate), linear velocity (0, 0, v).
/// Returns the relative rotation and translation (in the starting body frame).
pub fn twist_exponential(kappa: f64, v: f64, roll_rate: f64, t: f64) -> (DMat3, DVec3) {
    let w = DVec3::new(-kappa * v, 0.0, roll_rate);
    let lin = DVec3::new(0.0, 0.0, v);
    let wn = w.length();
    let angle = wn * t;
    let wx = skew(w);
    let wx2 = wx * wx;
    // Coefficients of the Rodrigues rotation and of the SE(3) "V" matrix, with series near 0.
    let (a, b, c) = if angle.abs() < 1e-5 {
        let t2 = t * t;
        let a2 = angle * angle;
        (
            t * (1.0 - a2 / 6.0),
            t2 * (0.5 - a2 / 24.0),
            t2 * t * (1.0 / 6.0 - a2 / 120.0),
        )
    } else {
        let (s, co) = angle.sin_cos();
        (s / wn, (1.0 - co) / (wn * wn), (angle - s) / (wn * wn * wn))
    };
    let rot = DMat3::IDENTITY + wx * a + wx2 * b;
    let v_mat = DMat3::IDENTITY * t + wx * b + wx2 * c;
    (rot, v_mat * lin)
}

fn skew(w: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, w.z, -w.y),
        DVec3::new(-w.z, 0.0, w.x),
        DVec3::new(w.y, -w.x, 0.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::PlanarTip;

    #[test]
    fn twist_without_roll_equals_arc() {
        let mut a = SpatialTip::new(DVec3::ZERO, 0.01, 1);
        let mut b = a;
        a.advance_arc(0.002, 0.1);
        let (r, p) = twist_exponential(0.002, 2.0, 0.0, 0.05);
        b.position += b.frame * p;
        b.frame *= r;
        assert!((a.position - b.position).length() < 1e-13);
        assert!((a.frame.z_axis - b.frame.z_axis).length() < 1e-13);
    }

    #[test]
    fn instantaneous_flips_stay_in_plane_and_match_planar() {
        let mut s = SpatialTip::new(DVec3::ZERO, 0.0, 1);
        let mut p = PlanarTip::new(0.0, 0.0, 0.0);
        let mut sign = 1.0;
        for i in 0..1200 {
            if i % 300 == 150 {
                s.flip_instantly();
                sign = -sign;
            }
            s.advance_arc(0.002, 0.1);
            p.advance(0.002 * sign, 0.1);
        }
        assert_eq!(s.position.x, 0.0);
        assert!((s.position.y - p.y).abs() < 1e-12);
        assert!((s.position.z - p.z).abs() < 1e-12);
        assert!((s.theta() - p.theta()).abs() < 1e-14);
    }

    #[test]
    fn half_turn_of_roll_flips_the_bevel_and_drifts_out_of_plane() {
        let mut tip = SpatialTip::new(DVec3::ZERO, 0.0, 1);
        let rate = 5.0 * std::f64::consts::PI;
        tip.advance_twist(0.002, 2.0, rate, std::f64::consts::PI / rate);
        assert!(
            (tip.frame.y_axis.y + 1.0).abs() < 1e-6,
            "{:?}",
            tip.frame.y_axis
        );
        assert!(tip.position.x.abs() > 1e-6);
        // Frame stays orthonormal.
        let f = tip.frame;
        assert!(
            (f.transpose() * f - DMat3::IDENTITY)
                .abs()
                .to_cols_array()
                .iter()
                .all(|e| *e < 1e-12)
        );
    }

    #[test]
    fn twist_exponential_matches_fine_numerical_integration() {
        let (kappa, v, roll, t) = (0.002, 2.0, 3.0, 0.4);
        let mut exact = SpatialTip::new(DVec3::ZERO, 0.0, 1);
        exact.advance_twist(kappa, v, roll, t);
        // Explicit midpoint integration of dR/dt = R ŵ, dp/dt = R (0,0,v).
        let n = 200_000;
        let h = t / n as f64;
        let w = skew(DVec3::new(-kappa * v, 0.0, roll));
        let mut r = SpatialTip::new(DVec3::ZERO, 0.0, 1).frame;
        let mut p = DVec3::ZERO;
        for _ in 0..n {
            let r_mid = r + r * w * (h / 2.0);
            p += r_mid * DVec3::new(0.0, 0.0, v) * h;
            r += r_mid * w * h;
        }
        assert!(
            (p - exact.position).length() < 1e-8,
            "{p:?} vs {:?}",
            exact.position
        );
    }
}
