//! The app's state without any GUI type: the scenario, the live run, teleoperation of the
//! insertion speed, the controller mode, recording and replay. The GUI reads it and feeds it
//! one [`OperatorControls`] per frame; the tests drive it directly. Units: mm, s, rad.
//!
//! One file per concern, each an `impl AppModel` over the fields here: the frame and the run
//! (this file), the world and its edits (`world.rs`), the recording (`recording.rs`), teaching
//! (`teaching.rs`), the link (`link.rs`), the Rerun stream (`rerun.rs`), replay (`replay.rs`).

use std::path::{Path, PathBuf};

use crate::scenario::{self, LoadedScenario, Scenario};
use crate::scene::{SceneSnapshot, SceneStatic};
use crate::steering::Authority;

mod link;
mod recording;
mod replay;
mod rerun;
mod teaching;
mod world;

use super::design_check::DesignState;
use super::record::recording::{RecordingMeta, RecordingSummary, RecordingWriter, unix_now};
use super::record::replay::Replay;
use super::record::rerun_stream::{LiveFrame, RerunOutput, RerunStream, StreamTarget};
use super::run::clinician_run::{ClinicianRun, RunInput};
use super::run::link_worker::{LinkStatus, LinkWorker};
use super::run::linked_live::LiveLinkedRun;
use super::run::run_views::Outbox;
use super::run::simulated_run::SimulatedRun;
use super::teaching::{ActiveAttempt, AttemptResult, Teaching, TeachingOptions};

/// Largest speed the slider and the pedal command, mm/s.
pub const MAX_SPEED: f64 = 10.0;

/// Simulated seconds a finished insertion stays on screen before `repeat_insertions` resets.
pub const REPEAT_REST_S: f64 = 10.0;

/// How the notice of a refused edit of the world begins.
const REFUSED_EDIT: &str = "not moved: ";

/// What the operator's controls read during one frame (keys, pedal, flip button).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OperatorControls {
    /// Insert key (Up/W) held: insert at the set speed.
    pub insert_held: bool,
    /// Gamepad pedal (right trigger), 0–1 of the set speed; None when no gamepad.
    pub pedal: Option<f64>,
    /// Flip requested (F key or the gamepad's confirm button) this frame.
    pub flip: bool,
}

/// How the app was configured.
#[derive(Debug, Clone)]
pub struct ModelConfig {
    /// Where recording folders go; None = do not record.
    pub recordings_dir: Option<PathBuf>,
    /// Master seed of the random draws.
    pub seed: u64,
    /// Simulated seconds per wall-clock second (1 = real time).
    pub time_scale: f64,
}

/// How the clinician inserts the needle, from the keys, the pedal and the top bar.
#[derive(Debug, Clone, Default)]
pub struct Teleop {
    /// Set speed for the insert key, mm/s (0–`MAX_SPEED`).
    pub set_speed: f64,
    /// Autopilot: insert at the scenario's speed schedule.
    pub autopilot: bool,
    /// Paused: no insertion.
    pub paused: bool,
    /// Soak: after each finished insertion rest [`REPEAT_REST_S`], then reset (the autopilot
    /// drives the next one).
    pub repeat_insertions: bool,
    /// Seconds the finished insertion has rested (the soak).
    rested: f64,
    /// The insert control was held last frame (a new press is an edge).
    was_pressing: bool,
}

/// The Rig panel's settings of the link to a tracker and a robot.
pub struct AppLink {
    /// The Rig panel's tracker URL.
    pub tracker_url: String,
    /// The Rig panel's robot URL (empty: the tracker's).
    pub robot_url: String,
    /// The rest of the link's settings (the scenario's `[link]` table with any flags applied).
    spec: crate::scenario::LinkSpec,
}

/// The live run's recording: its folder's writer, and why the last one could not be written.
#[derive(Default)]
struct Recorder {
    writer: Option<RecordingWriter>,
    warning: Option<String>,
}

/// What each new live run is given: its trial of the scenario's seed and who flips.
#[derive(Debug, Clone, Copy)]
struct RunSettings {
    trial: u64,
    authority: Authority,
}

/// The app's state.
pub struct AppModel {
    loaded: LoadedScenario,
    scene: SceneStatic,
    /// The live run: a simulated session, or a tracker and a robot over the link.
    live: Box<dyn ClinicianRun>,
    recording: Recorder,
    config: ModelConfig,
    next_run: RunSettings,
    /// How the clinician inserts: the set speed, the autopilot, the pause, the soak.
    pub teleop: Teleop,
    app_time: f64,
    /// The design assistant's values.
    pub design: DesignState,
    /// The last error to show (a scenario that failed to load, a replay that failed to open).
    pub notice: Option<String>,
    replay: Option<Replay>,
    collect_outbox: bool,
    /// The link to a tracker and a robot, and the Rig panel's settings.
    pub link: AppLink,
    /// The live run's Rerun stream ("Stream to Rerun").
    rerun: RerunOutput,
    /// Teaching: the curriculum, the trainee, the attempt under way and the last result.
    pub teaching: Teaching,
}

impl AppModel {
    /// A model with `loaded` as the scenario.
    pub fn new(loaded: LoadedScenario, config: ModelConfig) -> Self {
        let sc = &loaded.scenario;
        let live = Box::new(SimulatedRun::new(sc, config.seed, 0));
        let link_tracker = sc
            .link
            .tracker
            .clone()
            .unwrap_or_else(|| "igtl://127.0.0.1:18944".into());
        let link_robot = sc.link.robot.clone().unwrap_or_default();
        let link_spec = sc.link.clone();
        let mut m = Self {
            scene: SceneStatic::from_scenario(sc),
            teleop: Teleop {
                set_speed: sc.insertion.speed.clamp(0.0, MAX_SPEED),
                ..Teleop::default()
            },
            design: DesignState::from_scenario(sc),
            loaded,
            live,
            recording: Recorder::default(),
            config,
            next_run: RunSettings {
                trial: 0,
                authority: Authority::Automatic,
            },
            app_time: 0.0,
            notice: None,
            replay: None,
            collect_outbox: false,
            link: AppLink {
                tracker_url: link_tracker,
                robot_url: link_robot,
                spec: link_spec,
            },
            rerun: RerunOutput::default(),
            teaching: Teaching::new(&TeachingOptions::default()),
        };
        m.start_recording();
        m
    }

    /// The scenario shown.
    pub fn loaded(&self) -> &LoadedScenario {
        self.replay.as_ref().map_or(&self.loaded, |r| &r.loaded)
    }

    /// The static scene shown.
    pub fn scene(&self) -> &SceneStatic {
        let base = self.replay.as_ref().map_or(&self.scene, |r| &r.scene);
        self.shown().edited_world().map_or(base, |(_, scene)| scene)
    }

    /// The run shown (the replay while one is open, else the live run).
    pub fn shown(&self) -> &dyn ClinicianRun {
        match &self.replay {
            Some(r) => r.shown(),
            None => self.live.as_ref(),
        }
    }

    /// The live run.
    pub fn live(&self) -> &dyn ClinicianRun {
        self.live.as_ref()
    }

    /// The live run's scenario (not a replay's).
    pub fn live_loaded(&self) -> &LoadedScenario {
        &self.loaded
    }

    /// The live run's static scene (not a replay's).
    pub fn live_scene(&self) -> &SceneStatic {
        self.live
            .edited_world()
            .map_or(&self.scene, |(_, scene)| scene)
    }

    /// The scene snapshot of the live run (not a replay's): a linked run's is built from what
    /// was measured.
    pub fn live_snapshot(&self) -> SceneSnapshot<'_> {
        SceneSnapshot {
            ghost: self.live_ghost(),
            ..self.live.snapshot(&self.scene)
        }
    }

    /// The scene snapshot of the run shown: a linked run's is built from what was measured.
    pub fn snapshot(&self) -> SceneSnapshot<'_> {
        let snap = self.shown().snapshot(self.scene());
        SceneSnapshot {
            ghost: self.ghost_path(snap.time),
            ..snap
        }
    }

    /// The controller mode.
    pub fn authority(&self) -> Authority {
        self.next_run.authority
    }

    /// Speed the session is commanded this frame, mm/s.
    pub fn commanded_speed(&self, input: &OperatorControls) -> f64 {
        let (finished, time) = (self.live.is_finished(), self.live.time());
        if self.teleop.paused || finished || self.replay.is_some() {
            return 0.0;
        }
        if self.teleop.autopilot {
            return self.loaded.scenario.scheduled_speed(time);
        }
        let pedal = input.pedal.unwrap_or(0.0).clamp(0.0, 1.0);
        if input.insert_held {
            self.teleop.set_speed
        } else if pedal > 0.02 {
            pedal * self.teleop.set_speed
        } else {
            0.0
        }
    }

    /// Advance the live session by one frame of `wall_dt` seconds (scaled to simulated time).
    pub fn advance(&mut self, wall_dt: f64, input: &OperatorControls) {
        self.advance_run(wall_dt, input);
        self.stream_frame();
    }

    fn advance_run(&mut self, wall_dt: f64, input: &OperatorControls) {
        // A replay holds the live run: the clinician's input goes to the replay's slider only.
        let input = if self.replay.is_some() {
            OperatorControls::default()
        } else {
            *input
        };
        if input.flip {
            self.flip();
        }
        let pressing = input.insert_held || input.pedal.unwrap_or(0.0) > 0.02;
        let frame = RunInput {
            wall_dt,
            time_scale: self.config.time_scale,
            speed: self.commanded_speed(&input),
            pressed: pressing && !self.teleop.was_pressing,
            paused: self.teleop.paused || self.replay.is_some(),
        };
        self.teleop.was_pressing = pressing;
        let was_finished = self.live.is_finished();
        let dt = self.live.advance(&frame, self.recording.writer.as_mut());
        self.app_time += dt;
        if self.live.is_finished() && !was_finished {
            self.finish_attempt();
            self.close_recording();
        }
        // A soak repeats simulated insertions only: it never drives a robot by itself.
        if self.teleop.repeat_insertions
            && self.replay.is_none()
            && self.live.is_finished()
            && !self.is_linked()
        {
            self.teleop.rested += dt;
            if self.teleop.rested >= REPEAT_REST_S {
                self.teleop.rested = 0.0;
                self.reset();
                self.teleop.autopilot = true;
            }
        }
        if let Some(r) = self.recording.writer.as_mut() {
            r.maybe_flush();
        }
    }

    /// The clinician flips now (F key, gamepad, button). Returns the reaction time to advice
    /// (a linked run's comes back with its next report).
    pub fn flip(&mut self) -> Option<f64> {
        if self.replay.is_some() {
            return None;
        }
        self.live.flip(self.recording.writer.as_mut())
    }

    /// Change who flips.
    pub fn set_authority(&mut self, a: Authority) {
        if a != self.next_run.authority {
            self.next_run.authority = a;
            self.live.set_authority(a, self.recording.writer.as_mut());
        }
    }

    /// Start the scenario again (a new recording folder); keeps the mode and the set speed. A
    /// linked run starts a new linked run with the same tracker and robot.
    pub fn reset(&mut self) {
        if self.is_linked() {
            self.connect_link();
        } else {
            self.reset_simulated();
        }
    }

    /// Close the live run (a linked robot stops as its worker goes) and start a simulated one.
    /// The world as the clinician edited it stays for the next run (the new recording folder's
    /// `scenario.toml` has it); loading the scenario again starts from the file.
    fn reset_simulated(&mut self) {
        self.close_recording();
        self.next_run.trial += 1;
        // In an exercise, the new run is a new attempt (an unfinished one is not kept).
        if let Some((exercise, autopilot)) = self.teaching.exercise_run.clone() {
            self.teaching.attempt = Some(ActiveAttempt {
                exercise,
                trial: self.next_run.trial,
                started_unix: unix_now(),
                autopilot,
            });
            self.teaching.card_open = false;
        }
        if let Some((world, scene)) = self.live.edited_world() {
            let (world, scene) = (world.clone(), scene.clone());
            if !self.loaded.origin.ends_with("(edited)") {
                self.loaded.origin = format!("{} (edited)", self.loaded.origin);
            }
            self.loaded.source = world.to_toml();
            self.loaded.scenario = world;
            self.scene = scene;
        }
        // Dropping a linked run's worker sends speed 0 with the roll held and closes the
        // connections before the new run starts.
        self.live = Box::new(SimulatedRun::new(
            &self.loaded.scenario,
            self.config.seed,
            self.next_run.trial,
        ));
        if self.teaching.attempt.is_some() {
            self.live.keep_speed_profile();
        }
        self.set_collect_outbox(self.collect_outbox);
        self.teleop.paused = false;
        self.start_recording();
        if self.next_run.authority != Authority::Automatic {
            self.live
                .set_authority(self.next_run.authority, self.recording.writer.as_mut());
        }
    }

    /// Simulated time since the app opened, over every run, s (the wall clock when linked).
    pub fn app_time(&self) -> f64 {
        self.app_time
    }

    /// The live run's number: 0 for the first, +1 at every reset or scenario change.
    pub fn trial(&self) -> u64 {
        self.next_run.trial
    }

    /// Close the recording (summary) and stop a linked robot before the app exits.
    pub fn shutdown(&mut self) {
        if let Some(s) = self.rerun.stream.take() {
            s.stop();
        }
        self.close_recording();
        self.live.stop();
    }
}

impl Drop for AppModel {
    fn drop(&mut self) {
        self.close_recording();
    }
}
