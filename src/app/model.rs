//! The app's state without any GUI type: the scenario, the live run, teleoperation of the
//! insertion speed, the controller mode, recording and replay. The GUI reads it and feeds it
//! one [`OperatorControls`] per frame; the tests drive it directly. Units: mm, s, rad.

use std::path::{Path, PathBuf};

use crate::scenario::{self, LoadedScenario, Scenario};
use crate::scene::{SceneSnapshot, SceneStatic};
use crate::steering::Authority;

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
    /// Where session folders go; None = do not record.
    pub sessions_dir: Option<PathBuf>,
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

    fn start_recording(&mut self) {
        let Some(root) = self.config.sessions_dir.clone() else {
            return;
        };
        let meta = RecordingMeta {
            origin: self.loaded.origin.clone(),
            seed: self.config.seed,
            trial: self.next_run.trial,
            started_unix_s: unix_now(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            exercise: self
                .teaching
                .attempt
                .as_ref()
                .map(|a| a.exercise.spec.id.clone()),
        };
        match RecordingWriter::create(
            &root,
            &self.loaded.scenario.name,
            &self.loaded.source,
            &meta,
        ) {
            Ok(r) => {
                self.recording.warning = None;
                self.recording.writer = Some(r);
            }
            Err(e) => {
                self.recording.writer = None;
                self.recording.warning =
                    Some(format!("not recording: {e:#} (tried {})", root.display()));
            }
        }
    }

    fn close_recording(&mut self) {
        let (finished, metrics) = self.live.summary();
        if let Some(r) = self.recording.writer.as_mut() {
            r.finish(&RecordingSummary {
                finished,
                metrics,
                reaction_times_s: self.live.views().reaction_times.clone(),
            });
        }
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

    /// The scenario of the run shown as the clinician's edits left it.
    pub fn world(&self) -> &Scenario {
        match self.shown().edited_world() {
            Some((world, _)) => world,
            None => &self.loaded().scenario,
        }
    }

    /// Make a teaching edit of the live simulated world (the target or an obstacle moved with
    /// the mouse): recorded, and the plan follows at once. Refused (with why in `notice`)
    /// while a replay is open, over a link, after the run ended, or where the scenario's rules
    /// forbid it (an obstacle over the entry point or the target, a target out of reach).
    pub fn edit_world(&mut self, edit: crate::scenario::WorldEdit) -> bool {
        if self.replay.is_some() {
            self.notice = Some("close the replay to edit the live run".into());
            return false;
        }
        if self.teaching.attempt.is_some() {
            self.notice = Some(format!(
                "{REFUSED_EDIT}an exercise's world is the exercise's: edit it in free play"
            ));
            return false;
        }
        match self.live.edit_world(edit, self.recording.writer.as_mut()) {
            Ok(()) => {
                if self
                    .notice
                    .as_deref()
                    .is_some_and(|n| n.starts_with(REFUSED_EDIT))
                {
                    self.notice = None;
                }
                true
            }
            Err(e) => {
                self.notice = Some(format!("{REFUSED_EDIT}{e}"));
                false
            }
        }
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

    /// The controller's ghost path to show with the run shown at `time` s: the last attempt's
    /// while its run is the live one, a replayed attempt's up to the slider's instant.
    fn ghost_path(&self, time: f64) -> &[crate::scene::PathPoint] {
        if let Some(r) = &self.replay {
            let g = r.ghost.as_slice();
            return &g[..g.partition_point(|p| p.time <= time + 1e-9)];
        }
        self.live_ghost()
    }

    /// The ghost of the last attempt while its run is the live one.
    fn live_ghost(&self) -> &[crate::scene::PathPoint] {
        match &self.teaching.result {
            Some(res) if res.trial == self.next_run.trial && !self.is_linked() => {
                &res.outcome.ghost.path
            }
            _ => &[],
        }
    }

    /// Use `opts` for teaching (the history file, a teacher's exercise folder, the trainee);
    /// with an exercise, start it (flown by the controller when `autopilot`).
    pub fn set_teaching(&mut self, opts: &TeachingOptions, autopilot: bool) -> bool {
        self.teaching.reconfigure(opts);
        for e in &self.teaching.curriculum.refused {
            eprintln!("warning: exercise refused: {e}");
        }
        match &opts.exercise {
            Some(id) => self.start_exercise(id, autopilot),
            None => true,
        }
    }

    /// Start exercise `id` for the trainee named in [`Teaching::trainee`]: its scenario in a new
    /// run, its mode; `autopilot`: the controller flies it (marked so in the history).
    /// Refused with a notice for an unknown exercise or without a trainee.
    pub fn start_exercise(&mut self, id: &str, autopilot: bool) -> bool {
        let Some(exercise) = self.teaching.curriculum.find(id).cloned() else {
            self.notice = Some(format!(
                "no exercise {id:?} (exercises: {})",
                self.teaching.curriculum.ids().join(", ")
            ));
            return false;
        };
        if self.teaching.trainee.trim().is_empty() {
            self.notice = Some("type the trainee's name first (Trainee panel)".into());
            return false;
        }
        if self.is_linked() {
            self.notice = Some("exercises run simulated: disconnect the rig first".into());
            return false;
        }
        self.teaching.picked = Some(id.to_string());
        // The reset in `replace_scenario` begins the attempt on the new run.
        self.teaching.exercise_run = Some((exercise.clone(), autopilot));
        self.replace_scenario(exercise.loaded.clone());
        self.set_authority(if autopilot {
            Authority::Automatic
        } else {
            exercise.spec.mode
        });
        self.teleop.autopilot = autopilot;
        true
    }

    /// Score the attempt whose run just ended, run its ghost, record both and open the card.
    fn finish_attempt(&mut self) {
        let Some(a) = self.teaching.attempt.take() else {
            return;
        };
        if a.trial != self.next_run.trial || self.is_linked() {
            return;
        }
        let t0 = std::time::Instant::now();
        let Some(session) = self.live.session() else {
            return;
        };
        let views = self.live.views();
        let score = views.score.score(
            session.tip_position(),
            &session.metrics(),
            session.target_position(),
            a.exercise.spec.pass.error_mm,
            &views.reaction_times,
        );
        let outcome = crate::teaching::AttemptOutcome::of(
            &a.exercise,
            self.config.seed,
            a.trial,
            score,
            self.live.speed_profile(),
        );
        let scored_in_ms = t0.elapsed().as_secs_f64() * 1e3;
        let trainee = self.teaching.trainee.trim().to_string();
        let session_dir = self.recording_dir().map(Path::to_path_buf);
        let recorded = match self.teaching.history() {
            Some(h) => h
                .record(&crate::teaching::NewAttempt {
                    trainee: &trainee,
                    exercise: &a.exercise,
                    started_unix: a.started_unix,
                    finished_unix: unix_now(),
                    seed: self.config.seed,
                    trial: a.trial,
                    autopilot: a.autopilot,
                    outcome: &outcome,
                    session_dir: session_dir.as_deref(),
                })
                .map_err(|e| e.to_string()),
            None => Err(self.teaching.history_error.clone().unwrap_or_default()),
        };
        let past = self
            .teaching
            .history()
            .and_then(|h| h.attempts(Some(&trainee)).ok())
            .unwrap_or_default()
            .into_iter()
            .filter(|r| r.exercise_id == a.exercise.spec.id)
            .collect();
        self.teaching.forget_trainees();
        self.teaching.result = Some(AttemptResult {
            exercise: a.exercise,
            trainee,
            outcome,
            trial: a.trial,
            autopilot: a.autopilot,
            recorded,
            past,
            scored_in_ms,
        });
        self.teaching.card_open = true;
    }

    /// True while linked to a tracker and a robot.
    pub fn is_linked(&self) -> bool {
        self.live.link_urls().is_some()
    }

    /// Whether the run shown is a linked one: live while linked, or a linked session's replay.
    pub fn shows_linked_run(&self) -> bool {
        self.shown().is_measured()
    }

    /// The newest ultrasound frame of the linked run shown: live, the newest received; in a
    /// linked session's replay, the newest its journal kept at the slider's instant.
    pub fn received_image(&self) -> Option<std::sync::Arc<crate::link::ReceivedImage>> {
        self.shown().received_image()
    }

    /// The live link's state (None when simulated).
    pub fn link_status(&self) -> Option<&LinkStatus> {
        self.live.link_status()
    }

    /// The link's settings in use (the scenario's `[link]` table with any flags applied).
    pub fn link_spec(&self) -> &crate::scenario::LinkSpec {
        &self.link.spec
    }

    /// The linked rig's URLs, when linked.
    pub fn link_urls(&self) -> Option<(&str, &str)> {
        self.live.link_urls()
    }

    /// Link to the tracker and robot of the Rig panel's URLs (the scenario's `[link]` table for
    /// the rest). On a bad URL the simulated run stays and the error is kept in `notice`.
    pub fn connect_link(&mut self) -> bool {
        let mut sc = self.loaded.scenario.clone();
        sc.link = self.link.spec.clone();
        sc.link.tracker = Some(self.link.tracker_url.trim().to_string());
        let robot = self.link.robot_url.trim();
        sc.link.robot = Some(if robot.is_empty() {
            self.link.tracker_url.trim().to_string()
        } else {
            robot.to_string()
        });
        self.connect_link_scenario(sc)
    }

    /// Link with `sc`'s `[link]` table (validated here).
    pub fn connect_link_scenario(&mut self, sc: Scenario) -> bool {
        let bad: Vec<String> = scenario::violations(&sc)
            .into_iter()
            .filter(|v| v.key.starts_with("link."))
            .map(|v| format!("`{}` {}", v.key, v.message))
            .collect();
        if !bad.is_empty() {
            self.notice = Some(format!("cannot link: {}", bad.join("; ")));
            return false;
        }
        self.replay = None;
        self.teaching.attempt = None;
        self.teaching.exercise_run = None;
        self.reset_simulated();
        self.link.spec = sc.link.clone();
        let journal = self
            .recording_dir()
            .map(|d| d.join(crate::link::JOURNAL_FILE));
        match LinkWorker::start(&sc, self.next_run.authority, journal.as_deref()) {
            Ok(rig) => {
                self.link.tracker_url = rig.tracker.clone();
                self.link.robot_url = rig.robot.clone();
                self.live = Box::new(LiveLinkedRun::new(rig, sc.target.deflection));
                self.set_collect_outbox(self.collect_outbox);
                self.teleop.autopilot = false;
                self.notice = None;
                true
            }
            Err(e) => {
                self.notice = Some(format!("cannot link: {e}"));
                false
            }
        }
    }

    /// Stop the robot, close the link and go back to a simulated run.
    pub fn disconnect_link(&mut self) {
        if self.is_linked() {
            self.reset_simulated();
        }
    }

    /// The controller mode.
    pub fn authority(&self) -> Authority {
        self.next_run.authority
    }

    /// The session folder being written, if recording.
    pub fn recording_dir(&self) -> Option<&Path> {
        self.recording
            .writer
            .as_ref()
            .filter(|r| r.error().is_none())
            .map(|r| r.dir())
    }

    /// Why the run is not (or no longer) recorded, if so.
    pub fn recording_warning(&self) -> Option<String> {
        self.recording.warning.clone().or_else(|| {
            self.recording
                .writer
                .as_ref()
                .and_then(|r| r.error().map(str::to_string))
        })
    }

    /// The open replay.
    pub fn replay(&self) -> Option<&Replay> {
        self.replay.as_ref()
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

    /// Start streaming the live run to a Rerun viewer, or stop; a failure is kept in
    /// [`rerun`](Self::rerun)'s `error`, never a panic.
    pub fn toggle_rerun(&mut self, target: &StreamTarget) {
        if let Some(s) = self.rerun.stream.take() {
            self.set_collect_outbox(false);
            s.stop();
            return;
        }
        match RerunStream::start(target, &self.loaded, self.live_scene(), self.next_run.trial) {
            Ok(s) => {
                self.set_collect_outbox(true);
                self.rerun.stream = Some(s);
                self.rerun.error = None;
            }
            Err(e) => self.rerun.error = Some(e),
        }
    }

    /// The live run's Rerun stream and its last failure.
    pub fn rerun(&self) -> &RerunOutput {
        &self.rerun
    }

    /// Log the frame's new state to the Rerun stream; a viewer that goes away stops it with a
    /// message.
    fn stream_frame(&mut self) {
        let Some(mut s) = self.rerun.stream.take() else {
            return;
        };
        let outbox = self.take_outbox();
        let frame = LiveFrame {
            trial: self.next_run.trial,
            loaded: &self.loaded,
            scene: self.live_scene(),
            outbox: &outbox,
            snapshot: self.live_snapshot(),
        };
        match s.after_frame(&frame) {
            Ok(()) => self.rerun.stream = Some(s),
            Err(e) => {
                self.rerun.error = Some(e);
                self.set_collect_outbox(false);
                s.stop();
            }
        }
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

    /// Start the scenario again (a new session folder); keeps the mode and the set speed. A
    /// linked run starts a new linked session with the same tracker and robot.
    pub fn reset(&mut self) {
        if self.is_linked() {
            self.connect_link();
        } else {
            self.reset_simulated();
        }
    }

    /// Close the live run (a linked robot stops as its worker goes) and start a simulated one.
    /// The world as the clinician edited it stays for the next run (the new session folder's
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

    /// Load another scenario (a path or a bundled name). On failure the previous scenario
    /// stays loaded and the error is kept in `notice`.
    pub fn load_scenario(&mut self, spec: &str) -> bool {
        match scenario::load(spec) {
            Ok(l) => {
                self.teaching.attempt = None;
                self.teaching.exercise_run = None;
                self.replace_scenario(l);
                true
            }
            Err(e) => {
                self.notice = Some(format!("could not load {spec}: {e}"));
                false
            }
        }
    }

    fn replace_scenario(&mut self, l: LoadedScenario) {
        self.scene = SceneStatic::from_scenario(&l.scenario);
        self.design = DesignState::from_scenario(&l.scenario);
        self.teleop.set_speed = l.scenario.insertion.speed.clamp(0.0, MAX_SPEED);
        self.loaded = l;
        self.notice = None;
        self.replay = None;
        self.reset();
    }

    /// Use the design assistant's values in a new session of the current scenario.
    pub fn apply_design(&mut self) {
        self.teaching.exercise_run = None;
        self.teaching.attempt = None;
        let mut l = self.loaded.clone();
        self.design.apply_to(&mut l.scenario);
        l.source = l.scenario.to_toml();
        l.origin = format!("{} (design edited)", self.loaded.origin);
        let design = self.design;
        self.replace_scenario(l);
        self.design = design;
    }

    /// Open a recorded session folder for replay (the live run is kept, paused).
    pub fn open_replay(&mut self, dir: &Path) -> bool {
        match Replay::open(dir) {
            Ok(r) => {
                self.replay = Some(r);
                self.teleop.paused = true;
                true
            }
            Err(e) => {
                self.notice = Some(format!(
                    "could not open the recording {}: {e:#}",
                    dir.display()
                ));
                false
            }
        }
    }

    /// Move the replay's time slider to `t` (s).
    pub fn seek_replay(&mut self, t: f64) {
        if let Some(r) = self.replay.as_mut() {
            r.seek(t);
        }
    }

    /// Leave the replay and go back to the live run.
    pub fn close_replay(&mut self) {
        self.replay = None;
    }

    /// Simulated time since the app opened, over every run, s (the wall clock when linked).
    pub fn app_time(&self) -> f64 {
        self.app_time
    }

    /// The live run's number: 0 for the first, +1 at every reset or scenario change.
    pub fn trial(&self) -> u64 {
        self.next_run.trial
    }

    /// Collect the live run's ticks and events for [`AppModel::take_outbox`] (a stream).
    pub fn set_collect_outbox(&mut self, on: bool) {
        self.collect_outbox = on;
        self.live.views_mut().outbox = on.then(Outbox::default);
    }

    /// The ticks and events of the live run since the last call (empty unless collecting).
    pub fn take_outbox(&mut self) -> Outbox {
        match self.live.views_mut().outbox.as_mut() {
            Some(o) => std::mem::take(o),
            None => Outbox::default(),
        }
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
