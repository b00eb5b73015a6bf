//! Streams one insertion, simulated or linked, through the one driver ([`stream_insertion`],
//! over [`crate::insertion::Insertion`]): a session advances from one tracker tick to the next
//! (exactly the steps of `Session::run_to_end`), a linked run by one pump of its speed
//! profile; after each step the events are logged, then the scene snapshot and the ticks'
//! series, the viewers' health is checked and the pacer holds a simulated run to wall-clock
//! time if asked. Units: mm, s, rad.

use std::time::{Duration, Instant};

use rerun::components::TextLogLevel;
use rerun::log::ChunkBatcherConfig;
use rerun::{AnyValues, RecordingStream, RecordingStreamBuilder};

use super::blueprint::{LayoutHints, send_layout};
use super::pacing::{Pacer, Pacing};
use super::scene_log::SceneLogger;
use super::setup::{OpenSinks, ViewerHandle};
use super::viewer_sink::ViewerLoss;
use crate::events::{Event, Observer, Tick};
use crate::insertion::{Insertion, Schedule, drive};
use crate::plant::TrialDraw;
use crate::scenario::Scenario;
use crate::scene::{PathRecorder, SceneSnapshot, SceneStatic};
use crate::session::{Session, TrialMetrics};

/// The application id of needlesteer recordings (the viewer keys layouts by it).
pub const APPLICATION_ID: &str = "needlesteer";
/// How long the stream batches what is logged before it goes out, when it goes only to files
/// (`--save`, `--stdout`; with a viewer, the SDK's default of 0.2 s keeps the view live). The
/// .rrd writer keeps an index entry per chunk in memory until the file closes (the footer), so
/// fewer, longer chunks make a smaller file and less memory: six 20 mm linked insertions in
/// 5.5 min took 1.7 MB and +4.1 MB of memory with 1 s, 5.1 MB and +9.5 MB with 0.2 s
/// (docs/link.md, "Long linked runs"). A crash (not a stop: that flushes) loses at most this
/// much of the recording.
pub const RECORDING_FLUSH_TICK: Duration = Duration::from_secs(1);
/// How long the end of a run waits for the sinks to take the last data.
pub const FLUSH_TIMEOUT: Duration = Duration::from_secs(10);

/// One headless run.
#[derive(Debug, Clone)]
pub struct StreamSpec<'a> {
    /// The effective scenario (a speed profile already applied).
    pub scenario: &'a Scenario,
    /// Its TOML text, logged as the recording's `scenario` document.
    pub scenario_text: &'a str,
    /// Where the scenario came from (a path or `bundled:<name>`).
    pub origin: &'a str,
    /// Master seed.
    pub seed: u64,
    /// Trial index under that seed.
    pub trial: u64,
    /// Wall-clock pacing.
    pub pacing: Pacing,
    /// Ultrasound images per second of session time (image tracker only; 0: none).
    pub image_rate: f64,
}

/// What happened to one viewer.
#[derive(Debug, Clone)]
pub struct ViewerReport {
    /// Which viewer.
    pub label: String,
    /// Messages handed to its connection.
    pub handed_over: u64,
    /// Messages it missed.
    pub missed: u64,
    /// Why it stopped receiving, if it did.
    pub loss: Option<ViewerLoss>,
    /// Simulated time (s) and depth (mm) at which the run noticed the loss.
    pub noticed_at: Option<(f64, f64)>,
}

/// The result of a headless run.
#[derive(Debug, Clone)]
pub struct StreamOutcome {
    /// The trial's metrics.
    pub metrics: TrialMetrics,
    /// Simulated duration, s.
    pub sim_time: f64,
    /// Wall-clock time from opening the stream to closing every sink, s.
    pub wall_s: f64,
    /// Tracker ticks of the run (the recording has each, but one a second while the needle rests).
    pub ticks: u64,
    /// Ticks at which the controller evaluated s (= samples of `plots/sliding_surface` in motion).
    pub controller_ticks: u64,
    /// Session events logged.
    pub events: u64,
    /// The final flush of all sinks: `Err` says which did not take everything.
    pub flush: Result<(), String>,
    /// Per viewer.
    pub viewers: Vec<ViewerReport>,
    /// Complete copies written (file paths or `standard output`).
    pub files: Vec<String>,
}

/// How much a run logged.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct Tally {
    pub ticks: u64,
    pub controller_ticks: u64,
    pub events: u64,
}

impl StepLog {
    /// Log the step's events (each also handed to `seen`), counting them.
    pub fn log_events(
        &mut self,
        logger: &mut SceneLogger,
        tally: &mut Tally,
        mut seen: impl FnMut(&Event),
    ) -> Result<(), String> {
        for event in self.events.drain(..) {
            logger.log_event(&event).map_err(log_failed)?;
            seen(&event);
            tally.events += 1;
        }
        Ok(())
    }

    /// Log the time series of the step's ticks, counting them: the recording holds one sample
    /// per tick and one s per controller tick, except at rest, where it keeps one tick a second
    /// (`events::rest_thinning`). Returns whether this step's ticks went out now (at rest they are
    /// thinned and gathered).
    pub fn log_ticks(
        &mut self,
        logger: &mut SceneLogger,
        switching_threshold: Option<f64>,
        tally: &mut Tally,
    ) -> Result<bool, String> {
        let mut logged = false;
        for tick in self.ticks.drain(..) {
            tally.ticks += 1;
            tally.controller_ticks += u64::from(tick.surface.is_some());
            logged |= logger
                .log_tick(&tick, switching_threshold)
                .map_err(log_failed)?;
        }
        Ok(logged)
    }
}

/// Flush every sink (at most [`FLUSH_TIMEOUT`]) and close the stream; `Err` says which sink
/// did not take everything.
pub(super) fn close(rec: RecordingStream, logger: SceneLogger) -> Result<(), String> {
    let flush = rec
        .flush_with_timeout(FLUSH_TIMEOUT)
        .map_err(|e| e.to_string());
    drop(logger);
    drop(rec);
    flush
}

/// Collects a step's ticks and events for logging after the step.
#[derive(Default)]
pub(super) struct StepLog {
    pub ticks: Vec<Tick>,
    pub events: Vec<Event>,
}

impl Observer for StepLog {
    fn on_tick(&mut self, tick: &Tick) {
        self.ticks.push(*tick);
    }
    fn on_event(&mut self, event: &Event) {
        self.events.push(event.clone());
    }
}

/// A recording stream opened with the layout, the recording's properties and the static scene.
pub(super) struct Opened {
    pub rec: RecordingStream,
    pub logger: SceneLogger,
    pub viewers: Vec<ViewerHandle>,
    pub files: Vec<String>,
    pub watch: LossWatch,
    pub tally: Tally,
    pub started: Instant,
    /// The last snapshot logged by a step without ticks: (tip, base roll).
    pub idle_snapshot: Option<(glam::DVec3, f64)>,
}

impl Opened {
    /// Note any viewer lost by (time s, depth mm).
    pub fn check_viewers(&mut self, now: f64, depth: f64) -> Result<(), String> {
        self.watch
            .check(&self.viewers, &self.files, &mut self.logger, now, depth)
    }

    /// Log one step after the session or link moved: its snapshot (the 3D scene), then the
    /// time series of each tick it passed (one sample per tick), then any viewer lost.
    /// While the needle rests, a step whose ticks were all thinned out logs nothing.
    pub fn log_step(&mut self, step: &mut StepLog, snap: &SceneSnapshot<'_>) -> Result<(), String> {
        let had_ticks = !step.ticks.is_empty();
        let logged = step.log_ticks(
            &mut self.logger,
            snap.controller.switching_threshold,
            &mut self.tally,
        )?;
        // A step without ticks (a linked run before the tracker sees the tip, or between its
        // samples) logs the scene only when it moved: the viewer keeps showing the last one.
        let moved = self
            .idle_snapshot
            .is_none_or(|(tip, roll)| tip != snap.tip.position || roll != snap.tip.base_roll);
        if logged || (!had_ticks && !self.logger.resting() && moved) {
            self.logger.log_snapshot(snap, false).map_err(log_failed)?;
            if !had_ticks {
                self.idle_snapshot = Some((snap.tip.position, snap.tip.base_roll));
            }
        }
        self.check_viewers(snap.time, snap.depth)
    }

    /// Close the stream and report the run (`sim_time` s, its metrics).
    pub fn finish(mut self, sim_time: f64, metrics: TrialMetrics) -> StreamOutcome {
        let held = self.logger.log_held_tick().map_err(|e| e.to_string());
        let flush = close(self.rec, self.logger).and(held);
        StreamOutcome {
            sim_time,
            wall_s: self.started.elapsed().as_secs_f64(),
            metrics,
            ticks: self.tally.ticks,
            controller_ticks: self.tally.controller_ticks,
            events: self.tally.events,
            flush,
            viewers: self.watch.reports(&self.viewers),
            files: self.files,
        }
    }
}

/// Open the stream into `sinks` (returned with the static scene) and log what does not change: the layout, the `needlesteer`
/// properties (`scenario`, `origin`, `version` and `extra`) and the static scene.
pub(super) fn open_recording(
    sc: &Scenario,
    scenario_text: &str,
    origin: &str,
    name: String,
    extra: &[(&'static str, String)],
    sinks: OpenSinks,
) -> Result<(Opened, SceneStatic), String> {
    let started = Instant::now();
    let OpenSinks {
        sinks,
        viewers,
        files,
    } = sinks;
    let mut builder = RecordingStreamBuilder::new(APPLICATION_ID)
        .enabled(true)
        .recording_name(name);
    if viewers.is_empty() {
        // Only files: no one watches live, so batch longer (see RECORDING_FLUSH_TICK).
        builder = builder.batcher_config(ChunkBatcherConfig {
            flush_tick: RECORDING_FLUSH_TICK,
            ..ChunkBatcherConfig::DEFAULT
        });
    }
    let rec = builder
        .set_sinks(sinks)
        .map_err(|e| format!("cannot open the Rerun stream: {e}"))?;
    let scene = SceneStatic::from_scenario(sc);
    let hints = LayoutHints {
        switching_threshold: Some(sc.controller.switching_threshold),
    };
    send_layout(&rec, APPLICATION_ID, &scene, &hints).map_err(log_failed)?;
    let mut props = AnyValues::default()
        .with_component::<rerun::components::Text>("scenario", [sc.name.as_str()])
        .with_component::<rerun::components::Text>("origin", [origin])
        .with_component::<rerun::components::Text>("version", [env!("CARGO_PKG_VERSION")]);
    for (k, v) in extra {
        props = props.with_component::<rerun::components::Text>(*k, [v.as_str()]);
    }
    rec.send_property("needlesteer", &props)
        .map_err(log_failed)?;
    let mut logger = SceneLogger::new(rec.clone());
    logger
        .log_static(&scene, scenario_text)
        .map_err(log_failed)?;
    Ok((
        Opened {
            rec,
            logger,
            watch: LossWatch::new(&viewers),
            viewers,
            files,
            tally: Tally::default(),
            started,
            idle_snapshot: None,
        },
        scene,
    ))
}

/// The error of a failed log call.
pub(super) fn log_failed(e: rerun::RecordingStreamError) -> String {
    format!("cannot log to the Rerun stream: {e}")
}

/// Notices, once per viewer, that a viewer stopped receiving, and says so in the recording.
pub(super) struct LossWatch {
    noticed: Vec<Option<(f64, f64)>>,
}

impl LossWatch {
    pub fn new(viewers: &[ViewerHandle]) -> Self {
        Self {
            noticed: vec![None; viewers.len()],
        }
    }

    /// Check every viewer at (time s, depth mm); a loss is noted in the `events` log.
    pub fn check(
        &mut self,
        viewers: &[ViewerHandle],
        files: &[String],
        logger: &mut SceneLogger,
        now: f64,
        depth: f64,
    ) -> Result<(), String> {
        for (i, v) in viewers.iter().enumerate() {
            if self.noticed[i].is_none()
                && let Some(loss) = v.loss()
            {
                self.noticed[i] = Some((now, depth));
                let rest = if files.is_empty() {
                    String::new()
                } else {
                    format!("; the rest is only in {}", files.join(" and "))
                };
                logger
                    .note(
                        now,
                        depth,
                        TextLogLevel::WARN,
                        format!(
                            "{now:7.2} s  {depth:6.1} mm  {} lost: {loss}{rest}",
                            v.label
                        ),
                    )
                    .map_err(log_failed)?;
            }
        }
        Ok(())
    }

    /// The per-viewer reports.
    pub fn reports(self, viewers: &[ViewerHandle]) -> Vec<ViewerReport> {
        viewers
            .iter()
            .zip(self.noticed)
            .map(|(v, noticed_at)| ViewerReport {
                label: v.label.clone(),
                handed_over: v.stats.handed_over(),
                missed: v.stats.missed(),
                loss: v.loss(),
                noticed_at,
            })
            .collect()
    }
}

/// Run trial `spec.trial` of the scenario, logging into `sinks`. Fails only if the recording
/// stream cannot be created or written (never because a viewer went away).
pub fn stream_session(spec: &StreamSpec<'_>, sinks: OpenSinks) -> Result<StreamOutcome, String> {
    let sc = spec.scenario;
    let (mut out, scene) = open_recording(
        sc,
        spec.scenario_text,
        spec.origin,
        format!("{} · seed {} trial {}", sc.name, spec.seed, spec.trial),
        &[
            ("seed", spec.seed.to_string()),
            ("trial", spec.trial.to_string()),
        ],
        sinks,
    )?;
    out.logger.set_image_rate(spec.image_rate);
    let mut session = Session::new(sc, &TrialDraw::draw(sc, spec.seed, spec.trial));
    let (metrics, _) = stream_insertion(&mut session, &mut out, &scene, spec.pacing, |_| {})?;
    Ok(out.finish(session.time(), metrics))
}

/// The one Rerun driver, for either kind of insertion: step it at the scenario's schedule to
/// its end, logging after each step its events (each also handed to `seen`), its snapshot and
/// its ticks' series, held to `pacing` (a linked run is on the wall clock already: pass
/// [`Pacing::AsFastAsPossible`]); then stop it and log the summary. Returns the metrics and
/// every event.
pub(super) fn stream_insertion<I: Insertion>(
    insertion: &mut I,
    out: &mut Opened,
    scene: &SceneStatic,
    pacing: Pacing,
    mut seen: impl FnMut(&Event),
) -> Result<(TrialMetrics, Vec<Event>), String> {
    let mut path = PathRecorder::new();
    let mut step = StepLog::default();
    let mut events = Vec::new();
    out.logger
        .log_snapshot(&insertion.snapshot(scene, &path.points), false)
        .map_err(log_failed)?;
    let pacer = Pacer::start(pacing);
    let mut heard = (&mut path, &mut step);
    drive(
        insertion,
        &mut Schedule,
        &mut heard,
        |insertion, (path, step)| {
            step.log_events(&mut out.logger, &mut out.tally, |e| {
                seen(e);
                events.push(e.clone());
            })?;
            // The exact end point (and any instant a step ends between ticks) joins the path.
            if let Some(p) = insertion.path_point() {
                path.push_point(p);
            }
            let now = insertion.time();
            let snap = insertion.snapshot(scene, &path.points);
            out.log_step(step, &snap)?;
            pacer.wait_for(now);
            Ok(())
        },
    )?;
    insertion.stop();
    let snap = insertion.snapshot(scene, &path.points);
    let metrics = insertion.metrics(&events);
    out.logger
        .log_summary(&metrics, snap.time, snap.depth)
        .map_err(log_failed)?;
    Ok((metrics, events))
}
