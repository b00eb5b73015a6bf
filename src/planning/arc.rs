//! The plan's piece: a constant-curvature arc of the needle tip in closed form. From `start`
//! along the unit `tangent`, bending toward the unit `normal` (⟂ tangent) with curvature κ:
//! p(s) = start + tangent·sin(κs)/κ + normal·(1 − cos κs)/κ.

use glam::DVec3;

use super::shape::Obstacle;

/// Below this curvature (1/mm) an arc is computed as a straight line.
const STRAIGHT: f64 = 1e-9;

/// How near the truth an arc's clearance is found, mm: [`Arc::clearance`] is a lower bound
/// within it, and [`Arc::clears`] refuses only arcs that come within it of a margin.
pub const CLEARANCE_TOLERANCE: f64 = 0.01;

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

    /// The clearance of the arc to `obstacles`, mm: the least over every point of it, as a
    /// lower bound within [`CLEARANCE_TOLERANCE`] of the truth. From samples at most `spacing`
    /// mm apart, refined where it matters: a signed distance changes by at most the distance
    /// moved, so between two samples h mm apart with clearances a and b no point is nearer
    /// than (a + b − h)/2, and an interval whose bound could be the least is halved until it
    /// is within the tolerance (Piyavskii's bound for a 1-Lipschitz function).
    pub fn clearance(&self, obstacles: &[Obstacle], spacing: f64) -> f64 {
        let (n, h) = self.samples(spacing);
        let mid = self.point(self.length / 2.0);
        let mut points = LazyPoints::new(self, n, h);
        let mut least = f64::INFINITY;
        for o in obstacles {
            // Every point is within length/2 of the midpoint: none is nearer than this.
            if o.clearance(mid) - self.length / 2.0 >= least {
                continue;
            }
            let values: Vec<f64> = points.get().iter().map(|p| o.clearance(*p)).collect();
            least = least.min(self.least_of(o, &values, h, least));
        }
        least
    }

    /// Whether [`clearance`](Self::clearance) is ≥ 0: every point of the arc keeps out of
    /// every margin, to within [`CLEARANCE_TOLERANCE`] (an arc nearer than that to touching
    /// is refused). Faster than the clearance itself: an obstacle farther from the midpoint
    /// than half the length is skipped, a sample inside a margin ends it, and an interval is
    /// halved only while its bound is below zero.
    pub fn clears(&self, obstacles: &[Obstacle], spacing: f64) -> bool {
        self.blocked_by(obstacles, spacing).is_none()
    }

    /// The index of the first of `obstacles` whose margin the arc enters (as
    /// [`clears`](Self::clears) finds it), `None` if it clears them all.
    pub fn blocked_by(&self, obstacles: &[Obstacle], spacing: f64) -> Option<usize> {
        let (n, h) = self.samples(spacing);
        let mid = self.point(self.length / 2.0);
        let mut points = LazyPoints::new(self, n, h);
        obstacles
            .iter()
            .position(|o| !self.keeps_out_of(o, mid, &mut points, h))
    }

    /// Whether the arc, its midpoint `mid` and its samples `points` `h` mm apart, keeps out of
    /// `o`'s margin.
    fn keeps_out_of(&self, o: &Obstacle, mid: DVec3, points: &mut LazyPoints, h: f64) -> bool {
        if o.clearance(mid) - self.length / 2.0 >= 0.0 {
            return true;
        }
        let pts = points.get();
        let mut before = o.clearance(pts[0]);
        if before < 0.0 {
            return false;
        }
        for (i, p) in pts.iter().enumerate().skip(1) {
            let after = o.clearance(*p);
            if after < 0.0
                || (before + after < h
                    && !self.interval_clears(o, (i - 1) as f64 * h, h, before, after))
            {
                return false;
            }
            before = after;
        }
        true
    }

    /// Whether the `h` mm of the arc from `s` (its ends' clearances to `o` `a` and `b`, both
    /// ≥ 0) keep out of `o`'s margin, halving the interval while its bound is below zero.
    fn interval_clears(&self, o: &Obstacle, s: f64, h: f64, a: f64, b: f64) -> bool {
        if a + b >= h {
            return true;
        }
        if h <= CLEARANCE_TOLERANCE {
            return false;
        }
        let half = h / 2.0;
        let m = o.clearance(self.point(s + half));
        m >= 0.0
            && self.interval_clears(o, s, half, a, m)
            && self.interval_clears(o, s + half, half, m, b)
    }

    /// The least clearance to `o` of the arc sampled `h` mm apart with clearances `values`, as
    /// a lower bound within [`CLEARANCE_TOLERANCE`]; intervals that cannot hold anything below
    /// `known` (a least already found elsewhere) are not refined.
    fn least_of(&self, o: &Obstacle, values: &[f64], h: f64, known: f64) -> f64 {
        let mut best = values.iter().copied().fold(known, f64::min);
        let mut bound = f64::INFINITY;
        let mut open: Vec<(f64, f64, f64, f64)> = values
            .windows(2)
            .enumerate()
            .map(|(i, w)| (i as f64 * h, h, w[0], w[1]))
            .collect();
        while let Some((s, len, a, b)) = open.pop() {
            let lower = 0.5 * (a + b - len);
            if lower >= best - CLEARANCE_TOLERANCE {
                bound = bound.min(lower.min(best));
                continue;
            }
            let half = len / 2.0;
            let m = o.clearance(self.point(s + half));
            best = best.min(m);
            open.push((s, half, a, m));
            open.push((s + half, half, m, b));
        }
        // Below every sample found, and within the tolerance of the least of them.
        bound.min(best).max(best - CLEARANCE_TOLERANCE)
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
    fn the_clearance_is_found_within_its_tolerance_and_clears_agrees_with_the_truth() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let mut grazing = 0;
        for case in 0..300 {
            let q = DVec3::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-4.0..4.0),
                rng.random_range(20.0..100.0),
            );
            let arc = Arc::through(DVec3::ZERO, DVec3::Z, q).unwrap();
            // An obstacle whose margin comes within ±0.3 mm of the arc at a random point.
            let s = rng.random_range(0.0..arc.length);
            let near = arc.point(s);
            let away = (arc.normal * rng.random_range(-1.0..1.0)
                + DVec3::X * rng.random_range(-1.0..1.0))
            .normalize_or(DVec3::X);
            let radius = rng.random_range(0.3..1.2);
            let gap = rng.random_range(-0.3..0.3);
            let shape = if case % 2 == 0 {
                super::super::Shape::Sphere {
                    center: near + away * (radius + 0.5 + gap),
                    radius,
                }
            } else {
                let c = near + away * (radius + 0.5 + gap);
                let axis = away.cross(arc.tangent_at(s)).normalize_or(DVec3::X) * 4.0;
                super::super::Shape::Capsule {
                    from: c - axis,
                    to: c + axis,
                    radius,
                }
            };
            let o = [Obstacle {
                name: "o".into(),
                shape,
                margin: 0.5,
            }];
            let truth = (0..=200_000)
                .map(|i| o[0].clearance(arc.point(arc.length * i as f64 / 200_000.0)))
                .fold(f64::INFINITY, f64::min);
            for spacing in [0.5, 2.0] {
                let bound = arc.clearance(&o, spacing);
                assert!(bound <= truth + 1e-9, "{case}: {bound} > {truth}");
                assert!(
                    bound >= truth - CLEARANCE_TOLERANCE - 1e-9,
                    "{case}: {bound} far below {truth}"
                );
                let clears = arc.clears(&o, spacing);
                assert!(!clears || truth >= -1e-9, "{case}: clears at {truth}");
                assert!(
                    clears || truth < CLEARANCE_TOLERANCE,
                    "{case}: refused at {truth}"
                );
            }
            grazing += usize::from(truth.abs() < 0.25);
        }
        // Most cases are the ones the old bound got wrong: within half a spacing of touching.
        assert!(grazing > 150, "{grazing}");
    }
}
