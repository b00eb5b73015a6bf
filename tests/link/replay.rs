//! Replay of a linked run (docs/link.md, "Replay"): the journal of what the controller side took
//! in, replayed through the same controller side with no connection, gives the live run's
//! ticks, events, estimates, decisions and commands bit for bit.

use std::time::{Duration, Instant};

use super::support::{linked_to, rig_on_a_free_port, short_scenario, sphere};
use needlesteer::events::Trace;
use needlesteer::link::journal::{read_records, write_records};
use needlesteer::link::rig::RigOptions;
use needlesteer::link::{LinkRecord, LinkedFinish, LinkedRun, NeedleCommand};
use needlesteer::steering::{Authority, Resume};

fn bits(c: &NeedleCommand) -> (u64, u64, u64) {
    (c.seq, c.speed.to_bits(), c.roll.to_bits())
}

/// A linked run of `sc` through a rig with `options`, keeping its journal, once connected.
fn journaled_run(
    sc: needlesteer::scenario::Scenario,
    options: RigOptions,
) -> (
    LinkedRun,
    needlesteer::link::rig::Rig,
    needlesteer::scenario::Scenario,
) {
    let rig = rig_on_a_free_port(&sc, options);
    let linked = linked_to(sc, rig.addr());
    let mut run = LinkedRun::new(&linked, Resume::OnPress).expect("linked");
    run.keep_records();
    run.wait_connected().expect("connected");
    (run, rig, linked)
}

/// The commands a journal says were sent.
fn sent_commands(records: &[LinkRecord]) -> Vec<(u64, u64, u64)> {
    records
        .iter()
        .filter_map(|r| match r {
            LinkRecord::Sent { command, .. } => Some(bits(command)),
            _ => None,
        })
        .collect()
}

#[test]
fn a_linked_run_replays_from_its_journal_bit_for_bit() {
    let (mut run, rig, linked) = journaled_run(
        short_scenario(),
        RigOptions {
            seed: 4,
            dropout: 0.1,
            ..RigOptions::default()
        },
    );
    let mut live = Trace::default();
    // The clinician: advisory mode for a while (flips confirmed by hand), then automatic,
    // pressing again now and then.
    run.set_authority(Authority::Advisory);
    let t0 = Instant::now();
    let mut switched = false;
    while run.finish().is_none() && t0.elapsed() < Duration::from_secs(25) {
        run.pump(5.0, Duration::from_millis(20), &mut live);
        let t = t0.elapsed().as_secs_f64();
        if !switched && t > 3.0 {
            run.clinician_flip(&mut live);
            run.set_authority(Authority::Automatic);
            switched = true;
        }
        if ((t * 10.0) as u64).is_multiple_of(20) {
            run.release();
        }
    }
    assert_eq!(run.finish(), Some(LinkedFinish::TargetReached));
    run.stop_motion();
    let records = run.take_records();
    let live_flips = run.steering().flips();
    let live_estimate = run.steering().last_estimate();
    drop(run);
    let _ = rig.stop();

    // Through the file format.
    let mut file = Vec::new();
    write_records(&mut file, &records).expect("write");
    let read = read_records(file.as_slice()).expect("read");
    assert_eq!(read, records);

    let sent = sent_commands(&records);
    assert!(sent.len() > 100, "{} commands", sent.len());
    assert!(live.ticks.len() > 50 && live_flips >= 1);

    let mut replay = LinkedRun::replayer(&linked, Resume::OnPress);
    let mut replayed = Trace::default();
    let mut replay_sent = Vec::new();
    for r in &read {
        replay_sent.extend(replay.replay(r, &mut replayed).iter().map(bits));
    }
    assert_eq!(replay_sent, sent, "the commands");
    assert_eq!(
        replayed.ticks, live.ticks,
        "the ticks: estimates, s, decisions"
    );
    assert_eq!(replayed.events, live.events, "the events");
    assert_eq!(replay.steering().flips(), live_flips);
    assert_eq!(replay.steering().last_estimate(), live_estimate);
    assert_eq!(replay.finish(), Some(LinkedFinish::TargetReached));
}

#[test]
fn a_journal_cut_short_by_a_crash_reads_to_its_last_whole_line() {
    let records = [
        LinkRecord::Started {
            wall: 1.5e9,
            scenario: Box::new(short_scenario()),
            resume: Resume::OnPress,
            plans_off_thread: false,
        },
        LinkRecord::Release { at_ns: 10 },
    ];
    let mut file = Vec::new();
    write_records(&mut file, &records).expect("write");
    file.extend_from_slice(b"{\"kind\":\"robot\",\"at_");
    assert_eq!(read_records(file.as_slice()).expect("read"), records);
    let bad = b"{\"kind\":\"nonsense\"}\n{\"kind\":\"release\",\"at_ns\":1}\n";
    let err = read_records(&bad[..]).expect_err("a bad line mid-file");
    assert!(err.starts_with("line 1:"), "{err}");
}

#[test]
fn headless_journals_and_replay_checks_every_command_against_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = dir.path().join("short.toml");
    std::fs::write(&scenario, short_scenario().to_toml()).expect("scenario");
    let (rig, _err, url) = super::support::spawn_rig(&scenario, &["--once"]);
    let journal = dir.path().join("run.jsonl.gz");
    let needlesteer = || std::process::Command::new(env!("CARGO_BIN_EXE_needlesteer"));
    let out = needlesteer()
        .arg("headless")
        .arg("--scenario")
        .arg(&scenario)
        .args(["--tracker", &url, "--json", "--journal"])
        .arg(&journal)
        .output()
        .expect("headless");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let live: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let _ = rig.wait_with_output();
    // `replay FILE --json`, which must succeed: its JSON and its standard error.
    let replay = |file: &std::path::Path| {
        let out = needlesteer()
            .arg("replay")
            .arg(file)
            .arg("--json")
            .output()
            .expect("replay");
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{stderr}");
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        (json, stderr)
    };
    let (replayed, stderr) = replay(&journal);
    assert_eq!(replayed["first_difference"], serde_json::Value::Null);
    assert!(
        replayed["commands_replayed"].as_u64().unwrap_or(0) > 100,
        "{replayed}"
    );
    assert_eq!(replayed["commands_replayed"], replayed["commands_recorded"]);
    assert_eq!(replayed["rotations"], live["rotations"]);
    assert_eq!(replayed["finish"], "target-reached");
    assert_eq!(replayed["complete"], true);
    assert!(!stderr.contains("ends before the run did"), "{stderr}");
    assert_eq!(
        replayed["final_measured_error_mm"],
        live["final_measured_error_mm"]
    );

    // Cut about half way (a crash, a full disk), between an input and the command it caused:
    // what it holds is replayed, the command past its end is no difference, and it says that
    // the journal ends before the run did.
    let records = needlesteer::link::journal::read_journal(&journal).expect("read");
    let cut = dir.path().join("cut.jsonl");
    let at = (records.len() / 2..records.len())
        .find(|&k| matches!(records[k], LinkRecord::Sent { .. }))
        .expect("a command in the second half");
    let mut half = Vec::new();
    write_records(&mut half, &records[..at]).expect("write");
    std::fs::write(&cut, half).expect("write");
    let (replayed, stderr) = replay(&cut);
    assert!(
        replayed["commands_past_the_end"].as_u64().unwrap_or(0) >= 1,
        "{replayed}"
    );
    assert_eq!(replayed["complete"], false, "{replayed}");
    assert_eq!(replayed["first_difference"], serde_json::Value::Null);
    assert!(stderr.contains("ends before the run did"), "{stderr}");

    // Not a journal: a clear error, not a panic.
    let bad = dir.path().join("bad.jsonl");
    std::fs::write(&bad, "{\"kind\":\"release\",\"at_ns\":1}\n").expect("write");
    let out = needlesteer()
        .arg("replay")
        .arg(&bad)
        .output()
        .expect("replay");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("not a link journal"), "{stderr}");
}

#[test]
fn a_replay_shows_the_ultrasound_frames_the_journal_kept_at_the_image_rate() {
    let mut sc = short_scenario();
    sc.link.image_device = Some("Image_Reference".into());
    let (mut run, rig, linked) = journaled_run(
        sc,
        RigOptions {
            seed: 2,
            ..RigOptions::default()
        },
    );
    let mut live = Trace::default();
    let t0 = Instant::now();
    while run.finish().is_none() && t0.elapsed() < Duration::from_secs(25) {
        run.pump(5.0, Duration::from_millis(20), &mut live);
    }
    assert_eq!(run.finish(), Some(LinkedFinish::TargetReached));
    run.stop_motion();
    let frames = run.stats().images;
    let newest = run.received_image().expect("frames").clone();
    let records = run.take_records();
    drop(run);
    let _ = rig.stop();

    let kept: Vec<(u64, &needlesteer::link::JournalImage)> = records
        .iter()
        .filter_map(|r| match r {
            LinkRecord::Image { at_ns, image } => Some((*at_ns, &**image)),
            _ => None,
        })
        .collect();
    // While the needle moves, two frames a second of the tracker's many.
    let span = (kept.last().expect("frames kept").0 - kept[0].0) as f64 * 1e-9;
    assert!(span > 1.0, "{span} s of frames");
    let rate = (kept.len() - 1) as f64 / span;
    assert!(
        (1.5..=2.2).contains(&rate) && (kept.len() as u64) * 5 < frames,
        "{} of {frames} frames kept over {span:.2} s: {rate:.2} a second",
        kept.len()
    );
    for (_, kept) in &kept {
        let img = kept.decode().expect("a kept frame decodes");
        assert!(img.is_whole() && img.gray.iter().any(|&g| g > 0));
        assert!(
            img.outcome.detection.is_some(),
            "the needle is in the kept frames"
        );
    }
    assert!(newest.index >= kept.last().expect("kept").1.index());

    // Through the file format exactly (the frames are JPEGs in memory too).
    let mut file = Vec::new();
    write_records(&mut file, &records).expect("write");
    let read = read_records(file.as_slice()).expect("read");
    assert_eq!(read, records);
    let jpeg_bytes: usize = kept
        .iter()
        .map(|(_, i)| serde_json::to_string(i).expect("json").len())
        .sum();
    eprintln!(
        "{} frames kept: {:.1} kB each as base64 JPEG",
        kept.len(),
        jpeg_bytes as f64 / kept.len() as f64 / 1e3
    );

    // The replay shows each kept frame from its instant on, and its commands are the live
    // ones (the frames are for the picture: the samples they gave are their own records).
    let mut replay = LinkedRun::replayer(&linked, Resume::OnPress);
    let mut replayed = Trace::default();
    let scene = needlesteer::scene::SceneStatic::from_scenario(&linked);
    assert!(replay.received_image().is_none());
    let (mut shown, mut replay_sent) = (0, Vec::new());
    for r in &read {
        replay_sent.extend(replay.replay(r, &mut replayed).iter().map(bits));
        if let LinkRecord::Image { image, .. } = r {
            let decoded = image.decode().expect("decodes");
            assert_eq!(replay.received_image().map(|i| &**i), Some(&decoded));
            shown += 1;
        }
        if let (Some(img), Some(t)) = (replay.received_image(), r.at_ns()) {
            let snapshot_image = replay
                .snapshot_with_image(&scene, &[])
                .image
                .map(|i| (i.index, i.placement));
            assert_eq!(
                snapshot_image,
                Some((img.index, img.placement)),
                "at {t} ns"
            );
        }
    }
    assert_eq!(shown, kept.len());
    let sent = sent_commands(&records);
    assert_eq!(replay_sent, sent);
    assert_eq!(replayed.ticks, live.ticks);
}

/// A run with a tracked moving target among obstacles (issue 24) replays from its journal: the
/// target samples, the predictions and re-plans they lead to, every command, tick and event.
#[test]
fn a_tracked_moving_target_among_obstacles_replays_bit_for_bit() {
    let mut sc = short_scenario();
    sc.target.motion.kind = needlesteer::scenario::MotionKind::Sine;
    sc.target.motion.amplitude = [0.0, 0.8, 0.0];
    sc.target.motion.period = 3.0;
    sc.obstacles = vec![sphere(
        "lesion",
        [0.0, sc.target.deflection + 2.5, 25.0],
        0.6,
        0.3,
    )];
    assert!(needlesteer::scenario::violations(&sc).is_empty());
    let (mut run, rig, linked) = journaled_run(sc, RigOptions::default());
    let mut live = Trace::default();
    let t0 = Instant::now();
    while run.finish().is_none() && t0.elapsed() < Duration::from_secs(25) {
        run.pump(5.0, Duration::from_millis(20), &mut live);
    }
    run.stop_motion();
    let records = run.take_records();
    assert!(run.stats().target_samples > 50);
    let live_aim = run.steering().aim();
    drop(run);
    let _ = rig.stop();
    let targets = records
        .iter()
        .filter(|r| matches!(r, LinkRecord::Target { .. }))
        .count();
    assert!(targets > 50, "{targets} target records");
    // Its re-plans were answered off the control thread, each answer taken at its record.
    assert!(
        records
            .iter()
            .any(|r| matches!(r, LinkRecord::PlanAnswered { .. })),
        "no re-plan answered"
    );
    let mut file = Vec::new();
    write_records(&mut file, &records).expect("write");
    let read = read_records(file.as_slice()).expect("read");
    assert_eq!(read, records);
    let mut replay = LinkedRun::replayer(&linked, Resume::OnPress);
    let mut replayed = Trace::default();
    let mut replay_sent = Vec::new();
    for r in &read {
        replay_sent.extend(replay.replay(r, &mut replayed).iter().map(bits));
    }
    assert_eq!(replay_sent, sent_commands(&records), "the commands");
    assert_eq!(replayed.ticks, live.ticks, "the ticks");
    assert_eq!(replayed.events, live.events, "the events");
    assert_eq!(replay.steering().aim(), live_aim);
}
