//! Fig. 5-like panels per set: (left) one trial's deflection against depth with its flip points
//! and, underneath, the bevel pattern; (middle) the error e = y − y_d over trials against depth
//! (5–95 % band, median, the first six trials); (right) the distribution of the targeting error.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::full_palette::{GREY_400, GREY_600, ORANGE_700};

use super::{FAMILY, padded, plot_err};
use crate::bench::report::SetResult;
use crate::bench::sets::BenchSet;
use crate::bench::traces::{ErrorEnvelope, TrialTrace, error_envelope, trace_trial};

/// Everything one set's panels need.
pub struct SetData {
    /// Set id (file name).
    pub id: String,
    /// Title.
    pub title: String,
    /// Trial 0, traced.
    pub trace: TrialTrace,
    /// e over trials against depth.
    pub envelope: ErrorEnvelope,
    /// Signed targeting errors of every trial, mm.
    pub finals: Vec<f64>,
    /// The paper's max targeting error for this set, mm.
    pub paper_max: Option<f64>,
}

impl SetData {
    /// Trace trial 0 and the error envelope over `envelope_trials` trials of `set`.
    pub fn compute(set: &BenchSet, result: &SetResult, envelope_trials: u64) -> Self {
        let sc = &set.scenario;
        Self {
            id: set.id.clone(),
            title: sc.name.clone(),
            trace: trace_trial(sc, result.seed, 0),
            envelope: error_envelope(sc, result.seed, envelope_trials, 1.0, 6),
            finals: result.trials.iter().map(|t| t.target_error_mm).collect(),
            paper_max: result.paper.map(|p| p.target_max_abs_error_mm),
        }
    }
}

/// One set's three panels as a PNG at `path`.
pub fn set_figures(path: &Path, d: &SetData) -> Result<()> {
    let root = BitMapBackend::new(path, (1800, 460)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    draw_set_row(&root, d)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Draw one set's three panels side by side into `area`.
pub fn draw_set_row<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, d: &SetData) -> Result<()> {
    let (title, body) = area.split_vertically(34);
    title
        .draw_text(&d.title, &(FAMILY, 22).into_text_style(&title), (12, 6))
        .map_err(plot_err)?;
    let cols = body.split_evenly((1, 3));
    draw_trial(&cols[0], &d.trace)?;
    draw_envelope(&cols[1], &d.envelope)?;
    draw_histogram(&cols[2], &d.finals, d.paper_max)?;
    Ok(())
}

fn draw_trial<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, t: &TrialTrace) -> Result<()> {
    let h = area.dim_in_pixel().1;
    let (top, bottom) = area.split_vertically((h as f64 * 0.74) as u32);
    draw_deflection(&top, t)?;
    draw_bevel_pattern(&bottom, t)
}

/// One trial's deflection: the readings, y_d, the tip and its flips, with a legend.
fn draw_deflection<DB: DrawingBackend>(top: &DrawingArea<DB, Shift>, t: &TrialTrace) -> Result<()> {
    let ys = t
        .points
        .iter()
        .map(|p| p.y)
        .chain(t.points.iter().filter_map(|p| p.measured))
        .chain([t.target_deflection]);
    let y_range = padded(ys, 1.0);
    let mut chart = ChartBuilder::on(top)
        .caption(
            format!(
                "trial {}: deflection, {} flips, |e(L)| = {:.2} mm",
                t.trial,
                t.flips.len(),
                t.metrics.target_error_mm.abs()
            ),
            (FAMILY, 16),
        )
        .margin(8)
        .x_label_area_size(0)
        .y_label_area_size(52)
        .build_cartesian_2d(0.0..t.target_depth, y_range)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .y_desc("deflection y [mm]")
        .label_style((FAMILY, 13))
        .x_labels(7)
        .draw()
        .map_err(plot_err)?;
    chart
        .draw_series(t.points.iter().step_by(4).filter_map(|p| {
            p.measured
                .map(|m| Circle::new((p.depth, m), 1, GREY_400.filled()))
        }))
        .map_err(plot_err)?
        .label("tracker reading")
        .legend(|(x, y)| Circle::new((x + 10, y), 2, GREY_400.filled()));
    chart
        .draw_series(DashedLineSeries::new(
            [
                (0.0, t.target_deflection),
                (t.target_depth, t.target_deflection),
            ],
            6,
            4,
            BLACK.stroke_width(1),
        ))
        .map_err(plot_err)?
        .label("desired y_d")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    chart
        .draw_series(LineSeries::new(
            t.points.iter().map(|p| (p.depth, p.y)),
            BLUE.stroke_width(2),
        ))
        .map_err(plot_err)?
        .label("tip deflection")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(
            t.flips
                .iter()
                .map(|f| TriangleMarker::new((f.depth, f.y), 7, RED.filled())),
        )
        .map_err(plot_err)?
        .label("flip (180° rotation)")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, RED.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FAMILY, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(GREY_600)
        .draw()
        .map_err(plot_err)?;
    Ok(())
}

/// The bevel's state (±1) along the trial, as steps.
fn draw_bevel_pattern<DB: DrawingBackend>(
    bottom: &DrawingArea<DB, Shift>,
    t: &TrialTrace,
) -> Result<()> {
    let mut pattern = ChartBuilder::on(bottom)
        .margin_left(8)
        .margin_right(8)
        .margin_bottom(4)
        .x_label_area_size(34)
        .y_label_area_size(52)
        .build_cartesian_2d(0.0..t.target_depth, -1.6..1.6)
        .map_err(plot_err)?;
    pattern
        .configure_mesh()
        .x_desc("depth z [mm]")
        .y_desc("bevel")
        .y_labels(3)
        .y_label_formatter(&|v| {
            if *v > 0.5 {
                "+1".into()
            } else if *v < -0.5 {
                "−1".into()
            } else {
                "".into()
            }
        })
        .label_style((FAMILY, 13))
        .x_labels(7)
        .disable_y_mesh()
        .draw()
        .map_err(plot_err)?;
    let mut steps = Vec::with_capacity(2 * t.points.len());
    let mut last: Option<(f64, i8)> = None;
    for p in &t.points {
        if let Some((_, b)) = last
            && b != p.bevel
        {
            steps.push((p.depth, b as f64));
        }
        steps.push((p.depth, p.bevel as f64));
        last = Some((p.depth, p.bevel));
    }
    pattern
        .draw_series(LineSeries::new(steps, ORANGE_700.stroke_width(2)))
        .map_err(plot_err)?;
    Ok(())
}

fn draw_envelope<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    env: &ErrorEnvelope,
) -> Result<()> {
    let depth_max = env.depth.last().copied().unwrap_or(1.0) + 0.5;
    let ys = env
        .p05
        .iter()
        .chain(&env.p95)
        .copied()
        .chain(env.examples.iter().flatten().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("error e = y − y_d over {} trials", env.trials),
            (FAMILY, 16),
        )
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(52)
        .build_cartesian_2d(0.0..depth_max, padded(ys, 1.0))
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("depth z [mm]")
        .y_desc("error [mm]")
        .label_style((FAMILY, 13))
        .x_labels(7)
        .draw()
        .map_err(plot_err)?;
    let band: Vec<(f64, f64)> = env
        .depth
        .iter()
        .zip(&env.p95)
        .map(|(z, e)| (*z, *e))
        .chain(env.depth.iter().zip(&env.p05).rev().map(|(z, e)| (*z, *e)))
        .collect();
    chart
        .draw_series(std::iter::once(Polygon::new(band, BLUE.mix(0.18).filled())))
        .map_err(plot_err)?
        .label("5–95 % of trials")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLUE.mix(0.18).filled()));
    let palette = [GREEN, MAGENTA, CYAN, ORANGE_700, GREY_600, RED];
    for (i, ex) in env.examples.iter().enumerate() {
        let style = palette[i % palette.len()].mix(0.7).stroke_width(1);
        let s = chart
            .draw_series(LineSeries::new(ex.iter().copied(), style))
            .map_err(plot_err)?;
        if i == 0 {
            s.label(format!("trials 0–{}", env.examples.len().saturating_sub(1)))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
    }
    chart
        .draw_series(LineSeries::new(
            env.depth.iter().copied().zip(env.p50.iter().copied()),
            BLUE.stroke_width(2),
        ))
        .map_err(plot_err)?
        .label("median")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FAMILY, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(GREY_600)
        .draw()
        .map_err(plot_err)?;
    Ok(())
}

fn draw_histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    finals: &[f64],
    paper_max: Option<f64>,
) -> Result<()> {
    let extent = finals
        .iter()
        .fold(0.0f64, |m, e| m.max(e.abs()))
        .max(paper_max.unwrap_or(0.0))
        .max(0.1)
        * 1.08;
    let bins = 41usize;
    let width = 2.0 * extent / bins as f64;
    let mut counts = vec![0u32; bins];
    for e in finals {
        let k = (((e + extent) / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.15;
    let mean_abs = finals.iter().map(|e| e.abs()).sum::<f64>() / finals.len().max(1) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "targeting error e(L), {} trials, mean |e| {:.2} mm",
                finals.len(),
                mean_abs
            ),
            (FAMILY, 16),
        )
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(52)
        .build_cartesian_2d(-extent..extent, 0.0..top)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("e at the target depth [mm]")
        .y_desc("trials")
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FAMILY, 13))
        .draw()
        .map_err(plot_err)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(k, c)| {
            let x0 = -extent + k as f64 * width;
            Rectangle::new(
                [(x0, 0.0), (x0 + width * 0.92, *c as f64)],
                BLUE.mix(0.6).filled(),
            )
        }))
        .map_err(plot_err)?
        .label("simulated")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLUE.mix(0.6).filled()));
    if let Some(m) = paper_max {
        for x in [-m, m] {
            let s = chart
                .draw_series(DashedLineSeries::new(
                    [(x, 0.0), (x, top)],
                    6,
                    4,
                    RED.stroke_width(2),
                ))
                .map_err(plot_err)?;
            if x > 0.0 {
                s.label(format!("paper's max targeting error ±{m:.2} mm"))
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2))
                    });
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FAMILY, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(GREY_600)
        .draw()
        .map_err(plot_err)?;
    Ok(())
}
