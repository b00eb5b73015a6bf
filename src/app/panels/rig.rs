//! The Rig panel: simulated (the in-process plant) or linked to a tracker and a needle robot
//! over OpenIGTLink, with connect/disconnect and each connection's state.

use eframe::egui::{self, RichText};

use crate::app::model::AppModel;

use super::{amber, bad, good};

/// Show the Rig panel.
pub fn show(ui: &mut egui::Ui, model: &mut AppModel) {
    ui.heading("Rig");
    if model.replay().is_some_and(|r| r.linked().is_some()) {
        // The view shows a linked run's journal; this panel is about the live rig.
        ui.label(
            RichText::new(
                "replaying a linked run: what its tracker and robot reported, from its \
                 journal. Below: the live rig.",
            )
            .color(amber())
            .small(),
        );
    }
    if !model.is_linked() {
        ui.label("simulated: the needle, tissue and tracker run in this app");
        egui::Grid::new("rig_urls").num_columns(2).show(ui, |ui| {
            ui.label("tracker");
            ui.add(egui::TextEdit::singleline(&mut model.link.tracker_url).desired_width(190.0));
            ui.end_row();
            ui.label("robot");
            ui.add(
                egui::TextEdit::singleline(&mut model.link.robot_url)
                    .hint_text("same as tracker")
                    .desired_width(190.0),
            );
            ui.end_row();
        });
        if ui
            .button("Connect")
            .on_hover_text("link to a tracker and a robot (e.g. `needlesteer rig`)")
            .clicked()
        {
            model.connect_link();
        }
        return;
    }
    let (tracker, robot) = model
        .link_urls()
        .map(|(t, r)| (t.to_string(), r.to_string()))
        .unwrap_or_default();
    match model.link_status().and_then(|s| s.alarm) {
        // The same colour and words as the banner over the view.
        Some(alarm) => {
            ui.label(RichText::new("linked · STOPPED").color(bad()).strong());
            ui.label(RichText::new(alarm.message()).color(bad()).small());
        }
        None => {
            ui.label(RichText::new("linked").color(good()).strong());
        }
    }
    ui.monospace(format!("tracker {tracker}"));
    if robot != tracker {
        ui.monospace(format!("robot   {robot}"));
    }
    if let Some(st) = model.link_status() {
        for c in &st.connections {
            let (state, col) = if c.connected {
                ("up", good())
            } else {
                ("DOWN", bad())
            };
            ui.label(
                RichText::new(format!(
                    "{state} {} ({}): {} msgs, {} corrupt, {} unknown",
                    c.url,
                    c.roles.join("+"),
                    c.counts.messages,
                    c.counts.corrupt(),
                    c.counts.unknown_type
                ))
                .color(col)
                .small(),
            );
            if !c.connected
                && let Some(e) = &c.last_error
            {
                ui.label(RichText::new(e).color(amber()).small());
            }
        }
        ui.small(format!(
            "robot depth {}, speed sent {:.2} mm/s",
            st.robot_depth.map_or("—".into(), |d| format!("{d:.2} mm")),
            st.speed_sent
        ));
    }
    if ui
        .button("Disconnect")
        .on_hover_text("stop the robot and go back to the simulated rig")
        .clicked()
    {
        model.disconnect_link();
    }
}
