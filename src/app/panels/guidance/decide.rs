//! What the guidance overlay says, decided apart from how it is drawn: the flip cue, the alarm
//! in force and whether the tracked data is back, what is withheld while the guard holds the
//! needle and why, the banner's and the resume instruction's words, the warnings, the colours
//! of the speed gauge and the link line. Pure functions of the model and the snapshot, tested
//! without a window.

use eframe::egui::Color32;

use crate::app::model::AppModel;
use crate::events::Alarm;
use crate::scene::SceneSnapshot;
use crate::steering::Authority;

use super::super::{amber, bad, good};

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

/// The alarm in force on the run the view shows: a linked run's guard (the live one, or a
/// linked run's replay at the slider's instant), or in a simulation the hold before an
/// obstacle that the snapshot reports. While a data alarm stands, the overlay withholds what it
/// would derive from the tracked data.
pub fn alarm_in_force(model: &AppModel) -> Option<Alarm> {
    if let Some(linked) = model.replay().and_then(|r| r.linked()) {
        // A linked run's replay: the alarm the live run had at the slider's instant.
        return linked.run().alarm();
    }
    if model.is_linked() && model.replay().is_none() {
        return model.link_status().and_then(|s| s.alarm);
    }
    model
        .snapshot()
        .controller
        .clearance
        .filter(|c| c.held)
        .map(|_| Alarm::ObstacleAhead)
}

/// True when the data whose loss raised `alarm` is fresh again while the alarm still latches
/// (it clears only on a new press): so far only a tracker back after a stale spell, judged by
/// the newest sample's age against `stale_after` (s).
pub fn data_back(alarm: Alarm, sample_age: Option<f64>, stale_after: f64) -> bool {
    alarm == Alarm::TrackerStale && sample_age.is_some_and(|a| a <= stale_after)
}

/// Why the prediction and the flip cue are withheld during `alarm`, in a few words (`back`: the
/// data is fresh again, the alarm waits for a press; see [`data_back`]).
pub fn withheld_reason(alarm: Alarm, back: bool) -> &'static str {
    match alarm {
        _ if back => "not resumed",
        Alarm::TrackerStale | Alarm::RobotStale => "data stale",
        Alarm::RobotDisconnected => "robot not connected",
        Alarm::NoTrackerPastPreInsertion => "no tracker data",
        Alarm::PastTarget => "needle past the target",
        Alarm::ObstacleAhead => "obstacle ahead",
    }
}

/// The arrival law's other prediction: where a rotation now would land the tip.
pub(super) fn arrival_after_rotation(a: &crate::steering::ArrivalPrediction) -> String {
    let what = if (a.rotation.abs() - std::f64::consts::PI).abs() < 1e-6 {
        "a flip".to_string()
    } else {
        format!("a roll of {:+.0}°", a.rotation.to_degrees())
    };
    format!(
        "after {what} now: {:.2} mm off (x {:+.2}, y {:+.2}), κ {:.4} 1/mm",
        a.rotated.length(),
        a.rotated.x,
        a.rotated.y,
        a.kappa
    )
}

/// The line shown instead of the prediction at the target during `alarm`.
pub fn prediction_withheld(alarm: Alarm, back: bool) -> String {
    format!("prediction withheld: {}", withheld_reason(alarm, back))
}

/// The line shown instead of the flip cue during `alarm`.
pub fn flip_cue_withheld(alarm: Alarm, back: bool) -> String {
    format!("flip advice withheld: {}", withheld_reason(alarm, back))
}

/// How the clinician resumes after `alarm` (None for an alarm that does not latch). The app's
/// guard clears a latched alarm only on a new press of the insert control with fresh data
/// (`Resume::OnPress`; a press while the data is still stale is not kept). The autopilot does
/// not press, so with the autopilot on the instruction names the key that does; one press
/// resumes the autopilot's schedule. `back`: the data is fresh again ([`data_back`]).
pub fn resume_instruction(alarm: Alarm, autopilot: bool, back: bool) -> Option<String> {
    if alarm == Alarm::ObstacleAhead {
        return Some(
            "flip the bevel away (F) or move the target: the needle goes on once the path ahead \
             is clear or a new plan avoids the obstacle"
                .into(),
        );
    }
    if !alarm.latches() {
        return None;
    }
    if back {
        return Some(if autopilot {
            "the tracker is back: press insert (Up/W) to resume the autopilot".into()
        } else {
            "the tracker is back: release and press insert (Up/W) again to resume".into()
        });
    }
    let when = match alarm {
        Alarm::TrackerStale => "the tracker is back",
        Alarm::RobotStale => "the robot reports again",
        _ => "the robot is connected again",
    };
    Some(if autopilot {
        format!("to resume the autopilot, press insert (Up/W) once {when}")
    } else {
        format!("to resume, release and press insert (Up/W) again once {when}")
    })
}

/// The alarm banner's two lines: what stopped, and how to resume in the current mode.
pub fn alarm_banner_text(alarm: Alarm, autopilot: bool, back: bool) -> (String, Option<String>) {
    (
        format!("STOPPED: {}", alarm.message()),
        resume_instruction(alarm, autopilot, back),
    )
}

/// The warnings to show now.
pub fn warnings(model: &AppModel) -> Vec<String> {
    let snap = model.snapshot();
    let c = &snap.controller;
    let run = model.shown();
    let mut w = Vec::new();
    if c.theta_max > 0.0 && c.theta.abs() > 0.8 * c.theta_max {
        // θ comes from the tracked tip: with the tracker stale it is the last fresh value.
        let stale = alarm_in_force(model).is_some_and(|a| {
            a == Alarm::TrackerStale
                && !data_back(
                    a,
                    model.link_status().and_then(|s| s.sample_age),
                    model.link_spec().stale_after,
                )
        });
        let last = if stale { " (last fresh data)" } else { "" };
        w.push(format!(
            "|θ| = {:.2}° near θ* = {:.2}°{last}",
            c.theta.abs().to_degrees(),
            c.theta_max.to_degrees()
        ));
    }
    if run
        .views()
        .plots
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

/// True when `alarm` leaves the robot's own reports fresh (its roll: a rotation under way).
pub(super) fn robot_data_fresh(alarm: Alarm) -> bool {
    !matches!(alarm, Alarm::RobotStale | Alarm::RobotDisconnected)
}

/// The flip cue's text and colour with fresh data (`roll`: a 3D controller's advised roll,
/// rad, said as an angle instead of a flip).
pub(super) fn cue_text(
    cue: FlipCue,
    authority: Authority,
    blink: bool,
    roll: Option<f64>,
) -> (String, Color32) {
    let what = match roll {
        Some(a) => format!("ROLL {:+.0}°", a.to_degrees()),
        None => "FLIP".to_string(),
    };
    match cue {
        FlipCue::Flipping(f) => (format!("FLIPPING {:.0} %", 100.0 * f), amber()),
        FlipCue::Advised if authority == Authority::Advisory => (
            format!("{what} — press F"),
            if blink { bad() } else { amber() },
        ),
        FlipCue::Advised => (format!("controller advises: {what} (F)"), amber()),
        FlipCue::Coming => ("flip coming".to_string(), amber()),
        FlipCue::None => (String::new(), Color32::WHITE),
    }
}

/// The colour of the link line: the alarm colour while the link is down or the guard holds the
/// needle, amber while it waits for the robot's first report, green otherwise.
pub fn link_line_colour(up: bool, alarm: Option<Alarm>, waiting: bool) -> Color32 {
    if !up || alarm.is_some() {
        bad()
    } else if waiting {
        amber()
    } else {
        good()
    }
}
