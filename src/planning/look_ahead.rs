//! The guard's look-ahead: the tip's path over the next few mm with the bevel kept (an arc in
//! closed form), and the least clearance along it to the obstacles' margins.

use super::arc::Arc;
use super::shape::Obstacle;

/// Samples along the look-ahead are at most this far apart, mm.
const SPACING: f64 = 0.25;
/// An obstacle is left out of the samples only when its bound is past the least clearance
/// by more than this, mm: rounding (a normal of norm 1 ± 1 ulp) cannot then decide it.
const PRUNE_SLACK: f64 = 1e-6;

/// How near the path ahead comes to the obstacles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ahead {
    /// The obstacle it comes nearest to (its index in the list).
    pub obstacle: usize,
    /// A lower bound on the clearance to that obstacle's margin along the path, mm (negative:
    /// the path enters the margin).
    pub clearance: f64,
    /// How far along the path the least clearance is, mm.
    pub at: f64,
}

/// Where a look-ahead of one curvature and length is sampled: at most [`SPACING`] apart, the
/// arc length and the offsets along the tangent and toward the normal of each sample. They do
/// not depend on the pose, so a guard makes them once.
#[derive(Debug, Clone, PartialEq)]
pub struct AheadSamples {
    /// The spacing, mm.
    h: f64,
    /// (s, along, toward) of each sample, mm.
    offsets: Vec<[f64; 3]>,
}

impl AheadSamples {
    /// The samples of `path`'s curvature and length.
    pub fn of(path: &Arc) -> Self {
        let n = (path.length / SPACING).ceil().max(1.0) as usize;
        let h = path.length / n as f64;
        let offsets = (0..=n)
            .map(|i| {
                let s = i as f64 * h;
                let (along, toward) = path.offsets(s);
                [s, along, toward]
            })
            .collect();
        Self { h, offsets }
    }
}

/// The least clearance of `path` to `obstacles`' margins, a lower bound from samples at most
/// 0.25 mm apart (a signed distance changes by at most the distance moved); `None` without
/// obstacles.
pub fn look_ahead(path: &Arc, obstacles: &[Obstacle]) -> Option<Ahead> {
    look_ahead_with(path, obstacles, &AheadSamples::of(path))
}

/// [`look_ahead`] with the samples of `path`'s curvature and length made beforehand.
pub fn look_ahead_with(
    path: &Arc,
    obstacles: &[Obstacle],
    samples: &AheadSamples,
) -> Option<Ahead> {
    let h = samples.h;
    // Along the path no sample is nearer an obstacle than its start's clearance less the
    // length: an obstacle whose bound is past the start's least clearance cannot hold the
    // least one (nor tie it), so only the others are sampled; the answer is the full scan's.
    let at_start: Vec<f64> = obstacles.iter().map(|o| o.clearance(path.start)).collect();
    let least_at_start = at_start.iter().copied().fold(f64::INFINITY, f64::min) - h / 2.0;
    let near: Vec<(usize, &Obstacle)> = obstacles
        .iter()
        .enumerate()
        .filter(|(k, _)| at_start[*k] - path.length - h / 2.0 <= least_at_start + PRUNE_SLACK)
        .collect();
    let mut best: Option<Ahead> = None;
    for &[s, along, toward] in &samples.offsets {
        let p = path.start + path.tangent * along + path.normal * toward;
        for &(k, o) in &near {
            let c = o.clearance(p) - h / 2.0;
            if best.is_none_or(|b| c < b.clearance) {
                best = Some(Ahead {
                    obstacle: k,
                    clearance: c,
                    at: s,
                });
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::Shape;
    use glam::DVec3;

    #[test]
    fn a_straight_path_at_a_sphere_finds_it_where_the_closed_form_says() {
        let sphere = Obstacle {
            name: "lesion".into(),
            shape: Shape::Sphere {
                center: DVec3::new(0.0, 0.0, 10.0),
                radius: 2.0,
            },
            margin: 0.5,
        };
        let path = |length| Arc {
            start: DVec3::ZERO,
            tangent: DVec3::Z,
            normal: DVec3::Y,
            kappa: 0.0,
            length,
        };
        // The margin begins at z = 7.5: 5 mm ahead does not reach it, 8 mm does.
        let short = look_ahead(&path(5.0), std::slice::from_ref(&sphere)).unwrap();
        assert!((short.clearance - 2.5).abs() <= 0.125 + 1e-9, "{short:?}");
        assert_eq!(short.at, 5.0);
        let long = look_ahead(&path(8.0), std::slice::from_ref(&sphere)).unwrap();
        assert!(
            long.clearance < 0.0 && long.clearance >= -0.5 - 0.125,
            "{long:?}"
        );
        assert_eq!(look_ahead(&path(8.0), &[]), None);
    }
}
