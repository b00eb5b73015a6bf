//! The help overlay (F1 or ?): every key and gamepad control.

use eframe::egui;

use crate::app::model::AppModel;

use super::{FrameInfo, View};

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
    ("R", "reset: a new session (and recording folder)"),
    ("F1 or ?", "this help"),
    ("drag / right-drag / wheel", "viewport: orbit / pan / zoom"),
    (
        "Ctrl + drag",
        "move the target (across) or an obstacle; the plan follows (simulated runs)",
    ),
    (
        "Ctrl + click / right-click",
        "place a 2 mm sphere obstacle / take an obstacle away",
    ),
    (
        "gamepad RT",
        "analog speed pedal (fraction of the set speed)",
    ),
    ("gamepad A (South)", "flip / confirm"),
    ("gamepad Start", "pause / resume"),
];

/// The help window (keys and controls).
#[derive(Debug, Default)]
pub struct HelpWindow {
    /// Shown.
    pub open: bool,
}

impl HelpWindow {
    /// Open it if closed, close it if open.
    pub fn toggle(&mut self) {
        self.open = !self.open;
    }
}

impl View for HelpWindow {
    fn ui(&mut self, ui: &mut egui::Ui, _model: &mut AppModel, frame: &FrameInfo<'_>) {
        if self.open {
            keys_window(ui.ctx(), &mut self.open, frame.gamepad);
        }
    }
}

fn keys_window(ctx: &egui::Context, open: &mut bool, gamepad: &str) {
    egui::Window::new("Keys and controls").collapsible(false).resizable(false).open(open).show(ctx, |ui| {
        egui::Grid::new("keys").striped(true).show(ui, |ui| {
            for (k, what) in KEYS {
                ui.strong(*k);
                ui.label(*what);
                ui.end_row();
            }
        });
        ui.separator();
        ui.label(gamepad);
        ui.label("Every session is recorded (scenario, ticks.csv, events.jsonl, inputs.csv, summary.json).");
    });
}
