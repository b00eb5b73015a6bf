//! Streams a linked insertion to Rerun: the same scene, plots and events as a simulated run,
//! built from what the link measured (the tracked path, the estimate, s; no truth series). The
//! run drives the scenario's speed profile on the wall clock through the speed guard. With
//! `link.image_device`, the probe's received frames go to `world/ultrasound/image` too.

use std::time::Duration;

use super::drive::{StepLog, StreamOutcome, log_failed, open_recording};
use super::setup::OpenSinks;
use crate::events::Event;
use crate::link::{LinkedFinish, LinkedRun};
use crate::scenario::Scenario;
use crate::scene::PathRecorder;
use crate::session::TrialMetrics;

/// Run `run` (already connected) with `sc`'s speed profile, logging into `sinks`, with at most
/// `image_rate` received ultrasound images per second (the detections go at every frame).
pub fn stream_linked(
    sc: &Scenario,
    scenario_text: &str,
    origin: &str,
    run: &mut LinkedRun,
    sinks: OpenSinks,
    image_rate: f64,
) -> Result<(LinkedFinish, StreamOutcome, Vec<Event>), String> {
    let link = format!(
        "tracker {} robot {}",
        sc.link.tracker.as_deref().unwrap_or("?"),
        sc.link.robot.as_deref().unwrap_or("?")
    );
    let (mut out, scene) = open_recording(
        sc,
        scenario_text,
        origin,
        format!("{} · linked", sc.name),
        &[("link", link)],
        sinks,
    )?;
    out.logger.set_image_rate(image_rate);
    let mut path = PathRecorder::new();
    let mut step = StepLog::default();
    let mut all_events = Vec::new();
    let profile_start = run.time();
    let finish = loop {
        let v = sc.scheduled_speed(run.time() - profile_start);
        run.pump(v, Duration::from_millis(20), &mut (&mut path, &mut step));
        step.log_events(&mut out.logger, &mut out.tally, |e| {
            eprintln!("  {}", e.describe());
            all_events.push(e.clone());
        })?;
        let snap = run.snapshot(&scene, &path.points);
        out.log_step(&mut step, &snap)?;
        if let Some((sample, outcome)) = run.last_image() {
            let index = run.stats().images - run.stats().images_refused;
            out.logger
                .log_received_frame(
                    sample,
                    outcome,
                    &sc.ultrasound,
                    index,
                    snap.time,
                    snap.depth,
                )
                .map_err(log_failed)?;
        }
        if let Some(f) = run.finish() {
            run.stop_motion();
            break f;
        }
    };
    let snap = run.snapshot(&scene, &path.points);
    let metrics = TrialMetrics {
        reached: finish == LinkedFinish::TargetReached,
        rotations: run.steering().flips(),
        flip_depths_mm: all_events
            .iter()
            .filter_map(|e| match e {
                Event::FlipStarted { depth, .. } => Some(*depth),
                _ => None,
            })
            .collect(),
        target_error_mm: snap.controller.error_measured.unwrap_or(f64::NAN),
        duration_s: snap.time,
        ..TrialMetrics::default()
    };
    out.logger
        .log_summary(&metrics, snap.time, snap.depth)
        .map_err(log_failed)?;
    let end = snap.time;
    Ok((finish, out.finish(end, metrics), all_events))
}
