//! The guard's look-ahead: the tip's path over the next few mm with the bevel kept (an arc in
//! closed form), and the least clearance along it to the obstacles' margins.

use super::arc::Arc;
use super::shape::Obstacle;

/// Samples along the look-ahead are at most this far apart, mm.
const SPACING: f64 = 0.25;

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

/// The least clearance of `path` to `obstacles`' margins, a lower bound from samples at most
/// 0.25 mm apart (a signed distance changes by at most the distance moved); `None` without
/// obstacles.
pub fn look_ahead(path: &Arc, obstacles: &[Obstacle]) -> Option<Ahead> {
    let n = (path.length / SPACING).ceil().max(1.0) as usize;
    let h = path.length / n as f64;
    let mut best: Option<Ahead> = None;
    for i in 0..=n {
        let s = i as f64 * h;
        let p = path.point(s);
        for (k, o) in obstacles.iter().enumerate() {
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
