//! The planar planner's "blocked" checked against an independent brute-force search on random
//! fields (`docs/planning.md`, *Complete in the plane*). The brute force shares nothing with the
//! planner but the fields: its own arc geometry (heading θ from the insertion axis, exact
//! circles), every obstacle as the disc it cuts from the plane, a finer lattice (switching every
//! [`STEP`] mm of depth among five curvatures, cells a quarter of the planner's) and its own
//! clearance test (dense samples, their spacing taken off). It looks for a way whose clearance
//! is at least the planner's kept clearance plus one of the planner's lateral cells; wherever it
//! finds one, the planner must plan. Its answers are slow to make (seconds a field in release),
//! so they are fixtures: `tests/fixtures/planning/planar-fields.json`, made by the ignored test
//! below, and each way in them is re-checked here before it is believed.

use glam::DVec3;
use needlesteer::planning::{self, FieldSpec, LATERAL_CELL, NoPlan, Problem, random_field};
use needlesteer::scenario::{ObstacleSpec, PlannerSpec};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// The curvature bound of the fields, 1/mm (the avoid-obstacles plan's).
const KAPPA: f64 = 0.00225;
/// Depth between the brute force's switches, mm.
const STEP: f64 = 1.0;
/// Its cells: lateral mm and heading rad.
const CELL_Y: f64 = 0.025;
const CELL_THETA: f64 = 0.0005;
/// Its clearance samples' spacing along an arc, mm.
const SAMPLE: f64 = 0.05;
/// The extra clearance its ways keep beyond each margin: one of the planner's cells.
const EXTRA: f64 = LATERAL_CELL;
const TARGET: DVec3 = DVec3::new(0.0, 1.0, 120.0);
const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/planning/planar-fields.json"
);

/// One field and the brute force's answer.
#[derive(Debug, Serialize, Deserialize)]
struct Field {
    seed: u64,
    obstacles: Vec<ObstacleSpec>,
    /// The way found: (arc length mm, signed curvature 1/mm) from the start, the last arc
    /// ending at the target; `None`: none at the brute force's resolution.
    way: Option<Vec<(f64, f64)>>,
}

/// An obstacle as the plane x = 0 cuts it: a disc (z, y, radius + margin + `EXTRA`).
fn discs(obstacles: &[ObstacleSpec]) -> Vec<(f64, f64, f64)> {
    obstacles
        .iter()
        .map(|o| {
            let r = o.radius.expect("spheres and capsules") + o.margin + EXTRA;
            let c = match (o.center, o.from, o.to) {
                (Some(c), _, _) => c,
                // The fields' capsules lie along x, across the plane: their axis cuts it here.
                (None, Some(a), Some(b)) => {
                    assert!(a[1] == b[1] && a[2] == b[2] && a[0] * b[0] < 0.0, "{o:?}");
                    [0.0, a[1], a[2]]
                }
                _ => panic!("{o:?}"),
            };
            (c[2], c[1], r)
        })
        .collect()
}

/// A pose in the plane: depth, lateral offset, heading from the z axis toward +y.
#[derive(Debug, Clone, Copy)]
struct Pose {
    z: f64,
    y: f64,
    theta: f64,
}

impl Pose {
    /// `s` mm along an arc of signed curvature `k`.
    fn along(self, k: f64, s: f64) -> Pose {
        if k.abs() < 1e-12 {
            return Pose {
                z: self.z + s * self.theta.cos(),
                y: self.y + s * self.theta.sin(),
                ..self
            };
        }
        let t = self.theta + k * s;
        Pose {
            z: self.z + (t.sin() - self.theta.sin()) / k,
            y: self.y - (t.cos() - self.theta.cos()) / k,
            theta: t,
        }
    }

    /// The arc length to depth `z` on curvature `k`, if it gets there heading forward.
    fn length_to(self, k: f64, z: f64) -> Option<f64> {
        if k.abs() < 1e-12 {
            return Some((z - self.z) / self.theta.cos());
        }
        let sine = self.theta.sin() + k * (z - self.z);
        (sine.abs() < 0.9).then(|| (sine.asin() - self.theta) / k)
    }

    /// The one arc to `(z, y)`: its signed curvature and length, if it is ahead.
    fn arc_to(self, z: f64, y: f64) -> Option<(f64, f64)> {
        let (dz, dy) = (z - self.z, y - self.y);
        let (c, s) = (self.theta.cos(), self.theta.sin());
        let (along, perp) = (dz * c + dy * s, dy * c - dz * s);
        if along <= 0.0 {
            return None;
        }
        let d2 = dz * dz + dy * dy;
        let k = 2.0 * perp / d2;
        let swept = 2.0 * (perp.abs() / d2.sqrt()).min(1.0).asin();
        let length = if k.abs() < 1e-12 {
            d2.sqrt()
        } else {
            swept / k.abs()
        };
        Some((k, length))
    }
}

/// Whether every point of the arc keeps out of every disc: samples at most [`SAMPLE`] apart,
/// each at least half the spacing outside.
fn clear(from: Pose, k: f64, length: f64, discs: &[(f64, f64, f64)]) -> bool {
    clear_at(from, k, length, discs, SAMPLE)
}

/// [`clear`] with samples at most `spacing` apart.
fn clear_at(from: Pose, k: f64, length: f64, discs: &[(f64, f64, f64)], spacing: f64) -> bool {
    let n = (length / spacing).ceil().max(1.0) as usize;
    let h = length / n as f64;
    let near: Vec<_> = discs
        .iter()
        .filter(|(z, _, r)| *z + r + h >= from.z && *z - r - h <= from.z + length)
        .collect();
    (0..=n).all(|i| {
        let p = from.along(k, i as f64 * h);
        near.iter()
            .all(|(z, y, r)| (p.z - z).hypot(p.y - y) >= r + h / 2.0)
    })
}

/// The brute force: breadth first over depth steps of [`STEP`] mm from `start`, each pose
/// going on with five curvatures, poses merged in cells of [`CELL_Y`] × [`CELL_THETA`], every
/// pose trying the target with one clear arc within the bound.
fn brute_force(start: Pose, target: DVec3, discs: &[(f64, f64, f64)]) -> Option<Vec<(f64, f64)>> {
    let curvatures = [0.0, KAPPA, -KAPPA, 0.5 * KAPPA, -0.5 * KAPPA];
    // Each pose with the arcs that led to it.
    let mut frontier: Vec<(Pose, Vec<(f64, f64)>)> = vec![(start, Vec::new())];
    let mut z = start.z;
    while !frontier.is_empty() {
        for (pose, arcs) in &frontier {
            if let Some((k, length)) = pose.arc_to(target.z, target.y)
                && k.abs() <= KAPPA
                && clear(*pose, k, length, discs)
            {
                let mut way = arcs.clone();
                way.push((length, k));
                return Some(merged(way));
            }
        }
        let next = z + STEP;
        if next >= target.z {
            return None;
        }
        let mut seen = HashSet::new();
        let mut following = Vec::new();
        for (pose, arcs) in &frontier {
            for k in curvatures {
                let Some(s) = pose.length_to(k, next) else {
                    continue;
                };
                let end = pose.along(k, s);
                // Can it still reach the target with one arc within the bound?
                if !end
                    .arc_to(target.z, target.y)
                    .is_some_and(|(need, _)| need.abs() <= KAPPA)
                    || !clear(*pose, k, s, discs)
                {
                    continue;
                }
                let key = (
                    (end.y / CELL_Y).round() as i64,
                    (end.theta / CELL_THETA).round() as i64,
                );
                if seen.insert(key) {
                    let mut a = arcs.clone();
                    a.push((s, k));
                    following.push((end, a));
                }
            }
        }
        frontier = following;
        z = next;
    }
    None
}

/// `arcs` with each run of one curvature joined (the same circle on).
fn merged(arcs: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (length, k) in arcs {
        match out.last_mut() {
            Some(last) if last.1 == k => last.0 += length,
            _ => out.push((length, k)),
        }
    }
    out
}

/// The fields: five planar obstacles each (spheres and capsules across the plane) between
/// 15 mm and the target, drawn by seed.
fn field(seed: u64) -> Vec<ObstacleSpec> {
    random_field(
        &FieldSpec {
            count: 5,
            entry: DVec3::ZERO,
            target: TARGET,
            kappa_max: KAPPA,
            margin: 0.5,
            planar: true,
            from_depth: 15.0,
        },
        seed,
    )
}

const START: Pose = Pose {
    z: 0.0,
    y: 0.0,
    theta: 0.0,
};

#[test]
#[ignore = "makes the fixture: cargo test --release --test core -- --ignored brute_force"]
fn brute_force_answers_are_made_for_the_fixture() {
    let fields: Vec<Field> = (0..300)
        .map(|seed| {
            let obstacles = field(seed);
            let way = brute_force(START, TARGET, &discs(&obstacles));
            Field {
                seed,
                obstacles,
                way,
            }
        })
        .collect();
    std::fs::create_dir_all(std::path::Path::new(FIXTURE).parent().unwrap()).unwrap();
    std::fs::write(FIXTURE, serde_json::to_string(&fields).unwrap()).unwrap();
}

/// The default planner without a wall-clock budget (debug builds are slow; the answers are
/// the same).
fn spec() -> PlannerSpec {
    PlannerSpec {
        time_budget: 600.0,
        ..PlannerSpec::default()
    }
}

#[test]
fn where_the_brute_force_finds_a_way_with_a_cell_to_spare_the_planner_plans_in_the_plane_and_in_3d()
{
    let fields: Vec<Field> =
        serde_json::from_str(&std::fs::read_to_string(FIXTURE).expect("the fixture")).unwrap();
    assert_eq!(fields.len(), 300);
    let (mut ways, mut missed, mut missed_3d) = (0, Vec::new(), Vec::new());
    for f in &fields {
        assert_eq!(
            f.obstacles,
            field(f.seed),
            "field {} is drawn as it was",
            f.seed
        );
        let obstacles = planning::obstacles_of(&f.obstacles);
        let p = Problem {
            start: DVec3::ZERO,
            tangent: DVec3::Z,
            target: TARGET,
            obstacles: &obstacles,
            kappa_max: KAPPA,
            planar: true,
        };
        let answer = planning::plan(&p, &spec());
        if let Ok(planned) = &answer {
            // What it plans keeps out of every margin, checked every 0.01 mm.
            for arc in &planned.plan.arcs {
                let n = (arc.length / 0.01).ceil() as usize;
                for i in 0..=n {
                    let q = arc.point(arc.length * i as f64 / n as f64);
                    assert!(
                        obstacles.iter().all(|o| o.clearance(q) >= 0.0),
                        "field {}",
                        f.seed
                    );
                }
            }
        }
        if let Some(way) = &f.way {
            // The fixture's way is believed only once checked again, its runs of one
            // curvature joined: it ends at the target, bends within the bound and keeps the
            // extra clearance, less the 0.01 mm its samples 0.01 mm apart leave open.
            let d: Vec<_> = discs(&f.obstacles)
                .into_iter()
                .map(|(z, y, r)| (z, y, r - 0.01))
                .collect();
            let mut at = START;
            for &(length, k) in way {
                assert!(k.abs() <= KAPPA * (1.0 + 1e-12));
                assert!(
                    clear_at(at, k, length, &d, 0.01),
                    "field {}: the way is not clear",
                    f.seed
                );
                at = at.along(k, length);
            }
            assert!((at.z - TARGET.z).hypot(at.y - TARGET.y) < 1e-6);
            ways += 1;
            if let Err(e) = answer {
                missed.push((f.seed, e));
            }
            // A way in the plane is a way in 3D: the 3D planner (a 3D controller's) finds
            // one too.
            let in_3d = planning::plan(&Problem { planar: false, ..p }, &spec());
            if let Err(e) = in_3d {
                missed_3d.push((f.seed, e));
            }
        } else {
            assert!(
                matches!(answer, Ok(_) | Err(NoPlan::Blocked { .. })),
                "field {}: {answer:?}",
                f.seed
            );
        }
    }
    assert!(
        missed.is_empty(),
        "{} of {ways} ways missed: {missed:?}",
        missed.len()
    );
    assert!(
        missed_3d.is_empty(),
        "{} of {ways} ways missed in 3D: {missed_3d:?}",
        missed_3d.len()
    );
    // Both answers occur: the fields test the planner's "blocked" as well as its plans.
    assert!(
        (30..=270).contains(&ways),
        "{ways} of 300 fields have a way"
    );
}
