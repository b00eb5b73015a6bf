//! The needle model a session uses: the planar unicycle when flips are instantaneous, the
//! spatial bevel-tip model when a flip takes time (mm, s, rad).

use glam::{DMat3, DVec3};

use crate::kinematics::{ArcStep, PlanarTip, SpatialTip};

/// Either tip model behind one interface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Needle {
    /// Paper's planar model (instantaneous flips).
    Planar(PlanarTip),
    /// Webster's SE(3) model (finite rotation speed).
    Spatial(SpatialTip),
}

impl Needle {
    /// Depth z, mm.
    #[inline]
    pub fn z(&self) -> f64 {
        match self {
            Needle::Planar(p) => p.z,
            Needle::Spatial(s) => s.position.z,
        }
    }

    /// Deflection y, mm.
    #[inline]
    pub fn y(&self) -> f64 {
        match self {
            Needle::Planar(p) => p.y,
            Needle::Spatial(s) => s.position.y,
        }
    }

    /// Lateral x, mm (0 for the planar model).
    #[inline]
    pub fn x(&self) -> f64 {
        match self {
            Needle::Planar(_) => 0.0,
            Needle::Spatial(s) => s.position.x,
        }
    }

    /// Tip position (x, y, z), mm.
    pub fn position(&self) -> DVec3 {
        DVec3::new(self.x(), self.y(), self.z())
    }

    /// Tip angle θ in the y–z plane, rad.
    #[inline]
    pub fn theta(&self) -> f64 {
        match self {
            Needle::Planar(p) => p.sin_theta.atan2(p.cos_theta),
            Needle::Spatial(s) => s.theta(),
        }
    }

    /// tan θ, cheaper than θ itself (one division, no trigonometry).
    #[inline]
    pub fn tan_theta(&self) -> f64 {
        match self {
            Needle::Planar(p) => p.sin_theta / p.cos_theta,
            Needle::Spatial(s) => s.frame.z_axis.y / s.frame.z_axis.z,
        }
    }

    /// Tip frame (columns x_b, y_b = bevel side, z_b = tangent). For the planar model it is built
    /// from θ and the bevel side.
    pub fn frame(&self, bevel: i8) -> DMat3 {
        match self {
            Needle::Planar(p) => SpatialTip::new(DVec3::ZERO, p.theta(), bevel).frame,
            Needle::Spatial(s) => s.frame,
        }
    }

    /// Move for `dt` s at speed `v` mm/s with curvature `kappa` (1/mm, ≥ 0) toward the bevel side
    /// `bevel`, rolling at `roll_rate` rad/s (spatial model only).
    #[inline]
    pub fn advance(&mut self, kappa: f64, bevel: i8, v: f64, roll_rate: f64, dt: f64) {
        match self {
            Needle::Planar(p) => p.advance(kappa * bevel as f64, v * dt),
            Needle::Spatial(s) => s.advance_twist(kappa, v, roll_rate, dt),
        }
    }

    /// Depth (mm) after [`advance_arc`](Self::advance_arc) with `arc`, computed exactly as that
    /// move computes it.
    #[inline]
    pub fn z_after(&self, arc: &ArcStep) -> f64 {
        match self {
            Needle::Planar(p) => p.z + (p.cos_theta * arc.along - p.sin_theta * arc.toward),
            Needle::Spatial(s) => {
                s.position.z + (s.frame.z_axis.z * arc.along + s.frame.y_axis.z * arc.toward)
            }
        }
    }

    /// Move along a precomputed arc without roll: `arc` must be
    /// `arc_displacement(kappa·bevel, s)` for the planar model, `arc_displacement(kappa, s)` for
    /// the spatial one.
    #[inline]
    pub fn advance_arc(&mut self, arc: &ArcStep) {
        match self {
            Needle::Planar(p) => p.advance_with(arc),
            Needle::Spatial(s) => s.advance_with(arc),
        }
    }

    /// Time (s, ≤ `dt`) until the tip reaches depth `z_target` under the same motion as
    /// [`advance`](Self::advance). `None` if it does not within `dt`.
    pub fn time_to_depth(
        &self,
        kappa: f64,
        bevel: i8,
        v: f64,
        roll_rate: f64,
        dt: f64,
        z_target: f64,
    ) -> Option<f64> {
        if v <= 0.0 {
            return None;
        }
        let arc_time = |s: Option<f64>| s.map(|s| (s / v).min(dt));
        match self {
            Needle::Planar(p) => arc_time(p.arc_length_to_depth(kappa * bevel as f64, z_target)),
            Needle::Spatial(s) if roll_rate == 0.0 => {
                arc_time(s.arc_length_to_depth(kappa, z_target))
            }
            Needle::Spatial(s) => {
                // A roll during the step: bisection with secant steps on the exact closed form.
                let f = |t: f64| s.after_twist(kappa, v, roll_rate, t).position.z - z_target;
                let (mut lo, mut hi) = (0.0, dt);
                let (mut f_lo, mut f_hi) = (f(lo), f(hi));
                if f_hi < 0.0 {
                    return None;
                }
                for _ in 0..60 {
                    let mut mid = lo - f_lo * (hi - lo) / (f_hi - f_lo);
                    if !(mid > lo && mid < hi) {
                        mid = 0.5 * (lo + hi);
                    }
                    let fm = f(mid);
                    if fm.abs() < 1e-12 {
                        return Some(mid);
                    }
                    if fm < 0.0 {
                        lo = mid;
                        f_lo = fm;
                    } else {
                        hi = mid;
                        f_hi = fm;
                    }
                    if hi - lo < 1e-13 {
                        break;
                    }
                }
                Some(hi)
            }
        }
    }

    /// Roll the tip instantly by `angle` rad (spatial model; the planar model has no roll).
    pub fn roll_instantly(&mut self, angle: f64) {
        if let Needle::Spatial(s) = self {
            s.roll_by(angle);
        }
    }

    /// Flip the bevel instantly (spatial model; the planar model keeps the side in the session).
    pub fn flip_instantly(&mut self) {
        if let Needle::Spatial(s) = self {
            s.flip_instantly();
        }
    }
}
