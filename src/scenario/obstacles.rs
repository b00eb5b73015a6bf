//! The scenario's obstacles (`[[obstacles]]`) and the planner's settings (`[planner]`), in the
//! insertion frame (mm): what the plan and the guard must keep clear of, with a margin each.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// What an obstacle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObstacleKind {
    /// A ball: `center`, `radius` (a lesion, a node).
    Sphere,
    /// The points within `radius` of the segment `from`–`to` (a vessel, the urethra).
    Capsule,
    /// Everything on the side of the plane through `point` that `normal` points to (bone
    /// such as the pubic arch).
    Halfspace,
}

impl ObstacleKind {
    /// The kind's name as the scenario file spells it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sphere => "sphere",
            Self::Capsule => "capsule",
            Self::Halfspace => "halfspace",
        }
    }
}

/// One `[[obstacles]]` table. Which point keys it has depends on its kind; validation names a
/// missing or a foreign one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Shown in messages, the app and the recording.
    #[serde(default)]
    pub name: String,
    /// Sphere, capsule or half-space.
    pub kind: ObstacleKind,
    /// A sphere's centre, mm (x, y, z).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    /// A sphere's or a capsule's radius, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// A capsule's first end, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<[f64; 3]>,
    /// A capsule's second end, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<[f64; 3]>,
    /// A point on a half-space's boundary plane, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 3]>,
    /// A half-space's outward normal (into the obstacle); any length but zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 3]>,
    /// The clearance the plan and the guard keep from it, mm.
    #[serde(default = "default_margin")]
    pub margin: f64,
}

fn default_margin() -> f64 {
    0.5
}

impl ObstacleSpec {
    /// A sphere named `name` at `center` (mm) of `radius` and `margin` (mm).
    pub fn sphere(name: &str, center: [f64; 3], radius: f64, margin: f64) -> Self {
        Self {
            name: name.to_string(),
            kind: ObstacleKind::Sphere,
            center: Some(center),
            radius: Some(radius),
            from: None,
            to: None,
            point: None,
            normal: None,
            margin,
        }
    }

    /// Its shape; `None` when a key its kind needs is missing or the normal is zero.
    pub fn shape(&self) -> Option<Shape> {
        let v = |a: Option<[f64; 3]>| a.map(DVec3::from_array);
        Some(match self.kind {
            ObstacleKind::Sphere => Shape::Sphere {
                center: v(self.center)?,
                radius: self.radius?,
            },
            ObstacleKind::Capsule => Shape::Capsule {
                from: v(self.from)?,
                to: v(self.to)?,
                radius: self.radius?,
            },
            ObstacleKind::Halfspace => Shape::Halfspace {
                point: v(self.point)?,
                normal: v(self.normal)?.try_normalize()?,
            },
        })
    }

    /// How far `p` is outside its margin, mm (negative: inside it); `None` as for
    /// [`shape`](Self::shape).
    pub fn clearance(&self, p: DVec3) -> Option<f64> {
        Some(self.shape()?.signed_distance(p) - self.margin)
    }

    /// How messages call it: its name, or its kind and index.
    pub fn label(&self, index: usize) -> String {
        if self.name.is_empty() {
            format!("{} #{index}", self.kind.name())
        } else {
            format!("\"{}\"", self.name)
        }
    }
}

/// An obstacle's shape in the insertion frame, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Its centre.
        center: DVec3,
        /// Its radius.
        radius: f64,
    },
    /// The points within `radius` of the segment `from`–`to`.
    Capsule {
        /// One end of the axis.
        from: DVec3,
        /// The other end.
        to: DVec3,
        /// Its radius.
        radius: f64,
    },
    /// The points p with (p − point)·normal ≥ 0.
    Halfspace {
        /// A point on the boundary plane.
        point: DVec3,
        /// Unit normal into the obstacle.
        normal: DVec3,
    },
}

impl Shape {
    /// The signed distance from `p` to the shape's surface, mm: positive outside, negative
    /// inside.
    #[inline]
    pub fn signed_distance(&self, p: DVec3) -> f64 {
        match *self {
            Shape::Sphere { center, radius } => (p - center).length() - radius,
            Shape::Capsule { from, to, radius } => {
                let axis = to - from;
                let len2 = axis.length_squared();
                let t = if len2 > 0.0 {
                    ((p - from).dot(axis) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (p - (from + axis * t)).length() - radius
            }
            Shape::Halfspace { point, normal } => -(p - point).dot(normal),
        }
    }
}

/// The `[planner]` table: the path planner around the obstacles (`docs/planning.md`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerSpec {
    /// The plan's curvature bound as a fraction of `design.curvature_estimate` (the curvature
    /// the needle is sure to reach), (0, 1].
    pub curvature_safety: f64,
    /// The planner's seed: the same seed, scenario and start give the same plan.
    pub seed: u64,
    /// Most tree nodes before it gives up, the deterministic budget.
    pub max_nodes: usize,
    /// Most samples the tree draws before it gives up (deterministic, like `max_nodes`; a
    /// tree that grows but never reaches the target is stopped by it long before the time
    /// budget).
    pub max_samples: usize,
    /// Most wall-clock time for one plan, s; reported when it runs out first.
    pub time_budget: f64,
    /// Longest arc one extension of the tree adds, mm.
    pub step: f64,
    /// Share of the samples drawn at the target.
    pub goal_bias: f64,
    /// Clearance the plan keeps beyond every margin for the controller's following error, mm.
    pub clearance: f64,
    /// Most re-plans per second while the tracked target moves, Hz (0: never re-plan).
    pub rate: f64,
    /// Re-plan at once when the tip's estimate is farther than this from the plan, mm.
    pub tube: f64,
    /// How far ahead of the tip the guard predicts its path with the bevel kept, mm: when
    /// that path enters an obstacle's margin and no re-plan avoids it, the needle stops.
    pub look_ahead: f64,
}

impl PlannerSpec {
    /// Whether every key has its default (the table is then left out of a written scenario).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

impl Default for PlannerSpec {
    fn default() -> Self {
        Self {
            curvature_safety: 0.9,
            seed: 1,
            max_nodes: 3000,
            max_samples: 15_000,
            time_budget: 0.5,
            step: 10.0,
            goal_bias: 0.2,
            clearance: 1.0,
            rate: 10.0,
            tube: 2.0,
            look_ahead: 5.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distances_match_their_closed_forms() {
        let sphere = Shape::Sphere {
            center: DVec3::new(0.0, 0.0, 60.0),
            radius: 2.0,
        };
        assert_eq!(sphere.signed_distance(DVec3::new(0.0, 5.0, 60.0)), 3.0);
        assert_eq!(sphere.signed_distance(DVec3::new(0.0, 0.0, 60.0)), -2.0);
        let capsule = Shape::Capsule {
            from: DVec3::new(-10.0, 3.0, 50.0),
            to: DVec3::new(10.0, 3.0, 50.0),
            radius: 1.0,
        };
        // Beside the axis: the distance to the line; past an end: to the end's cap.
        assert!((capsule.signed_distance(DVec3::new(4.0, 0.0, 50.0)) - 2.0).abs() < 1e-12);
        assert!((capsule.signed_distance(DVec3::new(13.0, 7.0, 50.0)) - 4.0).abs() < 1e-12);
        let degenerate = Shape::Capsule {
            from: DVec3::ZERO,
            to: DVec3::ZERO,
            radius: 1.0,
        };
        assert!((degenerate.signed_distance(DVec3::new(0.0, 3.0, 4.0)) - 4.0).abs() < 1e-12);
        let bone = Shape::Halfspace {
            point: DVec3::new(0.0, 8.0, 0.0),
            normal: DVec3::Y,
        };
        assert_eq!(bone.signed_distance(DVec3::new(5.0, 6.5, 80.0)), 1.5);
        assert_eq!(bone.signed_distance(DVec3::new(5.0, 9.0, 80.0)), -1.0);
    }
}
