//! Sweep and comparison figures: mean targeting error against mean rotations with the Pareto
//! front marked, heat maps over a 2-D grid, and the controllers' trade-off.

use std::path::{Path, PathBuf};

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::full_palette::{GREY_400, GREY_600};

use super::{FAMILY, ensure_font, padded, plot_err};
use crate::bench::compare::CompareResult;
use crate::bench::sweep::SweepResult;
use crate::stats::TrialStats;

/// A statistic drawn in a heat map.
type Metric = fn(&TrialStats) -> f64;

/// Write `tradeoff.png` and, for 2-D grids, `heatmap-error.png` and `heatmap-rotations.png`.
pub fn sweep_figures(dir: &Path, r: &SweepResult) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    let mut out = Vec::new();
    let path = dir.join("tradeoff.png");
    {
        let root = BitMapBackend::new(&path, (1100, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        draw_tradeoff(&root, r)?;
        root.present().map_err(plot_err)?;
    }
    out.push(path);
    if r.grid.axes.len() == 2 {
        let metrics: [(&str, &str, Metric); 2] = [
            ("heatmap-error.png", "mean targeting error [mm]", |s| {
                s.target_mean_abs_error_mm
            }),
            ("heatmap-rotations.png", "mean rotations", |s| {
                s.mean_rotations
            }),
        ];
        for (file, label, f) in metrics {
            let path = dir.join(file);
            {
                let root = BitMapBackend::new(&path, (1000, 760)).into_drawing_area();
                root.fill(&WHITE).map_err(plot_err)?;
                draw_heatmap(&root, r, label, f)?;
                root.present().map_err(plot_err)?;
            }
            out.push(path);
        }
    }
    Ok(out)
}

fn draw_tradeoff<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, r: &SweepResult) -> Result<()> {
    let xs = padded(r.points.iter().map(|p| p.stats.mean_rotations), 1.0);
    let ys = padded(
        r.points.iter().map(|p| p.stats.target_mean_abs_error_mm),
        0.05,
    );
    let names: Vec<&str> = r.grid.axes.iter().map(|a| a.name.as_str()).collect();
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "trade-off over {} ({} trials per point, seed {})",
                names.join(" × "),
                r.trials,
                r.seed
            ),
            (FAMILY, 20),
        )
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(xs.start.max(0.0)..xs.end, ys.start.max(0.0)..ys.end)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("mean rotations per insertion")
        .y_desc("mean targeting error |e(L)| [mm]")
        .label_style((FAMILY, 14))
        .draw()
        .map_err(plot_err)?;
    chart
        .draw_series(r.points.iter().map(|p| {
            Circle::new(
                (p.stats.mean_rotations, p.stats.target_mean_abs_error_mm),
                4,
                GREY_400.filled(),
            )
        }))
        .map_err(plot_err)?
        .label("grid point")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, GREY_400.filled()));
    let front: Vec<(f64, f64)> = r
        .pareto_front
        .iter()
        .map(|&i| {
            (
                r.points[i].stats.mean_rotations,
                r.points[i].stats.target_mean_abs_error_mm,
            )
        })
        .collect();
    chart
        .draw_series(LineSeries::new(front.iter().copied(), RED.stroke_width(2)))
        .map_err(plot_err)?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    chart
        .draw_series(front.iter().map(|p| Circle::new(*p, 6, RED.filled())))
        .map_err(plot_err)?;
    // Label the Pareto points (every point for small 1-D grids) with their parameter values.
    let label_all = r.grid.axes.len() == 1 && r.points.len() <= 25;
    for p in &r.points {
        if !(label_all || p.pareto) {
            continue;
        }
        let text = p
            .values
            .iter()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(", ");
        // Offset the label a few pixels up-right of its marker.
        let at = (p.stats.mean_rotations, p.stats.target_mean_abs_error_mm);
        let font = (FAMILY, 12)
            .into_font()
            .color(if p.pareto { &RED } else { &GREY_600 });
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(at) + Text::new(text, (8, -16), font),
            ))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FAMILY, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(GREY_600)
        .draw()
        .map_err(plot_err)?;
    Ok(())
}

/// A blue → yellow colour map for t in [0, 1].
fn colour(t: f64) -> RGBColor {
    let stops = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let k = (t.floor() as usize).min(stops.len() - 2);
    let f = t - k as f64;
    let (a, b) = (stops[k], stops[k + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn draw_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    r: &SweepResult,
    label: &str,
    f: fn(&TrialStats) -> f64,
) -> Result<()> {
    let (ax, ay) = (&r.grid.axes[0], &r.grid.axes[1]);
    let (nx, ny) = (ax.values.len(), ay.values.len());
    let values: Vec<f64> = r.points.iter().map(|p| f(&p.stats)).collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = (hi - lo).max(1e-12);
    let (plot, bar) = area.split_horizontally(area.dim_in_pixel().0 - 130);
    let mut chart = ChartBuilder::on(&plot)
        .caption(
            format!("{label} ({} trials per cell)", r.trials),
            (FAMILY, 20),
        )
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..nx as f64 - 0.5, -0.5..ny as f64 - 0.5)
        .map_err(plot_err)?;
    let xv = ax.values.clone();
    let yv = ay.values.clone();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(ax.key.as_str())
        .y_desc(ay.key.as_str())
        .x_labels(nx.min(12))
        .y_labels(ny.min(12))
        .x_label_formatter(&|x| cell_label(&xv, *x))
        .y_label_formatter(&|y| cell_label(&yv, *y))
        .label_style((FAMILY, 13))
        .draw()
        .map_err(plot_err)?;
    // Point index = i * ny + j (first axis slowest).
    chart
        .draw_series(
            (0..nx)
                .flat_map(|i| (0..ny).map(move |j| (i, j)))
                .map(|(i, j)| {
                    let v = values[i * ny + j];
                    Rectangle::new(
                        [
                            (i as f64 - 0.5, j as f64 - 0.5),
                            (i as f64 + 0.5, j as f64 + 0.5),
                        ],
                        colour((v - lo) / span).filled(),
                    )
                }),
        )
        .map_err(plot_err)?;
    if nx * ny <= 150 {
        chart
            .draw_series(
                (0..nx)
                    .flat_map(|i| (0..ny).map(move |j| (i, j)))
                    .map(|(i, j)| {
                        let v = values[i * ny + j];
                        let c = if (v - lo) / span > 0.6 { BLACK } else { WHITE };
                        Text::new(
                            format!("{v:.2}"),
                            (i as f64 - 0.3, j as f64 + 0.1),
                            (FAMILY, 11).into_font().color(&c),
                        )
                    }),
            )
            .map_err(plot_err)?;
    }
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(62)
        .margin_right(60)
        .y_label_area_size(0)
        .right_y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, lo..(lo + span))
        .map_err(plot_err)?;
    scale
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style((FAMILY, 12))
        .draw()
        .map_err(plot_err)?;
    let steps = 100;
    scale
        .draw_series((0..steps).map(|k| {
            let a = lo + span * k as f64 / steps as f64;
            let b = lo + span * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colour(k as f64 / steps as f64).filled(),
            )
        }))
        .map_err(plot_err)?;
    Ok(())
}

/// The grid value at an integer cell position (labels only at cell centres).
fn cell_label(values: &[f64], x: f64) -> String {
    let k = x.round();
    if (x - k).abs() > 1e-6 || k < 0.0 {
        return String::new();
    }
    values
        .get(k as usize)
        .map_or(String::new(), |v| format!("{v}"))
}

/// `compare.png`: every controller's mean targeting error against its mean rotations (log scale).
pub fn compare_figure(dir: &Path, r: &CompareResult) -> Result<PathBuf> {
    ensure_font()?;
    let path = dir.join("compare.png");
    {
        let root = BitMapBackend::new(&path, (1100, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let xmax = r
            .rows
            .iter()
            .map(|row| row.stats.mean_rotations)
            .fold(1.0, f64::max)
            * 6.0;
        let ymax = r
            .rows
            .iter()
            .map(|row| row.stats.target_p95_abs_error_mm)
            .fold(0.1, f64::max)
            * 1.15;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "controllers on the same {} trials: {}",
                    r.trials, r.scenario_name
                ),
                (FAMILY, 18),
            )
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((0.5..xmax).log_scale(), 0.0..ymax)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("mean rotations per insertion (log; 0 drawn at 0.5)")
            .y_desc("targeting error |e(L)| [mm]: mean, bar to 95th pct")
            .label_style((FAMILY, 14))
            .draw()
            .map_err(plot_err)?;
        for (k, row) in r.rows.iter().enumerate() {
            let x = row.stats.mean_rotations.max(0.5);
            // Alternate label heights so that neighbours (the two sliding rows) do not overlap.
            let dy = if k % 2 == 0 { 0.03 } else { -0.03 } * ymax;
            let (m, p) = (
                row.stats.target_mean_abs_error_mm,
                row.stats.target_p95_abs_error_mm,
            );
            chart
                .draw_series(LineSeries::new([(x, m), (x, p)], BLUE.stroke_width(2)))
                .map_err(plot_err)?;
            chart
                .draw_series(std::iter::once(Circle::new((x, m), 6, BLUE.filled())))
                .map_err(plot_err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!(
                        "{} ({:.0} rad)",
                        row.controller, row.stats.mean_total_rotation_rad
                    ),
                    (x * 1.08, m + dy),
                    (FAMILY, 13).into_font(),
                )))
                .map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(path)
}
