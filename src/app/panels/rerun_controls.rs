//! The "Stream to Rerun" section: spawn a viewer or connect to one. The model owns the stream
//! ([`AppModel::toggle_rerun`]); this section holds only what the clinician types.

use eframe::egui::{self, RichText};

use crate::app::model::AppModel;
use crate::app::record::rerun_stream::StreamTarget;

use super::{bad, good};

/// The "Stream to Rerun" section's state.
pub struct RerunControls {
    /// Spawn a viewer (else connect to `url`).
    pub spawn: bool,
    /// The viewer URL to connect to.
    pub url: String,
}

impl Default for RerunControls {
    fn default() -> Self {
        Self {
            spawn: false,
            url: crate::rerun_sink::DEFAULT_CONNECT_URL.to_string(),
        }
    }
}

impl RerunControls {
    /// Where the section says to stream.
    pub fn target(&self) -> StreamTarget {
        if self.spawn {
            StreamTarget::Spawn
        } else {
            StreamTarget::Connect(self.url.trim().to_string())
        }
    }

    /// The collapsible section in the side panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut AppModel) {
        egui::CollapsingHeader::new(RichText::new("Stream to Rerun").heading())
            .default_open(false)
            .show(ui, |ui| {
                let streaming = model.rerun().stream.is_some();
                ui.add_enabled_ui(!streaming, |ui| {
                    ui.radio_value(&mut self.spawn, true, "spawn a viewer (`rerun` on PATH)");
                    ui.horizontal(|ui| {
                        ui.radio_value(&mut self.spawn, false, "connect");
                        ui.add(egui::TextEdit::singleline(&mut self.url).desired_width(190.0));
                    });
                });
                let label = if streaming {
                    "Stop streaming"
                } else {
                    "Stream to Rerun"
                };
                if ui.button(label).clicked() {
                    model.toggle_rerun(&self.target());
                }
                if let Some(s) = &model.rerun().stream {
                    ui.colored_label(good(), format!("streaming to {}", s.label));
                }
                if let Some(e) = &model.rerun().error {
                    ui.colored_label(bad(), e);
                }
            });
    }
}
