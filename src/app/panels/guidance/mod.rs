//! The guidance overlay on the viewport, readable at a glance: depth and distance to target,
//! the error now and predicted at the target if the bevel is kept, the FLIP cue, the bevel
//! glyph (animated with the model's roll during a flip), flips used / budget, the speed gauge
//! coloured by the safe-speed band, and warnings. On a linked rig, while the speed guard holds
//! the needle (an alarm in force), nothing derived from the tracked data is shown as if it were
//! current: the prediction and the flip cue say they are withheld, the measured error says how
//! old it is, the link line and the banner take the alarm colour. What it says is decided in
//! `decide.rs` (pure functions, tested without a window); this file draws it.

use eframe::egui::{
    self, Align, Align2, Color32, FontId, Pos2, Rect, RichText, Stroke, Vec2, text::LayoutJob,
};

use crate::app::model::{AppModel, MAX_SPEED};
use crate::events::Alarm;
use crate::scene::SceneSnapshot;
use crate::steering::Authority;

mod decide;

pub use decide::*;

use super::{FrameInfo, View, amber, bad, good, mode1, mode2, ui_color};
use crate::palette;

fn bevel_glyph(p: &egui::Painter, center: Pos2, r: f32, roll: f64, bevel: i8) {
    p.circle_stroke(center, r, Stroke::new(2.0, Color32::from_gray(160)));
    // Roll 0: bevel toward +y (up on screen); the glyph turns with the model's roll.
    let dir = Vec2::new(roll.sin() as f32, -(roll.cos() as f32));
    let col = if bevel > 0 { mode1() } else { mode2() };
    p.arrow(center - dir * r * 0.6, dir * r * 1.4, Stroke::new(4.0, col));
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
            model.teleop.set_speed =
                (model.teleop.set_speed + f64::from(scroll) * 0.01).clamp(0.0, MAX_SPEED);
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
    let set = x(model.teleop.set_speed);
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
            model.teleop.set_speed
        ),
        None => format!(
            "speed {speed:.1} mm/s (set {:.1}) · depth-based surface: no speed limit from eq. 11/20",
            model.teleop.set_speed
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
        let reactions = &model.live().views().reaction_times;
        if reactions.len() > self.reactions_seen {
            self.last_reaction = reactions.last().copied();
        }
        self.reactions_seen = reactions.len();
        show(ui, self.view, self.strip, model, self.last_reaction);
    }
}

/// What the guidance says, decided from the model before anything is drawn.
struct Guidance {
    /// The alarm in force.
    alarm: Option<Alarm>,
    /// The alarm whose data the guidance would be drawn from (not the obstacle's hold: there
    /// the data is fresh, and a flip may be what clears the way).
    withheld: Option<Alarm>,
    /// The data the alarm is about is back (the alarm waits for the clinician).
    back: bool,
    /// How old the newest tracker sample is, while it is stale: the measured error is the last
    /// one, not the tip's now.
    tracker_age: Option<f64>,
    /// The flip cue.
    cue: FlipCue,
    /// The warnings on the right.
    warnings: Vec<String>,
}

impl Guidance {
    fn of(model: &AppModel, snap: &SceneSnapshot<'_>) -> Self {
        let advice = snap.controller.advice_pending && model.authority() != Authority::Automatic;
        let alarm = alarm_in_force(model);
        let sample_age = model.link_status().and_then(|s| s.sample_age);
        let stale_after = model.link_spec().stale_after;
        let back = alarm.is_some_and(|a| data_back(a, sample_age, stale_after));
        Self {
            alarm,
            withheld: alarm.filter(|a| a.withholds_guidance()),
            back,
            tracker_age: sample_age.filter(|_| alarm == Some(Alarm::TrackerStale) && !back),
            cue: flip_cue(snap, advice),
            warnings: warnings(model),
        }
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
    let g = Guidance::of(model, &snap);
    let panel = Rect::from_min_size(rect.min + Vec2::new(10.0, 10.0), Vec2::new(300.0, 250.0));
    let mut child = ui.new_child(egui::UiBuilder::new().max_rect(panel));
    egui::Frame::new()
        .fill(ui_color(palette::OVERLAY_BOX))
        .corner_radius(6.0)
        .inner_margin(10.0)
        .show(&mut child, |ui| readout(ui, &snap, &g, last_reaction));
    let p = ui.painter_at(rect);
    bevel_beside(&p, panel, &snap);
    let c = &snap.controller;
    let (withheld, cue) = (g.withheld, g.cue);
    let blink = (ui.input(|i| i.time) * 3.0).fract() < 0.6;
    let (text, col) = match (cue, withheld) {
        // A rotation under way is the robot's state: shown while the robot's data is fresh.
        (FlipCue::Flipping(f), Some(a)) if robot_data_fresh(a) => {
            (format!("FLIPPING {:.0} %", 100.0 * f), amber())
        }
        // Withheld (said in the readout box): no cue from the data before the alarm.
        (_, Some(_)) => (String::new(), Color32::WHITE),
        (cue, None) => cue_text(cue, model.authority(), blink, c.advised_roll),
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
    for (i, w) in g.warnings.iter().enumerate() {
        p.text(
            Pos2::new(rect.right() - 12.0, rect.top() + 14.0 + 20.0 * i as f32),
            Align2::RIGHT_TOP,
            format!("! {w}"),
            FontId::proportional(15.0),
            amber(),
        );
    }
    link_state(&p, rect, model);
    if !model.is_linked()
        && let Some(a) = g.alarm
    {
        let (headline, resume) = alarm_banner_text(a, model.teleop.autopilot, false);
        banner(&p, rect, &headline, resume.as_deref(), bad());
    }
    let room = strip.width() - 40.0 - crate::app::view::viewport::TOOLBAR_WIDTH;
    let g = Rect::from_min_size(
        Pos2::new(strip.left() + 20.0, strip.top() + 28.0),
        Vec2::new(room.clamp(160.0, 520.0), 16.0),
    );
    gauge(ui, g, model);
}

/// The readout box: depth, the error (measured, 3D, off the plan), the plan's refusal and
/// clearance, the arrival predictions (or why they are withheld), the flips, a target the
/// tissue moved and the last reaction time.
fn readout(ui: &mut egui::Ui, snap: &SceneSnapshot<'_>, g: &Guidance, last_reaction: Option<f64>) {
    let c = &snap.controller;
    let (depth, target_z, r) = (snap.depth, snap.scene.target.z, snap.scene.target_radius);
    let (tracker_age, withheld, back) = (g.tracker_age, g.withheld, g.back);
    let target_shift = snap.target - snap.scene.target;
    ui.set_width(280.0);
    ui.label(
        RichText::new(format!("depth {depth:5.1} / {target_z:.0} mm"))
            .size(22.0)
            .strong()
            .color(Color32::WHITE),
    );
    ui.label(RichText::new(format!("to target {:5.1} mm", (target_z - depth).max(0.0))).size(16.0));
    // On a linked rig there is no truth: the headline is the measured error.
    let (headline, word) = match c.error_true {
        Some(e) => (Some(e), "error"),
        None => (c.error_measured, "measured error"),
    };
    let ecol = match headline.map(f64::abs) {
        _ if tracker_age.is_some() => Color32::GRAY,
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
    if let Some(age) = tracker_age {
        ui.label(
            RichText::new(format!("last measured {age:.1} s ago"))
                .size(15.0)
                .color(bad()),
        );
    }
    if let (Some(m), Some(_)) = (c.error_measured, c.error_true) {
        ui.label(format!("measured {m:+.2} mm"));
    }
    // A 3D controller: the error has two axes; the headline is y's.
    if let Some(t) = &c.transverse {
        let [ex, ey] = t.error;
        ui.label(
            RichText::new(format!(
                "3D error {:.2} mm (x {ex:+.2}, y {ey:+.2})",
                ex.hypot(ey)
            ))
            .size(15.0),
        );
    }
    // Among obstacles the controller follows the plan: how far off it the tip is.
    if let Some(want) = snap.plan.and_then(|p| p.desired(depth)) {
        let off = snap.tip.position.y - want.y;
        let col = if off.abs() <= r { good() } else { amber() };
        ui.label(
            RichText::new(format!("off the plan {off:+.2} mm"))
                .size(15.0)
                .color(col),
        );
    }
    if let Some(refusal) = c.clearance.as_ref().and_then(|cl| cl.refusal.as_ref()) {
        refusal_lines(ui, refusal);
    }
    if let Some(cl) = &c.clearance {
        clearance_line(ui, cl, snap.scene);
    }
    arrival_lines(ui, c, withheld, back, r);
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
}

/// What the tip lands at if the bevel is kept (and after a rotation now, for the arrival law),
/// or why that is withheld under `withheld`.
fn arrival_lines(
    ui: &mut egui::Ui,
    c: &crate::scene::ControllerView,
    withheld: Option<Alarm>,
    back: bool,
    r: f64,
) {
    match (withheld, c.predicted_final_error) {
        // The estimate behind it is from before the alarm: not shown as current.
        (Some(a), _) => {
            ui.label(
                RichText::new(prediction_withheld(a, back))
                    .size(15.0)
                    .color(bad()),
            );
            // Where the flip cue would be it could collide with the warnings: here, with
            // the other withheld line.
            ui.label(
                RichText::new(flip_cue_withheld(a, back))
                    .size(15.0)
                    .color(bad()),
            );
        }
        (None, Some(p)) => {
            // In 3D the kept bevel's landing point is off both axes; the arrival law
            // predicts it (and after a rotation now) itself.
            let landing = match c.arrival {
                Some(a) if c.transverse.is_some() => Some([a.kept.x, a.kept.y]),
                _ => c.transverse.and_then(|t| t.predicted_landing),
            };
            let (off, text) = match landing {
                Some([lx, ly]) => (
                    lx.hypot(ly),
                    format!(
                        "at target if bevel kept: {:.2} mm off (x {lx:+.2}, y {ly:+.2})",
                        lx.hypot(ly)
                    ),
                ),
                None => (p.abs(), format!("at target if bevel kept: {p:+.2} mm")),
            };
            let pcol = if off <= r { good() } else { amber() };
            ui.label(RichText::new(text).size(15.0).color(pcol));
            if let Some(a) = c.arrival.filter(|a| a.rotation != 0.0 && a.to_go > 0.0) {
                ui.label(RichText::new(arrival_after_rotation(&a)).size(15.0))
                    .on_hover_text(
                        "The arrival law rotates when waiting longer would leave the \
                         target out of the rotation's reach: the rotated arrival then \
                         lands on it (docs/arrival.md).",
                    );
            }
        }
        (None, None) => {
            ui.label("at target if bevel kept: —");
        }
    }
}

/// The bevel glyph to the right of the panel, the motor's roll over it when the shaft's
/// torsion holds the tip back, and what the bevel is.
fn bevel_beside(p: &egui::Painter, panel: Rect, snap: &SceneSnapshot<'_>) {
    let (tip_roll, base_roll, tip_bevel) = (snap.tip.roll, snap.tip.base_roll, snap.tip.bevel);
    let gc = Pos2::new(panel.right() + 50.0, panel.top() + 50.0);
    let lag = base_roll - tip_roll;
    bevel_glyph(p, gc, 30.0, tip_roll, tip_bevel);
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
}

/// The link at a glance (bottom-left of the view) and, while the guard holds the needle, a
/// banner across the view that no one can miss.
fn link_state(p: &egui::Painter, rect: Rect, model: &AppModel) {
    if model.replay().is_some() {
        if let Some(alarm) = alarm_in_force(model) {
            let headline = format!("STOPPED: {}", alarm.message());
            let detail = "replay: the live session was stopped here";
            banner(p, rect, &headline, Some(detail), bad());
        }
        return;
    }
    if !model.is_linked() {
        return;
    }
    let Some(st) = model.link_status() else {
        banner(p, rect, "LINK: connecting…", None, amber());
        return;
    };
    let up = st.connections.iter().all(|c| c.connected);
    let corrupt: u64 = st.connections.iter().map(|c| c.counts.corrupt()).sum();
    let age = st
        .sample_age
        .map_or("no sample yet".into(), |a| format!("age {:.0} ms", a * 1e3));
    let stale_after = model.link_spec().stale_after;
    let back = st
        .alarm
        .is_some_and(|a| data_back(a, st.sample_age, stale_after));
    let stopped = st.alarm.map_or(String::new(), |a| {
        format!(" · STOPPED ({})", withheld_reason(a, back))
    });
    let text = format!(
        "LINK {}{stopped} · tracker {:.1} Hz, {age} · {} dropped, {corrupt} corrupt · sent {:.2} mm/s",
        if up { "connected" } else { "DOWN" },
        st.sample_rate,
        st.dropped,
        st.speed_sent
    );
    let galley = p.layout(
        text,
        FontId::monospace(13.0),
        link_line_colour(up, st.alarm, st.waiting),
        (rect.width() - 28.0).max(100.0),
    );
    let at = Pos2::new(rect.left() + 10.0, rect.bottom() - 40.0 - galley.size().y);
    p.rect_filled(
        Rect::from_min_size(at, galley.size()).expand(4.0),
        3.0,
        ui_color(palette::OVERLAY_BOX),
    );
    p.galley(at, galley, Color32::WHITE);
    if let Some(alarm) = st.alarm {
        let (headline, resume) = alarm_banner_text(alarm, model.teleop.autopilot, back);
        banner(p, rect, &headline, resume.as_deref(), bad());
    } else if st.waiting {
        banner(
            p,
            rect,
            "LINK: waiting for the robot's first state report",
            None,
            amber(),
        );
    }
}

/// The planner's refusal in the readout: what the controller does without a new plan, and
/// (smaller, under it) the scenario key to change; the hover says what that means.
fn refusal_lines(ui: &mut egui::Ui, refusal: &crate::scene::RefusalView) {
    let (line, hover) = if refusal.kept {
        (
            format!("no new plan ({}): the last one is kept", refusal.kind),
            "No plan within the needle's curvature bound reaches the target from where the tip \
             is; the controller follows the plan it had. The guard still stops the needle before \
             any margin.",
        )
    } else {
        (
            format!(
                "no plan ({}): steering straight at the target",
                refusal.kind
            ),
            "The planner found no way around the obstacles; the controller steers straight at \
             the target. The guard still stops the needle before any margin.",
        )
    };
    ui.label(RichText::new(line).size(15.0).color(amber()))
        .on_hover_text(hover);
    if !refusal.remedy.is_empty() {
        ui.label(
            RichText::new(format!("to plan: {}", refusal.remedy))
                .size(12.0)
                .color(amber()),
        );
    }
}

/// The obstacles' line of the readout: the tip's clearance to the nearest margin (the path
/// ahead's on a linked rig, where there is no truth), and the path ahead's when it is nearer,
/// amber within 1 mm, the alarm colour inside a margin or while the guard holds the needle.
fn clearance_line(
    ui: &mut egui::Ui,
    c: &crate::scene::ClearanceView,
    scene: &crate::scene::SceneStatic,
) {
    let Some(headline) = c.headline() else {
        return;
    };
    let name = c
        .obstacle
        .and_then(|i| scene.obstacles.get(i))
        .map_or("an obstacle", |o| o.name.as_str());
    let least = c.ahead.map_or(headline, |a| a.min(headline));
    let col = if c.held || least < 0.0 {
        bad()
    } else if least < 1.0 {
        amber()
    } else {
        good()
    };
    let mut text = match c.tip {
        Some(t) => format!("clearance {t:.2} mm ({name})"),
        None => format!("clearance ahead {headline:.2} mm ({name})"),
    };
    if let (Some(_), Some(a)) = (c.tip, c.ahead)
        && a < headline
    {
        text += &format!(", ahead {a:.2}");
    }
    if c.held {
        text += ": held";
    }
    ui.label(RichText::new(text).size(15.0).color(col).strong());
}

/// A band across the middle of the view: `headline` in large type and `detail` under it, both
/// centred and wrapped to the view's width, so neither end is ever cut off.
fn banner(p: &egui::Painter, rect: Rect, headline: &str, detail: Option<&str>, col: Color32) {
    const PAD: Vec2 = Vec2::new(16.0, 10.0);
    let mut job = LayoutJob::default();
    job.append(
        headline,
        0.0,
        egui::TextFormat::simple(FontId::proportional(24.0), col),
    );
    if let Some(d) = detail {
        job.append(
            &format!("\n{d}"),
            0.0,
            egui::TextFormat::simple(FontId::proportional(18.0), Color32::WHITE),
        );
    }
    job.wrap.max_width = (rect.width() - 2.0 * PAD.x).max(50.0);
    job.halign = Align::Center;
    let galley = p.layout_job(job);
    let h = galley.size().y + 2.0 * PAD.y;
    let band = Rect::from_min_size(
        Pos2::new(rect.left(), rect.center().y - h * 0.5),
        Vec2::new(rect.width(), h),
    );
    p.rect_filled(band, 0.0, ui_color(palette::ALARM_BACKGROUND));
    p.rect_stroke(band, 0.0, Stroke::new(3.0, col), egui::StrokeKind::Inside);
    // A centred job's rows are laid out about x = 0: its position is the centre of its top.
    p.galley(Pos2::new(band.center().x, band.top() + PAD.y), galley, col);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hold_before_an_obstacle_says_how_to_go_on_and_keeps_the_guidance() {
        let (headline, resume) = alarm_banner_text(Alarm::ObstacleAhead, true, false);
        assert!(headline.starts_with("STOPPED: the path ahead enters an obstacle's margin"));
        assert!(resume.unwrap().contains("flip the bevel away (F)"));
        // The data is fresh: the prediction and the flip cue stay (a flip may clear the way);
        // a stale tracker's alarm withholds them.
        assert!(!Alarm::ObstacleAhead.withholds_guidance());
        assert!(Alarm::TrackerStale.withholds_guidance());
    }

    #[test]
    fn a_3d_controllers_advice_is_said_as_a_roll_angle() {
        let (text, _) = cue_text(FlipCue::Advised, Authority::Advisory, false, Some(1.0));
        assert_eq!(text, "ROLL +57° — press F");
        let (text, _) = cue_text(FlipCue::Advised, Authority::Manual, false, Some(-0.5));
        assert_eq!(text, "controller advises: ROLL -29° (F)");
        let (text, _) = cue_text(FlipCue::Advised, Authority::Advisory, false, None);
        assert_eq!(text, "FLIP — press F");
    }

    #[test]
    fn the_speed_bar_is_green_inside_amber_at_a_marginal_bound_red_outside() {
        assert_eq!(speed_colour(3.0, 2.0006, 66.7), good());
        assert_eq!(speed_colour(2.0, 2.0006, 66.7), amber());
        assert_eq!(speed_colour(1.5, 2.0006, 66.7), bad());
        assert_eq!(speed_colour(70.0, 2.0006, 66.7), bad());
    }

    #[test]
    fn the_resume_instruction_names_the_insert_key_in_either_mode() {
        let auto = resume_instruction(Alarm::TrackerStale, true, false).unwrap();
        assert!(
            auto.contains("autopilot") && auto.contains("press insert (Up/W)"),
            "{auto}"
        );
        let manual = resume_instruction(Alarm::TrackerStale, false, false).unwrap();
        assert!(manual.contains("release and press insert"), "{manual}");
        let back = resume_instruction(Alarm::TrackerStale, true, true).unwrap();
        assert!(back.starts_with("the tracker is back"), "{back}");
        assert_eq!(resume_instruction(Alarm::PastTarget, true, false), None);
        let (headline, _) = alarm_banner_text(Alarm::RobotStale, false, false);
        assert!(headline.starts_with("STOPPED: robot state stale"));
        assert!(data_back(Alarm::TrackerStale, Some(0.1), 0.25));
        assert!(!data_back(Alarm::TrackerStale, Some(3.0), 0.25));
        assert!(!data_back(Alarm::RobotStale, Some(0.1), 0.25));
        assert_eq!(withheld_reason(Alarm::TrackerStale, false), "data stale");
        assert_eq!(withheld_reason(Alarm::TrackerStale, true), "not resumed");
    }

    #[test]
    fn the_link_line_takes_the_alarm_colour() {
        assert_eq!(link_line_colour(true, None, false), good());
        assert_eq!(link_line_colour(true, None, true), amber());
        assert_eq!(
            link_line_colour(true, Some(Alarm::TrackerStale), false),
            bad()
        );
        assert_eq!(link_line_colour(false, None, false), bad());
    }
}
