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
}
