//! "Stream to Rerun": the live run goes to a Rerun viewer through the headless sink's
//! [`SceneLogger`] (the same entities, timelines and layout as `needlesteer headless`): the
//! scene snapshot once per frame, every tracker tick and every event. After a reset or a new
//! scenario the next run becomes a new recording in the same viewer. Units: mm, s, rad.

use crate::rerun_sink::{self, APPLICATION_ID, LayoutHints, SceneLogger, SinkRequest, send_layout};

use crate::app::run::run_views::Outbox;
use crate::scenario::LoadedScenario;
use crate::scene::{SceneSnapshot, SceneStatic};

/// Port a spawned viewer listens on (Rerun's default).
pub const SPAWN_PORT: u16 = 9876;

/// Where to stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StreamTarget {
    /// Start a viewer (`rerun` on PATH) on [`SPAWN_PORT`].
    Spawn,
    /// A running viewer's gRPC URL, e.g. `rerun+http://127.0.0.1:9876/proxy`.
    Connect(String),
}

/// The app's Rerun output as the model owns it: the open stream, if any, and why the last one
/// could not start or stopped (shown by the side panel's "Stream to Rerun" section).
#[derive(Default)]
pub struct RerunOutput {
    /// The open stream.
    pub stream: Option<RerunStream>,
    /// The last failure.
    pub error: Option<String>,
}

/// An open stream of the app's live run.
pub struct RerunStream {
    /// The viewer's URL (a spawned viewer is reached there for later recordings).
    url: String,
    logger: SceneLogger,
    trial: u64,
    /// What the stream goes to, for the UI.
    pub label: String,
}

/// What the live run did this frame, for the stream (built by the model, which owns both).
pub struct LiveFrame<'a> {
    /// The live run's number (a new number: a new run, a new recording).
    pub trial: u64,
    /// Its scenario.
    pub loaded: &'a LoadedScenario,
    /// Its static scene.
    pub scene: &'a SceneStatic,
    /// Its ticks and events since the last frame.
    pub outbox: &'a Outbox,
    /// What it shows now.
    pub snapshot: SceneSnapshot<'a>,
}

fn open_recording(
    req: &SinkRequest,
    loaded: &LoadedScenario,
    scene: &SceneStatic,
    trial: u64,
) -> Result<SceneLogger, String> {
    let sinks = rerun_sink::open(req)?;
    let sc = &loaded.scenario;
    let rec = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_name(format!("{} · app run {}", sc.name, trial))
        .set_sinks(sinks.sinks)
        .map_err(|e| format!("cannot open the Rerun stream: {e}"))?;
    let fail = |e: rerun::RecordingStreamError| format!("cannot log to the Rerun stream: {e}");
    let hints = LayoutHints {
        switching_threshold: Some(sc.controller.switching_threshold),
    };
    send_layout(&rec, APPLICATION_ID, scene, &hints).map_err(fail)?;
    let mut logger = SceneLogger::new(rec);
    logger.log_static(scene, &loaded.source).map_err(fail)?;
    Ok(logger)
}

impl RerunStream {
    /// Open the stream for run `trial` of `loaded` (spawning the viewer if asked). The owner
    /// collects the run's ticks and events for [`RerunStream::after_frame`].
    pub fn start(
        target: &StreamTarget,
        loaded: &LoadedScenario,
        scene: &SceneStatic,
        trial: u64,
    ) -> Result<Self, String> {
        let (req, url, label) = match target {
            StreamTarget::Spawn => (
                SinkRequest {
                    spawn: Some(SPAWN_PORT),
                    ..SinkRequest::default()
                },
                format!("rerun+http://127.0.0.1:{SPAWN_PORT}/proxy"),
                format!("spawned viewer on port {SPAWN_PORT}"),
            ),
            StreamTarget::Connect(url) => (
                SinkRequest {
                    connect: vec![url.clone()],
                    ..SinkRequest::default()
                },
                url.clone(),
                format!("viewer at {url}"),
            ),
        };
        let logger = open_recording(&req, loaded, scene, trial)?;
        Ok(Self {
            url,
            logger,
            trial,
            label,
        })
    }

    /// Log what the live run did this frame. A new run (reset, new scenario) starts a new
    /// recording in the same viewer.
    pub fn after_frame(&mut self, frame: &LiveFrame<'_>) -> Result<(), String> {
        if frame.trial != self.trial {
            let req = SinkRequest {
                connect: vec![self.url.clone()],
                ..SinkRequest::default()
            };
            let _ = self.logger.log_held_tick();
            self.logger = open_recording(&req, frame.loaded, frame.scene, frame.trial)?;
            self.trial = frame.trial;
        }
        let out = frame.outbox;
        let fail = |e: rerun::RecordingStreamError| format!("cannot log to the Rerun stream: {e}");
        for event in &out.events {
            self.logger.log_event(event).map_err(fail)?;
        }
        if out.ticks.is_empty() && out.events.is_empty() {
            return Ok(());
        }
        let snap = &frame.snapshot;
        let mut logged = !out.events.is_empty();
        for tick in &out.ticks {
            logged |= self
                .logger
                .log_tick(tick, snap.controller.switching_threshold)
                .map_err(fail)?;
        }
        // At rest, frames whose ticks were thinned out send nothing.
        if logged {
            self.logger.log_snapshot(snap, false).map_err(fail)?;
        }
        Ok(())
    }

    /// Stop: flush what is queued (bounded).
    pub fn stop(mut self) {
        let _ = self.logger.log_held_tick();
        let _ = self
            .logger
            .stream()
            .flush_with_timeout(rerun_sink::FLUSH_TIMEOUT);
    }
}
