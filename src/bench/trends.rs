//! The paper's qualitative claims (§IV) checked on simulated sets: does the model reproduce them?
//! Each check compares the simulated statistics the same way the paper compares its rows.

use super::paper::PHYSICS_SUFFIX;
use super::report::{SetResult, Trend};
use crate::stats::TrialStats;

/// "Similar error" (set 4 vs set 1): mean abs error within this relative difference. The paper
/// itself calls 0.46 vs 0.62 mm (26 % apart) "comparable".
pub const SIMILAR_ERROR: f64 = 0.30;

/// The trends whose sets are present in `results`: for the kinematic sets (ids `paper-set1` …
/// `paper-set6`), then for the sets with the physics (`paper-set1-physics` …).
pub fn paper_trends(results: &[SetResult]) -> Vec<Trend> {
    let mut out = family_trends(results, "", "kinematic");
    out.extend(family_trends(results, PHYSICS_SUFFIX, "physics"));
    out
}

fn family_trends(results: &[SetResult], suffix: &str, model: &'static str) -> Vec<Trend> {
    let find_result = |id: &str| -> Option<&SetResult> {
        results.iter().find(|r| r.id == format!("{id}{suffix}"))
    };
    let find = |id: &str| -> Option<&TrialStats> { find_result(id).map(|r| &r.stats) };
    let mut out = Vec::new();
    let s1 = find("paper-set1");
    if let (Some(a), Some(b)) = (s1, find("paper-set2")) {
        out.push(Trend {
            model,
            id: "set2-vs-set1-path",
            claim: "smaller s_s (0.5 vs 1 mm) → more rotations and less error along the path",
            paper: "max rotations 9 vs 6; mean abs error 0.47 vs 0.62 mm".into(),
            simulated: format!(
                "mean rotations {:.2} vs {:.2}; mean abs error {:.3} vs {:.3} mm",
                b.mean_rotations,
                a.mean_rotations,
                b.path_mean_abs_error_mm,
                a.path_mean_abs_error_mm
            ),
            reproduced: b.mean_rotations > a.mean_rotations
                && b.path_mean_abs_error_mm < a.path_mean_abs_error_mm,
        });
        out.push(Trend {
            model,
            id: "set2-vs-set1-target",
            claim: "smaller s_s (0.5 vs 1 mm) → more rotations and less targeting error",
            paper: "max rotations 9 vs 6; max targeting error 0.91 vs 1.23 mm".into(),
            simulated: format!(
                "mean rotations {:.2} vs {:.2}; mean targeting error {:.3} vs {:.3} mm",
                b.mean_rotations,
                a.mean_rotations,
                b.target_mean_abs_error_mm,
                a.target_mean_abs_error_mm
            ),
            reproduced: b.mean_rotations > a.mean_rotations
                && b.target_mean_abs_error_mm < a.target_mean_abs_error_mm,
        });
    }
    if let (Some(a), Some(b)) = (s1, find("paper-set3")) {
        out.push(Trend {
            model,
            id: "set3-vs-set1-path",
            claim: "v = 4 mm/s with b = 8 s → less error along the path",
            paper: "mean abs error 0.37 vs 0.62 mm".into(),
            simulated: format!(
                "mean abs error {:.3} vs {:.3} mm",
                b.path_mean_abs_error_mm, a.path_mean_abs_error_mm
            ),
            reproduced: b.path_mean_abs_error_mm < a.path_mean_abs_error_mm,
        });
        out.push(Trend {
            model,
            id: "set3-vs-set1-target",
            claim: "v = 4 mm/s with b = 8 s → less targeting error",
            paper: "max targeting error 0.89 vs 1.23 mm".into(),
            simulated: format!(
                "mean targeting error {:.3} vs {:.3} mm",
                b.target_mean_abs_error_mm, a.target_mean_abs_error_mm
            ),
            reproduced: b.target_mean_abs_error_mm < a.target_mean_abs_error_mm,
        });
    }
    if let (Some(a), Some(b)) = (s1, find("paper-set4")) {
        let rel = (b.path_mean_abs_error_mm - a.path_mean_abs_error_mm).abs()
            / a.path_mean_abs_error_mm.max(1e-12);
        out.push(Trend {
            model,
            id: "set4-vs-set1",
            claim: "stiffer 20 % gelatin → more rotations, similar error",
            paper: "rotations 5–7 vs 3–6; mean abs error 0.46 vs 0.62 mm".into(),
            simulated: format!(
                "mean rotations {:.2} vs {:.2}; mean abs error {:.3} vs {:.3} mm ({:.0} % apart, 'similar' = within {:.0} %)",
                b.mean_rotations,
                a.mean_rotations,
                b.path_mean_abs_error_mm,
                a.path_mean_abs_error_mm,
                100.0 * rel,
                100.0 * SIMILAR_ERROR
            ),
            reproduced: b.mean_rotations > a.mean_rotations && rel <= SIMILAR_ERROR,
        });
    }
    if let Some(b) = find("paper-set5") {
        let set5 = find_result("paper-set5");
        let radius = set5.map_or(1.0, |r| r.target_radius_mm);
        let within = set5.map_or(0.0, |r| fraction_within(r, radius));
        out.push(Trend {
            model,
            id: "set5-reached",
            claim: "a y_d = −2 mm target is reached",
            paper: "max targeting error 0.58 mm".into(),
            simulated: format!(
                "mean targeting {:.3} mm, 95th percentile {:.3} mm, max {:.3} mm; {:.1} % of trials within the {radius} mm target",
                b.target_mean_abs_error_mm,
                b.target_p95_abs_error_mm,
                b.target_max_abs_error_mm,
                100.0 * within
            ),
            reproduced: within >= 0.95,
        });
    }
    if let Some(b) = find("paper-set6") {
        out.push(Trend {
            model,
            id: "set6-under-2mm",
            claim: "two-layer biological tissue: targeting error still under 2 mm",
            paper: "max targeting error 1.76 mm".into(),
            simulated: format!(
                "max targeting {:.3} mm, 95th percentile {:.3} mm",
                b.target_max_abs_error_mm, b.target_p95_abs_error_mm
            ),
            reproduced: b.target_max_abs_error_mm < 2.0,
        });
    }
    out
}

fn fraction_within(r: &SetResult, radius: f64) -> f64 {
    if r.trials.is_empty() {
        return 0.0;
    }
    r.trials
        .iter()
        .filter(|t| t.target_error_mm.abs() <= radius)
        .count() as f64
        / r.trials.len() as f64
}
