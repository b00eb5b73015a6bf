//! `bench --obstacles FILE`: the planner and the controller over random obstacle fields
//! (`planning::random_field`: 1 to 20 spheres and capsules between the entry and the target,
//! seeded), next to a no-planner baseline (the same trials steered straight at the target,
//! never re-planned; the guard still stops them before a margin). Success: the target depth
//! reached, no margin entered and the target within 1 mm. Statistics are over the fields that
//! have a plan; the others are counted by the planner's reason. Core code, no UI.

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::Serialize;

use crate::planning::{self, FieldSpec, random_field};
use crate::plant::TrialDraw;
use crate::scenario::{
    MotionKind, Scenario, TargetMotionSpec, entry_pose, target_point, violations,
};
use crate::session::{Session, TrialMetrics};

/// The obstacle counts benched.
pub const FIELD_SIZES: [usize; 4] = [1, 5, 10, 20];

/// The targeting error a success stays within, mm.
pub const SUCCESS_ERROR_MM: f64 = 1.0;

/// How the bench moves the target (`--target-motion`).
pub const MOTIONS: [&str; 3] = ["none", "sine 5 mm", "step 2–5 mm"];

/// One field size, with the planner or without, with one target motion.
#[derive(Debug, Clone, Serialize)]
pub struct ObstacleRow {
    /// Obstacles per field.
    pub obstacles: usize,
    /// How the target moved (one of [`MOTIONS`]).
    pub motion: &'static str,
    /// Whether the controller followed the plan (false: steered straight at the target).
    pub planner: bool,
    /// Fields drawn.
    pub fields: usize,
    /// Fields with a plan (the statistics are over these).
    pub planned_fields: usize,
    /// Trials run (planned fields × trials per field).
    pub trials: usize,
    /// Share of trials that reached the target depth with no margin entered and |e| ≤ 1 mm.
    pub success: f64,
    /// Share of trials that entered a margin.
    pub margin_entered: f64,
    /// Share of trials the guard stopped before an obstacle (the path ahead entered a margin
    /// and no re-plan avoided it).
    pub stopped: f64,
    /// The least clearance to a margin over all trials, mm.
    pub min_clearance_mm: f64,
    /// The mean of each trial's least clearance, mm.
    pub mean_clearance_mm: f64,
    /// Mean |targeting error| (3D when the scenario steers in 3D), mm.
    pub target_error_mm: f64,
    /// Mean 180° rotations per trial.
    pub rotations: f64,
    /// Median plan time over the planned fields, ms.
    pub plan_ms_p50: f64,
    /// 99th percentile of the plan time, ms.
    pub plan_ms_p99: f64,
    /// Mean nodes per plan (lattice poses in the plane, tree nodes in 3D).
    pub plan_nodes: f64,
}

/// The whole bench.
#[derive(Debug, Clone, Serialize)]
pub struct ObstacleBench {
    /// Scenario name.
    pub scenario: String,
    /// Master seed.
    pub seed: u64,
    /// Fields per size.
    pub fields: usize,
    /// Trials per field.
    pub trials_per_field: u64,
    /// With and without the planner, per field size.
    pub rows: Vec<ObstacleRow>,
    /// Fields without a plan, by the planner's reason (`NoPlan::kind`).
    pub no_plan: BTreeMap<String, usize>,
    /// The field the figure draws: the first with a plan among the most crowded that have
    /// one, as (obstacles, index) for [`field_scenario`].
    pub figure_field: Option<(usize, usize)>,
    /// Median time to the answer on the fields without a plan, ms.
    pub no_plan_ms_p50: f64,
    /// 99th percentile of that time, ms.
    pub no_plan_ms_p99: f64,
}

/// One field: its plan's time and nodes, or why it has none; each trial with and without it.
struct FieldRun {
    /// The plan's time (ms) and nodes, or why there is none and how long that took to say.
    plan: Result<(f64, usize), (String, f64)>,
    planned: Vec<TrialMetrics>,
    straight: Vec<TrialMetrics>,
    /// With `--target-motion`: the planned trials again with each moving target of
    /// [`MOTIONS`] after the first.
    moving: Vec<Vec<TrialMetrics>>,
}

/// The moving targets of field `index` of `count` obstacles under `seed`: a breathing sine of
/// 5 mm in y (20 s period), and a step of 2–5 mm up or down once the tip is 40–75 % of the way.
fn field_motions(sc: &Scenario, count: usize, seed: u64, index: usize) -> [TargetMotionSpec; 2] {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(
        seed ^ 0x005E_ED0F_7A26 ^ ((count as u64) << 40) ^ index as u64,
    );
    let sine = TargetMotionSpec {
        kind: MotionKind::Sine,
        amplitude: [0.0, 5.0, 0.0],
        period: 20.0,
        ..TargetMotionSpec::default()
    };
    let size = rng.random_range(2.0..=5.0) * if rng.random::<bool>() { 1.0 } else { -1.0 };
    let step = TargetMotionSpec {
        kind: MotionKind::Step,
        at_depth: sc.insertion.depth * rng.random_range(0.4..=0.75),
        by: [0.0, size, 0.0],
        ..TargetMotionSpec::default()
    };
    [sine, step]
}

/// `sc` with field `index` of `count` obstacles drawn under `seed`.
pub fn field_scenario(sc: &Scenario, count: usize, seed: u64, index: usize) -> Scenario {
    let mut s = sc.clone();
    let (entry, _) = entry_pose(sc);
    let field_seed = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add((count as u64) << 32 | index as u64);
    s.obstacles = random_field(
        &FieldSpec {
            count,
            entry,
            target: target_point(sc),
            kappa_max: planning::kappa_max(sc),
            margin: 0.5,
            planar: !sc.controller.kind_is_3d(),
            from_depth: planning::committed_arc(sc).end().z + 5.0,
        },
        field_seed,
    );
    s
}

fn run_field(sc: &Scenario, trials: u64, seed: u64, motions: &[TargetMotionSpec]) -> FieldRun {
    let began = std::time::Instant::now();
    let found = planning::plan_scenario(sc);
    let plan = match &found {
        Ok(p) => Ok((p.seconds * 1e3, p.nodes)),
        Err(e) => Err((e.kind().to_string(), began.elapsed().as_secs_f64() * 1e3)),
    };
    let (mut planned, mut straight, mut moving) = (Vec::new(), Vec::new(), Vec::new());
    let mut no_planner = sc.clone();
    no_planner.planner.rate = 0.0;
    if let Ok(first) = found {
        // One plan for the field's trials (it depends on the field alone).
        for i in 0..trials {
            let draw = TrialDraw::draw(sc, seed, i);
            let mut session = Session::with_first_plan(sc, &draw, Some(Ok(first.plan.clone())));
            planned.push(session.run_to_end(&mut ()));
            // Steered straight at the target, never re-planned: no plan at all.
            let mut blind = Session::with_first_plan(&no_planner, &draw, None);
            straight.push(blind.run_to_end(&mut ()));
        }
        for m in motions {
            let mut moved = sc.clone();
            moved.target.motion = *m;
            moving.push(
                (0..trials)
                    .map(|i| {
                        let draw = TrialDraw::draw(sc, seed, i);
                        let first = Some(Ok(first.plan.clone()));
                        Session::with_first_plan(&moved, &draw, first).run_to_end(&mut ())
                    })
                    .collect(),
            );
        }
    }
    FieldRun {
        plan,
        planned,
        straight,
        moving,
    }
}

fn error_of(t: &TrialMetrics) -> f64 {
    if t.three_d {
        t.target_error_mm.hypot(t.target_lateral_mm)
    } else {
        t.target_error_mm.abs()
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn row(
    obstacles: usize,
    (planner, motion): (bool, usize),
    runs: &[FieldRun],
    plan_ms: &[f64],
    nodes: f64,
) -> ObstacleRow {
    let trials: Vec<&TrialMetrics> = runs
        .iter()
        .flat_map(|r| match (planner, motion) {
            (false, _) => r.straight.iter(),
            (true, 0) => r.planned.iter(),
            (true, m) => r.moving.get(m - 1).map_or([].iter(), |t| t.iter()),
        })
        .collect();
    let n = trials.len().max(1) as f64;
    let clearance = |t: &TrialMetrics| t.min_clearance_mm.unwrap_or(f64::INFINITY);
    ObstacleRow {
        obstacles,
        motion: MOTIONS[motion],
        planner,
        fields: runs.len(),
        planned_fields: runs.iter().filter(|r| r.plan.is_ok()).count(),
        trials: trials.len(),
        success: trials
            .iter()
            .filter(|t| t.reached && !t.margin_entered && error_of(t) <= SUCCESS_ERROR_MM)
            .count() as f64
            / n,
        margin_entered: trials.iter().filter(|t| t.margin_entered).count() as f64 / n,
        stopped: trials.iter().filter(|t| t.obstacle_stops > 0).count() as f64 / n,
        min_clearance_mm: trials
            .iter()
            .map(|t| clearance(t))
            .fold(f64::INFINITY, f64::min),
        mean_clearance_mm: trials.iter().map(|t| clearance(t)).sum::<f64>() / n,
        target_error_mm: trials.iter().map(|t| error_of(t)).sum::<f64>() / n,
        rotations: trials.iter().map(|t| t.rotations as f64).sum::<f64>() / n,
        plan_ms_p50: quantile(plan_ms, 0.5),
        plan_ms_p99: quantile(plan_ms, 0.99),
        plan_nodes: nodes,
    }
}

/// Bench `sc` (its own obstacles replaced by each random field) over `fields` fields of each
/// size in [`FIELD_SIZES`], `trials` trials each with and without the planner, and with
/// `target_motion` again with the planner for each moving target of [`MOTIONS`]. An error
/// names the scenario key a field would violate.
pub fn bench_obstacles(
    sc: &Scenario,
    fields: usize,
    trials: u64,
    seed: u64,
    target_motion: bool,
) -> Result<ObstacleBench, String> {
    let mut rows = Vec::new();
    let mut no_plan = BTreeMap::new();
    let mut no_plan_ms = Vec::new();
    let mut figure_field = None;
    for count in FIELD_SIZES {
        let scenarios: Vec<Scenario> = (0..fields)
            .map(|i| field_scenario(sc, count, seed, i))
            .collect();
        if let Some(v) = scenarios.iter().flat_map(violations).next() {
            return Err(format!("`{}` {}", v.key, v.message));
        }
        let runs: Vec<FieldRun> = scenarios
            .par_iter()
            .enumerate()
            .map(|(i, s)| {
                let motions = if target_motion {
                    field_motions(s, count, seed, i).to_vec()
                } else {
                    Vec::new()
                };
                run_field(s, trials, seed, &motions)
            })
            .collect();
        let mut plan_ms: Vec<f64> = runs
            .iter()
            .filter_map(|r| r.plan.as_ref().ok().map(|p| p.0))
            .collect();
        plan_ms.sort_by(f64::total_cmp);
        let planned: Vec<usize> = runs
            .iter()
            .filter_map(|r| r.plan.as_ref().ok().map(|p| p.1))
            .collect();
        let nodes = planned.iter().sum::<usize>() as f64 / planned.len().max(1) as f64;
        if let Some(i) = runs.iter().position(|r| r.plan.is_ok()) {
            figure_field = Some((count, i));
        }
        for r in &runs {
            if let Err((why, ms)) = &r.plan {
                *no_plan.entry(why.clone()).or_insert(0) += 1;
                no_plan_ms.push(*ms);
            }
        }
        rows.push(row(count, (true, 0), &runs, &plan_ms, nodes));
        rows.push(row(count, (false, 0), &runs, &plan_ms, nodes));
        if target_motion {
            for m in 1..MOTIONS.len() {
                rows.push(row(count, (true, m), &runs, &plan_ms, nodes));
            }
        }
    }
    no_plan_ms.sort_by(f64::total_cmp);
    Ok(ObstacleBench {
        scenario: sc.name.clone(),
        seed,
        fields,
        trials_per_field: trials,
        rows,
        no_plan,
        figure_field,
        no_plan_ms_p50: quantile(&no_plan_ms, 0.5),
        no_plan_ms_p99: quantile(&no_plan_ms, 0.99),
    })
}

/// The bench as a Markdown table.
pub fn obstacles_markdown(b: &ObstacleBench) -> String {
    let mut out = format!(
        "{}: {} random fields per size, {} trials each (seed {}); success = the target depth \
         reached, no margin entered and |e| ≤ {SUCCESS_ERROR_MM} mm, over the fields with a \
         plan\n\n\
         | obstacles | target | steering | planned fields | success | in a margin | stopped by the guard \
         | min clearance (mm) | mean clearance (mm) | error (mm) | rotations \
         | plan p50 / p99 (ms) | nodes |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        b.scenario, b.fields, b.trials_per_field, b.seed
    );
    for r in &b.rows {
        let steering = if r.planner { "plan" } else { "straight" };
        if r.trials == 0 {
            out += &format!(
                "| {} | {} | {steering} | 0 of {} | — | — | — | — | — | — | — | — | — |\n",
                r.obstacles, r.motion, r.fields
            );
            continue;
        }
        out += &format!(
            "| {} | {} | {} | {} of {} | {:.1} % | {:.1} % | {:.1} % | {:.2} | {:.2} | {:.2} | {:.1} | {} | {} |\n",
            r.obstacles,
            r.motion,
            steering,
            r.planned_fields,
            r.fields,
            100.0 * r.success,
            100.0 * r.margin_entered,
            100.0 * r.stopped,
            r.min_clearance_mm,
            r.mean_clearance_mm,
            r.target_error_mm,
            r.rotations,
            if r.planner {
                format!("{:.2} / {:.2}", r.plan_ms_p50, r.plan_ms_p99)
            } else {
                "—".into()
            },
            if r.planner {
                format!("{:.0}", r.plan_nodes)
            } else {
                "—".into()
            },
        );
    }
    if !b.no_plan.is_empty() {
        let counts: Vec<String> = b
            .no_plan
            .iter()
            .map(|(why, n)| format!("{why}: {n}"))
            .collect();
        out += &format!(
            "\nfields without a plan: {}; said in {:.2} ms (p50), {:.2} ms (p99)\n",
            counts.join(", "),
            b.no_plan_ms_p50,
            b.no_plan_ms_p99
        );
    }
    out
}
