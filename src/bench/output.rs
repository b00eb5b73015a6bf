//! Files the bench writes: every trial and the table as CSV and JSON, the Markdown table, the
//! comparison and the sweep. CSV floats are written shortest-round-trip, so they parse back exactly.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::compare::CompareResult;
use super::report::BenchReport;
use super::stats::COLUMNS;
use super::sweep::SweepResult;
use super::table;
use crate::trial_metrics::TrialMetrics;

/// One trial as a CSV row (flip depths joined with `;`). Units: mm, rad, s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// Set id.
    pub set: String,
    /// Trial index.
    pub trial: u64,
    /// Reached the target depth.
    pub reached: bool,
    /// 180° rotations.
    pub rotations: u32,
    /// Signed targeting error, mm.
    pub target_error_mm: f64,
    /// Lateral x at the target, mm.
    #[serde(alias = "target_out_of_plane_mm")]
    pub target_lateral_mm: f64,
    /// Mean |e| along the insertion, mm.
    pub path_mean_abs_error_mm: f64,
    /// RMS of e along the insertion, mm.
    pub path_rmse_mm: f64,
    /// Max |e| along the insertion, mm.
    pub path_max_abs_error_mm: f64,
    /// Max |θ|, rad.
    pub max_abs_angle_rad: f64,
    /// Max |x|, mm.
    #[serde(alias = "max_out_of_plane_mm")]
    pub max_lateral_mm: f64,
    /// Total axial rotation, rad.
    pub total_rotation_rad: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Controller ticks in the error statistics.
    pub samples: u32,
    /// Tracker dropouts.
    pub dropouts: u32,
    /// Rejected outliers.
    pub outliers_rejected: u32,
    /// Initial tip angle, rad.
    pub initial_angle_rad: f64,
    /// Curvature scale.
    pub curvature_scale: f64,
    /// Flip depths, mm, `;`-separated.
    pub flip_depths_mm: String,
}

impl TrialRow {
    /// The row of trial `t` of set `set`.
    pub fn new(set: &str, t: &TrialMetrics) -> Self {
        Self {
            set: set.to_string(),
            trial: t.trial,
            reached: t.reached,
            rotations: t.rotations,
            target_error_mm: t.target_error_mm,
            target_lateral_mm: t.target_lateral_mm,
            path_mean_abs_error_mm: t.path_mean_abs_error_mm,
            path_rmse_mm: t.path_rmse_mm,
            path_max_abs_error_mm: t.path_max_abs_error_mm,
            max_abs_angle_rad: t.max_abs_angle_rad,
            max_lateral_mm: t.max_lateral_mm,
            total_rotation_rad: t.total_rotation_rad,
            duration_s: t.duration_s,
            samples: t.samples,
            dropouts: t.dropouts,
            outliers_rejected: t.outliers_rejected,
            initial_angle_rad: t.initial_angle_rad,
            curvature_scale: t.curvature_scale,
            flip_depths_mm: t
                .flip_depths_mm
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(";"),
        }
    }
}

/// One table row as CSV (the paper's rows have empty cells for what it does not give).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Set id.
    pub set: String,
    /// `paper` or `simulated`.
    pub source: String,
    /// Trials.
    pub trials: u64,
    /// Fewest rotations.
    pub min_rotations: u32,
    /// Most rotations.
    pub max_rotations: u32,
    /// Mean rotations (empty for the paper).
    pub mean_rotations: Option<f64>,
    /// Pooled mean |e|, mm.
    pub path_mean_abs_error_mm: f64,
    /// Pooled σ of |e|, mm.
    pub path_std_abs_error_mm: f64,
    /// RMSE, mm (the paper's as printed).
    pub path_rmse_mm: f64,
    /// Mean of per-trial max |e|, mm.
    pub mean_path_max_abs_error_mm: f64,
    /// Max |targeting error|, mm.
    pub target_max_abs_error_mm: f64,
    /// Mean |targeting error|, mm (empty for the paper).
    pub target_mean_abs_error_mm: Option<f64>,
    /// Signed mean targeting error, mm (empty for the paper).
    pub target_mean_error_mm: Option<f64>,
}

/// The object `bench --json` prints and `table.json` holds.
pub fn bench_json(report: &BenchReport, elapsed_s: f64) -> Value {
    let columns: serde_json::Map<String, Value> = COLUMNS
        .iter()
        .map(|(k, v)| (k.to_string(), json!(v)))
        .collect();
    json!({
        "trials_per_set": report.trials_per_set,
        "seed_override": report.seed_override,
        "elapsed_s": elapsed_s,
        "columns": columns,
        "sets": report.sets,
        "trends": report.trends,
    })
}

/// The table's rows (paper rows first within each set).
pub fn table_rows(report: &BenchReport) -> Vec<TableRow> {
    let mut rows = Vec::new();
    for r in &report.sets {
        if let Some(p) = &r.paper {
            rows.push(TableRow {
                set: r.id.clone(),
                source: "paper".into(),
                trials: p.trials as u64,
                min_rotations: p.min_rotations,
                max_rotations: p.max_rotations,
                mean_rotations: None,
                path_mean_abs_error_mm: p.path_mean_abs_error_mm,
                path_std_abs_error_mm: p.path_std_abs_error_mm,
                path_rmse_mm: p.path_rmse_mm,
                mean_path_max_abs_error_mm: p.mean_path_max_abs_error_mm,
                target_max_abs_error_mm: p.target_max_abs_error_mm,
                target_mean_abs_error_mm: None,
                target_mean_error_mm: None,
            });
        }
        let s = &r.stats;
        rows.push(TableRow {
            set: r.id.clone(),
            source: "simulated".into(),
            trials: s.trials,
            min_rotations: s.min_rotations,
            max_rotations: s.max_rotations,
            mean_rotations: Some(s.mean_rotations),
            path_mean_abs_error_mm: s.path_mean_abs_error_mm,
            path_std_abs_error_mm: s.path_std_abs_error_mm,
            path_rmse_mm: s.path_rmse_mm,
            mean_path_max_abs_error_mm: s.mean_path_max_abs_error_mm,
            target_max_abs_error_mm: s.target_max_abs_error_mm,
            target_mean_abs_error_mm: Some(s.target_mean_abs_error_mm),
            target_mean_error_mm: Some(s.target_mean_error_mm),
        });
    }
    rows
}

/// Write `rows` as CSV (a header from the first row's fields) to `path`.
pub fn write_csv<T: Serialize>(path: &Path, rows: impl IntoIterator<Item = T>) -> Result<()> {
    let mut w = csv::Writer::from_path(path)
        .with_context(|| format!("{}: cannot create", path.display()))?;
    for row in rows {
        w.serialize(row)
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    w.flush()
        .with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(())
}

/// trials.csv written as trials arrive, so a run of any length keeps none of them in memory.
pub struct TrialCsvWriter {
    path: PathBuf,
    writer: csv::Writer<fs::File>,
}

impl TrialCsvWriter {
    /// Create `dir` (if needed) and `dir/trials.csv`.
    pub fn create(dir: &Path) -> Result<Self> {
        create_dir(dir)?;
        let path = dir.join("trials.csv");
        let writer = csv::Writer::from_path(&path)
            .with_context(|| format!("{}: cannot create", path.display()))?;
        Ok(Self { path, writer })
    }

    /// Append the rows of `trials`, of set `set`.
    pub fn write(&mut self, set: &str, trials: &[TrialMetrics]) -> Result<()> {
        for t in trials {
            self.writer
                .serialize(TrialRow::new(set, t))
                .with_context(|| format!("{}: cannot write", self.path.display()))?;
        }
        Ok(())
    }

    /// Flush the file; returns its path.
    pub fn finish(mut self) -> Result<PathBuf> {
        self.writer
            .flush()
            .with_context(|| format!("{}: cannot write", self.path.display()))?;
        Ok(self.path)
    }
}

/// Write `text` to `path`, naming the file in the error.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()))
}

/// Create the output directory `dir` (and its parents), naming it in the error.
pub fn create_dir(dir: &Path) -> Result<()> {
    fs::create_dir_all(dir)
        .with_context(|| format!("--out {}: cannot create the directory", dir.display()))
}

/// Write trials.csv, trials.json, table.csv, table.json and table.md into `dir`.
pub fn write_bench(dir: &Path, report: &BenchReport, elapsed_s: f64) -> Result<Vec<PathBuf>> {
    create_dir(dir)?;
    let p = |n: &str| dir.join(n);
    let rows = report
        .sets
        .iter()
        .flat_map(|s| s.trials.iter().map(|t| TrialRow::new(&s.id, t)));
    write_csv(&p("trials.csv"), rows)?;
    let trials: serde_json::Map<String, Value> = report
        .sets
        .iter()
        .map(|s| {
            (
                s.id.clone(),
                serde_json::to_value(&s.trials).unwrap_or(Value::Null),
            )
        })
        .collect();
    write_text(&p("trials.json"), &serde_json::to_string(&trials)?)?;
    write_csv(&p("table.csv"), table_rows(report))?;
    write_text(
        &p("table.json"),
        &serde_json::to_string_pretty(&bench_json(report, elapsed_s))?,
    )?;
    write_text(&p("table.md"), &table::markdown(report))?;
    Ok([
        "trials.csv",
        "trials.json",
        "table.csv",
        "table.json",
        "table.md",
    ]
    .iter()
    .map(|n| p(n))
    .collect())
}

/// Write compare.csv, compare.json and compare.md into `dir`.
pub fn write_compare(dir: &Path, result: &CompareResult) -> Result<Vec<PathBuf>> {
    create_dir(dir)?;
    let p = |n: &str| dir.join(n);
    #[derive(Serialize)]
    struct Row<'a> {
        controller: &'a str,
        trials: u64,
        target_mean_abs_error_mm: f64,
        target_p95_abs_error_mm: f64,
        target_max_abs_error_mm: f64,
        path_mean_abs_error_mm: f64,
        min_rotations: u32,
        max_rotations: u32,
        mean_rotations: f64,
        mean_total_rotation_rad: f64,
        over_budget_fraction: f64,
    }
    let rows = result.rows.iter().map(|r| Row {
        controller: r.controller,
        trials: r.stats.trials,
        target_mean_abs_error_mm: r.stats.target_mean_abs_error_mm,
        target_p95_abs_error_mm: r.stats.target_p95_abs_error_mm,
        target_max_abs_error_mm: r.stats.target_max_abs_error_mm,
        path_mean_abs_error_mm: r.stats.path_mean_abs_error_mm,
        min_rotations: r.stats.min_rotations,
        max_rotations: r.stats.max_rotations,
        mean_rotations: r.stats.mean_rotations,
        mean_total_rotation_rad: r.stats.mean_total_rotation_rad,
        over_budget_fraction: r.over_budget_fraction,
    });
    write_csv(&p("compare.csv"), rows)?;
    write_text(&p("compare.json"), &serde_json::to_string_pretty(result)?)?;
    write_text(&p("compare.md"), &table::compare_markdown(result))?;
    Ok(["compare.csv", "compare.json", "compare.md"]
        .iter()
        .map(|n| p(n))
        .collect())
}

/// Write sweep.csv (one row per grid point: the parameters, then the table's columns) and
/// sweep.json into `dir`.
pub fn write_sweep(dir: &Path, result: &SweepResult) -> Result<Vec<PathBuf>> {
    create_dir(dir)?;
    let path = dir.join("sweep.csv");
    let mut w = csv::Writer::from_path(&path)
        .with_context(|| format!("{}: cannot create", path.display()))?;
    let mut header: Vec<String> = result.grid.axes.iter().map(|a| a.key.clone()).collect();
    header.extend(SWEEP_COLUMNS.iter().map(|s| s.to_string()));
    w.write_record(&header)?;
    for pt in &result.points {
        let s = &pt.stats;
        let mut rec: Vec<String> = pt.values.iter().map(|v| v.to_string()).collect();
        rec.extend(
            [
                s.trials as f64,
                s.min_rotations as f64,
                s.max_rotations as f64,
                s.mean_rotations,
                s.target_mean_abs_error_mm,
                s.target_p95_abs_error_mm,
                s.target_max_abs_error_mm,
                s.path_mean_abs_error_mm,
                s.path_std_abs_error_mm,
                s.path_rmse_mm,
                s.mean_path_max_abs_error_mm,
                s.mean_total_rotation_rad,
                s.max_abs_angle_rad,
            ]
            .iter()
            .map(|v| v.to_string()),
        );
        rec.push(pt.pareto.to_string());
        w.write_record(&rec)?;
    }
    w.flush()?;
    let json_path = dir.join("sweep.json");
    write_text(&json_path, &serde_json::to_string_pretty(result)?)?;
    Ok(vec![path, json_path])
}

/// The statistics columns of sweep.csv after the parameter columns.
pub const SWEEP_COLUMNS: &[&str] = &[
    "trials",
    "min_rotations",
    "max_rotations",
    "mean_rotations",
    "target_mean_abs_error_mm",
    "target_p95_abs_error_mm",
    "target_max_abs_error_mm",
    "path_mean_abs_error_mm",
    "path_std_abs_error_mm",
    "path_rmse_mm",
    "mean_path_max_abs_error_mm",
    "mean_total_rotation_rad",
    "max_abs_angle_rad",
    "pareto",
];
