//! The eframe application: reads the keyboard and gamepad, advances the model by the frame's
//! wall-clock time, lays out the panels and drives the scripting flags (autopilot, exit
//! after, screenshot, fps report).

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{Result, anyhow};
use eframe::egui;

use crate::scenario;
use crate::steering::Authority;

use super::gamepad::Gamepad;
use super::model::{AppModel, ModelConfig, OperatorControls};
use super::panels::guidance::GuidanceOverlay;
use super::panels::help::HelpWindow;
use super::panels::plots::PlotsPanel;
use super::panels::side::SidePanel;
use super::panels::top::TopBar;
use super::panels::{self, FrameInfo, View};
use super::view::perf::FrameStats;
use super::view::viewport::Viewport;

/// Longest wall-clock time one frame advances the session by, s.
const MAX_FRAME_DT: f64 = 1.0;

/// Height of the strip under the 3D view (speed gauge, view toolbar), logical px.
const GUIDANCE_STRIP: f32 = 74.0;

/// What the command line asked for.
#[derive(Debug, Clone)]
pub struct AppOptions {
    /// Scenario: a file or a bundled name.
    pub scenario: String,
    /// Start with the autopilot on.
    pub autopilot: bool,
    /// Controller mode at start.
    pub authority: Authority,
    /// Close after this many wall-clock seconds.
    pub exit_after: Option<f64>,
    /// Save a PNG of the whole window just before exit.
    pub screenshot: Option<PathBuf>,
    /// Print the frame statistics at exit.
    pub fps_report: bool,
    /// Turn the 3D view's camera a little every frame (a reproducible orbit for `--fps-report`).
    pub orbit_camera: bool,
    /// Soak: repeat autopilot insertions, resetting between them.
    pub repeat_insertions: bool,
    /// Session folders go here; None = do not record.
    pub recordings_dir: Option<PathBuf>,
    /// Simulated seconds per wall-clock second.
    pub time_scale: f64,
    /// Master seed.
    pub seed: u64,
    /// Window size, logical pixels.
    pub size: [f32; 2],
    /// The `[link]` table to start linked with (the scenario's, with the command line's flags
    /// applied); None: start simulated.
    pub link: Option<crate::scenario::LinkSpec>,
    /// A recorded recording folder to open for replay at start (the slider at its end).
    pub replay: Option<PathBuf>,
    /// Teaching: the trainee, the exercise to start, the history and exercise folders.
    pub teaching: super::teaching::TeachingOptions,
}

struct Exit {
    after: Option<f64>,
    screenshot: Option<PathBuf>,
    requested: Option<Instant>,
    shot: Option<Receiver<Arc<egui::ColorImage>>>,
    closing: bool,
}

/// The eframe app.
pub struct GuiApp {
    model: AppModel,
    top: TopBar,
    side: SidePanel,
    plots: PlotsPanel,
    guidance: GuidanceOverlay,
    help: HelpWindow,
    gamepad_status: String,
    last_work_ms: f64,
    viewport: Viewport,
    gamepad: Gamepad,
    stats: Arc<Mutex<FrameStats>>,
    fps_report: bool,
    started: Instant,
    last_time: Option<f64>,
    exit: Exit,
}

impl GuiApp {
    fn new(
        cc: &eframe::CreationContext<'_>,
        model: AppModel,
        opts: &AppOptions,
        stats: Arc<Mutex<FrameStats>>,
    ) -> Self {
        // A signal or a panic elsewhere wakes the UI, which then closes like a window close.
        let ctx = cc.egui_ctx.clone();
        crate::shutdown::on_request(move |_| ctx.request_repaint());
        Self::with_parts(
            &cc.egui_ctx,
            cc.wgpu_render_state.as_ref(),
            model,
            opts,
            stats,
        )
    }

    /// The app without a window or GPU (the viewport says so), for UI tests that drive
    /// [`GuiApp::frame`] with a test harness (e.g. `egui_kittest`).
    pub fn headless(ctx: &egui::Context, model: AppModel, opts: &AppOptions) -> Self {
        Self::with_parts(ctx, None, model, opts, Arc::default())
    }

    /// The model the app shows.
    pub fn model(&self) -> &AppModel {
        &self.model
    }

    /// The model, to set up a test.
    pub fn model_mut(&mut self) -> &mut AppModel {
        &mut self.model
    }

    /// Where the 3D view was drawn last frame, logical px.
    pub fn view_rect(&self) -> egui::Rect {
        self.guidance.view
    }

    fn with_parts(
        ctx: &egui::Context,
        wgpu: Option<&eframe::egui_wgpu::RenderState>,
        model: AppModel,
        opts: &AppOptions,
        stats: Arc<Mutex<FrameStats>>,
    ) -> Self {
        let mut visuals = egui::Visuals::dark();
        visuals.panel_fill = panels::ui_color(crate::palette::PANEL);
        ctx.set_visuals(visuals);
        let gamepad = Gamepad::new();
        Self {
            top: TopBar::default(),
            side: SidePanel::new(opts.recordings_dir.clone()),
            plots: PlotsPanel,
            guidance: GuidanceOverlay::default(),
            help: HelpWindow::default(),
            gamepad_status: gamepad.status().to_string(),
            last_work_ms: 0.0,
            viewport: Viewport::new(wgpu).orbiting(opts.orbit_camera),
            model,
            gamepad,
            stats,
            fps_report: opts.fps_report,
            started: Instant::now(),
            last_time: None,
            exit: Exit {
                after: opts.exit_after,
                screenshot: opts.screenshot.clone(),
                requested: None,
                shot: None,
                closing: false,
            },
        }
    }

    fn read_input(&mut self, ctx: &egui::Context) -> OperatorControls {
        let pad = self.gamepad.poll();
        self.gamepad_status = self.gamepad.status().to_string();
        let typing = ctx.egui_wants_keyboard_input();
        let (insert, flip, pause, reset, help, autopilot) = ctx.input(|i| {
            if typing {
                return (
                    false,
                    false,
                    false,
                    false,
                    i.key_pressed(egui::Key::F1),
                    false,
                );
            }
            (
                i.key_down(egui::Key::ArrowUp) || i.key_down(egui::Key::W),
                i.key_pressed(egui::Key::F),
                i.key_pressed(egui::Key::Space),
                i.key_pressed(egui::Key::R),
                i.key_pressed(egui::Key::F1) || i.key_pressed(egui::Key::Questionmark),
                i.key_pressed(egui::Key::A),
            )
        });
        if pause || pad.pause {
            self.model.teleop.paused = !self.model.teleop.paused;
        }
        if reset {
            self.model.reset();
        }
        if help {
            self.help.toggle();
        }
        if autopilot {
            self.model.teleop.autopilot = !self.model.teleop.autopilot;
        }
        OperatorControls {
            insert_held: insert,
            pedal: pad.pedal,
            flip: flip || pad.flip,
        }
    }

    fn scripting(&mut self, ctx: &egui::Context) {
        if self.exit.closing {
            return;
        }
        let due = self
            .exit
            .after
            .is_some_and(|s| self.started.elapsed().as_secs_f64() >= s);
        let close_requested = ctx.input(|i| i.viewport().close_requested());
        if let Some(cause) = crate::shutdown::requested() {
            eprintln!("needlesteer: {}: closing", cause.describe());
            self.close(ctx);
            return;
        }
        if !(due || close_requested) {
            return;
        }
        let Some(path) = self.exit.screenshot.clone() else {
            self.close(ctx);
            return;
        };
        if !due {
            // A window close without --exit-after: no screenshot of a half-closed window.
            self.close(ctx);
            return;
        }
        let received = match &self.exit.shot {
            None => {
                let (tx, rx) = channel();
                ctx.request_screenshot(move |img| {
                    let _ = tx.send(img);
                });
                self.exit.shot = Some(rx);
                self.exit.requested = Some(Instant::now());
                return;
            }
            Some(rx) => rx.try_recv().ok(),
        };
        if let Some(img) = received {
            if let Err(e) = super::record::screenshot::save_png(&path, &img) {
                eprintln!("error: --screenshot {}: {e:#}", path.display());
            }
            self.close(ctx);
        } else if self
            .exit
            .requested
            .is_some_and(|t| t.elapsed().as_secs_f64() > 5.0)
        {
            eprintln!(
                "error: --screenshot {}: the window never delivered its pixels",
                path.display()
            );
            self.close(ctx);
        }
    }

    fn close(&mut self, ctx: &egui::Context) {
        self.exit.closing = true;
        self.model.shutdown();
        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
    }
}

impl GuiApp {
    /// One frame: read the input, advance the session by the time since the last frame
    /// (egui's input clock: the wall clock in the app, the harness's steps in tests), build
    /// every panel and draw the scene. `cpu_usage`: eframe's CPU time of the previous frame, s.
    pub fn frame(&mut self, ui: &mut egui::Ui, cpu_usage: Option<f32>) {
        let t0 = Instant::now();
        let ctx = ui.ctx().clone();
        let now = ctx.input(|i| i.time);
        // A stalled frame (window dragged, machine suspended) must not jump the needle ahead.
        let wall_dt = self
            .last_time
            .map_or(0.0, |t| (now - t).clamp(0.0, MAX_FRAME_DT));
        self.last_time = Some(now);
        let input = self.read_input(&ctx);
        self.model.advance(wall_dt, &input);
        let session_ms = t0.elapsed().as_secs_f64() * 1e3;
        self.side.tradeoff.poll();

        let info = FrameInfo {
            work_ms: self.last_work_ms,
            gamepad: &self.gamepad_status,
        };
        self.top.ui(ui, &mut self.model, &info);
        if std::mem::take(&mut self.top.help_clicked) {
            self.help.toggle();
        }
        self.side.ui(ui, &mut self.model, &info);
        self.plots.ui(ui, &mut self.model, &info);
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE.fill(panels::ui_color(crate::palette::VIEW_BACKGROUND)))
            .show(ui, |ui| {
                let rect = ui.available_rect_before_wrap();
                // The 3D view above, a strip below for the speed gauge and the view toolbar,
                // so neither covers the scene's rulers.
                let strip_h = GUIDANCE_STRIP.min(rect.height() * 0.3);
                let (view, strip) = rect.split_top_bottom_at_y(rect.bottom() - strip_h);
                self.viewport.show(ui, view, strip, &self.model);
                for edit in self.viewport.take_edits() {
                    self.model.edit_world(edit);
                }
                self.guidance.view = view;
                self.guidance.strip = strip;
                self.guidance.ui(ui, &mut self.model, &info);
            });
        self.help.ui(ui, &mut self.model, &info);
        panels::trainee::card(&ctx, &mut self.model);

        self.scripting(&ctx);
        ctx.request_repaint();
        let work = t0.elapsed().as_secs_f64() * 1e3;
        self.last_work_ms = work;
        if let Ok(mut s) = self.stats.lock() {
            s.push(work, cpu_usage.map(|c| f64::from(c) * 1e3));
            s.push_phases(session_ms, self.viewport.scene_ms);
            if self.fps_report
                && let Some(line) = s.interval_report(self.model.app_time())
            {
                println!("{line}");
            }
        }
    }
}

impl eframe::App for GuiApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.frame(ui, frame.info().cpu_usage);
    }

    fn on_exit(&mut self) {
        self.model.shutdown();
    }
}

/// Open the app window and run until it is closed.
pub fn open_window(opts: AppOptions) -> Result<()> {
    let loaded = scenario::load(&opts.scenario)?;
    if !(opts.time_scale.is_finite() && opts.time_scale > 0.0 && opts.time_scale <= 100.0) {
        anyhow::bail!("--time-scale = {}: allowed range (0, 100]", opts.time_scale);
    }
    let mut model = AppModel::new(
        loaded,
        ModelConfig {
            recordings_dir: opts.recordings_dir.clone(),
            seed: opts.seed,
            time_scale: opts.time_scale,
        },
    );
    model.teleop.autopilot = opts.autopilot;
    model.teleop.repeat_insertions = opts.repeat_insertions;
    model.set_authority(opts.authority);
    if let Some(link) = &opts.link {
        let mut sc = model.live_loaded().scenario.clone();
        sc.link = link.clone();
        if !model.connect_link_scenario(sc) {
            anyhow::bail!("{}", model.notice.clone().unwrap_or_default());
        }
    }
    // Connecting turns the autopilot off; the flag asks for it explicitly.
    model.teleop.autopilot = opts.autopilot;
    if !model.set_teaching(&opts.teaching, opts.autopilot) {
        anyhow::bail!("{}", model.notice.clone().unwrap_or_default());
    }
    if let Some(dir) = &opts.replay {
        if !model.open_replay(dir) {
            anyhow::bail!("--replay: {}", model.notice.clone().unwrap_or_default());
        }
        model.seek_replay(f64::INFINITY);
    }
    if let Some(w) = model.recording_warning() {
        eprintln!("warning: {w}");
    }
    let stats = Arc::new(Mutex::new(FrameStats::default()));
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size(opts.size)
            .with_min_inner_size([640.0, 480.0])
            .with_title("needlesteer — bevel-tip needle steering"),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    let app_stats = stats.clone();
    let app_opts = opts.clone();
    eframe::run_native(
        "needlesteer",
        native,
        Box::new(move |cc| Ok(Box::new(GuiApp::new(cc, model, &app_opts, app_stats)))),
    )
    .map_err(|e| {
        anyhow!(
            "cannot open the app window: {e}. It needs a display (X11 or Wayland; xvfb-run for headless use) and a \
             Vulkan driver (for software rendering install mesa-vulkan-drivers and libvulkan1)"
        )
    })?;
    if opts.fps_report
        && let Ok(s) = stats.lock()
    {
        println!("{}", s.report());
    }
    Ok(())
}
