//! The bench's Markdown table: each set's simulated row next to the paper's Table II row, then
//! how every column is computed and which of the paper's trends the model reproduces.

use std::fmt::Write;

use super::compare::CompareResult;
use super::paper::{PHYSICS_SUFFIX, model_of};
use super::report::BenchReport;
use super::stats::COLUMNS;

const HEADER: &str = "| set | source | trials | rotations min–max | mean rotations | mean abs error [mm] | σ [mm] | RMSE [mm] | mean max error [mm] | max targeting error [mm] | mean targeting error [mm] |\n\
|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";

/// Whether the paper's mean abs error and max targeting error lie within the 5–95 % spread of
/// the simulated paper-sized batches, set by set.
fn spread_verdicts(report: &BenchReport, out: &mut String) {
    let rows: Vec<_> = report
        .sets
        .iter()
        .filter_map(|r| Some((r, r.paper.as_ref()?, r.batch.as_ref()?)))
        .collect();
    if rows.is_empty() {
        return;
    }
    out.push_str(
        "\n### The paper's batch against the simulated batches' spread (5–95 %)\n\n\
         | set | model | mean abs error: paper / spread | within | max targeting error: paper / spread | within |\n\
         |---|---|---|---|---|---|\n",
    );
    let yes = |v: f64, [lo, hi]: [f64; 2]| {
        if (lo..=hi).contains(&v) {
            "yes"
        } else {
            "**no**"
        }
    };
    for (r, p, b) in rows {
        let model = model_of(&r.id);
        let [pl, ph] = b.path_mean_abs_error_spread_mm;
        let [tl, th] = b.target_max_abs_error_spread_mm;
        let _ = writeln!(
            out,
            "| {} {} | {model} | {:.2} / {pl:.2}–{ph:.2} | {} | {:.2} / {tl:.2}–{th:.2} | {} |",
            p.set,
            p.tissue,
            p.path_mean_abs_error_mm,
            yes(p.path_mean_abs_error_mm, b.path_mean_abs_error_spread_mm),
            p.target_max_abs_error_mm,
            yes(p.target_max_abs_error_mm, b.target_max_abs_error_spread_mm),
        );
    }
}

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
            Some(p) if r.id.ends_with(PHYSICS_SUFFIX) => {
                format!("{} {}, physics", p.set, p.tissue)
            }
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
            let [pl, ph] = b.path_mean_abs_error_spread_mm;
            let [tl, th] = b.target_max_abs_error_spread_mm;
            let _ = writeln!(
                out,
                "|  | sim, batches of {} (median; 5–95 %) | {}×{} | {}–{} | | {:.3} ({:.2}–{:.2}) | | | | {:.3} ({:.2}–{:.2}) | |",
                b.size,
                b.batches,
                b.size,
                fmt_half(b.median_min_rotations),
                fmt_half(b.median_max_rotations),
                b.median_path_mean_abs_error_mm,
                pl,
                ph,
                b.median_target_max_abs_error_mm,
                tl,
                th
            );
        }
    }
    out.push_str(
        "\n† the paper's printed RMSE; not comparable with an RMS of the error (see below).\n",
    );
    spread_verdicts(report, &mut out);
    out.push_str("\n### How each column is computed\n\n");
    out.push_str(
        "e = y − y_d is the TRUE tip deflection error (mm), sampled at every 20 Hz controller tick from the moment the \
         tracker sees the tip to the target depth, plus one sample exactly at the target depth.\n\n",
    );
    for (name, text) in COLUMNS {
        let _ = writeln!(out, "- **{name}**: {text}");
    }
    if !report.trends.is_empty() {
        out.push_str("\n### The paper's trends in the simulation\n\n| model | trend | paper | simulated | reproduced |\n|---|---|---|---|---|\n");
        for t in &report.trends {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} |",
                t.model,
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
        "| controller | mean targeting error [mm] | 95th pct [mm] | max targeting error [mm] | mean abs error [mm] | mean 3D error [mm] | rotations min–max | mean rotations | mean total rotation [rad] | over budget |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for row in &result.rows {
        let s = &row.stats;
        let _ = writeln!(
            out,
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {}–{} | {:.2} | {:.1} | {:.1} % |",
            row.controller,
            s.target_mean_abs_error_mm,
            s.target_p95_abs_error_mm,
            s.target_max_abs_error_mm,
            s.path_mean_abs_error_mm,
            s.target_3d
                .map_or("—".to_string(), |d| format!("{:.3}", d.mean_error_mm)),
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
