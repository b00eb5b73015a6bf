//! The app's state model driven directly (no window): teleoperation, autopilot, advisory
//! mode, the design assistant, recording and replay, and the faults that must not panic.
#![cfg(feature = "gui")]

use std::path::{Path, PathBuf};

use needlesteer::app::design_check::Status;
use needlesteer::app::model::{AppModel, ModelConfig, OperatorControls, REPEAT_REST_S};
use needlesteer::app::record::recording::RecordingSummary;
use needlesteer::app::record::replay::Replay;
use needlesteer::events::Event;
use needlesteer::scenario;
use needlesteer::steering::Authority;

/// The simulated session shown (every run here is simulated unless it links).
fn sim<B: std::borrow::Borrow<AppModel>>(m: &B) -> &needlesteer::session::Session {
    m.borrow().shown().session().expect("a simulated run")
}

fn model(dir: Option<&Path>) -> AppModel {
    let loaded = scenario::load("paper-set1").expect("bundled scenario");
    AppModel::new(
        loaded,
        ModelConfig {
            recordings_dir: dir.map(Path::to_path_buf),
            seed: 7,
            time_scale: 1.0,
        },
    )
}

const FRAME: f64 = 1.0 / 30.0;
pub(crate) const HOLD: OperatorControls = OperatorControls {
    insert_held: true,
    pedal: None,
    flip: false,
};
const IDLE: OperatorControls = OperatorControls {
    insert_held: false,
    pedal: None,
    flip: false,
};

/// Run frames until `done` or `max_frames` (bounded).
fn frames_until(
    m: &mut AppModel,
    input: OperatorControls,
    max_frames: usize,
    done: impl Fn(&AppModel) -> bool,
) -> usize {
    for i in 0..max_frames {
        if done(m) {
            return i;
        }
        m.advance(FRAME, &input);
    }
    max_frames
}

#[test]
fn holding_the_insert_key_advances_at_the_set_speed_and_release_stops() {
    let mut m = model(None);
    m.teleop.set_speed = 4.0;
    for _ in 0..60 {
        m.advance(FRAME, &HOLD);
    }
    let z = m.snapshot().tip.position.z;
    // 2 s at 4 mm/s; the tip angle is a few mrad, so depth ≈ arc length.
    assert!((z - 8.0).abs() < 0.02, "depth after 2 s at 4 mm/s: {z}");
    assert!((m.shown().time() - 2.0).abs() < 1e-9);
    for _ in 0..30 {
        m.advance(FRAME, &IDLE);
    }
    let z2 = m.snapshot().tip.position.z;
    assert_eq!(z2, z, "released: the depth must not change");
    // The pedal commands a fraction of the set speed.
    for _ in 0..30 {
        m.advance(
            FRAME,
            &OperatorControls {
                insert_held: false,
                pedal: Some(0.5),
                flip: false,
            },
        );
    }
    let z3 = m.snapshot().tip.position.z;
    assert!(
        (z3 - z2 - 2.0).abs() < 0.02,
        "1 s at half of 4 mm/s: {}",
        z3 - z2
    );
}

#[test]
fn pause_stops_the_insertion() {
    let mut m = model(None);
    m.teleop.paused = true;
    for _ in 0..30 {
        m.advance(FRAME, &HOLD);
    }
    assert_eq!(m.snapshot().tip.position.z, 0.0);
}

#[test]
fn autopilot_runs_a_full_insertion_with_flips_in_the_event_list() {
    let mut m = model(None);
    m.teleop.autopilot = true;
    let n = frames_until(&mut m, IDLE, 30 * 200, |m| m.shown().is_finished());
    assert!(m.shown().is_finished(), "not finished after {n} frames");
    let z = m.snapshot().tip.position.z;
    assert!(
        (z - 120.0).abs() < 1e-6,
        "ends at the target depth, got {z}"
    );
    let flips = m
        .shown()
        .views()
        .plots
        .events
        .iter()
        .filter(|e| matches!(e, Event::FlipStarted { .. }))
        .count();
    assert!(
        flips >= 2,
        "the controller flips during the insertion ({flips} flips)"
    );
    assert_eq!(flips, m.shown().views().plots.flips.len());
    assert!(
        m.shown()
            .views()
            .plots
            .events
            .iter()
            .any(|e| matches!(e, Event::TargetReached { .. }))
    );
    // Plot data: every tracker tick (20 Hz for 60 s) folded into depth columns, at most one
    // column per 0.05 mm of the path.
    let h = &m.shown().views().plots;
    assert!(h.ticks > 1000, "{} ticks", h.ticks);
    let depth = m.snapshot().tip.position.z;
    assert!(
        h.columns.len() as f64 <= depth / 0.05 + 2.0 && h.columns.len() > 100,
        "{} columns over {depth} mm",
        h.columns.len()
    );
}

#[test]
fn advisory_mode_waits_for_the_confirmation_and_records_the_reaction_time() {
    let mut m = model(None);
    m.set_authority(Authority::Advisory);
    m.teleop.autopilot = true;
    frames_until(&mut m, IDLE, 30 * 200, |m| {
        sim(&m).advice().is_some() || m.shown().is_finished()
    });
    assert!(
        sim(&m).advice().is_some(),
        "the controller should ask for a flip during the insertion"
    );
    let flips = sim(&m).flips();
    // Two seconds without confirmation: no flip happens.
    for _ in 0..60 {
        m.advance(FRAME, &IDLE);
    }
    assert_eq!(
        sim(&m).flips(),
        flips,
        "advisory mode must not flip on its own"
    );
    assert!(sim(&m).advice().is_some());
    m.advance(FRAME, &OperatorControls { flip: true, ..IDLE });
    assert_eq!(sim(&m).flips(), flips + 1);
    let rt = m
        .shown()
        .views()
        .reaction_times
        .last()
        .copied()
        .expect("reaction time recorded");
    assert!((2.0..3.0).contains(&rt), "reaction time {rt} s");
}

#[test]
fn design_panel_flags_an_eq11_violation_with_the_bound() {
    let mut m = model(None);
    let ok = m.design.check();
    assert_ne!(
        ok[0].status,
        Status::Violated,
        "paper-set1 holds eq. 11 (maybe marginally): {}",
        ok[0].text
    );
    m.design.input.b = 1.0;
    let lines = m.design.check();
    assert_eq!(lines[0].label, "eq. 11");
    assert_eq!(lines[0].status, Status::Violated);
    assert!(lines[0].text.contains("need b >"), "{}", lines[0].text);
    assert!(m.design.apply_suggestion());
    assert!(
        m.design.check().iter().all(|l| l.status == Status::Ok),
        "{:?}",
        m.design.check()
    );
    m.design.switching_threshold = 1e3;
    assert_eq!(m.design.check()[2].status, Status::Violated);
}

fn only_session(root: &Path) -> PathBuf {
    let dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .expect("sessions dir")
        .map(|e| e.expect("entry").path())
        .collect();
    assert_eq!(dirs.len(), 1, "{dirs:?}");
    dirs[0].clone()
}

#[test]
fn replay_of_a_recorded_session_reproduces_its_final_metrics() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let mut m = model(Some(tmp.path()));
    // A varied run: manual speed, a pause, autopilot, an advisory phase with a late confirmation.
    m.teleop.set_speed = 3.0;
    for _ in 0..90 {
        m.advance(FRAME, &HOLD);
    }
    for _ in 0..10 {
        m.advance(FRAME, &IDLE);
    }
    m.set_authority(Authority::Advisory);
    m.teleop.autopilot = true;
    frames_until(&mut m, IDLE, 30 * 200, |m| {
        sim(&m).advice().is_some() || m.shown().is_finished()
    });
    for _ in 0..15 {
        m.advance(FRAME, &IDLE);
    }
    m.advance(FRAME, &OperatorControls { flip: true, ..IDLE });
    m.set_authority(Authority::Automatic);
    frames_until(&mut m, IDLE, 30 * 300, |m| m.shown().is_finished());
    assert!(m.shown().is_finished());
    let live = sim(&m).metrics();
    drop(m);
    let dir = only_session(tmp.path());
    for f in [
        "scenario.toml",
        "meta.json",
        "ticks.csv",
        "events.jsonl",
        "inputs.csv",
        "summary.json",
    ] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let summary: RecordingSummary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary"))
            .expect("parse");
    assert!(summary.finished);
    assert_eq!(summary.metrics, live);
    assert_eq!(summary.reaction_times_s.len(), 1);
    let mut r = Replay::open(&dir).expect("open replay");
    // Seeking to the middle and back, then to the end, gives the recorded run exactly.
    r.seek(r.duration / 2.0);
    assert!(
        (r.time() - r.duration / 2.0).abs() < 0.1,
        "seek to the middle: {}",
        r.time()
    );
    assert!(!r.shown().is_finished());
    r.seek(1.0);
    assert!(r.time() <= 1.0 + 1e-9);
    r.seek_end();
    assert!(r.shown().is_finished());
    assert_eq!(
        r.shown().session().expect("a simulated replay").metrics(),
        summary.metrics
    );
    // The ticks CSV holds one row per tracker tick up to the end.
    let ticks = std::fs::read_to_string(dir.join("ticks.csv")).expect("ticks");
    let last: f64 = ticks
        .lines()
        .last()
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.parse().ok())
        .expect("last tick");
    assert!(
        (last - live.duration_s).abs() < 0.06,
        "last tick {last} vs duration {}",
        live.duration_s
    );
}

/// Bytes of every file in a recording folder.
fn folder_bytes(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .expect("recording folder")
        .map(|e| e.expect("entry").metadata().expect("metadata").len())
        .sum()
}

#[test]
fn an_idle_hour_stays_small_in_memory_and_on_disk_and_replays_exactly() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let mut m = model(Some(tmp.path()));
    // Insert a little, rest for an hour of frames, insert again, then let the autopilot finish.
    m.teleop.set_speed = 3.0;
    for _ in 0..60 {
        m.advance(FRAME, &HOLD);
    }
    let (columns, points) = (
        m.shown().views().plots.columns.len(),
        m.shown().views().path.points.len(),
    );
    for _ in 0..30 * 3600 {
        m.advance(FRAME, &IDLE);
    }
    let h = &m.shown().views().plots;
    assert!(h.ticks > 72_000, "{} ticks", h.ticks);
    assert!(
        h.columns.len() <= columns + 1,
        "the rest folds into one plot column: {} after {columns}",
        h.columns.len()
    );
    assert!(
        m.shown().views().path.points.len() <= points + 1,
        "the rest adds no path point"
    );
    let dir = only_session(tmp.path());
    let rest_bytes = folder_bytes(&dir);
    assert!(
        rest_bytes < 1_000_000,
        "an idle hour took {rest_bytes} bytes"
    );
    for _ in 0..30 {
        m.advance(FRAME, &HOLD);
    }
    m.teleop.autopilot = true;
    frames_until(&mut m, IDLE, 30 * 300, |m| m.shown().is_finished());
    assert!(m.shown().is_finished());
    let live = sim(&m).metrics();
    let (live_time, live_ticks) = (m.shown().time(), m.shown().views().plots.ticks);
    drop(m);
    // ticks.csv: every tick in motion, one a second at rest (with the rest's last one).
    let ticks = std::fs::read_to_string(dir.join("ticks.csv")).expect("ticks");
    let rows = ticks.lines().count() as u64 - 1;
    assert!(
        rows > 3600 && rows < live_ticks - 60_000,
        "{rows} rows of {live_ticks} ticks"
    );
    let mut r = Replay::open(&dir).expect("open replay");
    assert!(r.inputs.len() < 2000, "{} inputs", r.inputs.len());
    r.seek_end();
    assert_eq!(r.shown().time(), live_time, "bit-identical time");
    assert_eq!(r.shown().views().plots.ticks, live_ticks);
    assert_eq!(
        r.shown().session().expect("a simulated replay").metrics(),
        live
    );
}

#[test]
fn repeated_insertions_reset_between_runs_and_keep_memory_per_run() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let loaded = scenario::load("paper-set1").expect("bundled scenario");
    let mut m = AppModel::new(
        loaded,
        ModelConfig {
            recordings_dir: Some(tmp.path().to_path_buf()),
            seed: 7,
            time_scale: 100.0,
        },
    );
    m.teleop.autopilot = true;
    m.teleop.repeat_insertions = true;
    // A finished run stays on screen for REPEAT_REST_S of simulated time before the reset.
    frames_until(&mut m, IDLE, 30 * 60, |m| m.shown().is_finished());
    // The rest counts from the frame the run finished in (its whole step).
    let step = FRAME * 100.0;
    let frames = frames_until(&mut m, IDLE, 30 * 60, |m| m.trial() >= 1) + 1;
    let rested = frames as f64 * step;
    assert!(
        rested >= REPEAT_REST_S - 1e-9 && rested < REPEAT_REST_S + step,
        "the finished run rested {rested} s"
    );
    frames_until(&mut m, IDLE, 30 * 60, |m| m.trial() >= 3);
    assert!(m.trial() >= 3, "trial {}", m.trial());
    assert!(m.teleop.autopilot, "the autopilot drives every run");
    assert!(
        m.shown().views().plots.ticks < 2000,
        "the history is the current run's"
    );
    let finished = std::fs::read_dir(tmp.path())
        .expect("sessions")
        .filter(|e| {
            let p = e.as_ref().expect("entry").path().join("summary.json");
            std::fs::read_to_string(p)
                .ok()
                .and_then(|t| serde_json::from_str::<RecordingSummary>(&t).ok())
                .is_some_and(|s| s.finished && s.metrics.reached)
        })
        .count();
    assert!(finished >= 3, "{finished} finished recordings");
    assert!(m.app_time() > 3.0 * 60.0, "app time {}", m.app_time());
}

#[test]
fn an_unwritable_sessions_folder_warns_and_keeps_running() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let blocker = tmp.path().join("not-a-folder");
    std::fs::write(&blocker, "x").expect("write");
    let root = blocker.join("sessions");
    let mut m = model(Some(&root));
    let w = m.recording_warning().expect("a warning");
    assert!(
        w.contains(&root.display().to_string()),
        "says where it tried: {w}"
    );
    assert!(m.recording_dir().is_none());
    for _ in 0..30 {
        m.advance(FRAME, &HOLD);
    }
    assert!(m.snapshot().tip.position.z > 1.0);
}

#[test]
fn a_scenario_that_fails_to_parse_keeps_the_previous_one() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let bad = tmp.path().join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\n[needle]\ncurvature = \"not a number\"\n",
    )
    .expect("write");
    let mut m = model(None);
    let before = m.loaded().scenario.name.clone();
    assert!(!m.load_scenario(bad.to_str().expect("utf8")));
    let notice = m.notice.clone().expect("error shown");
    assert!(notice.contains("bad.toml"), "{notice}");
    assert_eq!(m.loaded().scenario.name, before);
    assert!(m.load_scenario("teaching"));
    assert_ne!(m.loaded().scenario.name, before);
}

/// A short linked scenario for the app against `needlesteer rig` on loopback, whose tracker
/// goes silent for 0.6 s after 2.5 s of motion.
fn linked_model(dir: Option<&Path>) -> (AppModel, needlesteer::link::rig::Rig) {
    linked_model_with(
        dir,
        None,
        needlesteer::link::rig::RigOptions {
            port: 0,
            tracker_stops_after: Some(2.5),
            tracker_silent_for: Some(0.6),
            ..Default::default()
        },
    )
}

/// The short linked scenario with `image_device` (the rig sends its probe's frames then)
/// against a rig with `options`.
pub(crate) fn linked_model_with(
    dir: Option<&Path>,
    image_device: Option<&str>,
    options: needlesteer::link::rig::RigOptions,
) -> (AppModel, needlesteer::link::rig::Rig) {
    let mut loaded = super::short_linked_scenario();
    let sc = &mut loaded.scenario;
    sc.link.image_device = image_device.map(str::to_string);
    let rig = needlesteer::link::rig::Rig::start(sc, &options).expect("rig");
    let mut m = AppModel::new(
        loaded,
        ModelConfig {
            recordings_dir: dir.map(Path::to_path_buf),
            seed: 7,
            time_scale: 1.0,
        },
    );
    m.teleop.set_speed = 5.0;
    m.link.tracker_url = format!("igtl://{}", rig.addr());
    assert!(m.connect_link(), "{:?}", m.notice);
    (m, rig)
}

/// Wall-clock frames (the linked rig runs on the wall clock) until `done`, at most `secs`.
pub(crate) fn wall_frames(
    m: &mut AppModel,
    input: OperatorControls,
    secs: f64,
    done: impl Fn(&AppModel) -> bool,
) {
    let end = std::time::Instant::now() + std::time::Duration::from_secs_f64(secs);
    while std::time::Instant::now() < end && !done(m) {
        m.advance(FRAME, &input);
        std::thread::sleep(std::time::Duration::from_millis(15));
    }
}

#[test]
fn linked_the_app_shows_what_is_measured_and_stale_data_waits_for_a_new_press() {
    use needlesteer::events::Alarm;
    let dir = tempfile::tempdir().unwrap();
    let (mut m, rig) = linked_model(Some(dir.path()));
    assert!(m.is_linked());
    // Hold insert: the needle goes in on the robot; the path is the tracked tip.
    wall_frames(&mut m, HOLD, 6.0, |m| {
        m.link_status().is_some_and(|s| s.alarm.is_some())
    });
    let st = m.link_status().expect("status").clone();
    assert_eq!(st.alarm, Some(Alarm::TrackerStale), "{st:?}");
    let snap = m.snapshot();
    assert!(snap.depth > 5.0 && snap.controller.error_true.is_none());
    assert!(snap.controller.error_measured.is_some());
    // The tracker saw the tip from 5 mm (1 s) to 2.5 s of motion: about 30 samples.
    assert!(
        m.shown().views().path.points.len() > 15,
        "{}",
        m.shown().views().path.points.len()
    );
    assert!(
        m.shown()
            .views()
            .plots
            .columns
            .iter()
            .all(|c| c.high.error_true.is_none())
    );
    // Still holding after the tracker is back: the needle stays stopped.
    wall_frames(&mut m, HOLD, 1.0, |_| false);
    let st = m.link_status().expect("status");
    assert_eq!((st.alarm, st.speed_sent), (Some(Alarm::TrackerStale), 0.0));
    assert!(
        st.sample_age.is_some_and(|a| a < 0.25),
        "tracker fresh again"
    );
    // Release and press again: motion resumes.
    m.advance(FRAME, &IDLE);
    wall_frames(&mut m, HOLD, 1.0, |m| {
        m.link_status().is_some_and(|s| s.speed_sent > 0.0)
    });
    let st = m.link_status().expect("status");
    assert_eq!(st.alarm, None);
    assert!(st.speed_sent > 0.0);
    assert!(m.shown().views().plots.events.iter().any(|e| matches!(
        e,
        Event::Alarm {
            alarm: Alarm::TrackerStale,
            ..
        }
    )));
    // Disconnect: the robot is stopped and the app is simulated again.
    m.disconnect_link();
    assert!(!m.is_linked());
    drop(rig);
}

#[test]
fn a_linked_session_replays_from_its_folder_and_the_slider_seeks_both_ways() {
    let dir = tempfile::tempdir().unwrap();
    let (mut m, rig) = linked_model(Some(dir.path()));
    // Hold insert through the tracker's silence (a latched alarm), release, press again, to
    // the target.
    wall_frames(&mut m, HOLD, 5.0, |_| false);
    // Release and press again every 2 s until the target (a busy machine can starve the
    // tracker into another latched alarm).
    for _ in 0..12 {
        m.advance(FRAME, &IDLE);
        wall_frames(&mut m, HOLD, 2.0, |m| {
            m.link_status().is_some_and(|s| s.finish.is_some())
        });
        if m.link_status().is_some_and(|s| s.finish.is_some()) {
            break;
        }
    }
    assert!(
        m.link_status().is_some_and(|s| s.finish.is_some()),
        "the linked run reached the target"
    );
    wall_frames(&mut m, IDLE, 0.3, |_| false);
    let live_events = m.shown().views().plots.events.clone();
    let live_points: Vec<_> = m.shown().views().path.points.clone();
    assert!(
        live_events.iter().any(|e| matches!(e, Event::Alarm { .. }))
            && live_events
                .iter()
                .any(|e| matches!(e, Event::TargetReached { .. })),
        "{live_events:?}"
    );
    m.disconnect_link();
    drop(rig);
    // The app's folders: the simulated run it opened with, the linked one, the simulated one
    // after the disconnect; only the linked one has a journal.
    let linked: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .expect("sessions")
        .map(|e| e.expect("entry").path())
        .filter(|d| d.join(needlesteer::link::JOURNAL_FILE).exists())
        .collect();
    assert_eq!(linked.len(), 1, "{linked:?}");
    let session = linked[0].clone();
    assert!(m.open_replay(&session), "{:?}", m.notice);
    let duration = m.replay().expect("replay").duration;
    assert!(m.replay().is_some_and(|r| r.linked().is_some()));
    m.seek_replay(duration + 1.0);
    assert_eq!(m.shown().views().plots.events, live_events, "the events");
    // Bit for bit (the first points' s is NaN, which `==` never equals).
    assert_eq!(
        format!("{:?}", m.shown().views().path.points),
        format!("{live_points:?}"),
        "the path"
    );
    let end_depth = m.snapshot().depth;
    assert!(end_depth > 39.0, "{end_depth}");
    // At the live run's first alarm, the replay is stopped there too.
    let alarm_at = live_events
        .iter()
        .find_map(|e| match e {
            Event::Alarm { time, .. } => Some(*time),
            _ => None,
        })
        .expect("an alarm");
    m.seek_replay(alarm_at + 0.01);
    let replayed_alarm = m
        .replay()
        .and_then(|r| r.linked())
        .and_then(|l| l.run().alarm());
    assert!(
        replayed_alarm.is_some(),
        "the replay has the alarm in force"
    );
    // Back to the middle: part of it; forward again: all of it.
    m.seek_replay(duration / 2.0);
    assert!(m.shown().views().plots.events.len() < live_events.len());
    assert!(m.snapshot().depth < end_depth);
    m.seek_replay(duration + 1.0);
    assert_eq!(m.shown().views().plots.events, live_events);
}

#[test]
fn linked_a_bad_url_keeps_the_simulated_rig_and_says_why() {
    let mut m = model(None);
    m.link.tracker_url = "http://nowhere".into();
    assert!(!m.connect_link());
    assert!(!m.is_linked());
    let n = m.notice.clone().unwrap_or_default();
    assert!(
        n.contains("link.tracker") && n.contains("igtl://HOST:PORT"),
        "{n}"
    );
}

#[test]
fn linked_with_ultrasound_frames_the_app_gets_the_probe_frame_and_its_plane_and_replays_them() {
    let dir = tempfile::tempdir().unwrap();
    let (mut m, rig) = linked_model_with(
        Some(dir.path()),
        Some("Image_Reference"),
        needlesteer::link::rig::RigOptions {
            port: 0,
            ..Default::default()
        },
    );
    wall_frames(&mut m, HOLD, 8.0, |m| {
        m.link_status()
            .and_then(|s| s.image.as_ref())
            .is_some_and(|i| i.index > 20 && i.outcome.detection.is_some())
    });
    let st = m.link_status().expect("status").clone();
    let img = st.image.as_ref().expect("ultrasound frames over the link");
    assert!(
        img.index > 20 && img.outcome.detection.is_some(),
        "{:?}",
        img.outcome
    );
    assert_eq!(img.gray.len(), (img.width * img.height) as usize);
    assert!(
        img.gray.iter().any(|&g| g > 200),
        "the needle's echo is bright"
    );
    // The 3D view's plane is the probe's, behind the tip.
    assert_eq!(st.view.plane_z, Some(img.outcome.plane_z));
    let snap = m.snapshot();
    assert!(
        snap.depth > img.outcome.plane_z,
        "{} vs {}",
        snap.depth,
        img.outcome.plane_z
    );
    assert_eq!(
        snap.image.map(|i| (i.index, i.placement)),
        Some((img.index, img.placement)),
        "the 3D scene draws the received frame"
    );
    m.disconnect_link();
    drop(rig);
    // The replay shows the frames the journal kept: none at its start, one by the end, on the
    // received frame's plane.
    let session = std::fs::read_dir(dir.path())
        .expect("sessions")
        .map(|e| e.expect("entry").path())
        .find(|d| d.join(needlesteer::link::JOURNAL_FILE).exists())
        .expect("the linked run's folder");
    assert!(m.open_replay(&session), "{:?}", m.notice);
    assert!(m.shows_linked_run());
    m.seek_replay(0.0);
    assert!(m.received_image().is_none() && m.snapshot().image.is_none());
    let duration = m.replay().expect("replay").duration;
    m.seek_replay(duration + 1.0);
    let replayed = m.received_image().expect("the replay shows a kept frame");
    // A frame of this run the journal kept, at or after the one the status showed: the rig
    // streams on until the link closes (on a loaded machine, seconds of frames).
    assert!(
        replayed.index > 10 && replayed.index <= img.index + 400,
        "{} vs {}",
        replayed.index,
        img.index
    );
    assert_eq!(replayed.placement.col_step, img.placement.col_step);
    assert_eq!(
        m.snapshot().image.map(|i| i.index),
        Some(replayed.index),
        "the replay's 3D scene draws it"
    );
}

/// The guard before an obstacle in the app (issue 24): holding insert, the needle stops outside
/// the vessel's margin and the snapshot every view reads says so; the clinician's flip turns the
/// path ahead away and the needle goes on while insert is held.
#[test]
fn the_app_stops_before_an_obstacle_and_a_flip_clears_the_way() {
    let mut loaded = scenario::load("avoid-obstacles").expect("bundled scenario");
    let sc = &mut loaded.scenario;
    sc.obstacles.truncate(1);
    sc.obstacles[0].center = Some([0.0, -4.0, 60.0]);
    sc.obstacles[0].radius = Some(1.5);
    sc.planner.rate = 0.0;
    sc.planner.look_ahead = 40.0;
    let mut m = AppModel::new(
        loaded,
        ModelConfig {
            recordings_dir: None,
            seed: 1,
            time_scale: 4.0,
        },
    );
    m.set_authority(Authority::Manual);
    let held = |m: &AppModel| m.snapshot().controller.clearance.is_some_and(|c| c.held);
    let frames = frames_until(&mut m, HOLD, 3000, held);
    assert!(frames < 3000, "never held: {:?}", sim(&m).metrics());
    assert_eq!(
        sim(&m).alarm(),
        Some(needlesteer::events::Alarm::ObstacleAhead)
    );
    let at = sim(&m).tip_position();
    frames_until(&mut m, HOLD, 30, |_| false);
    assert!(
        (sim(&m).tip_position() - at).length() < 1e-9,
        "moved while held"
    );
    let c = m.snapshot().controller.clearance.unwrap();
    assert!(c.ahead.unwrap() < 0.0 && c.tip.unwrap() > 0.0, "{c:?}");
    m.advance(FRAME, &OperatorControls { flip: true, ..HOLD });
    let freed = frames_until(&mut m, HOLD, 300, |m| !held(m));
    assert!(freed < 300, "still held after the flip");
    frames_until(&mut m, HOLD, 120, |_| false);
    assert!(sim(&m).tip_position().z > at.z + 1.0);
    assert!(sim(&m).metrics().min_clearance_mm.unwrap() >= 0.0);
}

#[test]
fn edits_of_the_world_are_recorded_replay_exactly_and_stay_for_the_next_run() {
    use needlesteer::scenario::WorldEdit;
    let tmp = tempfile::tempdir().expect("tempdir");
    let loaded = scenario::load("avoid-obstacles").expect("bundled scenario");
    let mut m = AppModel::new(
        loaded,
        ModelConfig {
            recordings_dir: Some(tmp.path().to_path_buf()),
            seed: 5,
            time_scale: 4.0,
        },
    );
    m.teleop.autopilot = true;
    // Half way, the target moves up and a sphere goes in below the way; a sphere over the
    // target is refused and changes nothing.
    frames_until(&mut m, IDLE, 30 * 60, |m| sim(m).tip_position().z >= 50.0);
    assert!(m.edit_world(WorldEdit::MoveTarget { x: 0.0, y: 1.0 }));
    let target = scenario::target_point(m.world());
    assert!(!m.edit_world(WorldEdit::AddSphere {
        center: target.to_array(),
        radius: 2.0,
        margin: 0.5,
    }));
    assert!(
        m.notice.as_deref().is_some_and(|n| n.contains("target")),
        "{:?}",
        m.notice
    );
    assert!(m.edit_world(WorldEdit::AddSphere {
        center: [0.0, -6.0, 85.0],
        radius: 1.0,
        margin: 0.5,
    }));
    assert_eq!(m.notice, None);
    assert_eq!(m.scene().obstacles.len(), 3);
    frames_until(&mut m, IDLE, 30 * 200, |m| m.shown().is_finished());
    let live = sim(&m).metrics();
    assert!(live.reached && !live.margin_entered, "{live:?}");
    assert!(live.target_error_mm.abs() < 1.0, "{live:?}");
    let world = m.world().clone();
    // The next run starts in the edited world.
    m.reset();
    assert_eq!(m.live_loaded().scenario.obstacles, world.obstacles);
    assert_eq!(m.live_loaded().scenario.target.deflection, 1.0);
    assert!(m.live_loaded().origin.ends_with("(edited)"));
    drop(m);
    let mut sessions: Vec<_> = std::fs::read_dir(tmp.path())
        .expect("sessions")
        .map(|e| e.expect("entry").path())
        .collect();
    sessions.sort();
    let first = &sessions[0];
    let inputs = std::fs::read_to_string(first.join("inputs.csv")).expect("inputs");
    assert_eq!(
        inputs
            .lines()
            .filter(|l| l.starts_with("add_sphere,"))
            .count(),
        1
    );
    assert_eq!(
        inputs
            .lines()
            .filter(|l| l.starts_with("move_target,"))
            .count(),
        1
    );
    let mut r = Replay::open(first).expect("open replay");
    r.seek_end();
    assert_eq!(r.shown().session().expect("simulated").metrics(), live);
    assert_eq!(r.loaded.scenario.obstacles.len(), 2, "the file as it was");
    // The next session's scenario file is the edited world.
    let next = scenario::Scenario::from_toml(
        &std::fs::read_to_string(sessions[1].join("scenario.toml")).expect("scenario"),
        "next",
    )
    .expect("parses");
    assert_eq!(next.obstacles, world.obstacles);
}

#[test]
fn linked_with_obstacles_the_app_draws_the_plan_the_controller_side_follows() {
    let mut loaded = super::short_linked_scenario();
    let sc = &mut loaded.scenario;
    sc.obstacles = scenario::load("avoid-obstacles")
        .expect("bundled scenario")
        .scenario
        .obstacles;
    sc.obstacles.truncate(1);
    sc.obstacles[0].center = Some([0.0, -3.0, 25.0]);
    // Within the plan's curvature bound over the short insertion of the stiffer needle.
    sc.target.deflection = 0.5;
    sc.design.curvature_estimate = 0.005;
    assert!(
        scenario::violations(sc).is_empty(),
        "{:?}",
        scenario::violations(sc)
    );
    let first = needlesteer::steering::first_plan(sc).expect("obstacles");
    assert!(first.is_ok(), "{first:?}");
    let options = needlesteer::link::rig::RigOptions {
        port: 0,
        ..Default::default()
    };
    let rig = needlesteer::link::rig::Rig::start(sc, &options).expect("rig");
    let mut m = AppModel::new(
        loaded,
        ModelConfig {
            recordings_dir: None,
            seed: 7,
            time_scale: 1.0,
        },
    );
    m.link.tracker_url = format!("igtl://{}", rig.addr());
    assert!(m.connect_link(), "{:?}", m.notice);
    wall_frames(&mut m, IDLE, 5.0, |m| m.link_status().is_some());
    let snap = m.snapshot();
    let plan = snap.plan.expect("the plan is drawn over the link too");
    assert!(
        plan.end().is_some_and(|e| (e.z - 40.0).abs() < 1e-6),
        "{plan:?}"
    );
    assert!(!snap.scene.obstacles.is_empty());
    // Editing is the simulated world's only.
    assert!(!m.edit_world(needlesteer::scenario::WorldEdit::RemoveObstacle { index: 0 }));
    assert!(
        m.notice.as_deref().is_some_and(|n| n.contains("rig")),
        "{:?}",
        m.notice
    );
    m.disconnect_link();
    drop(rig);
}

#[test]
fn an_exercise_attempt_is_scored_against_its_ghost_kept_and_replayed_with_the_ghost() {
    use needlesteer::app::teaching::TeachingOptions;
    let tmp = tempfile::tempdir().expect("tempdir");
    let db = tmp.path().join("history.sqlite");
    let sessions = tmp.path().join("sessions");
    let mut m = AppModel::new(
        scenario::load("paper-set1").expect("bundled scenario"),
        ModelConfig {
            recordings_dir: Some(sessions.clone()),
            seed: 9,
            time_scale: 8.0,
        },
    );
    let opts = TeachingOptions {
        trainee: Some("ada".into()),
        exercise: Some("manual".into()),
        db: Some(db.clone()),
        exercises: Some(tmp.path().join("no-such-folder")),
    };
    assert!(m.set_teaching(&opts, false), "{:?}", m.notice);
    assert_eq!(m.authority(), Authority::Manual);
    assert_eq!(
        m.live_loaded().scenario.name,
        m.teaching
            .curriculum
            .find("manual")
            .unwrap()
            .loaded
            .scenario
            .name
    );
    // An edit of the exercise's world is refused.
    assert!(!m.edit_world(needlesteer::scenario::WorldEdit::MoveTarget { x: 0.0, y: 1.0 }));
    // The trainee holds the insert key (2 mm/s, the exercise's) and never flips.
    assert_eq!(m.teleop.set_speed, 2.0);
    frames_until(&mut m, HOLD, 30 * 120, |m| m.shown().is_finished());
    let res = m.teaching.result.clone().expect("a result");
    assert!(m.teaching.card_open);
    assert!(
        !res.outcome.passed && res.outcome.ghost_passed,
        "{:?} ghost {:?}",
        res.outcome.score,
        res.outcome.ghost.score
    );
    assert_eq!(res.outcome.score.rotations, 0);
    assert!(res.outcome.ghost.score.rotations > 0);
    assert!(res.scored_in_ms < 500.0, "{} ms", res.scored_in_ms);
    let id = res.recorded.clone().expect("kept");
    assert_eq!(res.past.len(), 1);
    assert_eq!(res.past[0].id, id);
    // The ghost is drawn beside the trainee's path.
    assert!(m.snapshot().ghost.len() > 10);
    // Demo: the controller flies the next attempt, marked so; both are in the history.
    assert!(m.start_exercise("manual", true));
    assert_eq!(m.authority(), Authority::Automatic);
    frames_until(&mut m, IDLE, 30 * 120, |m| m.shown().is_finished());
    let res = m.teaching.result.clone().expect("a result");
    assert!(
        res.autopilot && res.outcome.passed,
        "{:?}",
        res.outcome.score
    );
    assert_eq!(res.past.len(), 2);
    let h = needlesteer::teaching::History::open(&db).unwrap();
    let rows = h.attempts(Some("ada")).unwrap();
    assert_eq!(rows.len(), 2);
    assert!(!rows[0].autopilot && rows[1].autopilot);
    let dir = PathBuf::from(rows[0].recording_dir.clone().expect("recorded"));
    drop(m);
    // The first attempt's replay draws its ghost up to the slider.
    let mut r = Replay::open(&dir).expect("replay");
    assert_eq!(r.meta.exercise.as_deref(), Some("manual"));
    assert!(r.ghost.len() > 10);
    r.seek(10.0);
    let mut m = model(None);
    assert!(m.open_replay(&dir));
    m.seek_replay(10.0);
    let shown = m.snapshot().ghost.len();
    m.seek_replay(f64::INFINITY);
    assert!(0 < shown && shown < m.snapshot().ghost.len(), "{shown}");
}

#[test]
fn in_an_exercise_a_reset_is_a_new_attempt_and_leaving_it_ends_the_exercise() {
    use needlesteer::app::teaching::TeachingOptions;
    let tmp = tempfile::tempdir().expect("tempdir");
    let mut m = model(None);
    let opts = TeachingOptions {
        trainee: Some("ada".into()),
        db: Some(tmp.path().join("h.sqlite")),
        exercises: Some(tmp.path().join("none")),
        ..TeachingOptions::default()
    };
    assert!(m.set_teaching(&opts, false));
    m.teaching.trainee.clear();
    assert!(
        !m.start_exercise("first-insertion", false),
        "a trainee is needed"
    );
    m.teaching.trainee = "ada".into();
    assert!(!m.start_exercise("no-such", false));
    assert!(
        m.notice
            .as_deref()
            .is_some_and(|n| n.contains("first-insertion"))
    );
    assert!(m.start_exercise("first-insertion", false));
    let first = m.teaching.attempt.as_ref().unwrap().trial;
    // Half way, R: the unfinished attempt is dropped and a new one begins.
    frames_until(&mut m, HOLD, 30 * 10, |_| false);
    m.reset();
    let second = m.teaching.attempt.as_ref().expect("a new attempt").trial;
    assert_eq!(second, first + 1);
    frames_until(&mut m, HOLD, 30 * 100, |m| m.shown().is_finished());
    let res = m.teaching.result.clone().expect("scored");
    assert_eq!(res.trial, second);
    assert_eq!(res.past.len(), 1, "only the finished attempt is kept");
    // After the end, R is another attempt at the same exercise.
    m.reset();
    assert!(m.teaching.attempt.is_some() && !m.teaching.card_open);
    // Another scenario leaves the exercise.
    assert!(m.load_scenario("paper-set2"));
    assert!(m.teaching.attempt.is_none() && m.teaching.exercise_run.is_none());
    m.reset();
    assert!(m.teaching.attempt.is_none());
}

/// A target dragged where no plan reaches from the tip (avoid-obstacles at 37 mm: the tip runs
/// below the lesion, and over the vessel there is no room to climb to +1 mm at the plan's
/// curvature bound) keeps the plan in hand, and the view says so: the clinician sees why the
/// plan did not follow the target.
/// avoid-obstacles with a sphere placed above the way at 35 mm (a Ctrl-click at 20 mm) and the
/// autopilot run on to 37 mm: the tip runs below the lesion, and from here no plan within the
/// curvature bound climbs to +1 mm over the vessel.
pub(crate) fn below_the_lesion_at_37_mm() -> AppModel {
    use needlesteer::scenario::WorldEdit;
    let mut m = AppModel::new(
        scenario::load("avoid-obstacles").expect("bundled scenario"),
        ModelConfig {
            recordings_dir: None,
            seed: 1,
            time_scale: 2.0,
        },
    );
    m.teleop.autopilot = true;
    frames_until(&mut m, IDLE, 3000, |m| m.live_snapshot().depth > 20.0);
    assert!(m.edit_world(WorldEdit::AddSphere {
        center: [0.0, 2.0, 35.0],
        radius: 1.0,
        margin: 0.5,
    }));
    frames_until(&mut m, IDLE, 3000, |m| m.live_snapshot().depth > 37.0);
    m
}

#[test]
fn a_dragged_target_no_plan_reaches_keeps_the_plan_and_says_so() {
    use needlesteer::scenario::WorldEdit;
    let mut m = below_the_lesion_at_37_mm();
    let end = |m: &AppModel| {
        m.live_snapshot()
            .plan
            .map(|p| p.polyline(1.0).last().copied())
    };
    let kept = |m: &AppModel| {
        m.live_snapshot()
            .controller
            .clearance
            .and_then(|c| c.refusal)
            .filter(|r| r.kept)
            .map(|r| (r.kind, r.remedy))
    };
    assert_eq!(kept(&m), None);
    let before = end(&m);
    assert!(
        m.edit_world(WorldEdit::MoveTarget { x: 0.0, y: -2.0 }),
        "{:?}",
        m.notice
    );
    assert_eq!(end(&m), before, "the plan in hand is kept");
    let (kind, remedy) = kept(&m).expect("the plan in hand is kept, and the overlay says so");
    assert_eq!(kind, "blocked");
    assert!(remedy.contains("planner.clearance"), "{remedy}");
    assert!(
        m.shown()
            .views()
            .plots
            .events
            .iter()
            .any(|e| e.describe().contains("no new plan, the last one is kept")),
        "no warning"
    );
}
