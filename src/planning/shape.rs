//! Obstacles as the planner and the guard see them: a named shape (its signed distance in
//! closed form is the scenario's, [`Shape`]) with a margin.

use glam::DVec3;

use crate::scenario::ObstacleSpec;
pub use crate::scenario::Shape;

/// An obstacle: a named shape and the clearance to keep from it.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Its name in messages and views (`sphere #2` when the scenario gave none).
    pub name: String,
    /// Its shape.
    pub shape: Shape,
    /// The clearance to keep, mm.
    pub margin: f64,
}

impl Obstacle {
    /// The obstacle a validated `[[obstacles]]` table describes (`index` names an unnamed
    /// one); `None` when a key its kind needs is missing or the normal is zero.
    pub fn from_spec(spec: &ObstacleSpec, index: usize) -> Option<Self> {
        let shape = spec.shape()?;
        Some(Self {
            name: if spec.name.is_empty() {
                format!("{} #{index}", spec.kind.name())
            } else {
                spec.name.clone()
            },
            shape,
            margin: spec.margin,
        })
    }

    /// How far `p` is outside the margin, mm (negative: inside it).
    #[inline]
    pub fn clearance(&self, p: DVec3) -> f64 {
        self.shape.signed_distance(p) - self.margin
    }
}

/// A fingerprint of `obstacles`, their names and every number: equal while none was placed,
/// moved or taken away (what a view's cache of them is keyed by).
pub fn fingerprint(obstacles: &[Obstacle]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for o in obstacles {
        o.name.hash(&mut h);
        let mut put = |v: f64| v.to_bits().hash(&mut h);
        put(o.margin);
        match o.shape {
            Shape::Sphere { center, radius } => {
                center.to_array().into_iter().for_each(&mut put);
                put(radius);
            }
            Shape::Capsule { from, to, radius } => {
                from.to_array().into_iter().for_each(&mut put);
                to.to_array().into_iter().for_each(&mut put);
                put(radius);
            }
            Shape::Halfspace { point, normal } => {
                point.to_array().into_iter().for_each(&mut put);
                normal.to_array().into_iter().for_each(&mut put);
            }
        }
        // The kind, so that no two kinds' numbers read alike.
        std::mem::discriminant(&o.shape).hash(&mut h);
    }
    h.finish()
}

/// The obstacles of a scenario, in its order.
pub fn obstacles_of(specs: &[ObstacleSpec]) -> Vec<Obstacle> {
    specs
        .iter()
        .enumerate()
        .filter_map(|(i, s)| Obstacle::from_spec(s, i))
        .collect()
}

/// The smallest clearance of `p` over `obstacles` and the index of the obstacle it is to;
/// `None` without obstacles.
#[inline]
pub fn nearest(obstacles: &[Obstacle], p: DVec3) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    for (i, o) in obstacles.iter().enumerate() {
        let c = o.clearance(p);
        if best.is_none_or(|(b, _)| c < b) {
            best = Some((c, i));
        }
    }
    best
}

/// The convex polygon where the plane through `point` with unit normal `n` crosses the box
/// `lo`–`hi` (mm), its corners in order around it; empty where it misses the box. How the views
/// draw a halfspace: the plane cut to the tissue block.
pub fn plane_in_box(point: DVec3, n: DVec3, lo: DVec3, hi: DVec3) -> Vec<DVec3> {
    let corner = |i: u32| {
        DVec3::new(
            if i & 1 != 0 { hi.x } else { lo.x },
            if i & 2 != 0 { hi.y } else { lo.y },
            if i & 4 != 0 { hi.z } else { lo.z },
        )
    };
    let mut hits: Vec<DVec3> = Vec::new();
    for i in 0..8u32 {
        for bit in [1u32, 2, 4] {
            if i & bit != 0 {
                continue;
            }
            let (a, b) = (corner(i), corner(i | bit));
            let (da, db) = ((a - point).dot(n), (b - point).dot(n));
            if (da <= 0.0) != (db <= 0.0) {
                let p = a + (b - a) * (da / (da - db));
                if hits.iter().all(|q| (*q - p).length() > 1e-6) {
                    hits.push(p);
                }
            }
        }
    }
    if hits.len() < 3 {
        return Vec::new();
    }
    let mid = hits.iter().copied().sum::<DVec3>() / hits.len() as f64;
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let angle = |p: &DVec3| (*p - mid).dot(v).atan2((*p - mid).dot(u));
    hits.sort_by(|a, b| angle(a).total_cmp(&angle(b)));
    hits
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_obstacle_counts_its_margin() {
        let o = |center: DVec3, margin| Obstacle {
            name: String::new(),
            shape: Shape::Sphere {
                center,
                radius: 1.0,
            },
            margin,
        };
        let field = [
            o(DVec3::new(0.0, 4.0, 0.0), 0.0),
            o(DVec3::new(0.0, -3.5, 0.0), 1.0),
        ];
        // 3 mm from the first's surface, 2.5 from the second's, whose margin takes 1 more.
        assert_eq!(nearest(&field, DVec3::ZERO), Some((1.5, 1)));
        assert_eq!(nearest(&[], DVec3::ZERO), None);
    }

    #[test]
    fn a_plane_cuts_a_box_in_a_closed_convex_polygon() {
        let (lo, hi) = (DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 10.0));
        // Across the depth: a rectangle of the box's width and height.
        let q = plane_in_box(DVec3::new(0.0, 0.0, 4.0), DVec3::Z, lo, hi);
        assert_eq!(q.len(), 4);
        assert!(q.iter().all(|p| (p.z - 4.0).abs() < 1e-12));
        // Corner-cutting: a triangle; every corner on the plane and in the box.
        let n = DVec3::ONE.normalize();
        let q = plane_in_box(hi - DVec3::splat(0.5), n, lo, hi);
        assert_eq!(q.len(), 3);
        for p in &q {
            assert!(((*p - (hi - DVec3::splat(0.5))).dot(n)).abs() < 1e-9);
        }
        assert!(plane_in_box(DVec3::new(0.0, 5.0, 0.0), DVec3::Y, lo, hi).is_empty());
    }
}
