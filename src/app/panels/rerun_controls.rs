//! The "Stream to Rerun" section: spawn a viewer or connect to one, and the open stream.

use eframe::egui::{self, RichText};

use crate::app::model::AppModel;
use crate::app::rerun_stream::{RerunStream, StreamTarget};

use super::{bad, good};

/// The "Stream to Rerun" section's state.
pub struct RerunControls {
    /// Spawn a viewer (else connect to `url`).
    pub spawn: bool,
    /// The viewer URL to connect to.
    pub url: String,
    /// The open stream.
    pub stream: Option<RerunStream>,
    /// The last failure (shown in the panel).
    pub error: Option<String>,
}

impl RerunControls {
    /// Start or stop streaming; a failure is kept in `error`, never a panic.
    pub fn toggle(&mut self, model: &mut AppModel) {
        if let Some(s) = self.stream.take() {
            s.stop(model);
            return;
        }
        let target = if self.spawn {
            StreamTarget::Spawn
        } else {
            StreamTarget::Connect(self.url.trim().to_string())
        };
        match RerunStream::start(&target, model) {
            Ok(s) => {
                self.stream = Some(s);
                self.error = None;
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// Log the frame's new state; a viewer that goes away stops the stream with a message.
    pub fn after_frame(&mut self, model: &mut AppModel) {
        if let Some(s) = self.stream.as_mut()
            && let Err(e) = s.after_frame(model)
        {
            self.error = Some(e);
            if let Some(s) = self.stream.take() {
                s.stop(model);
            }
        }
    }
}

impl Default for RerunControls {
    fn default() -> Self {
        Self {
            spawn: false,
            url: crate::rerun_sink::DEFAULT_CONNECT_URL.to_string(),
            stream: None,
            error: None,
        }
    }
}

impl RerunControls {
    /// The collapsible section in the side panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &mut AppModel) {
        egui::CollapsingHeader::new(RichText::new("Stream to Rerun").heading())
            .default_open(false)
            .show(ui, |ui| {
                let streaming = self.stream.is_some();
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
                    self.toggle(model);
                }
                if let Some(s) = &self.stream {
                    ui.colored_label(good(), format!("streaming to {}", s.label));
                }
                if let Some(e) = &self.error {
                    ui.colored_label(bad(), e);
                }
            });
    }
}
