//! The help overlay (F1 or ?): every key and gamepad control.

use eframe::egui;

use crate::app::gui::UiState;

const KEYS: &[(&str, &str)] = &[
    ("Up / W (hold)", "insert at the set speed; release stops"),
    (
        "mouse wheel on the gauge",
        "change the set speed (0–10 mm/s)",
    ),
    ("A", "autopilot on/off (the scenario's speed schedule)"),
    ("Space", "pause / resume"),
    (
        "F",
        "flip the bevel (confirm advice in advisory mode; manual mode)",
    ),
    ("R", "reset: a new session (and session folder)"),
    ("F1 or ?", "this help"),
    ("drag / right-drag / wheel", "viewport: orbit / pan / zoom"),
    (
        "gamepad RT",
        "analog speed pedal (fraction of the set speed)",
    ),
    ("gamepad A (South)", "flip / confirm"),
    ("gamepad Start", "pause / resume"),
];

/// Show the help window when open.
pub fn show(ctx: &egui::Context, state: &mut UiState) {
    if !state.help_open {
        return;
    }
    egui::Window::new("Keys and controls").collapsible(false).resizable(false).open(&mut state.help_open).show(ctx, |ui| {
        egui::Grid::new("keys").striped(true).show(ui, |ui| {
            for (k, what) in KEYS {
                ui.strong(*k);
                ui.label(*what);
                ui.end_row();
            }
        });
        ui.separator();
        ui.label(state.gamepad_status.as_str());
        ui.label("Every session is recorded (scenario, ticks.csv, events.jsonl, inputs.csv, summary.json).");
    });
}
