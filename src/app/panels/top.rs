//! The top bar: scenario picker, controller mode, autopilot/pause/reset, recording indicator,
//! frame time, help.

use eframe::egui::{self, RichText};

use crate::app::model::AppModel;
use crate::scenario;
use crate::steering::Authority;

use super::{FrameInfo, View, amber, bad, good};

/// The top bar's state: the scenario field, and whether "?" was pressed this frame.
#[derive(Debug, Default)]
pub struct TopBar {
    /// Text field: scenario file to open.
    scenario_text: String,
    /// Set when the help button was pressed (the shell toggles the help window).
    pub help_clicked: bool,
}

impl View for TopBar {
    fn ui(&mut self, ui: &mut egui::Ui, model: &mut AppModel, frame: &FrameInfo<'_>) {
        self.bar(ui, model, frame.work_ms);
    }
}

impl TopBar {
    fn bar(&mut self, ui: &mut egui::Ui, model: &mut AppModel, work_ms: f64) {
        egui::Panel::top("top_bar").show(ui, |ui| {
        ui.horizontal_wrapped(|ui| {
            ui.strong("needlesteer");
            ui.separator();
            let current = model.loaded().origin.clone();
            let mut pick: Option<String> = None;
            egui::ComboBox::from_id_salt("scenario_picker")
                .selected_text(current.trim_start_matches("bundled:").to_string())
                .width(190.0)
                .show_ui(ui, |ui| {
                    for name in scenario::bundled_names() {
                        if ui.selectable_label(current == format!("bundled:{name}"), name).clicked() {
                            pick = Some(name.to_string());
                        }
                    }
                });
            let edit = ui.add(egui::TextEdit::singleline(&mut self.scenario_text).hint_text("scenario.toml").desired_width(130.0));
            let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if (ui.button("Open").clicked() || enter) && !self.scenario_text.trim().is_empty() {
                pick = Some(self.scenario_text.trim().to_string());
            }
            if let Some(spec) = pick {
                model.load_scenario(&spec);
            }
            ui.separator();
            let mut mode = model.authority();
            ui.label("mode");
            ui.selectable_value(&mut mode, Authority::Automatic, "automatic").on_hover_text("the controller flips");
            ui.selectable_value(&mut mode, Authority::Advisory, "advisory")
                .on_hover_text("the controller shows FLIP, you confirm with F");
            ui.selectable_value(&mut mode, Authority::Manual, "manual").on_hover_text("you flip; the advice is shown");
            model.set_authority(mode);
            ui.separator();
            let ap = if model.teleop.autopilot { RichText::new("Autopilot ON").color(good()).strong() } else { RichText::new("Autopilot") };
            if ui.selectable_label(model.teleop.autopilot, ap).on_hover_text("A: insert at the scenario's speed schedule").clicked() {
                model.teleop.autopilot = !model.teleop.autopilot;
            }
            let pause = if model.teleop.paused { RichText::new("Resume").color(amber()) } else { RichText::new("Pause") };
            if ui.button(pause).on_hover_text("Space").clicked() {
                model.teleop.paused = !model.teleop.paused;
            }
            if ui.button("Reset").on_hover_text("R").clicked() {
                model.reset();
            }
            ui.separator();
            match (model.recording_dir(), model.recording_warning()) {
                (Some(dir), _) => {
                    ui.label(RichText::new("REC").color(bad()).strong()).on_hover_text(dir.display().to_string());
                }
                (None, Some(w)) => {
                    ui.label(RichText::new("not recording").color(amber())).on_hover_text(w);
                }
                (None, None) => {
                    ui.label("not recording");
                }
            }
            if model.replay().is_some() {
                ui.label(RichText::new("REPLAY").color(amber()).strong());
            }
            ui.separator();
            ui.label(format!("work {work_ms:.1} ms")).on_hover_text(
                "this frame's session update + UI build + scene render + wait for that render (excludes presentation)",
            );
            if ui.button("?").on_hover_text("F1: keys").clicked() {
                self.help_clicked = true;
            }
        });
        if let Some(n) = model.notice.clone() {
            ui.horizontal(|ui| {
                ui.colored_label(bad(), n);
                if ui.small_button("dismiss").clicked() {
                    model.notice = None;
                }
            });
        }
    });
    }
}
