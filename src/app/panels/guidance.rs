//! The guidance overlay on the viewport, readable at a glance: depth and distance to target,
//! the error now and predicted at the target if the bevel is kept, the FLIP cue, the bevel
//! glyph (animated with the model's roll during a flip), flips used / budget, the speed gauge
//! coloured by the safe-speed band, and warnings.

use eframe::egui::{self, Align2, Color32, FontId, Pos2, Rect, RichText, Stroke, Vec2};

use crate::app::model::{AppModel, MAX_SPEED};
use crate::scene::SceneSnapshot;
use crate::session::Authority;

use super::{FrameInfo, View, amber, bad, good, mode1, mode2, ui_color};
use crate::palette;

/// What a flip cue says.
#[derive(Debug, Clone, PartialEq)]
pub enum FlipCue {
    /// A flip is in progress (fraction done).
    Flipping(f64),
    /// The controller waits for the clinician (advisory) or recommends (manual).
    Advised,
    /// s is within 20 % of the threshold on the side that flips.
    Coming,
    /// Nothing.
    None,
}

/// The flip cue for a snapshot.
pub fn flip_cue(snap: &SceneSnapshot<'_>, advice: bool) -> FlipCue {
    if let Some(p) = snap.tip.rotation_progress {
        return FlipCue::Flipping(p);
    }
    if advice {
        return FlipCue::Advised;
    }
    let c = &snap.controller;
    match (c.surface, c.switching_threshold) {
        (Some(s), Some(ss))
            if ss > 0.0 && s * f64::from(snap.tip.bevel) > 0.8 * ss && !c.finished =>
        {
            FlipCue::Coming
        }
        _ => FlipCue::None,
    }
}

/// The warnings to show now.
pub fn warnings(model: &AppModel) -> Vec<String> {
    let snap = model.snapshot();
    let c = &snap.controller;
    let run = model.shown();
    let mut w = Vec::new();
    if c.theta_max > 0.0 && c.theta.abs() > 0.8 * c.theta_max {
        w.push(format!(
            "|θ| = {:.2}° near θ* = {:.2}°",
            c.theta.abs().to_degrees(),
            c.theta_max.to_degrees()
        ));
    }
    if run
        .history
        .last_dropout
        .is_some_and(|t| snap.time - t < 1.0)
    {
        w.push("tracker dropout: the tip was lost in the image".into());
    }
    if c.flips >= c.budget {
        w.push(format!("flip budget spent ({} of {})", c.flips, c.budget));
    }
    if c.finished {
        let moved = (snap.target - snap.scene.target).length() > 1e-3;
        w.push(match c.error_true.or(c.error_measured) {
            Some(e) if moved => format!(
                "target depth reached: final error {e:+.2} mm to y_d, {:+.2} mm to the moved target",
                snap.tip.position.y - snap.target.y
            ),
            Some(e) => format!("target depth reached: final error {e:+.2} mm"),
            None => "target depth reached".into(),
        });
    }
    if !c.sensing && snap.depth > 0.0 {
        w.push("tracker does not see the tip yet".into());
    }
    w
}

fn bevel_glyph(p: &egui::Painter, center: Pos2, r: f32, roll: f64, bevel: i8) {
    p.circle_stroke(center, r, Stroke::new(2.0, Color32::from_gray(160)));
    // Roll 0: bevel toward +y (up on screen); the glyph turns with the model's roll.
    let dir = Vec2::new(roll.sin() as f32, -(roll.cos() as f32));
    let col = if bevel > 0 { mode1() } else { mode2() };
    p.arrow(center - dir * r * 0.6, dir * r * 1.4, Stroke::new(4.0, col));
}

/// The speed bar's colour: green inside the safe band, amber within 1 % of a bound (where the
/// design check calls eq. 11 or 20 marginal: the small-angle form holds, tan θ* does not),
/// red outside.
pub fn speed_colour(speed: f64, lo: f64, hi: f64) -> Color32 {
    if (lo..=hi).contains(&speed) {
        good()
    } else if speed >= lo * 0.99 && speed <= hi * 1.01 {
        amber()
    } else {
        bad()
    }
}

fn gauge(ui: &mut egui::Ui, rect: Rect, model: &mut AppModel) {
    let resp = ui.interact(
        rect,
        ui.scope_id().with("speed_gauge"),
        egui::Sense::hover(),
    );
    if resp.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            model.set_speed = (model.set_speed + f64::from(scroll) * 0.01).clamp(0.0, MAX_SPEED);
        }
    }
    let p = ui.painter_at(rect.expand(20.0));
    let x = |v: f64| rect.left() + (v / MAX_SPEED).clamp(0.0, 1.0) as f32 * rect.width();
    p.rect_filled(rect, 3.0, Color32::from_gray(45));
    let band = model.design.speed_band();
    let snap_c = model.snapshot().controller;
    let speed = if snap_c.finished { 0.0 } else { snap_c.speed };
    let bar = match band {
        Some((lo, hi)) => {
            p.rect_filled(
                Rect::from_x_y_ranges(x(lo)..=x(hi), rect.y_range()),
                3.0,
                ui_color(palette::GOOD.with_alpha(0.6)),
            );
            speed_colour(speed, lo, hi)
        }
        None => {
            p.rect_filled(rect, 3.0, ui_color(palette::GOOD.with_alpha(0.45)));
            good()
        }
    };
    let set = x(model.set_speed);
    p.line_segment(
        [
            Pos2::new(set, rect.top() - 4.0),
            Pos2::new(set, rect.bottom() + 4.0),
        ],
        Stroke::new(2.0, Color32::WHITE),
    );
    let now = Rect::from_x_y_ranges(rect.left()..=x(speed), rect.shrink(5.0).y_range());
    p.rect_filled(now, 2.0, if speed == 0.0 { good() } else { bar });
    let label = match band {
        Some((lo, hi)) => format!(
            "speed {speed:.1} mm/s (set {:.1}) · safe band {lo:.2}–{hi:.2} mm/s (eq. 11, 20)",
            model.set_speed
        ),
        None => format!(
            "speed {speed:.1} mm/s (set {:.1}) · depth-based surface: no speed limit from eq. 11/20",
            model.set_speed
        ),
    };
    p.text(
        rect.center_top() - Vec2::new(0.0, 4.0),
        Align2::CENTER_BOTTOM,
        label,
        FontId::proportional(14.0),
        Color32::WHITE,
    );
    for v in [0.0, 2.0, 4.0, 6.0, 8.0, 10.0] {
        p.text(
            Pos2::new(x(v), rect.bottom() + 2.0),
            Align2::CENTER_TOP,
            format!("{v:.0}"),
            FontId::proportional(11.0),
            Color32::from_gray(170),
        );
    }
}

/// Draw the overlay on the viewport `rect` and the speed gauge in `strip` (left of the view
/// toolbar).
/// The guidance overlay on the 3D view, and the speed gauge in the strip under it.
#[derive(Debug)]
pub struct GuidanceOverlay {
    /// Where the 3D view is (set by the shell each frame before [`View::ui`]).
    pub view: Rect,
    /// The strip under the view.
    pub strip: Rect,
    /// Reaction time of the last confirmed advice, s.
    last_reaction: Option<f64>,
    /// Confirmed advices seen so far (a reset empties the list).
    reactions_seen: usize,
}

impl Default for GuidanceOverlay {
    fn default() -> Self {
        Self {
            view: Rect::NOTHING,
            strip: Rect::NOTHING,
            last_reaction: None,
            reactions_seen: 0,
        }
    }
}

impl View for GuidanceOverlay {
    fn ui(&mut self, ui: &mut egui::Ui, model: &mut AppModel, _frame: &FrameInfo<'_>) {
        let reactions = &model.live().reaction_times;
        if reactions.len() > self.reactions_seen {
            self.last_reaction = reactions.last().copied();
        }
        self.reactions_seen = reactions.len();
        show(ui, self.view, self.strip, model, self.last_reaction);
    }
}

fn show(
    ui: &mut egui::Ui,
    rect: Rect,
    strip: Rect,
    model: &mut AppModel,
    last_reaction: Option<f64>,
) {
    if rect.width() < 200.0 || rect.height() < 150.0 {
        return;
    }
    let snap = model.snapshot();
    let c = snap.controller;
    let advice = c.advice_pending && model.authority() != Authority::Automatic;
    let cue = flip_cue(&snap, advice);
    let target_z = snap.scene.target.z;
    let depth = snap.depth;
    let tip_roll = snap.tip.roll;
    let base_roll = snap.tip.base_roll;
    let tip_bevel = snap.tip.bevel;
    let target_shift = snap.target - snap.scene.target;
    let r = snap.scene.target_radius;
    let warn = warnings(model);
    let panel = Rect::from_min_size(rect.min + Vec2::new(10.0, 10.0), Vec2::new(300.0, 250.0));
    let mut child = ui.new_child(egui::UiBuilder::new().max_rect(panel));
    egui::Frame::new()
        .fill(ui_color(palette::OVERLAY_BOX))
        .corner_radius(6.0)
        .inner_margin(10.0)
        .show(&mut child, |ui| {
            ui.set_width(280.0);
            ui.label(
                RichText::new(format!("depth {depth:5.1} / {target_z:.0} mm"))
                    .size(22.0)
                    .strong()
                    .color(Color32::WHITE),
            );
            ui.label(
                RichText::new(format!("to target {:5.1} mm", (target_z - depth).max(0.0)))
                    .size(16.0),
            );
            // On a linked rig there is no truth: the headline is the measured error.
            let (headline, word) = match c.error_true {
                Some(e) => (Some(e), "error"),
                None => (c.error_measured, "measured error"),
            };
            let ecol = match headline.map(f64::abs) {
                Some(a) if a <= r => good(),
                Some(a) if a <= 2.0 * r => amber(),
                Some(_) => bad(),
                None => Color32::GRAY,
            };
            ui.label(
                RichText::new(match headline {
                    Some(e) => format!("{word} {e:+.2} mm"),
                    None => format!("{word} —"),
                })
                .size(20.0)
                .color(ecol)
                .strong(),
            );
            if let (Some(m), Some(_)) = (c.error_measured, c.error_true) {
                ui.label(format!("measured {m:+.2} mm"));
            }
            match c.predicted_final_error {
                Some(p) => {
                    let pcol = if p.abs() <= r { good() } else { amber() };
                    ui.label(
                        RichText::new(format!("at target if bevel kept: {p:+.2} mm"))
                            .size(15.0)
                            .color(pcol),
                    );
                }
                None => {
                    ui.label("at target if bevel kept: —");
                }
            }
            ui.label(RichText::new(format!("flips {} / {}", c.flips, c.budget)).size(15.0));
            if target_shift.length() > 1e-3 {
                ui.label(
                    RichText::new(format!(
                        "target moved by the tissue: y {:+.2} mm, x {:+.2} mm; the tip is {:+.2} mm from it",
                        target_shift.y,
                        target_shift.x,
                        snap.tip.position.y - snap.target.y
                    ))
                    .color(amber()),
                );
            }
            if let Some(rt) = last_reaction {
                ui.small(format!("last reaction time {rt:.2} s"));
            }
        });
    // Bevel glyph and flip cue to the right of the panel.
    let p = ui.painter_at(rect);
    let gc = Pos2::new(panel.right() + 50.0, panel.top() + 50.0);
    let lag = base_roll - tip_roll;
    bevel_glyph(&p, gc, 30.0, tip_roll, tip_bevel);
    if lag.abs() > 1e-4 {
        // The motor's roll, thin, over the tip's: the shaft's torsion holds the tip back.
        let dir = Vec2::new(base_roll.sin() as f32, -(base_roll.cos() as f32));
        p.arrow(
            gc - dir * 30.0 * 0.6,
            dir * 30.0 * 1.4,
            Stroke::new(2.0, ui_color(palette::BASE_ROLL)),
        );
    }
    p.text(
        gc + Vec2::new(0.0, 40.0),
        Align2::CENTER_TOP,
        if tip_bevel > 0 {
            "bevel +y (mode 1)"
        } else {
            "bevel −y (mode 2)"
        },
        FontId::proportional(13.0),
        Color32::WHITE,
    );
    if lag.abs() > 1e-4 {
        p.text(
            gc + Vec2::new(0.0, 58.0),
            Align2::CENTER_TOP,
            format!("tip lags the base (thin) by {:.1}°", lag.abs().to_degrees()),
            FontId::proportional(12.0),
            amber(),
        );
    }
    let blink = (ui.input(|i| i.time) * 3.0).fract() < 0.6;
    let (text, col) = match cue {
        FlipCue::Flipping(f) => (format!("FLIPPING {:.0} %", 100.0 * f), amber()),
        FlipCue::Advised if model.authority() == Authority::Advisory => (
            "FLIP — press F".to_string(),
            if blink { bad() } else { amber() },
        ),
        FlipCue::Advised => ("controller advises: FLIP (F)".to_string(), amber()),
        FlipCue::Coming => ("flip coming".to_string(), amber()),
        FlipCue::None => (String::new(), Color32::WHITE),
    };
    if !text.is_empty() {
        p.text(
            Pos2::new(rect.center().x + 60.0, rect.top() + 16.0),
            Align2::CENTER_TOP,
            text,
            FontId::proportional(30.0),
            col,
        );
    }
    for (i, w) in warn.iter().enumerate() {
        p.text(
            Pos2::new(rect.right() - 12.0, rect.top() + 14.0 + 20.0 * i as f32),
            Align2::RIGHT_TOP,
            format!("! {w}"),
            FontId::proportional(15.0),
            amber(),
        );
    }
    link_state(&p, rect, model);
    let room = strip.width() - 40.0 - crate::app::viewport::TOOLBAR_WIDTH;
    let g = Rect::from_min_size(
        Pos2::new(strip.left() + 20.0, strip.top() + 28.0),
        Vec2::new(room.clamp(160.0, 520.0), 16.0),
    );
    gauge(ui, g, model);
}

/// The link at a glance (bottom-left of the view) and, while the guard holds the needle, a
/// banner across the view that no one can miss.
fn link_state(p: &egui::Painter, rect: Rect, model: &AppModel) {
    if !model.is_linked() {
        return;
    }
    let Some(st) = model.link_status() else {
        banner(p, rect, "LINK: connecting…", amber());
        return;
    };
    let up = st.connections.iter().all(|c| c.connected);
    let corrupt: u64 = st.connections.iter().map(|c| c.counts.corrupt()).sum();
    let age = st
        .sample_age
        .map_or("no sample yet".into(), |a| format!("age {:.0} ms", a * 1e3));
    let text = format!(
        "LINK {} · tracker {:.1} Hz, {age} · {} dropped, {corrupt} corrupt · sent {:.2} mm/s",
        if up { "connected" } else { "DOWN" },
        st.sample_rate,
        st.dropped,
        st.speed_sent
    );
    let galley = p.layout_no_wrap(
        text,
        FontId::monospace(13.0),
        if up { good() } else { bad() },
    );
    let at = Pos2::new(rect.left() + 10.0, rect.bottom() - 40.0 - galley.size().y);
    p.rect_filled(
        Rect::from_min_size(at, galley.size()).expand(4.0),
        3.0,
        ui_color(palette::OVERLAY_BOX),
    );
    p.galley(at, galley, Color32::WHITE);
    if let Some(alarm) = st.alarm {
        let resume = if alarm.latches() {
            " — release and press insert again to resume"
        } else {
            ""
        };
        banner(
            p,
            rect,
            &format!("STOPPED: {}{resume}", alarm.message()),
            bad(),
        );
    } else if st.waiting {
        banner(
            p,
            rect,
            "LINK: waiting for the robot's first state report",
            amber(),
        );
    }
}

fn banner(p: &egui::Painter, rect: Rect, text: &str, col: Color32) {
    let band = Rect::from_min_size(
        Pos2::new(rect.left(), rect.center().y - 28.0),
        Vec2::new(rect.width(), 56.0),
    );
    p.rect_filled(band, 0.0, ui_color(palette::ALARM_BACKGROUND));
    p.rect_stroke(band, 0.0, Stroke::new(3.0, col), egui::StrokeKind::Inside);
    p.text(
        band.center(),
        Align2::CENTER_CENTER,
        text,
        FontId::proportional(24.0),
        col,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_speed_bar_is_green_inside_amber_at_a_marginal_bound_red_outside() {
        assert_eq!(speed_colour(3.0, 2.0006, 66.7), good());
        assert_eq!(speed_colour(2.0, 2.0006, 66.7), amber());
        assert_eq!(speed_colour(1.5, 2.0006, 66.7), bad());
        assert_eq!(speed_colour(70.0, 2.0006, 66.7), bad());
    }
}
