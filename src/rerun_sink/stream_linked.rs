//! Streams a linked insertion to Rerun through the one driver the simulated run uses
//! ([`stream_insertion`]): the same scene, plots and events, built from what the link measured
//! (the tracked path, the estimate, s; no truth series). The run drives the scenario's speed
//! profile on the wall clock through the speed guard. With `link.image_device`, the probe's
//! received frames go to `world/ultrasound/image` as the simulated probe's do.

use super::pacing::Pacing;
use super::setup::OpenSinks;
use super::stream::{StreamOutcome, open_recording, stream_insertion};
use crate::events::Event;
use crate::link::{LinkedFinish, LinkedRun};
use crate::scenario::Scenario;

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
    let (metrics, events) =
        stream_insertion(run, &mut out, &scene, Pacing::AsFastAsPossible, |e| {
            eprintln!("  {}", e.describe());
        })?;
    let finish = run.finish().unwrap_or(LinkedFinish::TimedOut);
    let end = run.time();
    Ok((finish, out.finish(end, metrics), events))
}
