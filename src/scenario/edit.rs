//! Teaching edits of a scenario's world: the target moved across at its depth, an obstacle
//! placed, moved or taken away. An edit is applied to a copy and kept only if the copy passes
//! the scenario's own validation, so an obstacle that would swallow the entry point or the
//! target, or a target the needle cannot reach, is refused with the same message a scenario
//! file would get.

use super::{ObstacleKind, ObstacleSpec, Scenario};

/// Radius of a sphere placed with the mouse, mm.
pub const PLACED_RADIUS: f64 = 2.0;

/// One change to the simulated world, as the app's mouse makes it and a recording replays it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WorldEdit {
    /// The target to `x` (lateral) and `y` (deflection) at its depth, mm.
    MoveTarget {
        /// Lateral, mm (0 for a planar controller).
        x: f64,
        /// Deflection, mm.
        y: f64,
    },
    /// Obstacle `index` moved whole so that its anchor ([`anchor`]) is at `to`, mm.
    MoveObstacle {
        /// Its index in `[[obstacles]]`.
        index: usize,
        /// Where its anchor goes, mm (x, y, z).
        to: [f64; 3],
    },
    /// A sphere placed at `center` with `radius` and `margin`, mm.
    AddSphere {
        /// Its centre, mm.
        center: [f64; 3],
        /// Its radius, mm.
        radius: f64,
        /// Its margin, mm.
        margin: f64,
    },
    /// Obstacle `index` taken away.
    RemoveObstacle {
        /// Its index in `[[obstacles]]`.
        index: usize,
    },
}

/// The point an obstacle is moved by: a sphere's centre, a capsule's midpoint, a half-space's
/// boundary point; `None` when the key its kind needs is missing.
pub fn anchor(o: &ObstacleSpec) -> Option<[f64; 3]> {
    match o.kind {
        ObstacleKind::Sphere => o.center,
        ObstacleKind::Capsule => {
            let (a, b) = (o.from?, o.to?);
            Some([0, 1, 2].map(|i| 0.5 * (a[i] + b[i])))
        }
        ObstacleKind::Halfspace => o.point,
    }
}

fn moved(p: Option<[f64; 3]>, by: [f64; 3]) -> Option<[f64; 3]> {
    p.map(|p| [0, 1, 2].map(|i| p[i] + by[i]))
}

impl WorldEdit {
    /// `sc` with the edit made, or why it is refused (the obstacle named, the rule broken).
    pub fn applied(&self, sc: &Scenario) -> Result<Scenario, String> {
        let mut out = sc.clone();
        let missing = |index: usize| {
            format!(
                "there is no obstacle #{index} (the scenario has {})",
                sc.obstacles.len()
            )
        };
        match *self {
            WorldEdit::MoveTarget { x, y } => {
                if !(x.is_finite() && y.is_finite()) {
                    return Err(format!("the target cannot move to ({x}, {y}) mm"));
                }
                out.target.lateral = if sc.controller.kind_is_3d() { x } else { 0.0 };
                out.target.deflection = y;
            }
            WorldEdit::MoveObstacle { index, to } => {
                let o = out.obstacles.get_mut(index).ok_or_else(|| missing(index))?;
                let from =
                    anchor(o).ok_or_else(|| format!("{} has no position", o.label(index)))?;
                let by = [0, 1, 2].map(|i| to[i] - from[i]);
                if by.iter().any(|v| !v.is_finite()) {
                    return Err(format!("{} cannot move to {to:?} mm", o.label(index)));
                }
                o.center = moved(o.center, by);
                o.from = moved(o.from, by);
                o.to = moved(o.to, by);
                o.point = moved(o.point, by);
            }
            WorldEdit::AddSphere {
                center,
                radius,
                margin,
            } => {
                // A name no obstacle has (views key their entities by name).
                let name = (1..)
                    .map(|k| format!("placed {k}"))
                    .find(|n| out.obstacles.iter().all(|o| &o.name != n))
                    .expect("some name is free");
                out.obstacles
                    .push(ObstacleSpec::sphere(&name, center, radius, margin));
            }
            WorldEdit::RemoveObstacle { index } => {
                if index >= out.obstacles.len() {
                    return Err(missing(index));
                }
                out.obstacles.remove(index);
            }
        }
        let bad: Vec<String> = super::violations(&out)
            .into_iter()
            .map(|v| format!("`{}` {}", v.key, v.message))
            .collect();
        if bad.is_empty() {
            Ok(out)
        } else {
            Err(bad.join("; "))
        }
    }

    /// What the edit does to `sc` (the scenario before it), in words for the event log.
    pub fn describe(&self, sc: &Scenario) -> String {
        let label = |i: usize| {
            sc.obstacles
                .get(i)
                .map_or_else(|| format!("obstacle #{i}"), |o| o.label(i))
        };
        match *self {
            WorldEdit::MoveTarget { x, y } => {
                format!("the target moved to x {x:+.2} mm, y {y:+.2} mm")
            }
            WorldEdit::MoveObstacle { index, to } => format!(
                "{} moved to ({:.2}, {:.2}, {:.1}) mm",
                label(index),
                to[0],
                to[1],
                to[2]
            ),
            WorldEdit::AddSphere {
                center,
                radius,
                margin,
            } => format!(
                "a sphere of {radius:.1} mm (margin {margin:.1} mm) placed at ({:.2}, {:.2}, \
                 {:.1}) mm",
                center[0], center[1], center[2]
            ),
            WorldEdit::RemoveObstacle { index } => format!("{} taken away", label(index)),
        }
    }

    /// One `inputs.csv` row after its kind column (numbers written round-trip exact).
    pub fn to_fields(&self) -> String {
        match *self {
            WorldEdit::MoveTarget { x, y } => format!("move_target,{x:?},{y:?}"),
            WorldEdit::MoveObstacle {
                index,
                to: [x, y, z],
            } => {
                format!("move_obstacle,{index},{x:?},{y:?},{z:?}")
            }
            WorldEdit::AddSphere {
                center: [x, y, z],
                radius,
                margin,
            } => format!("add_sphere,{x:?},{y:?},{z:?},{radius:?},{margin:?}"),
            WorldEdit::RemoveObstacle { index } => format!("remove_obstacle,{index}"),
        }
    }

    /// Parse what [`to_fields`](Self::to_fields) wrote; `None` for anything else.
    pub fn from_fields<'a>(kind: &str, mut f: impl Iterator<Item = &'a str>) -> Option<Self> {
        let mut num = || f.next()?.trim().parse::<f64>().ok();
        let edit = match kind {
            "move_target" => WorldEdit::MoveTarget {
                x: num()?,
                y: num()?,
            },
            "move_obstacle" => {
                let index = num()?;
                WorldEdit::MoveObstacle {
                    index: as_index(index)?,
                    to: [num()?, num()?, num()?],
                }
            }
            "add_sphere" => WorldEdit::AddSphere {
                center: [num()?, num()?, num()?],
                radius: num()?,
                margin: num()?,
            },
            "remove_obstacle" => WorldEdit::RemoveObstacle {
                index: as_index(num()?)?,
            },
            _ => return None,
        };
        Some(edit)
    }
}

fn as_index(v: f64) -> Option<usize> {
    (v >= 0.0 && v.fract() == 0.0 && v < 1e6).then_some(v as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn avoid() -> Scenario {
        crate::scenario::load("avoid-obstacles")
            .expect("bundled")
            .scenario
    }

    #[test]
    fn a_moved_sphere_keeps_its_size_and_a_capsule_its_axis() {
        let mut sc = avoid();
        sc.obstacles.push(ObstacleSpec {
            name: "vessel".into(),
            kind: ObstacleKind::Capsule,
            center: None,
            radius: Some(1.0),
            from: Some([-5.0, 6.0, 40.0]),
            to: Some([5.0, 6.0, 44.0]),
            point: None,
            normal: None,
            margin: 0.5,
        });
        let last = sc.obstacles.len() - 1;
        let out = WorldEdit::MoveObstacle {
            index: last,
            to: [0.0, 7.0, 50.0],
        }
        .applied(&sc)
        .expect("a clear place");
        let c = &out.obstacles[last];
        assert_eq!(c.from, Some([-5.0, 7.0, 48.0]));
        assert_eq!(c.to, Some([5.0, 7.0, 52.0]));
        assert_eq!(anchor(c), Some([0.0, 7.0, 50.0]));
        assert_eq!(out.obstacles[..last], sc.obstacles[..last]);
    }

    #[test]
    fn an_edit_that_breaks_a_rule_is_refused_with_the_rule() {
        let sc = avoid();
        let target = crate::scenario::target_point(&sc);
        let err = WorldEdit::AddSphere {
            center: target.to_array(),
            radius: PLACED_RADIUS,
            margin: 0.5,
        }
        .applied(&sc)
        .expect_err("on the target");
        assert!(err.contains("obstacles["), "{err}");
        assert!(err.contains("target"), "{err}");
        let err = WorldEdit::AddSphere {
            center: [0.0, 0.0, 0.5],
            radius: PLACED_RADIUS,
            margin: 0.5,
        }
        .applied(&sc)
        .expect_err("on the entry");
        assert!(err.contains("entry"), "{err}");
        let err = WorldEdit::MoveTarget { x: 0.0, y: 45.0 }
            .applied(&sc)
            .expect_err("out of reach");
        assert!(err.contains("target.deflection"), "{err}");
        let err = WorldEdit::RemoveObstacle { index: 99 }
            .applied(&sc)
            .expect_err("no such obstacle");
        assert!(err.contains("no obstacle #99"), "{err}");
    }

    #[test]
    fn a_planar_target_stays_in_the_plane_and_every_edit_reads_back() {
        let sc = avoid();
        let out = WorldEdit::MoveTarget { x: 3.0, y: 2.5 }
            .applied(&sc)
            .expect("reachable");
        assert_eq!((out.target.lateral, out.target.deflection), (0.0, 2.5));
        let edits = [
            WorldEdit::MoveTarget { x: 0.1, y: -2.25 },
            WorldEdit::MoveObstacle {
                index: 1,
                to: [0.0, 1.0 / 3.0, 61.5],
            },
            WorldEdit::AddSphere {
                center: [0.0, -3.0, 50.0],
                radius: 2.0,
                margin: 0.5,
            },
            WorldEdit::RemoveObstacle { index: 0 },
        ];
        for e in edits {
            let row = e.to_fields();
            let mut f = row.split(',');
            let kind = f.next().expect("kind");
            assert_eq!(WorldEdit::from_fields(kind, f), Some(e), "{row}");
        }
        assert_eq!(
            WorldEdit::from_fields("move_obstacle", "-1,0,0,0".split(',')),
            None
        );
        assert_eq!(WorldEdit::from_fields("warp", "1".split(',')), None);
        // Placed, one taken away, placed again: every name stays its own.
        let place = |y: f64| WorldEdit::AddSphere {
            center: [0.0, y, 30.0],
            radius: 0.5,
            margin: 0.5,
        };
        let two = place(-6.0)
            .applied(&sc)
            .and_then(|s| place(6.0).applied(&s))
            .unwrap();
        let one = WorldEdit::RemoveObstacle { index: 2 }
            .applied(&two)
            .unwrap();
        let again = place(-8.0).applied(&one).unwrap();
        let mut names: Vec<&str> = again.obstacles.iter().map(|o| o.name.as_str()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), again.obstacles.len(), "{names:?}");
    }
}
