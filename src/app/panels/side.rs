//! The side panel: teleoperation, the controller's parameters, the design assistant, the
//! event list and recordings/replay.

use std::path::PathBuf;

use eframe::egui::{self, RichText};

use crate::app::model::{AppModel, MAX_SPEED};
use crate::scenario::SurfaceKind;

use super::rerun_controls::RerunControls;
use super::ultrasound::UltrasoundPanel;
use super::{FrameInfo, View, amber, bad, status_color};
use crate::app::tradeoff::TradeoffView;

/// The side panel's state: the replay controls, the Rerun stream and the trade-off view.
pub struct SidePanel {
    /// Sessions folder (for the recordings list).
    recordings_dir: Option<PathBuf>,
    /// Text field: recording folder to open.
    replay_text: String,
    /// Replay slider position, s.
    replay_time: f64,
    /// The "Stream to Rerun" section.
    pub rerun: RerunControls,
    /// The design assistant's trade-off view (Monte Carlo over s_s).
    pub tradeoff: TradeoffView,
    /// The live ultrasound image.
    pub ultrasound: UltrasoundPanel,
    /// The newest recordings and when the folder was read (re-read every
    /// [`SESSIONS_REFRESH`], not every frame: the folder grows to thousands in a clinic).
    sessions: Option<(std::time::Instant, Vec<PathBuf>)>,
}

/// How often the recordings list re-reads the recordings folder.
const SESSIONS_REFRESH: std::time::Duration = std::time::Duration::from_secs(2);

impl SidePanel {
    /// A side panel listing the recordings under `recordings_dir`.
    pub fn new(recordings_dir: Option<PathBuf>) -> Self {
        Self {
            recordings_dir,
            replay_text: String::new(),
            replay_time: 0.0,
            rerun: RerunControls::default(),
            tradeoff: TradeoffView::default(),
            ultrasound: UltrasoundPanel::default(),
            sessions: None,
        }
    }

    fn newest_sessions(&mut self) -> Vec<PathBuf> {
        let Some(root) = &self.recordings_dir else {
            return Vec::new();
        };
        match &self.sessions {
            Some((at, list)) if at.elapsed() < SESSIONS_REFRESH => list.clone(),
            _ => {
                let list = list_sessions(root);
                self.sessions = Some((std::time::Instant::now(), list.clone()));
                list
            }
        }
    }
}

impl View for SidePanel {
    fn ui(&mut self, ui: &mut egui::Ui, model: &mut AppModel, frame: &FrameInfo<'_>) {
        egui::Panel::left("side_panel")
            .default_size(300.0)
            .min_size(240.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical()
                    .auto_shrink([false, false])
                    .show(ui, |ui| {
                        teleop(ui, model, frame.gamepad);
                        ui.separator();
                        super::trainee::show(ui, model);
                        ui.separator();
                        super::rig::show(ui, model);
                        ui.separator();
                        super::transverse::show(ui, model);
                        self.ultrasound.ui(ui, model);
                        ui.separator();
                        controller(ui, model);
                        ui.separator();
                        design(ui, model, &mut self.tradeoff);
                        ui.separator();
                        events(ui, model);
                        ui.separator();
                        self.recordings(ui, model);
                        ui.separator();
                        self.rerun.ui(ui, model);
                    });
            });
    }
}

fn teleop(ui: &mut egui::Ui, model: &mut AppModel, gamepad: &str) {
    ui.heading("Insertion");
    ui.add(
        egui::Slider::new(&mut model.teleop.set_speed, 0.0..=MAX_SPEED)
            .text("mm/s set speed")
            .fixed_decimals(1),
    );
    ui.label("hold Up / W to insert, release to stop");
    ui.small(gamepad);
}

fn controller(ui: &mut egui::Ui, model: &AppModel) {
    let sc = &model.loaded().scenario;
    let c = &sc.controller;
    ui.heading("Controller");
    egui::Grid::new("ctrl_grid").num_columns(2).show(ui, |ui| {
        let row = |ui: &mut egui::Ui, k: &str, v: String| {
            ui.label(k);
            ui.monospace(v);
            ui.end_row();
        };
        row(
            ui,
            "kind / surface",
            format!("{:?} / {:?}", c.kind, c.surface).to_lowercase(),
        );
        match c.surface {
            SurfaceKind::Time => row(ui, "b", format!("{:.3} s", c.b)),
            SurfaceKind::Depth => row(
                ui,
                "b_z",
                format!("{:.2} mm", c.depth_b(sc.insertion.speed)),
            ),
        }
        row(ui, "c", format!("{:.3}", c.c));
        row(ui, "s_s", format!("{:.3} mm", c.switching_threshold));
        row(ui, "hold-off", format!("{:.2} s", c.holdoff));
        row(ui, "flip budget", format!("{}", c.max_rotations));
        let rate = sc.needle.rotation_speed.rad_per_s();
        row(
            ui,
            "flip time",
            if rate.is_finite() {
                format!("{:.3} s (π / {rate:.2} rad/s)", std::f64::consts::PI / rate)
            } else {
                "instant".into()
            },
        );
        row(
            ui,
            "tracker",
            format!("{:.0} Hz, σ {:.2} mm", sc.sensing.rate, sc.sensing.noise),
        );
    });
    if !model.shown().views().reaction_times.is_empty() {
        let rt = &model.shown().views().reaction_times;
        let mean = rt.iter().sum::<f64>() / rt.len() as f64;
        ui.label(format!(
            "reaction time to advice: last {:.2} s, mean {mean:.2} s ({} flips)",
            rt[rt.len() - 1],
            rt.len()
        ));
    }
}

fn design(ui: &mut egui::Ui, model: &mut AppModel, tradeoff_view: &mut TradeoffView) {
    egui::CollapsingHeader::new(RichText::new("Design assistant (eq. 11, 20, 21)").heading())
        .default_open(true)
        .show(ui, |ui| {
            let d = &mut model.design;
            egui::Grid::new("design_grid")
                .num_columns(2)
                .show(ui, |ui| {
                    let row = |ui: &mut egui::Ui,
                               k: &str,
                               v: &mut f64,
                               speed: f64,
                               range: std::ops::RangeInclusive<f64>,
                               unit: &str| {
                        ui.label(k);
                        ui.add(
                            egui::DragValue::new(v)
                                .speed(speed)
                                .range(range)
                                .suffix(unit)
                                .max_decimals(5),
                        );
                        ui.end_row();
                    };
                    row(
                        ui,
                        "θ*",
                        &mut d.input.theta_max,
                        0.0005,
                        0.001..=0.78,
                        " rad",
                    );
                    row(
                        ui,
                        "k0",
                        &mut d.input.curvature,
                        0.00002,
                        1e-5..=0.1,
                        " 1/mm",
                    );
                    row(ui, "v", &mut d.input.speed, 0.01, 0.01..=MAX_SPEED, " mm/s");
                    row(ui, "b", &mut d.input.b, 0.05, 0.001..=1e4, " s");
                    row(ui, "c", &mut d.input.c, 0.01, 0.001..=100.0, "");
                    row(
                        ui,
                        "s_s",
                        &mut d.switching_threshold,
                        0.01,
                        0.0..=100.0,
                        " mm",
                    );
                    row(
                        ui,
                        "y_d",
                        &mut d.input.target_deflection,
                        0.05,
                        -50.0..=50.0,
                        " mm",
                    );
                });
            for line in d.check() {
                ui.horizontal_wrapped(|ui| {
                    ui.colored_label(
                        status_color(line.status),
                        RichText::new(line.label).strong(),
                    );
                    ui.colored_label(status_color(line.status), line.text);
                });
            }
            match d.speed_band() {
                Some((lo, hi)) => {
                    ui.label(format!(
                        "safe speed band (eq. 11, 20): {lo:.2}–{hi:.2} mm/s"
                    ));
                }
                None => {
                    ui.label(
                        "depth-based surface: the stability band does not depend on the speed",
                    );
                }
            }
            ui.horizontal(|ui| {
                if ui
                    .button("Apply suggested values")
                    .on_hover_text("b, c, s_s from the core's suggest() for this θ*")
                    .clicked()
                    && !model.design.apply_suggestion()
                {
                    model.notice = Some(
                        "no (b, c, s_s) satisfies eq. 11, 20 and 21 for this θ*, k0, v and target"
                            .into(),
                    );
                }
                if ui.button("Use in a new session").clicked() {
                    model.apply_design();
                }
            });
            tradeoff(ui, model, tradeoff_view);
        });
}

fn events(ui: &mut egui::Ui, model: &AppModel) {
    ui.heading("Events");
    let ev = &model.shown().views().plots.events;
    egui::ScrollArea::vertical()
        .id_salt("events")
        .max_height(160.0)
        .stick_to_bottom(true)
        .show(ui, |ui| {
            for e in ev.iter().rev().take(200).rev() {
                let text = e.describe();
                match e {
                    crate::events::Event::Warning { .. }
                    | crate::events::Event::Alarm { .. }
                    | crate::events::Event::Stopped { .. } => {
                        ui.colored_label(bad(), RichText::new(text).monospace().small())
                    }
                    crate::events::Event::FlipStarted { .. }
                    | crate::events::Event::FlipAdvised { .. } => {
                        ui.colored_label(amber(), RichText::new(text).monospace().small())
                    }
                    _ => ui.label(RichText::new(text).monospace().small()),
                };
            }
        });
}

fn list_sessions(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.join("inputs.csv").is_file())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v.reverse();
    v.truncate(8);
    v
}

impl SidePanel {
    fn recordings(&mut self, ui: &mut egui::Ui, model: &mut AppModel) {
        egui::CollapsingHeader::new(RichText::new("Recordings and replay").heading())
            .default_open(false)
            .show(ui, |ui| {
                if let Some(dir) = model.recording_dir() {
                    ui.small(format!("recording to {}", dir.display()));
                }
                if let Some(w) = model.recording_warning() {
                    ui.colored_label(amber(), w);
                }
                let mut open: Option<PathBuf> = None;
                for p in self.newest_sessions() {
                    let name = p
                        .file_name()
                        .map(|n| n.to_string_lossy().to_string())
                        .unwrap_or_default();
                    if ui.small_button(name).clicked() {
                        open = Some(p);
                    }
                }
                ui.horizontal(|ui| {
                    ui.add(
                        egui::TextEdit::singleline(&mut self.replay_text)
                            .hint_text("recording folder")
                            .desired_width(170.0),
                    );
                    if ui.button("Replay").clicked() && !self.replay_text.trim().is_empty() {
                        open = Some(PathBuf::from(self.replay_text.trim()));
                    }
                });
                if let Some(p) = open
                    && model.open_replay(&p)
                {
                    self.replay_time = 0.0;
                    model.seek_replay(0.0);
                }
                let info = model
                    .replay()
                    .map(|r| (r.duration, r.dir.clone(), r.summary.clone()));
                if let Some((duration, dir, summary)) = info {
                    ui.label(format!("replaying {}", dir.display()));
                    if ui
                        .add(
                            egui::Slider::new(&mut self.replay_time, 0.0..=duration.max(0.01))
                                .text("s"),
                        )
                        .changed()
                    {
                        model.seek_replay(self.replay_time);
                    }
                    if let Some(s) = summary {
                        ui.small(format!(
                            "recorded: final error {:+.3} mm, {} flips",
                            s.metrics.target_error_mm, s.metrics.rotations
                        ));
                    }
                    if ui.button("Back to the live session").clicked() {
                        model.close_replay();
                    }
                }
            });
    }
}

fn tradeoff(ui: &mut egui::Ui, model: &AppModel, view: &mut TradeoffView) {
    use egui_plot::{Legend, Line, Plot, PlotPoints, Points};
    ui.horizontal(|ui| {
        let label = if view.busy() {
            "computing…"
        } else {
            "Trade-off over s_s"
        };
        if ui
            .add_enabled(!view.busy(), egui::Button::new(label))
            .on_hover_text(format!(
                "mean |targeting error| against mean rotations for s_s from ×0.25 to ×3 of the \
                 value above, {} Monte Carlo trials each (the bench's sweep)",
                crate::app::tradeoff::TRIALS_PER_POINT
            ))
            .clicked()
        {
            let mut sc = model.loaded().scenario.clone();
            model.design.apply_to(&mut sc);
            view.start(sc);
        }
        if view.busy() {
            ui.ctx().request_repaint();
        }
    });
    match &view.result {
        Some(Ok(t)) => {
            ui.small(format!(
                "{} trials in {:.2} s · diamond: s_s = {:.2} mm",
                t.trials, t.seconds, t.current
            ));
            let all: Vec<[f64; 2]> = t
                .points
                .iter()
                .map(|p| [p.mean_rotations, p.mean_abs_targeting_error])
                .collect();
            let front: Vec<[f64; 2]> = t
                .points
                .iter()
                .filter(|p| p.pareto)
                .map(|p| [p.mean_rotations, p.mean_abs_targeting_error])
                .collect();
            let current: Vec<[f64; 2]> = t
                .points
                .iter()
                .filter(|p| (p.switching_threshold - t.current).abs() < 1e-12)
                .map(|p| [p.mean_rotations, p.mean_abs_targeting_error])
                .collect();
            Plot::new("tradeoff_plot")
                .height(170.0)
                .x_axis_label("mean rotations")
                .y_axis_label("mean |e(L)| (mm)")
                .legend(Legend::default())
                .show(ui, |p| {
                    p.line(Line::new("s_s sweep", PlotPoints::from(all.clone())));
                    p.points(Points::new("all", PlotPoints::from(all)).radius(3.0));
                    p.points(
                        Points::new("Pareto", PlotPoints::from(front))
                            .radius(4.5)
                            .color(super::good()),
                    );
                    p.points(
                        Points::new("current s_s", PlotPoints::from(current))
                            .radius(7.0)
                            .shape(egui_plot::MarkerShape::Diamond)
                            .color(amber()),
                    );
                });
        }
        Some(Err(e)) => {
            ui.colored_label(bad(), e);
        }
        None => {}
    }
}
