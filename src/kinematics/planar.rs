//! The paper's planar unicycle (eq. 1–3) in (z, y, θ), integrated exactly over circular arcs.

use super::arc::{ArcStep, arc_displacement, arc_length_to_depth_gain};

/// Planar tip state. z: insertion depth (mm); y: deflection (mm); heading stored as the unit
/// vector (cos θ, sin θ) so that advancing an arc is a rotation rather than new sin/cos calls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarTip {
    /// Insertion depth, mm.
    pub z: f64,
    /// Deflection, mm.
    pub y: f64,
    /// cos θ of the tip angle θ (rad, from the z axis).
    pub cos_theta: f64,
    /// sin θ of the tip angle θ.
    pub sin_theta: f64,
}

impl PlanarTip {
    /// A tip at (z, y) mm with tip angle `theta` rad.
    pub fn new(z: f64, y: f64, theta: f64) -> Self {
        let (sin_theta, cos_theta) = theta.sin_cos();
        Self {
            z,
            y,
            cos_theta,
            sin_theta,
        }
    }

    /// Tip angle θ in rad.
    pub fn theta(&self) -> f64 {
        self.sin_theta.atan2(self.cos_theta)
    }

    /// Advance along an arc of length `s` mm with signed curvature `k` 1/mm (exact, eq. 1–3).
    #[inline]
    pub fn advance(&mut self, k: f64, s: f64) {
        self.advance_with(&arc_displacement(k, s));
    }

    /// Advance along a precomputed arc (`arc_displacement(k, s)`).
    #[inline]
    pub fn advance_with(&mut self, a: &ArcStep) {
        // Normal n = (−sin θ, cos θ) in (z, y): the side a positive curvature turns to.
        self.z += self.cos_theta * a.along - self.sin_theta * a.toward;
        self.y += self.sin_theta * a.along + self.cos_theta * a.toward;
        let c = self.cos_theta * a.cos_phi - self.sin_theta * a.sin_phi;
        self.sin_theta = self.sin_theta * a.cos_phi + self.cos_theta * a.sin_phi;
        self.cos_theta = c;
    }

    /// Arc length (mm) until the tip reaches depth `z_target` with curvature `k`, if it does.
    pub fn arc_length_to_depth(&self, k: f64, z_target: f64) -> Option<f64> {
        arc_length_to_depth_gain(
            self.cos_theta,
            -k.signum() * self.sin_theta,
            k.abs(),
            z_target - self.z,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_closed_form_of_eq_13_14() {
        let (k, theta0) = (0.002, 0.02);
        let mut tip = PlanarTip::new(0.0, 0.0, theta0);
        for _ in 0..1200 {
            tip.advance(k, 0.1);
        }
        let s = 120.0;
        let theta = theta0 + k * s;
        let y = -(theta.cos() - theta0.cos()) / k;
        let z = (theta.sin() - theta0.sin()) / k;
        assert!((tip.theta() - theta).abs() < 1e-12);
        assert!((tip.y - y).abs() < 1e-10, "{} vs {}", tip.y, y);
        assert!((tip.z - z).abs() < 1e-10);
    }
}
