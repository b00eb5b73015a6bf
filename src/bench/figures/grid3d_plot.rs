//! `grid3d.png` for `bench --sets 3d`: the mean 3D targeting error against the target's
//! lateral offset x_d, one line per controller, one panel per tissue (set 1 without and with
//! the physics). Each point is the mean over the grid's deflections y_d, with a bar from the
//! best to the worst y_d; offsets the design's k0 does not guarantee for every y_d are shaded.

use std::path::{Path, PathBuf};

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FAMILY, ensure_font, plot_err};
use crate::bench::grid3d::{CONTROLLERS, LATERALS, kind_name};
use crate::bench::report::BenchReport;
use crate::bench::sets::BenchSet;
use crate::mechanics::Mechanics;
use crate::scenario;

/// One cell's tissue (with the physics or not), x_d, controller name and mean 3D error.
struct Cell {
    physics: bool,
    lateral: f64,
    controller: &'static str,
    error: f64,
    guaranteed: bool,
}

fn cells(sets: &[BenchSet], report: &BenchReport) -> Vec<Cell> {
    sets.iter()
        .zip(&report.sets)
        .map(|(set, result)| {
            let sc = &set.scenario;
            let n = result.trials.len().max(1) as f64;
            let error = result
                .trials
                .iter()
                .map(|t| t.target_error_mm.hypot(t.target_lateral_mm))
                .sum::<f64>()
                / n;
            Cell {
                physics: !Mechanics::for_scenario(sc).is_off(),
                lateral: sc.target.lateral,
                controller: kind_name(sc.controller.kind),
                error,
                guaranteed: scenario::reach(sc, sc.design.curvature_estimate).reachable(),
            }
        })
        .collect()
}

/// Write `grid3d.png` into `dir`.
pub fn grid3d_figure(dir: &Path, sets: &[BenchSet], report: &BenchReport) -> Result<PathBuf> {
    ensure_font()?;
    std::fs::create_dir_all(dir)?;
    let path = dir.join("grid3d.png");
    let cells = cells(sets, report);
    {
        let root = BitMapBackend::new(&path, (1400, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let panels = root.split_evenly((1, 2));
        for (panel, physics) in panels.iter().zip([false, true]) {
            let mine: Vec<&Cell> = cells.iter().filter(|c| c.physics == physics).collect();
            draw_panel(panel, &mine, physics)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(path)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    cells: &[&Cell],
    physics: bool,
) -> Result<()> {
    let ymax = cells.iter().map(|c| c.error).fold(0.5, f64::max).min(12.0) * 1.1;
    let xmax = LATERALS.iter().copied().fold(0.0, f64::max) + 1.0;
    let title = if physics {
        "set 1 + physics: mean 3D error at the target"
    } else {
        "set 1: mean 3D error at the target"
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 18))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5..xmax, 0.0..ymax)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("lateral offset x_d [mm] (bar: best to worst y_d)")
        .y_desc("|(x − x_d, y − y_d)| [mm]")
        .label_style((FAMILY, 14))
        .draw()
        .map_err(plot_err)?;
    // Offsets where k0 does not guarantee every y_d of the grid.
    for &x in &LATERALS {
        if cells.iter().any(|c| c.lateral == x && !c.guaranteed) {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.6, 0.0), (x + 0.6, ymax)],
                    RGBColor(235, 235, 235).filled(),
                )))
                .map_err(plot_err)?;
        }
    }
    let colours: [RGBColor; CONTROLLERS.len()] = [
        RGBColor(120, 120, 120),
        RGBColor(20, 90, 220),
        RGBColor(220, 110, 20),
        RGBColor(30, 150, 80),
    ];
    for (kind, colour) in CONTROLLERS.iter().zip(colours) {
        let name = kind_name(*kind);
        let mut line = Vec::new();
        for &x in &LATERALS {
            let e: Vec<f64> = cells
                .iter()
                .filter(|c| c.lateral == x && c.controller == name)
                .map(|c| c.error)
                .collect();
            if e.is_empty() {
                continue;
            }
            let mean = e.iter().sum::<f64>() / e.len() as f64;
            let (lo, hi) = e
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
            chart
                .draw_series(LineSeries::new(
                    [(x, lo.min(ymax)), (x, hi.min(ymax))],
                    colour.stroke_width(2),
                ))
                .map_err(plot_err)?;
            line.push((x, mean.min(ymax)));
        }
        chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(3)))
            .map_err(plot_err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3)));
        chart
            .draw_series(line.into_iter().map(|p| Circle::new(p, 5, colour.filled())))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 14))
        .draw()
        .map_err(plot_err)?;
    Ok(())
}
