//! `accuracy.png` for `bench --sets accuracy`: per case, the mean error at the target of the
//! paper's law and of the arrival law on the same trials (bars; |y − y_d| in the plane, the 3D
//! error for a 3D law), with each law's signed mean along y (dots): the bias the arrival law
//! removes. The goal's mean is the dashed line.

use std::path::{Path, PathBuf};

use anyhow::Result;
use plotters::prelude::*;

use super::{FAMILY, ensure_font, plot_err};
use crate::bench::accuracy::{AccuracyCase, AccuracyRow, GOAL_MEAN_ERROR};

/// Write `accuracy.png` into `dir`.
pub fn accuracy_figure(
    dir: &Path,
    cases: &[AccuracyCase],
    rows: &[AccuracyRow],
) -> Result<PathBuf> {
    ensure_font()?;
    std::fs::create_dir_all(dir)?;
    let path = dir.join("accuracy.png");
    let n = cases.len();
    let top = rows
        .iter()
        .map(|r| r.mean_error_mm.max(r.signed_y_mm.abs()))
        .fold(0.5, f64::max)
        * 1.1;
    let bottom = -rows
        .iter()
        .map(|r| (-r.signed_y_mm).max(0.0))
        .fold(0.0, f64::max)
        * 1.1;
    {
        let root = BitMapBackend::new(&path, (1300, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        // Cases top to bottom: case i sits at y = n − 1 − i.
        let y_of = |i: usize| (n - 1 - i) as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "where the needle lands: the paper's law and the arrival law on the same trials",
                (FAMILY, 20),
            )
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(170)
            .build_cartesian_2d(bottom.min(-0.1)..top, -0.5..(n as f64 - 0.5))
            .map_err(plot_err)?;
        let labels: Vec<String> = cases.iter().map(|c| c.id.clone()).collect();
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(n)
            .y_label_formatter(&|y| {
                let k = y.round();
                if (y - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < labels.len() {
                    labels[n - 1 - k as usize].clone()
                } else {
                    String::new()
                }
            })
            .x_desc("mean error at the target (bars), signed mean y − y_d (dots) [mm]")
            .label_style((FAMILY, 14))
            .draw()
            .map_err(plot_err)?;
        let colours = [RGBColor(150, 150, 150), RGBColor(20, 90, 220)];
        for (k, (law, colour)) in ["paper", "arrival"].iter().zip(colours).enumerate() {
            let offset = if k == 0 { 0.2 } else { -0.2 };
            let mine: Vec<(usize, &AccuracyRow)> =
                rows.iter().filter(|r| r.law == *law).enumerate().collect();
            chart
                .draw_series(mine.iter().map(|(i, r)| {
                    let y = y_of(*i) + offset;
                    Rectangle::new(
                        [(0.0, y - 0.18), (r.mean_error_mm, y + 0.18)],
                        colour.filled(),
                    )
                }))
                .map_err(plot_err)?
                .label(format!("{law}: mean error"))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 16, y + 6)], colour.filled())
                });
            chart
                .draw_series(mine.iter().map(|(i, r)| {
                    Circle::new((r.signed_y_mm, y_of(*i) + offset), 5, BLACK.filled())
                }))
                .map_err(plot_err)?;
        }
        chart
            .draw_series(DashedLineSeries::new(
                [(GOAL_MEAN_ERROR, -0.5), (GOAL_MEAN_ERROR, n as f64 - 0.5)],
                8,
                6,
                RGBColor(200, 40, 40).stroke_width(2),
            ))
            .map_err(plot_err)?
            .label(format!("goal: mean ≤ {GOAL_MEAN_ERROR} mm"))
            .legend(|(x, y)| {
                PathElement::new([(x, y), (x + 16, y)], RGBColor(200, 40, 40).stroke_width(2))
            });
        chart
            .draw_series(LineSeries::new(
                [(0.0, -0.5), (0.0, n as f64 - 0.5)],
                BLACK.stroke_width(1),
            ))
            .map_err(plot_err)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FAMILY, 14))
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(path)
}
