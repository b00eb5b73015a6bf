//! The plan's piece: a constant-curvature arc of the needle tip in closed form. From `start`
//! along the unit `tangent`, bending toward the unit `normal` (⟂ tangent) with curvature κ:
//! p(s) = start + tangent·sin(κs)/κ + normal·(1 − cos κs)/κ.

use glam::DVec3;

use super::shape::Obstacle;

/// Below this curvature (1/mm) an arc is computed as a straight line.
const STRAIGHT: f64 = 1e-9;

/// One constant-curvature arc, mm and 1/mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Where it starts.
    pub start: DVec3,
    /// The unit tangent at the start.
    pub tangent: DVec3,
    /// The unit direction it bends toward at the start (⟂ `tangent`).
    pub normal: DVec3,
    /// Its curvature, ≥ 0.
    pub kappa: f64,
    /// Its length along the needle.
    pub length: f64,
}

impl Arc {
    /// The arc from `start` along the unit `tangent` that passes through `q`, if `q` is ahead
    /// (the needle only advances): the one circle tangent to `tangent` at `start` through `q`,
    /// of curvature 2·|d⊥|/|d|² (d = q − start).
    pub fn through(start: DVec3, tangent: DVec3, q: DVec3) -> Option<Self> {
        let d = q - start;
        let along = d.dot(tangent);
        if along <= 0.0 {
            return None;
        }
        let perp = d - tangent * along;
        let off = perp.length();
        let dist = d.length();
        if off <= 1e-12 * (1.0 + dist) {
            return Some(Self {
                start,
                tangent,
                normal: any_normal(tangent),
                kappa: 0.0,
                length: dist,
            });
        }
        let kappa = 2.0 * off / (dist * dist);
        let swept = 2.0 * (off / dist).min(1.0).asin();
        Some(Self {
            start,
            tangent,
            normal: perp / off,
            kappa,
            length: swept / kappa,
        })
    }

    /// The same arc cut to at most `length` mm.
    pub fn cut(self, length: f64) -> Self {
        Self {
            length: self.length.min(length),
            ..self
        }
    }

    /// The point `s` mm along it.
    #[inline]
    pub fn point(&self, s: f64) -> DVec3 {
        let (along, toward) = self.offsets(s);
        self.start + self.tangent * along + self.normal * toward
    }

    /// The unit tangent `s` mm along it.
    #[inline]
    pub fn tangent_at(&self, s: f64) -> DVec3 {
        let (sin, cos) = (self.kappa * s).sin_cos();
        self.tangent * cos + self.normal * sin
    }

    /// Where it ends.
    pub fn end(&self) -> DVec3 {
        self.point(self.length)
    }

    /// The unit tangent where it ends.
    pub fn end_tangent(&self) -> DVec3 {
        self.tangent_at(self.length)
    }

    /// The roll whose bending direction is this arc's at its start, rad in (−π, π] (the
    /// convention of `docs/steering3d.md`: roll 0 bends toward +y, roll φ toward
    /// (−sin φ, cos φ)).
    pub fn roll(&self) -> f64 {
        (-self.normal.x).atan2(self.normal.y)
    }

    /// The arc length at which it reaches depth `z`, if it does (closed form: with
    /// u = κs, tangent.z·sin u − normal.z·cos u = κ(z − start.z) − normal.z).
    pub fn length_at_depth(&self, z: f64) -> Option<f64> {
        let dz = z - self.start.z;
        let s = if self.kappa < STRAIGHT {
            if self.tangent.z <= 0.0 {
                return None;
            }
            dz / self.tangent.z
        } else {
            let (tz, nz) = (self.tangent.z, self.normal.z);
            let r = tz.hypot(nz);
            let sine = (self.kappa * dz - nz) / r;
            if !(-1.0..=1.0).contains(&sine) {
                return None;
            }
            (nz.atan2(tz) + sine.asin()) / self.kappa
        };
        let slack = 1e-9 * (1.0 + self.length);
        (-slack..=self.length + slack)
            .contains(&s)
            .then_some(s.clamp(0.0, self.length))
    }

    /// A lower bound on the clearance of every point of the arc to `obstacles`, mm, from
    /// samples at most `spacing` mm apart: a signed distance changes by at most the distance
    /// moved, so no point between two samples is closer than theirs less half the spacing.
    pub fn clearance(&self, obstacles: &[Obstacle], spacing: f64) -> f64 {
        let (n, h) = self.samples(spacing);
        let mid = self.point(self.length / 2.0);
        let mut points = LazyPoints::new(self, n, h);
        let mut least = f64::INFINITY;
        for o in obstacles {
            // Every sample is within length/2 of the midpoint: none is nearer than this.
            if o.clearance(mid) - self.length / 2.0 >= least {
                continue;
            }
            for p in points.get() {
                least = least.min(o.clearance(*p));
            }
        }
        least - h / 2.0
    }

    /// Whether [`clearance`](Self::clearance) at `spacing` is ≥ 0, found faster: an obstacle
    /// farther from the midpoint than half the length and half the spacing is skipped, and
    /// the first sample nearer than half the spacing ends it.
    pub fn clears(&self, obstacles: &[Obstacle], spacing: f64) -> bool {
        let (n, h) = self.samples(spacing);
        let mid = self.point(self.length / 2.0);
        let mut points = LazyPoints::new(self, n, h);
        obstacles.iter().all(|o| {
            o.clearance(mid) - self.length / 2.0 >= h / 2.0
                || points.get().iter().all(|p| o.clearance(*p) >= h / 2.0)
        })
    }

    /// How many intervals of at most `spacing` mm cover it, and their length.
    fn samples(&self, spacing: f64) -> (usize, f64) {
        let n = (self.length / spacing).ceil().max(1.0) as usize;
        (n, self.length / n as f64)
    }

    /// Along the tangent and toward the normal, `s` mm along it (what [`point`](Self::point)
    /// adds to the start).
    #[inline]
    pub(crate) fn offsets(&self, s: f64) -> (f64, f64) {
        let k = self.kappa;
        if k < STRAIGHT {
            return (s, 0.5 * k * s * s);
        }
        let (sin, cos) = (k * s).sin_cos();
        (sin / k, (1.0 - cos) / k)
    }
}

/// A unit vector across `t`: toward +y where it can be.
fn any_normal(t: DVec3) -> DVec3 {
    (DVec3::Y - t * t.y)
        .try_normalize()
        .unwrap_or_else(|| (DVec3::X - t * t.x).normalize())
}

/// The samples of an arc, `h` mm apart, made at the first obstacle that needs them and then
/// kept for the others (the same points, so the same clearances).
struct LazyPoints<'a> {
    arc: &'a Arc,
    n: usize,
    h: f64,
    points: Vec<DVec3>,
}

impl<'a> LazyPoints<'a> {
    fn new(arc: &'a Arc, n: usize, h: f64) -> Self {
        Self {
            arc,
            n,
            h,
            points: Vec::new(),
        }
    }

    fn get(&mut self) -> &[DVec3] {
        if self.points.is_empty() {
            let (arc, h) = (self.arc, self.h);
            self.points = (0..=self.n).map(|i| arc.point(i as f64 * h)).collect();
        }
        &self.points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_arc_through_a_point_passes_through_it_tangent_at_the_start() {
        let start = DVec3::new(1.0, -2.0, 0.0);
        let tangent = DVec3::new(0.05, 0.02, 1.0).normalize();
        for q in [
            DVec3::new(4.0, 1.0, 100.0),
            DVec3::new(-3.0, 0.5, 40.0),
            start + tangent * 30.0,
        ] {
            let arc = Arc::through(start, tangent, q).expect("ahead");
            assert!((arc.end() - q).length() < 1e-9, "{:?} vs {q:?}", arc.end());
            assert!(arc.normal.dot(arc.tangent).abs() < 1e-12);
            // Constant curvature: the chord's angle to the tangent is half the swept angle.
            let swept = arc.kappa * arc.length;
            let chord = (q - start).normalize();
            let angle = chord.cross(tangent).length().atan2(chord.dot(tangent));
            assert!((angle - swept / 2.0).abs() < 1e-9, "{angle} vs {swept}");
            // The closed-form depth gives back every point's arc length.
            for s in [0.0, 0.3 * arc.length, arc.length] {
                let back = arc.length_at_depth(arc.point(s).z).expect("on the arc");
                assert!((back - s).abs() < 1e-7, "{back} vs {s}");
            }
        }
        assert!(Arc::through(start, tangent, start - tangent).is_none());
    }

    #[test]
    fn a_bent_arc_is_a_circle_of_its_radius() {
        let arc = Arc {
            start: DVec3::ZERO,
            tangent: DVec3::Z,
            normal: DVec3::Y,
            kappa: 0.01,
            length: 100.0,
        };
        let centre = DVec3::new(0.0, 100.0, 0.0);
        for s in [10.0, 50.0, 100.0] {
            assert!(((arc.point(s) - centre).length() - 100.0).abs() < 1e-9);
            assert!(arc.tangent_at(s).dot(arc.point(s) - centre).abs() < 1e-9);
        }
        assert_eq!(arc.roll(), 0.0);
        let rolled = Arc {
            normal: -DVec3::X,
            ..arc
        };
        assert!((rolled.roll() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn the_clearance_bound_is_never_above_the_true_one() {
        let sphere = Obstacle {
            name: "s".into(),
            shape: super::super::Shape::Sphere {
                center: DVec3::new(0.0, 3.0, 50.0),
                radius: 1.0,
            },
            margin: 0.5,
        };
        let arc = Arc::through(DVec3::ZERO, DVec3::Z, DVec3::new(0.0, 0.4, 100.0)).unwrap();
        // The arc's closest point to the centre, found finely.
        let truth = (0..=100_000)
            .map(|i| sphere.clearance(arc.point(arc.length * i as f64 / 100_000.0)))
            .fold(f64::INFINITY, f64::min);
        for spacing in [0.1, 0.5, 2.0, 10.0] {
            let bound = arc.clearance(std::slice::from_ref(&sphere), spacing);
            assert!(bound <= truth + 1e-12, "{spacing}: {bound} > {truth}");
            assert!(
                bound >= truth - spacing,
                "{spacing}: {bound} far below {truth}"
            );
            assert_eq!(
                arc.clears(std::slice::from_ref(&sphere), spacing),
                bound >= 0.0,
                "{spacing}"
            );
        }
    }
}
