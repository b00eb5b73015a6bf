//! `bench --sets 3d`: the 3D steering bench. Targets at the set-1 depth on a grid of lateral
//! offsets x_d × deflections y_d, with and without the physics beyond the kinematic model, for
//! the planar law (`sliding`, which steers y only), the 3D law (`sliding3d`), the spin
//! baseline after Rucker et al. 2013 (`spin3d`) and duty-cycled spinning after Minhas et al.
//! 2007 (`duty3d`) on the same trials. The table gives the 3D targeting error
//! |(x − x_d, y − y_d)| at the target depth,
//! per axis, the rolls and the total roll, and whether the design's curvature estimate
//! guarantees the cell (`scenario::reach`; every cell is within the needle's own reach).

use super::report::BenchReport;
use super::sets::BenchSet;
use crate::mechanics::Mechanics;
use crate::scenario::{self, ControllerKind, ScenarioError};
use crate::stats::TrialStats;

/// The lateral offsets x_d of the grid, mm.
pub const LATERALS: [f64; 4] = [0.0, 2.0, 5.0, 10.0];

/// The deflections y_d of the grid, mm.
pub const DEFLECTIONS: [f64; 5] = [0.0, 2.0, -2.0, 5.0, -5.0];

/// The tissues of the grid: set 1 without and with the physics.
pub const BASES: [&str; 2] = ["paper-set1", "paper-set1-physics"];

/// The controllers of the grid, on the same trials.
pub const CONTROLLERS: [ControllerKind; 4] = [
    ControllerKind::Sliding,
    ControllerKind::Sliding3d,
    ControllerKind::Spin3d,
    ControllerKind::Duty3d,
];

/// The controller's name in the grid's table and figure.
pub fn kind_name(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Sliding3d => "sliding3d",
        ControllerKind::Spin3d => "spin3d",
        ControllerKind::Duty3d => "duty3d",
        _ => "sliding",
    }
}

/// Every cell of the grid as a bench set, tissue by tissue, cell by cell, controller by
/// controller.
pub fn grid_3d_sets() -> Result<Vec<BenchSet>, ScenarioError> {
    let mut sets = Vec::new();
    for base in BASES {
        let loaded = scenario::load(base)?;
        for x_d in LATERALS {
            for y_d in DEFLECTIONS {
                for kind in CONTROLLERS {
                    let mut sc = loaded.scenario.clone();
                    sc.target.lateral = x_d;
                    sc.target.deflection = y_d;
                    sc.controller.kind = kind;
                    sc.name = format!("{} x_d = {x_d} y_d = {y_d} ({})", sc.name, kind_name(kind));
                    sets.push(BenchSet {
                        id: format!("{base}-x{x_d}-y{y_d}-{}", kind_name(kind)),
                        origin: format!("bundled:{base} (3D grid)"),
                        scenario: sc,
                    });
                }
            }
        }
    }
    Ok(sets)
}

/// The 3D error of one trial set: mean, σ, mean |x − x_d|, mean |y − y_d|.
fn errors_3d(trials: &[crate::session::TrialMetrics]) -> (f64, f64, f64, f64) {
    let n = trials.len().max(1) as f64;
    let e: Vec<f64> = trials
        .iter()
        .map(|t| t.target_error_mm.hypot(t.target_lateral_mm))
        .collect();
    let mean = e.iter().sum::<f64>() / n;
    let sd = (e.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let ex = trials
        .iter()
        .map(|t| t.target_lateral_mm.abs())
        .sum::<f64>()
        / n;
    let ey = trials.iter().map(|t| t.target_error_mm.abs()).sum::<f64>() / n;
    (mean, sd, ex, ey)
}

/// The grid's table (Markdown), `sets` in the order [`grid_3d_sets`] gave them to the report.
pub fn markdown(report: &BenchReport, sets: &[BenchSet]) -> String {
    let mut out = String::from(
        "| tissue | x_d mm | y_d mm | at k0 | controller | 3D error mm | |x − x_d| mm | |y − y_d| mm | rolls | total roll rad |\n\
         |---|---:|---:|---|---|---:|---:|---:|---:|---:|\n",
    );
    for (set, result) in sets.iter().zip(&report.sets) {
        let sc = &set.scenario;
        let reach = scenario::reach(sc, sc.design.curvature_estimate);
        let guaranteed = if reach.reachable() {
            format!("reachable (+{:.1} mm)", reach.margin())
        } else {
            format!("not guaranteed ({:.1} mm)", reach.margin())
        };
        let (mean, sd, ex, ey) = errors_3d(&result.trials);
        let s: &TrialStats = &result.stats;
        let tissue = if Mechanics::for_scenario(sc).is_off() {
            "set 1"
        } else {
            "set 1 + physics"
        };
        out.push_str(&format!(
            "| {tissue} | {} | {} | {guaranteed} | {} | {mean:.3} ± {sd:.3} | {ex:.3} | {ey:.3} | {:.2} | {:.1} |\n",
            sc.target.lateral,
            sc.target.deflection,
            kind_name(sc.controller.kind),
            s.mean_rotations,
            s.mean_total_rotation_rad
        ));
    }
    out
}
