//! The transverse "bullseye" view of a 3D controller: the plane across the needle at the tip's
//! depth, centred on the target's projection. It shows the tip's cross-section (the error e),
//! the sliding vector s with the ±s_s circle it must leave before the bevel rolls, the bending
//! direction the controller ordered, and where the tip lands at the target depth if the bevel
//! is kept. x is drawn to the right, y up, as seen from the needle's base (the 3D scene's
//! "needle" view).

use eframe::egui::{self, Align2, FontId, Pos2, RichText, Sense, Stroke, Vec2};

use crate::app::model::AppModel;
use crate::palette;
use crate::scene::TransverseView;

use super::ui_color;

/// The view's half-width at least, mm.
const MIN_HALF_WIDTH: f64 = 3.0;

/// The collapsible section in the side panel (shown only for a 3D controller).
pub fn show(ui: &mut egui::Ui, model: &AppModel) {
    let snap = model.snapshot();
    let c = &snap.controller;
    let Some(view) = c.transverse else {
        return;
    };
    egui::CollapsingHeader::new(RichText::new("Transverse view").heading())
        .id_salt("transverse view")
        .default_open(true)
        .show(ui, |ui| {
            bullseye(ui, &view, c.switching_threshold.unwrap_or(0.0));
            let [ex, ey] = view.error;
            let [sx, sy] = view.surface;
            ui.small(format!(
                "e = ({ex:+.2}, {ey:+.2}) mm, |e| {:.2} mm · s = ({sx:+.2}, {sy:+.2}) mm, |s| {:.2} of s_s {:.2} mm · bevel at {:.0}°",
                ex.hypot(ey),
                sx.hypot(sy),
                c.switching_threshold.unwrap_or(0.0),
                view.roll.to_degrees().rem_euclid(360.0)
            ));
            if let Some([lx, ly]) = view.predicted_landing {
                ui.small(format!(
                    "kept bevel lands {:.2} mm from the target ({lx:+.2}, {ly:+.2})",
                    lx.hypot(ly)
                ));
            }
        });
    ui.separator();
}

/// The drawing: target at the centre, 1 mm rings, the s_s circle, s, e and the bending arrow.
fn bullseye(ui: &mut egui::Ui, view: &TransverseView, s_s: f64) {
    let side = ui.available_width().min(280.0);
    let (response, painter) = ui.allocate_painter(Vec2::splat(side), Sense::hover());
    let rect = response.rect;
    let centre = rect.center();
    let [ex, ey] = view.error;
    let [sx, sy] = view.surface;
    let reach = [ex.hypot(ey), sx.hypot(sy), s_s]
        .into_iter()
        .chain(view.predicted_landing.map(|[x, y]| x.hypot(y)))
        .fold(MIN_HALF_WIDTH, f64::max);
    let half = (reach * 1.15).ceil();
    let scale = 0.5 * side / half as f32;
    let at = |x: f64, y: f64| centre + Vec2::new(x as f32 * scale, -(y as f32) * scale);
    painter.rect_filled(rect, 4.0, ui_color(palette::VIEW_BACKGROUND));
    let grid = Stroke::new(1.0, ui_color(palette::EDGE.with_alpha(0.25)));
    for r in 1..=half as i32 {
        painter.circle_stroke(centre, r as f32 * scale, grid);
    }
    painter.line_segment([at(-half, 0.0), at(half, 0.0)], grid);
    painter.line_segment([at(0.0, -half), at(0.0, half)], grid);
    let label = |p: Pos2, text: &str, align| {
        painter.text(
            p,
            align,
            text,
            FontId::proportional(11.0),
            ui_color(palette::LABEL),
        );
    };
    label(
        at(half, 0.0) + Vec2::new(-2.0, -2.0),
        "x",
        Align2::RIGHT_BOTTOM,
    );
    label(at(0.0, half) + Vec2::new(4.0, 2.0), "y", Align2::LEFT_TOP);
    label(
        rect.left_bottom() + Vec2::new(4.0, -4.0),
        "rings 1 mm",
        Align2::LEFT_BOTTOM,
    );
    // The target's projection, and the band s must leave before the bevel rolls.
    painter.circle_filled(centre, 5.0, ui_color(palette::TARGET));
    if s_s > 0.0 {
        painter.circle_stroke(
            centre,
            s_s as f32 * scale,
            Stroke::new(1.5, ui_color(palette::THRESHOLD)),
        );
    }
    // s from the centre: inside the circle the bevel holds.
    let past = sx.hypot(sy) > s_s;
    let s_color = if past {
        palette::SURFACE_PAST_THRESHOLD
    } else {
        palette::SURFACE
    };
    arrow(
        &painter,
        centre,
        at(sx, sy),
        Stroke::new(2.5, ui_color(s_color)),
    );
    // The tip's cross-section, and the way the bevel bends it.
    let tip = at(ex, ey);
    let (bx, by) = (-view.roll.sin(), view.roll.cos());
    let bend = tip + Vec2::new(bx as f32, -(by as f32)) * (0.25 * side);
    arrow(
        &painter,
        tip,
        bend,
        Stroke::new(2.0, ui_color(palette::MODE1)),
    );
    painter.circle_filled(tip, 5.0, ui_color(palette::MODE1));
    if let Some([lx, ly]) = view.predicted_landing {
        let p = at(lx, ly);
        let x = Stroke::new(1.5, ui_color(palette::DESIRED));
        painter.line_segment([p + Vec2::new(-5.0, -5.0), p + Vec2::new(5.0, 5.0)], x);
        painter.line_segment([p + Vec2::new(-5.0, 5.0), p + Vec2::new(5.0, -5.0)], x);
    }
}

/// A line from `from` to `to` with a head at `to`.
fn arrow(painter: &egui::Painter, from: Pos2, to: Pos2, stroke: Stroke) {
    let d = to - from;
    if d.length() < 1.0 {
        return;
    }
    painter.line_segment([from, to], stroke);
    let dir = d.normalized();
    let side = Vec2::new(-dir.y, dir.x);
    let head = 7.0;
    painter.line_segment([to, to - dir * head + side * head * 0.5], stroke);
    painter.line_segment([to, to - dir * head - side * head * 0.5], stroke);
}
