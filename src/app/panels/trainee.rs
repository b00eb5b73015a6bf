//! The Trainee panel (a section of the side panel): who is training, which exercise (its text
//! and pass rule), Start; and the result card (a window) when an attempt ends: the score next
//! to the controller's ghost on the same needle, pass or fail, and the progress over the
//! trainee's past attempts at the exercise.

use eframe::egui::{self, RichText};
use egui_plot::{Legend, Line, Plot, PlotPoints, Points};

use super::{amber, bad, good, ui_color};
use crate::app::model::AppModel;
use crate::palette;
use crate::teaching::{METRICS, Score};

/// The Trainee section.
pub fn show(ui: &mut egui::Ui, model: &mut AppModel) {
    egui::CollapsingHeader::new(RichText::new("Trainee").heading())
        .id_salt("trainee_section")
        .default_open(model.teaching.attempt.is_some() || model.teaching.picked.is_some())
        .show(ui, |ui| section(ui, model));
}

fn section(ui: &mut egui::Ui, model: &mut AppModel) {
    ui.horizontal(|ui| {
        ui.label("name");
        ui.add(
            egui::TextEdit::singleline(&mut model.teaching.trainee)
                .hint_text("new or existing")
                .desired_width(150.0),
        );
    });
    let known = model.teaching.trainees();
    if !known.is_empty() {
        ui.horizontal_wrapped(|ui| {
            ui.small("known:");
            for (name, n) in known.iter().take(8) {
                if ui
                    .small_button(format!("{name} ({n})"))
                    .on_hover_text("train as this trainee")
                    .clicked()
                {
                    model.teaching.trainee = name.clone();
                }
            }
        });
    }
    if let Some(e) = &model.teaching.history_error {
        ui.colored_label(bad(), RichText::new(format!("history: {e}")).small());
    }
    let picked = model.teaching.picked.clone();
    let title = picked
        .as_deref()
        .and_then(|id| model.teaching.curriculum.find(id))
        .map_or("pick an exercise".to_string(), |e| {
            format!("{}. {}", e.spec.order, e.spec.title)
        });
    egui::ComboBox::from_id_salt("exercise_pick")
        .selected_text(title)
        .width(260.0)
        .show_ui(ui, |ui| {
            for e in &model.teaching.curriculum.exercises {
                let label = format!("{}. {}", e.spec.order, e.spec.title);
                if ui
                    .selectable_label(picked.as_deref() == Some(e.spec.id.as_str()), label)
                    .clicked()
                {
                    model.teaching.picked = Some(e.spec.id.clone());
                }
            }
        });
    for r in &model.teaching.curriculum.refused {
        ui.colored_label(amber(), RichText::new(format!("refused: {r}")).small());
    }
    let Some(ex) = picked
        .as_deref()
        .and_then(|id| model.teaching.curriculum.find(id))
        .cloned()
    else {
        return;
    };
    ui.label(RichText::new(&ex.spec.text).small());
    ui.label(
        RichText::new(format!(
            "mode {} · pass: {}",
            ex.spec.mode.name(),
            ex.pass_text()
        ))
        .small(),
    );
    let under_way = model
        .teaching
        .attempt
        .as_ref()
        .is_some_and(|a| a.exercise.spec.id == ex.spec.id);
    ui.horizontal(|ui| {
        let start = ui
            .add_enabled(
                !model.teaching.trainee.trim().is_empty(),
                egui::Button::new(if under_way { "Start again" } else { "Start" }),
            )
            .on_disabled_hover_text("type the trainee's name first");
        if start.clicked() {
            model.start_exercise(&ex.spec.id, false);
        }
        if ui
            .button("Demo")
            .on_hover_text("the controller flies it (recorded as the autopilot's)")
            .clicked()
        {
            let name = model.teaching.trainee.trim().to_string();
            if name.is_empty() {
                model.teaching.trainee = "demo".into();
            }
            model.start_exercise(&ex.spec.id, true);
        }
        if model.teaching.result.is_some() && ui.button("Result").clicked() {
            model.teaching.card_open = true;
        }
    });
    if under_way {
        ui.colored_label(
            good(),
            RichText::new("attempt under way: insert to the target").small(),
        );
    }
}

/// The result card, while open.
pub fn card(ctx: &egui::Context, model: &mut AppModel) {
    let mut open = model.teaching.card_open;
    let db = model.teaching.db_path().display().to_string();
    let Some(res) = model.teaching.result.as_ref() else {
        return;
    };
    egui::Window::new(format!("Result: {}", res.exercise.spec.title))
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .default_width(470.0)
        .anchor(egui::Align2::RIGHT_TOP, egui::vec2(-16.0, 48.0))
        .show(ctx, |ui| {
            let (text, color) = if res.outcome.passed {
                ("PASSED", good())
            } else {
                ("NOT PASSED", bad())
            };
            ui.horizontal(|ui| {
                ui.label(RichText::new(text).heading().strong().color(color));
                ui.label(format!(
                    "{}{} · pass: {}",
                    res.trainee,
                    if res.autopilot { " (autopilot)" } else { "" },
                    res.exercise.pass_text()
                ));
            });
            scores(ui, &res.outcome);
            let law = match res.exercise.loaded.scenario.controller.law {
                crate::scenario::SteeringLaw::Paper => "the paper's sliding law",
                crate::scenario::SteeringLaw::Arrival => "the arrival law",
            };
            ui.small(format!(
                "The ghost: the controller ({law}) on the same needle, tissue and tracker draws \
                 at your speed profile (drawn faint in the 3D view) · scored in {:.0} ms",
                res.scored_in_ms
            ));
            match &res.recorded {
                Ok(id) => ui.small(format!("kept as attempt {id} in {db}")),
                Err(e) => ui.colored_label(bad(), RichText::new(format!("not kept: {e}")).small()),
            };
            progress(ui, &res.past);
        });
    model.teaching.card_open = open;
}

fn scores(ui: &mut egui::Ui, outcome: &crate::teaching::AttemptOutcome) {
    let (own, ghost): (&Score, &Score) = (&outcome.score, &outcome.ghost.score);
    let yes = |b: bool| if b { "yes" } else { "no" };
    egui::Grid::new("result_scores")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            ui.strong("");
            ui.strong("you");
            ui.colored_label(ui_color(palette::GHOST.with_alpha(1.0)), "ghost");
            ui.end_row();
            for m in METRICS {
                let (a, b) = (own.value(m.key), ghost.value(m.key));
                if a.is_none() && b.is_none() {
                    continue;
                }
                let fmt = |v: Option<f64>| {
                    v.map_or("—".to_string(), |v| {
                        if m.unit.is_empty() {
                            format!("{v:.0}")
                        } else {
                            format!("{v:.2} {}", m.unit)
                        }
                    })
                };
                ui.label(m.label);
                ui.monospace(fmt(a));
                ui.monospace(fmt(b));
                ui.end_row();
            }
            ui.label("target hit");
            ui.monospace(yes(own.hit));
            ui.monospace(yes(ghost.hit));
            ui.end_row();
            ui.label("passes");
            ui.monospace(yes(outcome.passed));
            ui.monospace(yes(outcome.ghost_passed));
            ui.end_row();
        });
}

fn progress(ui: &mut egui::Ui, past: &[crate::teaching::AttemptRow]) {
    if past.is_empty() {
        return;
    }
    ui.separator();
    ui.label(format!(
        "|e| over your {} attempts at this exercise",
        past.len()
    ));
    let own: Vec<[f64; 2]> = past
        .iter()
        .enumerate()
        .filter_map(|(i, a)| a.metrics.get("error_mm").map(|v| [i as f64 + 1.0, *v]))
        .collect();
    let ghost: Vec<[f64; 2]> = past
        .iter()
        .enumerate()
        .filter_map(|(i, a)| a.ghost.get("error_mm").map(|v| [i as f64 + 1.0, *v]))
        .collect();
    Plot::new("result_progress")
        .height(130.0)
        .legend(Legend::default())
        .x_axis_label("attempt")
        .y_axis_label("|e| (mm)")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show(ui, |p| {
            let grey = ui_color(palette::GHOST.with_alpha(1.0));
            p.line(Line::new("ghost", PlotPoints::new(ghost.clone())).color(grey));
            p.points(
                Points::new("", PlotPoints::new(ghost))
                    .radius(3.0)
                    .color(grey),
            );
            p.line(Line::new("you", PlotPoints::new(own.clone())).color(super::mode2()));
            p.points(
                Points::new("", PlotPoints::new(own))
                    .radius(3.0)
                    .color(super::mode2()),
            );
        });
}
