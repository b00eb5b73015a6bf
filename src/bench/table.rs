//! The bench's Markdown table: each set's simulated row next to the paper's Table II row, then
//! how every column is computed and which of the paper's trends the model reproduces.

use std::fmt::Write;

use super::compare::CompareResult;
use super::report::BenchReport;
use super::stats::COLUMNS;

const HEADER: &str = "| set | source | trials | rotations min–max | mean rotations | mean abs error [mm] | σ [mm] | RMSE [mm] | mean max error [mm] | max targeting error [mm] | mean targeting error [mm] |\n\
|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";

/// The whole report as Markdown: table, column definitions, trends.
pub fn markdown(report: &BenchReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "## Table II: paper vs simulation ({} trials per set, seed {})\n",
        report.trials_per_set,
        report
            .seed_override
            .map_or_else(|| "per scenario".to_string(), |s| s.to_string())
    );
    out.push_str(HEADER);
    for r in &report.sets {
        let s = &r.stats;
        let label = match &r.paper {
            Some(p) => format!("{} {}", p.set, p.tissue),
            None => r.id.clone(),
        };
        if let Some(p) = &r.paper {
            let _ = writeln!(
                out,
                "| {label} | paper (Table II) | {} | {}–{} | – | {:.2} | {:.2} | {}† | {:.2} | {:.2} | – |",
                p.trials,
                p.min_rotations,
                p.max_rotations,
                p.path_mean_abs_error_mm,
                p.path_std_abs_error_mm,
                p.path_rmse_mm,
                p.mean_path_max_abs_error_mm,
                p.target_max_abs_error_mm
            );
        }
        let _ = writeln!(
            out,
            "| {} | simulated | {} | {}–{} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            if r.paper.is_some() {
                ""
            } else {
                label.as_str()
            },
            s.trials,
            s.min_rotations,
            s.max_rotations,
            s.mean_rotations,
            s.path_mean_abs_error_mm,
            s.path_std_abs_error_mm,
            s.path_rmse_mm,
            s.mean_path_max_abs_error_mm,
            s.target_max_abs_error_mm,
            s.target_mean_abs_error_mm
        );
        if let Some(b) = &r.batch {
            let _ = writeln!(
                out,
                "|  | sim, batches of {} (median) | {}×{} | {}–{} | | | | | | {:.3} | |",
                b.size,
                b.batches,
                b.size,
                fmt_half(b.median_min_rotations),
                fmt_half(b.median_max_rotations),
                b.median_target_max_abs_error_mm
            );
        }
    }
    out.push_str(
        "\n† the paper's printed RMSE; not comparable with an RMS of the error (see below).\n",
    );
    out.push_str("\n### How each column is computed\n\n");
    out.push_str(
        "e = y − y_d is the TRUE tip deflection error (mm), sampled at every 20 Hz controller tick from the moment the \
         tracker sees the tip to the target depth, plus one sample exactly at the target depth.\n\n",
    );
    for (name, text) in COLUMNS {
        let _ = writeln!(out, "- **{name}**: {text}");
    }
    if !report.trends.is_empty() {
        out.push_str("\n### The paper's trends in the simulation\n\n| trend | paper | simulated | reproduced |\n|---|---|---|---|\n");
        for t in &report.trends {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} |",
                t.claim,
                t.paper,
                t.simulated,
                if t.reproduced { "yes" } else { "**no**" }
            );
        }
    }
    out
}

/// The controller comparison as Markdown.
pub fn compare_markdown(result: &CompareResult) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "## Controllers on the same trials: {} ({} trials, seed {})\n",
        result.scenario_name, result.trials, result.seed
    );
    let _ = writeln!(out, "Flip budget: {}\n", result.budget_note);
    out.push_str(
        "| controller | mean targeting error [mm] | 95th pct [mm] | max targeting error [mm] | mean abs error [mm] | rotations min–max | mean rotations | mean total rotation [rad] | over budget |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for row in &result.rows {
        let s = &row.stats;
        let _ = writeln!(
            out,
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {}–{} | {:.2} | {:.1} | {:.1} % |",
            row.controller,
            s.target_mean_abs_error_mm,
            s.target_p95_abs_error_mm,
            s.target_max_abs_error_mm,
            s.path_mean_abs_error_mm,
            s.min_rotations,
            s.max_rotations,
            s.mean_rotations,
            s.mean_total_rotation_rad,
            100.0 * row.over_budget_fraction
        );
    }
    if let Some(v) = &result.depth_vs_time {
        let _ = writeln!(out, "\nDepth-based vs time-based surface: {v}");
    }
    for note in &result.notes {
        let _ = writeln!(out, "\nNote: {note}");
    }
    out
}

fn fmt_half(x: f64) -> String {
    if x.fract() == 0.0 {
        format!("{x:.0}")
    } else {
        format!("{x:.1}")
    }
}
