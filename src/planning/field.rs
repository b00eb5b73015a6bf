//! Random obstacle fields for the bench and the tests: spheres (lesions, nodes) and capsules
//! across the insertion (vessels) between the entry and the target, inside the region a
//! plan can reach, seeded.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::scenario::{ObstacleKind, ObstacleSpec};

/// What a random field is drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSpec {
    /// How many obstacles.
    pub count: usize,
    /// The entry point, mm.
    pub entry: DVec3,
    /// The target, mm.
    pub target: DVec3,
    /// The plan's curvature bound, 1/mm: obstacles are placed where an arc of it reaches.
    pub kappa_max: f64,
    /// Each obstacle's margin, mm.
    pub margin: f64,
    /// Draw only in the y–z plane's neighbourhood (x of every obstacle 0, capsules along x).
    pub planar: bool,
    /// No obstacle before this depth, mm (past the needle's committed arc).
    pub from_depth: f64,
}

/// `spec.count` obstacles drawn with `seed`: a sphere of radius 0.3–1.2 mm or a capsule of
/// radius 0.2–0.6 mm and 4–16 mm long across the insertion axis, at a depth between
/// `from_depth` and 15 mm before the target, within the reachable band about the line to the
/// target. None holds the entry or the target within its margin plus 1 mm.
pub fn random_field(spec: &FieldSpec, seed: u64) -> Vec<ObstacleSpec> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let depth = spec.target.z - spec.entry.z;
    let mut out = Vec::with_capacity(spec.count);
    while out.len() < spec.count {
        let first = ((spec.from_depth - spec.entry.z) / depth).clamp(0.0, 1.0 - 15.0 / depth);
        let f = rng.random_range(first..=1.0 - 15.0 / depth);
        let along = f * depth;
        // The farthest an arc of κ_max gets off the line at this depth, either way.
        let band = spec.kappa_max * along * along / 2.0 + 0.5;
        let centre = spec.entry + (spec.target - spec.entry) * f;
        let x = if spec.planar {
            0.0
        } else {
            rng.random_range(-band..=band)
        };
        let c = centre + DVec3::new(x, rng.random_range(-band..=band), 0.0);
        let o = if rng.random::<f64>() < 0.6 {
            ObstacleSpec {
                name: format!("sphere {}", out.len()),
                kind: ObstacleKind::Sphere,
                center: Some(c.to_array()),
                radius: Some(rng.random_range(0.3..=1.2)),
                from: None,
                to: None,
                point: None,
                normal: None,
                margin: spec.margin,
            }
        } else {
            let half = rng.random_range(2.0..=8.0);
            let angle: f64 = if spec.planar {
                0.0
            } else {
                rng.random_range(0.0..std::f64::consts::PI)
            };
            let axis = DVec3::new(angle.cos(), angle.sin(), 0.0) * half;
            ObstacleSpec {
                name: format!("vessel {}", out.len()),
                kind: ObstacleKind::Capsule,
                center: None,
                radius: Some(rng.random_range(0.2..=0.6)),
                from: Some((c - axis).to_array()),
                to: Some((c + axis).to_array()),
                point: None,
                normal: None,
                margin: spec.margin,
            }
        };
        let keeps_clear = |p: DVec3| o.clearance(p).is_some_and(|c| c > 1.0);
        if keeps_clear(spec.entry) && keeps_clear(spec.target) {
            out.push(o);
        }
    }
    out
}
