//! `bench --sets accuracy`: where the needle lands, the paper's law next to the arrival law
//! (`controller.law = "arrival"`, `docs/arrival.md`) on the same trials of each case a clinician
//! meets: a tracker behind the tip, faster insertion with a target off the plane, a plan's
//! approach, a moving target. Each case is run as given (its b, c, s_s, speed and hold-off);
//! only the law differs. Units: mm, s, rad.

use serde::Serialize;

use crate::montecarlo::simulate_trials;
use crate::scenario::{
    self, ControllerKind, MotionKind, ObstacleSpec, Scenario, ScenarioError, SteeringLaw,
};
use crate::session::TrialMetrics;
use crate::stats::StreamQuantile;

/// One case of the bench.
#[derive(Debug, Clone)]
pub struct AccuracyCase {
    /// Short id.
    pub id: String,
    /// What it is, for the table.
    pub what: String,
    /// The scenario (with the paper's law).
    pub scenario: Scenario,
}

/// The goal of the accuracy bench for the arrival law, in every case: a mean 3D error at the
/// target of at most this, mm…
pub const GOAL_MEAN_ERROR: f64 = 0.25;
/// …each axis's signed mean error within this, mm…
pub const GOAL_SIGNED_MEAN: f64 = 0.05;
/// …with at most this many times the paper law's rotations.
pub const GOAL_ROTATION_RATIO: f64 = 1.5;

/// The lateral offsets x_d of the 3D cases, mm.
pub const LATERALS: [f64; 3] = [0.0, 2.5, 5.0];
/// The speeds of the 3D cases, mm/s (the hold-off at 4 mm/s is 4 s, the same 16 mm).
pub const SPEEDS: [f64; 2] = [2.0, 4.0];

fn load(name: &str) -> Result<Scenario, ScenarioError> {
    Ok(scenario::load(name)?.scenario)
}

/// Set 1 at 4 mm/s with a hold-off of 4 s (the same 16 mm of depth).
fn fast(mut sc: Scenario) -> Scenario {
    sc.insertion.speed = 4.0;
    sc.controller.holdoff = 4.0;
    sc
}

/// Every case, in table order.
pub fn accuracy_cases() -> Result<Vec<AccuracyCase>, ScenarioError> {
    let set1 = load("paper-set1")?;
    let case = |id: &str, what: &str, scenario: Scenario| AccuracyCase {
        id: id.to_string(),
        what: what.to_string(),
        scenario,
    };
    let mut cases = vec![
        case("paper-set1", "Table II set 1 (kinematic)", set1.clone()),
        case(
            "paper-set1-physics",
            "set 1, the tracker 8 mm behind the tip, shaft torsion",
            load("paper-set1-physics")?,
        ),
        case(
            "obstacle-field",
            "twenty spheres, a target breathing 1 mm",
            load("obstacle-field")?,
        ),
    ];
    let mut off_plane = fast(set1.clone());
    off_plane.controller.kind = ControllerKind::Sliding3d;
    off_plane.target.lateral = 3.0;
    cases.push(case(
        "set1-3d-fast",
        "set 1 at 4 mm/s, hold-off 4 s, sliding3d, x_d = 3",
        off_plane.clone(),
    ));
    let mut b8 = off_plane;
    b8.controller.b = 8.0;
    cases.push(case("set1-3d-fast-b8", "the same with b = 8", b8));
    let mut sphere = fast(set1.clone());
    sphere.design.curvature_estimate = 0.0025;
    sphere
        .obstacles
        .push(ObstacleSpec::sphere("lesion", [0.0, 0.0, 60.0], 1.0, 0.5));
    cases.push(case(
        "set1-fast-sphere",
        "set 1 at 4 mm/s, hold-off 4 s, k0 0.0025, a sphere (r 1) on the line at 60 mm",
        sphere,
    ));
    for speed in SPEEDS {
        for x_d in LATERALS {
            let mut sc = if speed > 2.0 {
                fast(set1.clone())
            } else {
                set1.clone()
            };
            sc.controller.kind = ControllerKind::Sliding3d;
            sc.target.lateral = x_d;
            cases.push(case(
                &format!("set1-3d-x{x_d}-v{speed}"),
                &format!("set 1, sliding3d, x_d = {x_d} mm at {speed} mm/s"),
                sc,
            ));
        }
    }
    let mut breathing = set1;
    breathing.target.motion.kind = MotionKind::Sine;
    breathing.target.motion.amplitude = [0.0, 5.0, 0.0];
    breathing.target.motion.period = 20.0;
    cases.push(case(
        "set1-breathing-5",
        "set 1, the target breathing 5 mm (20 s)",
        breathing,
    ));
    cases.push(case(
        "avoid-obstacles",
        "a lesion on the line and a vessel across",
        load("avoid-obstacles")?,
    ));
    Ok(cases)
}

/// What one law did on one case's trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyRow {
    /// The case's id.
    pub case: String,
    /// The law, `paper` or `arrival`.
    pub law: &'static str,
    /// Trials.
    pub trials: u64,
    /// The law steers in 3D: the error is |(x − x_d, y − y_d)|; in the plane it is |y − y_d|
    /// (|e(L)|, the paper's), the lateral x a planar law does not steer reported apart.
    pub three_d: bool,
    /// Mean over trials of the error at the target depth, mm.
    pub mean_error_mm: f64,
    /// Its 95th percentile, mm.
    pub p95_error_mm: f64,
    /// Mean over trials of x − x_d, mm.
    pub signed_x_mm: f64,
    /// Mean over trials of y − y_d, mm.
    pub signed_y_mm: f64,
    /// Mean rotations.
    pub rotations: f64,
    /// Mean total roll, rad.
    pub total_roll_rad: f64,
    /// Mean time with |s| > s_s after the hold-off, s.
    pub outside_band_s: f64,
    /// Trials that entered an obstacle's margin.
    pub in_a_margin: u64,
}

impl AccuracyRow {
    /// The row of `trials` of case `case` under `law`.
    pub fn of(case: &str, law: SteeringLaw, trials: &[TrialMetrics]) -> Self {
        let n = trials.len().max(1) as f64;
        let three_d = trials.iter().any(|t| t.three_d);
        let mut p95 = StreamQuantile::default();
        let mut mean = 0.0;
        for t in trials {
            let e = if three_d {
                t.target_error_mm.hypot(t.target_lateral_mm)
            } else {
                t.target_error_mm.abs()
            };
            p95.push(e);
            mean += e / n;
        }
        let avg = |f: fn(&TrialMetrics) -> f64| trials.iter().map(f).sum::<f64>() / n;
        Self {
            case: case.to_string(),
            law: law.name(),
            trials: trials.len() as u64,
            three_d,
            mean_error_mm: mean,
            p95_error_mm: p95.quantile(0.95),
            signed_x_mm: avg(|t| t.target_lateral_mm),
            signed_y_mm: avg(|t| t.target_error_mm),
            rotations: avg(|t| t.rotations as f64),
            total_roll_rad: avg(|t| t.total_rotation_rad),
            outside_band_s: avg(|t| t.outside_band_s),
            in_a_margin: trials.iter().filter(|t| t.margin_entered).count() as u64,
        }
    }

    /// Whether this arrival-law row meets the bench's goal next to the paper law's `paper`
    /// (each steered axis's signed mean: x only for a 3D law).
    pub fn meets_goal(&self, paper: &AccuracyRow) -> bool {
        self.mean_error_mm <= GOAL_MEAN_ERROR
            && (!self.three_d || self.signed_x_mm.abs() <= GOAL_SIGNED_MEAN)
            && self.signed_y_mm.abs() <= GOAL_SIGNED_MEAN
            && self.rotations <= GOAL_ROTATION_RATIO * paper.rotations.max(1.0)
            && self.in_a_margin == 0
    }
}

/// Both laws on the same `trials` trials (master seed `seed`, or each case's own) of every
/// case: the paper's row, then the arrival law's. `progress` gets the trials done.
pub fn run_accuracy<F: FnMut(u64)>(
    cases: &[AccuracyCase],
    trials: u64,
    seed: Option<u64>,
    mut progress: F,
) -> Vec<AccuracyRow> {
    let mut rows = Vec::with_capacity(2 * cases.len());
    let mut done = 0;
    for case in cases {
        for law in [SteeringLaw::Paper, SteeringLaw::Arrival] {
            let mut sc = case.scenario.clone();
            sc.controller.law = law;
            let seed = seed.unwrap_or(sc.monte_carlo.seed);
            let metrics = simulate_trials(&sc, seed, trials, |d| progress(done + d));
            done += trials;
            rows.push(AccuracyRow::of(&case.id, law, &metrics));
        }
    }
    rows
}

/// The table (Markdown): one row per case and law, the goal checked on the arrival law's.
pub fn markdown(cases: &[AccuracyCase], rows: &[AccuracyRow]) -> String {
    let mut out = String::from(
        "| case | law | mean error mm | p95 mm | signed x mm | signed y mm | rotations | total roll rad | \\|s\\| > s_s s | goal |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for (case, pair) in cases.iter().zip(rows.chunks(2)) {
        let [paper, arrival] = pair else { continue };
        for row in pair {
            let goal = if row.law == "arrival" {
                if arrival.meets_goal(paper) {
                    "met"
                } else {
                    "**not met**"
                }
            } else {
                ""
            };
            let margin = if row.in_a_margin > 0 {
                format!(" ({} in a margin)", row.in_a_margin)
            } else {
                String::new()
            };
            // A planar law's x is its lateral drift: shown, not steered.
            let x = if row.three_d {
                format!("{:+.3}", row.signed_x_mm)
            } else {
                format!("({:+.3})", row.signed_x_mm)
            };
            out.push_str(&format!(
                "| {} | {} | {:.3}{margin} | {:.3} | {x} | {:+.3} | {:.2} | {:.1} | {:.1} | {goal} |\n",
                if row.law == "paper" { &case.what } else { "" },
                row.law,
                row.mean_error_mm,
                row.p95_error_mm,
                row.signed_y_mm,
                row.rotations,
                row.total_roll_rad,
                row.outside_band_s,
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_is_a_valid_scenario_and_runs_with_either_law() {
        let cases = accuracy_cases().expect("bundled");
        assert_eq!(cases.len(), 6 + LATERALS.len() * SPEEDS.len() + 2);
        for case in &cases {
            for law in [SteeringLaw::Paper, SteeringLaw::Arrival] {
                let mut sc = case.scenario.clone();
                sc.controller.law = law;
                let v = scenario::violations(&sc);
                assert!(v.is_empty(), "{}: {v:?}", case.id);
            }
        }
    }
}
