//! The bottom panel's live plots (egui_plot): s against depth with the ±s_s band and flip
//! markers; the deflection error (truth and measured) with the target band; the tip angle
//! against ±θ*; the phase portrait e against ė with the lines s = ±s_s. They draw the history's
//! depth columns, so a frame's plotting cost follows the inserted length, not the session's age.

use eframe::egui::{self, Color32};
use egui_plot::{Axis, HLine, Legend, Line, MarkerShape, Plot, PlotPoints, Points, Span};

use crate::app::model::AppModel;
use crate::scenario::SurfaceKind;

use super::{FrameInfo, View, amber, bad, ui_color};
use crate::palette;

/// The bottom plots (s, e, θ and the phase plane); they keep no state of their own.
#[derive(Debug, Default)]
pub struct PlotsPanel;

impl View for PlotsPanel {
    fn ui(&mut self, ui: &mut egui::Ui, model: &mut AppModel, _frame: &FrameInfo<'_>) {
        show(ui, model);
    }
}

fn show(ui: &mut egui::Ui, model: &AppModel) {
    egui::Panel::bottom("plots")
        .resizable(true)
        .default_size(230.0)
        .min_size(120.0)
        .show(ui, |ui| {
            let h = ui.available_height().max(80.0);
            let torsion = model.scene().torsion;
            let n = if torsion { 5.0 } else { 4.0 };
            let w = (ui.available_width() - 6.0 * n) / n;
            ui.horizontal(|ui| {
                surface_plot(ui, model, w, h);
                error_plot(ui, model, w, h);
                angle_plot(ui, model, w, h);
                if torsion {
                    lag_plot(ui, model, w, h);
                }
                phase_plot(ui, model, w, h);
            });
        });
}

fn base<'a>(id: &'a str, w: f32, h: f32, x: &'a str, y: &'a str) -> Plot<'a> {
    Plot::new(id)
        .width(w)
        .height(h)
        .x_axis_label(x)
        .y_axis_label(y)
        .legend(Legend::default().position(egui_plot::Corner::LeftTop))
        .allow_scroll(false)
}

/// A plot against depth over the whole insertion (0 to the target depth), showing at least
/// ±`y_half` on its y axis.
fn depth_plot<'a>(
    id: &'a str,
    w: f32,
    h: f32,
    y: &'a str,
    model: &AppModel,
    y_half: f64,
) -> Plot<'a> {
    base(id, w, h, "depth (mm)", y)
        .include_x(0.0)
        .include_x(model.scene().target.z)
        .include_y(-y_half)
        .include_y(y_half)
}

fn surface_plot(ui: &mut egui::Ui, model: &AppModel, w: f32, h: f32) {
    let run = model.shown();
    let ss = model.loaded().scenario.controller.switching_threshold;
    let pts = run.views().plots.depth_series(|s| s.surface);
    let flips: Vec<[f64; 2]> = run
        .views()
        .plots
        .flips
        .iter()
        .map(|f| [f.depth, f.surface])
        .collect();
    depth_plot("plot_s", w, h, "s (mm)", model, ss)
        // s is large while the tracker's fit window fills (the hold-off); a fixed ±4 s_s keeps
        // the band and the flips readable, the early values run off the top and bottom.
        .auto_bounds([true, false])
        .default_y_bounds(-4.0 * ss.max(1e-3), 4.0 * ss.max(1e-3))
        .show(ui, |p| {
            p.span(
                Span::new("±s_s", -ss..=ss)
                    .axis(Axis::Y)
                    .fill(band(palette::THRESHOLD)),
            );
            p.line(
                Line::new("s", PlotPoints::new(pts))
                    .color(ui_color(palette::SURFACE))
                    .width(1.5),
            );
            p.points(
                Points::new("flip", PlotPoints::new(flips))
                    .shape(MarkerShape::Diamond)
                    .radius(5.0)
                    .color(amber())
                    .filled(true),
            );
        });
}

fn error_plot(ui: &mut egui::Ui, model: &AppModel, w: f32, h: f32) {
    let run = model.shown();
    let r = model.scene().target_radius;
    let truth = run.views().plots.depth_series(|s| s.error_true);
    let meas = run.views().plots.depth_series(|s| s.error_measured);
    let lateral = run.views().plots.depth_series(|s| s.lateral_error);
    depth_plot("plot_e", w, h, "error e (mm)", model, 2.0 * r).show(ui, |p| {
        p.span(
            Span::new("target ±r", -r..=r)
                .axis(Axis::Y)
                .fill(band(palette::TARGET)),
        );
        p.points(
            Points::new("measured", PlotPoints::new(meas))
                .radius(1.2)
                .color(ui_color(palette::ULTRASOUND)),
        );
        p.line(
            Line::new("truth", PlotPoints::new(truth))
                .color(ui_color(palette::TRUTH))
                .width(1.8),
        );
        if !lateral.is_empty() {
            p.line(
                Line::new("e_x (3D)", PlotPoints::new(lateral))
                    .color(ui_color(palette::OUT_OF_PLANE))
                    .width(1.5),
            );
        }
    });
}

fn angle_plot(ui: &mut egui::Ui, model: &AppModel, w: f32, h: f32) {
    let run = model.shown();
    let tmax = model.scene().theta_max.to_degrees();
    let pts = run
        .views()
        .plots
        .depth_series(|s| Some(s.theta.to_degrees()));
    depth_plot("plot_theta", w, h, "θ (deg)", model, 1.3 * tmax).show(ui, |p| {
        p.hline(HLine::new("±θ*", tmax).color(bad()));
        p.hline(HLine::new("±θ*", -tmax).color(bad()));
        p.line(
            Line::new("θ", PlotPoints::new(pts))
                .color(ui_color(palette::TIP_ANGLE))
                .width(1.5),
        );
    });
}

/// With `needle.torsion`: how far the tip's roll lags the base's, against depth. A flip shows
/// as a spike (the base turns first) that settles at the steady lag of the inserted length.
fn lag_plot(ui: &mut egui::Ui, model: &AppModel, w: f32, h: f32) {
    let run = model.shown();
    let pts = run
        .views()
        .plots
        .depth_series(|s| s.roll_lag.map(f64::to_degrees));
    depth_plot("plot_roll_lag", w, h, "base − tip roll (deg)", model, 5.0).show(ui, |p| {
        p.line(
            Line::new("tip lag", PlotPoints::new(pts))
                .color(ui_color(palette::BASE_ROLL))
                .width(1.5),
        );
    });
}

fn phase_plot(ui: &mut egui::Ui, model: &AppModel, w: f32, h: f32) {
    let run = model.shown();
    let sc = &model.loaded().scenario;
    let ctl = &sc.controller;
    let (b, rate_label, depth) = match ctl.surface {
        SurfaceKind::Time => (ctl.b, "ė (mm/s)", false),
        SurfaceKind::Depth => (ctl.depth_b(sc.insertion.speed), "de/dz", true),
    };
    let c = ctl.c;
    let ss = ctl.switching_threshold;
    let traj = run.views().plots.trajectory(|s| {
        let e = s.error_estimated?;
        let r = if depth { s.error_slope? } else { s.error_rate? };
        Some([e, r])
    });
    let emax = traj
        .iter()
        .map(|p| p[0].abs())
        .fold(1.2 * ss / c.max(1e-9), f64::max);
    let line =
        |k: f64| -> Vec<[f64; 2]> { vec![[-emax, (k + c * emax) / b], [emax, (k - c * emax) / b]] };
    let last = traj.last().copied();
    base("plot_phase", w, h, "e (mm)", rate_label).show(ui, |p| {
        p.line(
            Line::new("s = +s_s", PlotPoints::new(line(ss)))
                .color(bad())
                .width(1.0),
        );
        p.line(
            Line::new("s = −s_s", PlotPoints::new(line(-ss)))
                .color(bad())
                .width(1.0),
        );
        p.line(
            Line::new("s = 0", PlotPoints::new(line(0.0)))
                .color(Color32::from_gray(110))
                .width(1.0),
        );
        p.line(
            Line::new("trajectory", PlotPoints::new(traj))
                .color(ui_color(palette::SURFACE))
                .width(1.5),
        );
        if let Some(pt) = last {
            p.points(
                Points::new("now", PlotPoints::new(vec![pt]))
                    .radius(4.0)
                    .color(Color32::WHITE)
                    .filled(true),
            );
        }
    });
}

/// A translucent band in a palette colour (the target's ±r, the threshold's ±s_s).
fn band(c: palette::Color) -> Color32 {
    ui_color(c.with_alpha(0.22))
}
