//! `needlesteer headless --tracker URL --robot URL`: a linked insertion with no window. Drives
//! the scenario's speed profile through the speed guard, ends when the measured depth reaches
//! the target depth, logs every event on standard error and, with `--json`, prints one object.

use anyhow::Result;
use serde_json::json;

use super::headless_args::HeadlessArgs;
use super::interrupt::{HELD, Stopped, TIMED_OUT, Unfinished};
use crate::events::{Alarm, Event, Observer};
use crate::link::{LinkedFinish, LinkedRun};
use crate::rerun_sink::{self, OpenSinks};
use crate::scenario::Scenario;
use crate::shutdown;
use crate::steering::Resume;

/// Keeps the events and echoes them to standard error.
#[derive(Default)]
struct EventLog {
    events: Vec<Event>,
}

impl Observer for EventLog {
    const WANTS_TICKS: bool = false;
    fn on_event(&mut self, event: &Event) {
        if !matches!(event, Event::Dropout { .. }) {
            eprintln!("  {}", event.describe());
        }
        self.events.push(event.clone());
    }
}

/// Run a linked insertion of `sc` (its `[link]` table already holds the flags).
pub fn stream_linked_insertion(
    args: &HeadlessArgs,
    sc: &Scenario,
    text: &str,
    origin: &str,
    sinks: Option<OpenSinks>,
) -> Result<()> {
    if let Err(e) = shutdown::install() {
        eprintln!("warning: {e}; Ctrl-C will leave the robot to its dead-man");
    }
    let l = &sc.link;
    eprintln!(
        "headless (linked): {} ({origin}); tracker {}, robot {}{}",
        sc.name,
        l.tracker.as_deref().unwrap_or("?"),
        l.robot.as_deref().unwrap_or("?"),
        l.publish
            .as_deref()
            .map(|p| format!(", publishing to {p}"))
            .unwrap_or_default()
    );
    let mut run = LinkedRun::new(sc, Resume::AfterFresh).map_err(anyhow::Error::msg)?;
    if let Some(path) = &args.journal {
        run.journal_to(path).map_err(anyhow::Error::msg)?;
    }
    args.link.inject_faults()?;
    let (finish, events) = drive(args, sc, text, origin, sinks, &mut run)?;
    let stats = run.stats().clone();
    let last = run.last_sample();
    let final_error = last.map(|s| s.position.y - sc.target.deflection);
    let flip_depths: Vec<f64> = events
        .iter()
        .filter_map(|e| match e {
            Event::FlipStarted { depth, .. } => Some(*depth),
            _ => None,
        })
        .collect();
    let alarms: Vec<serde_json::Value> = events
        .iter()
        .filter_map(|e| match e {
            Event::Alarm { time, depth, alarm } => {
                Some(json!({"time_s": time, "depth_mm": depth, "alarm": alarm, "message": alarm.message()}))
            }
            _ => None,
        })
        .collect();
    let replans = ReplanFigures::of(&events);
    let ms = |q: f64| stats.latency_quantile(q).map(|s| s * 1e3);
    let (robot_depth, robot_roll) = run.robot_state();
    let status = run.connections();
    print_summary(&run, finish, final_error);
    let cause = run.stop_cause();
    let unfinished = unfinished(finish, run.alarm(), run.steering(), sc.max_time());
    if let Some(c) = cause {
        eprintln!(
            "  stopped: {}: speed 0 sent with the roll held at {:.3} rad (robot at {} mm), connections closed",
            c.describe(),
            run.roll_target(),
            robot_depth.map_or("?".into(), |d| format!("{d:.2}"))
        );
    }
    if args.report {
        println!(
            "sample-to-command latency: p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms over {} samples",
            ms(0.5).unwrap_or(f64::NAN),
            ms(0.99).unwrap_or(f64::NAN),
            ms(1.0).unwrap_or(f64::NAN),
            stats.latencies.len()
        );
        if replans.count > 0 {
            println!(
                "re-plans: {} over {:.1} s, median interval {:.1} ms, most in one second {}",
                replans.count,
                replans.span_s,
                replans.median_interval_s * 1e3,
                replans.most_in_a_second
            );
        }
    }
    if args.json {
        let out = json!({
            "scenario": sc.name,
            "finish": finish,
            "rotations": run.steering().flips(),
            "flip_depths_mm": flip_depths,
            "final_measured_error_mm": final_error,
            "final_measured_tip_mm": last.map(|s| s.position.to_array()),
            "robot_depth_mm": robot_depth,
            "robot_roll_rad": robot_roll,
            "roll_target_rad": run.roll_target(),
            "duration_s": run.time(),
            "stop_cause": cause,
            "stop_reason": cause.map(|c| c.describe()),
            "alarm_at_end": run.alarm(),
            "unfinished_reason": unfinished.as_ref().map(|u| u.reason.clone()),
            "exit_code": match (&cause, &unfinished) {
                (Some(c), _) => c.exit_code(),
                (None, Some(u)) => u.code,
                (None, None) => 0,
            },
            "alarms": alarms,
            "stats": stats,
            "latency_ms": {"p50": ms(0.5), "p99": ms(0.99), "max": ms(1.0)},
            "replans": {
                "count": replans.count,
                "span_s": replans.span_s,
                "median_interval_s": replans.median_interval_s,
                "most_in_a_second": replans.most_in_a_second,
            },
            "connections": status,
        });
        println!("{out}");
    }
    match (cause, unfinished) {
        (Some(cause), _) => Err(Stopped { cause }.into()),
        (None, Some(u)) => Err(u.into()),
        (None, None) => Ok(()),
    }
}

/// The run's summary on standard error: how it ended, the ultrasound, each connection, the
/// journal and the latency compensation.
fn print_summary(run: &LinkedRun, finish: LinkedFinish, final_error: Option<f64>) {
    let stats = run.stats();
    let status = run.connections();
    eprintln!(
        "  {}: measured error {} mm, {} rotations, {} tracker samples, {} commands sent, {} alarms",
        match finish {
            LinkedFinish::TargetReached => "target depth reached",
            LinkedFinish::TimedOut => "timed out",
            LinkedFinish::Stopped => "stopped",
        },
        final_error.map_or("?".into(), |e| format!("{e:+.3}")),
        run.steering().flips(),
        stats.tracker_samples,
        stats.commands_sent,
        stats.alarms
    );
    if stats.images > 0 {
        eprintln!(
            "  ultrasound: {} frames, needle found in {}, {} refused{}",
            stats.images,
            stats.image_detections,
            stats.images_refused,
            stats
                .last_image_problem
                .as_ref()
                .map_or(String::new(), |p| format!(" (last: {p})"))
        );
    }
    for c in &status {
        eprintln!(
            "  {} ({}): {} messages, {} corrupt, {} unknown, {} reconnects",
            c.url,
            c.roles.join("+"),
            c.counts.messages,
            c.counts.corrupt(),
            c.counts.unknown_type,
            c.counts.connects.saturating_sub(1)
        );
    }
    if let Some(e) = run.journal_error() {
        eprintln!("warning: {e}");
    }
    if stats.latency_compensated_s > 0.0 {
        eprintln!(
            "  tracker latency compensated: {:.1} ms{}",
            stats.latency_compensated_s * 1e3,
            if stats.latency_measured_s.is_some() {
                " (measured from the timestamps)"
            } else {
                ""
            }
        );
    }
    if let Some(p) = &stats.latency_problem {
        eprintln!("warning: {p}");
    }
}

/// Connect `run` and drive it to its end, streaming it to `sinks` if there are any: how it
/// finished and its events.
fn drive(
    args: &HeadlessArgs,
    sc: &Scenario,
    text: &str,
    origin: &str,
    sinks: Option<OpenSinks>,
    run: &mut LinkedRun,
) -> Result<(LinkedFinish, Vec<Event>)> {
    let mut log = EventLog::default();
    let stopped_early = |e: String| match shutdown::requested() {
        Some(cause) => {
            eprintln!("  {e}: nothing was commanded");
            anyhow::Error::new(Stopped { cause })
        }
        None => anyhow::Error::msg(e),
    };
    let finish = match sinks {
        None => {
            run.wait_connected().map_err(stopped_early)?;
            crate::insertion::run_to_end(run, &mut log).map_err(anyhow::Error::msg)?;
            run.finish().unwrap_or(LinkedFinish::TimedOut)
        }
        Some(sinks) => {
            for v in &sinks.viewers {
                if let Some(loss) = v.loss() {
                    eprintln!(
                        "warning: {}: {loss}; running anyway (--keep-going)",
                        v.label
                    );
                } else {
                    eprintln!("  streaming to {}", v.label);
                }
            }
            run.wait_connected().map_err(stopped_early)?;
            let (finish, outcome, events) =
                rerun_sink::stream_linked(sc, text, origin, run, sinks, args.image_rate)
                    .map_err(anyhow::Error::msg)?;
            log.events = events;
            for f in &outcome.files {
                eprintln!("  saved {f}");
            }
            for v in &outcome.viewers {
                match &v.loss {
                    None => eprintln!("  {}: {} messages delivered", v.label, v.handed_over),
                    Some(loss) => eprintln!(
                        "warning: {} stopped receiving: {loss}; it missed {} messages",
                        v.label, v.missed
                    ),
                }
            }
            if let Err(e) = &outcome.flush {
                eprintln!("warning: not every sink confirmed the end of the stream: {e}");
            }
            finish
        }
    };
    Ok((finish, log.events))
}

/// Why a run that finished as `finish` with `alarm` in force did not reach the target depth,
/// and its exit status (`None`: it did, or it was stopped from outside, which has its own).
fn unfinished(
    finish: LinkedFinish,
    alarm: Option<Alarm>,
    steer: &crate::steering::Steering,
    max_time: f64,
) -> Option<Unfinished> {
    if finish != LinkedFinish::TimedOut {
        return None;
    }
    let ran_out = format!("insertion.max_time ({max_time:.1} s) ran out before the target depth");
    Some(match (alarm, steer.obstacle_hold()) {
        (Some(Alarm::ObstacleAhead), Some(hold)) => Unfinished {
            code: HELD,
            reason: format!(
                "stopped by the guard: the path ahead enters the margin of obstacle \"{}\" \
                 ({:.2} mm) and no plan avoids it; held from {:.1} s until {ran_out}",
                hold.obstacle, hold.clearance, hold.since
            ),
        },
        (Some(a), _) => Unfinished {
            code: HELD,
            reason: format!("{}: held until {ran_out}", a.message()),
        },
        (None, _) => Unfinished {
            code: TIMED_OUT,
            reason: format!("timed out: {ran_out}"),
        },
    })
}

/// How often the controller side re-planned during a linked run.
struct ReplanFigures {
    count: usize,
    /// From the first re-plan to the last, s.
    span_s: f64,
    /// The median time between successive re-plans, s (NaN with fewer than two).
    median_interval_s: f64,
    /// The most re-plans within any one second.
    most_in_a_second: usize,
}

impl ReplanFigures {
    fn of(events: &[Event]) -> Self {
        let times: Vec<f64> = events
            .iter()
            .filter_map(|e| match e {
                Event::Replanned { time, .. } => Some(*time),
                _ => None,
            })
            .collect();
        let mut gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        gaps.sort_by(f64::total_cmp);
        let most = (0..times.len())
            .map(|i| times[i..].partition_point(|t| *t < times[i] + 1.0))
            .max()
            .unwrap_or(0);
        Self {
            count: times.len(),
            span_s: times.last().zip(times.first()).map_or(0.0, |(b, a)| b - a),
            median_interval_s: gaps.get(gaps.len() / 2).copied().unwrap_or(f64::NAN),
            most_in_a_second: most,
        }
    }
}
