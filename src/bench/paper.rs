//! The paper's own numbers: Table II of Fallahi et al., RA-L 2016, transcribed as published
//! (reference data for the bench's side-by-side table; never used by the simulation).
//! Units: mm, mm/s, s (b), rotations as counts.

use serde::Serialize;

/// The suffix of the Table II sets with the physics beyond the kinematic model
/// (`paper-set1-physics` …, `crate::mechanics`).
pub const PHYSICS_SUFFIX: &str = "-physics";

/// The family a set id belongs to: `physics` for `paper-setN-physics` (any id ending in
/// [`PHYSICS_SUFFIX`]), `kinematic` otherwise.
pub fn model_of(id: &str) -> &'static str {
    if id.ends_with(PHYSICS_SUFFIX) {
        "physics"
    } else {
        "kinematic"
    }
}

/// One row of the paper's Table II, exactly as printed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperRow {
    /// Set number 1–6.
    pub set: u8,
    /// The bundled scenario that models this set.
    pub scenario: &'static str,
    /// Tissue as described in the paper.
    pub tissue: &'static str,
    /// b of eq. 5, s.
    pub b: f64,
    /// c of eq. 5.
    pub c: f64,
    /// Insertion speed, mm/s.
    pub speed_mm_s: f64,
    /// Switching threshold s_s, mm.
    pub switching_threshold_mm: f64,
    /// Desired deflection y_d, mm.
    pub target_deflection_mm: f64,
    /// Number of trials in the experiment (§IV: six per gelatin set, ten in biological tissue).
    pub trials: u32,
    /// "Min # of rotation".
    pub min_rotations: u32,
    /// "Max # of rotations".
    pub max_rotations: u32,
    /// "Mean Absolute Error [mm]".
    pub path_mean_abs_error_mm: f64,
    /// "σ" (mm).
    pub path_std_abs_error_mm: f64,
    /// "RMSE [mm]" as printed (see `stats::COLUMNS` for why it cannot be an RMS of the error).
    pub path_rmse_mm: f64,
    /// "Mean Max Error [mm]".
    pub mean_path_max_abs_error_mm: f64,
    /// "Max Targeting Error [mm]".
    pub target_max_abs_error_mm: f64,
}

const fn row(
    set: u8,
    scenario: &'static str,
    tissue: &'static str,
    (b, c, speed_mm_s, switching_threshold_mm, target_deflection_mm): (f64, f64, f64, f64, f64),
    trials: u32,
    (min_rotations, max_rotations): (u32, u32),
    [
        path_mean_abs_error_mm,
        path_std_abs_error_mm,
        path_rmse_mm,
        mean_path_max_abs_error_mm,
        target_max_abs_error_mm,
    ]: [f64; 5],
) -> PaperRow {
    PaperRow {
        set,
        scenario,
        tissue,
        b,
        c,
        speed_mm_s,
        switching_threshold_mm,
        target_deflection_mm,
        trials,
        min_rotations,
        max_rotations,
        path_mean_abs_error_mm,
        path_std_abs_error_mm,
        path_rmse_mm,
        mean_path_max_abs_error_mm,
        target_max_abs_error_mm,
    }
}

/// Table II of the paper ("Summary of the experimental results"), as published.
pub const TABLE_II: [PaperRow; 6] = [
    row(
        1,
        "paper-set1",
        "gelatin 15%",
        (15.0, 1.0, 2.0, 1.0, 0.0),
        6,
        (3, 6),
        [0.62, 0.39, 0.0014, 1.39, 1.23],
    ),
    row(
        2,
        "paper-set2",
        "gelatin 15%",
        (15.0, 1.0, 2.0, 0.5, 0.0),
        6,
        (5, 9),
        [0.47, 0.31, 0.008, 1.14, 0.91],
    ),
    row(
        3,
        "paper-set3",
        "gelatin 15%",
        (8.0, 1.0, 4.0, 1.0, 0.0),
        6,
        (4, 5),
        [0.37, 0.34, 0.002, 1.01, 0.89],
    ),
    row(
        4,
        "paper-set4",
        "gelatin 20%",
        (15.0, 1.0, 2.0, 1.0, 0.0),
        6,
        (5, 7),
        [0.46, 0.33, 0.0005, 1.13, 1.16],
    ),
    row(
        5,
        "paper-set5",
        "gelatin 15%",
        (25.0, 1.0, 2.0, 0.8, -2.0),
        6,
        (4, 7),
        [0.67, 0.75, 0.05, 2.1, 0.58],
    ),
    row(
        6,
        "paper-set6",
        "biological",
        (15.0, 1.0, 2.0, 1.0, 0.0),
        10,
        (3, 7),
        [0.51, 0.32, 0.003, 1.12, 1.76],
    ),
];

/// The paper's row for a bundled scenario name (`paper-set1` … `paper-set6`, with or without
/// `bundled:`), if it is one.
pub fn paper_row(name: &str) -> Option<&'static PaperRow> {
    let name = name
        .trim_start_matches("bundled:")
        .trim_end_matches(".toml")
        .trim_end_matches(PHYSICS_SUFFIX);
    TABLE_II.iter().find(|r| r.scenario == name)
}

/// The six bundled Table II scenario names, in order.
pub fn paper_set_names() -> Vec<&'static str> {
    TABLE_II.iter().map(|r| r.scenario).collect()
}

/// The six bundled Table II scenarios with the physics beyond the kinematic model
/// (`paper-set1-physics` …), in order.
pub fn physics_set_names() -> Vec<String> {
    TABLE_II
        .iter()
        .map(|r| format!("{}{}", r.scenario, PHYSICS_SUFFIX))
        .collect()
}
