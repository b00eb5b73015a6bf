//! Whether the arrival law may leave a plan and fly straight to the target: every path it can
//! take from the tip to the target keeps clear of the obstacles. A path that starts at the tip
//! and ends at the target bending at most κ stays within κ·(ζ − z)·(L − ζ)/2 of the chord
//! between them at each depth ζ (z the tip's depth, L the target's), whatever its slope at the
//! tip; so the funnel of that radius about the chord, clear of every margin, is clear for all of
//! them. Units: mm, 1/mm.

use glam::DVec3;

use crate::planning::Obstacle;

/// Samples along the chord, at most this far apart, mm.
const SPACING: f64 = 1.0;

/// Whether the funnel from `tip` to `target` of curvature `kappa` clears every obstacle's
/// margin in `obstacles`, the target being up to `uncertainty` mm from where it is given (the
/// funnel widens toward it by that much).
pub fn funnel_is_clear(
    tip: DVec3,
    target: DVec3,
    kappa: f64,
    uncertainty: f64,
    obstacles: &[Obstacle],
) -> bool {
    let length = target.z - tip.z;
    if length <= 0.0 {
        return true;
    }
    let n = (length / SPACING).ceil().max(1.0) as usize;
    (0..=n).all(|i| {
        let f = i as f64 / n as f64;
        let point = tip.lerp(target, f);
        let radius = 0.5 * kappa * (f * length) * ((1.0 - f) * length) + f * uncertainty;
        obstacles.iter().all(|o| o.clearance(point) >= radius)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::ObstacleSpec;

    fn sphere(center: [f64; 3], radius: f64) -> Obstacle {
        Obstacle::from_spec(&ObstacleSpec::sphere("s", center, radius, 0.5), 0).expect("a sphere")
    }

    #[test]
    fn the_funnel_is_widest_half_way_and_closed_by_an_obstacle_in_it() {
        let (tip, target) = (DVec3::new(0.0, 0.0, 20.0), DVec3::new(0.0, 0.0, 120.0));
        // Half way the funnel of κ = 0.003 is 0.003·50·50/2 = 3.75 mm wide.
        let beside = sphere([0.0, 4.5, 70.0], 0.5);
        assert!(
            !funnel_is_clear(tip, target, 0.003, 0.0, std::slice::from_ref(&beside)),
            "its margin 3.5 mm off the chord"
        );
        assert!(
            funnel_is_clear(tip, target, 0.001, 0.0, std::slice::from_ref(&beside)),
            "a needle bending less"
        );
        // Near the target the funnel is narrow: the same sphere 3 mm before it is clear…
        let late = sphere([0.0, 2.0, 117.0], 0.5);
        assert!(funnel_is_clear(
            tip,
            target,
            0.003,
            0.0,
            std::slice::from_ref(&late)
        ));
        // …unless the target may be 1.5 mm off.
        assert!(!funnel_is_clear(
            tip,
            target,
            0.003,
            1.5,
            std::slice::from_ref(&late)
        ));
    }
}
