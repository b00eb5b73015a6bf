//! The linked loop on loopback: needlesteer's controller side against the `rig` simulator and
//! scripted peers, one test per safety rule of docs/link.md.

use std::io::Write;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use super::support::*;
use needlesteer::events::Alarm;
use needlesteer::events::{Event, Trace};
use needlesteer::link::igtl::{self, Content, Header, PointElement, Timestamp};
use needlesteer::link::rig::{Rig, RigOptions, RigSummary};
use needlesteer::link::{LinkedFinish, LinkedRun};
use needlesteer::scenario::Scenario;
use needlesteer::steering::Resume;

fn rig_options() -> RigOptions {
    RigOptions {
        port: 0,
        ..RigOptions::default()
    }
}

fn pump_for(run: &mut LinkedRun, speed: f64, secs: f64, trace: &mut Trace) {
    let end = Instant::now() + Duration::from_secs_f64(secs);
    while Instant::now() < end && run.finish().is_none() {
        run.pump(speed, Duration::from_millis(20), trace);
    }
}

fn alarms(trace: &Trace) -> Vec<Alarm> {
    trace
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Alarm { alarm, .. } => Some(*alarm),
            _ => None,
        })
        .collect()
}

/// Trial `seed`/0 of `sc` through a rig on a free loopback port, to the target: the linked run,
/// its events and the rig's truth.
fn through_the_rig(sc: &Scenario, seed: u64) -> (LinkedRun, Trace, RigSummary) {
    let rig = Rig::start(
        sc,
        &RigOptions {
            seed,
            ..rig_options()
        },
    )
    .expect("rig");
    let linked = linked_to(sc.clone(), rig.addr());
    let mut run = LinkedRun::new(&linked, Resume::AfterFresh).expect("linked run");
    let mut trace = Trace::default();
    assert_eq!(
        to_the_end(&mut run, &mut trace),
        LinkedFinish::TargetReached
    );
    std::thread::sleep(Duration::from_millis(100));
    let truth = rig.stop();
    (run, trace, truth)
}

#[test]
fn the_linked_loop_through_the_rig_reaches_the_target() {
    let sc = short_scenario();
    let (run, trace, truth) = through_the_rig(&sc, 1);
    let tip = run.last_sample().expect("tracker samples");
    assert!(run.steering().flips() >= 1, "the controller flipped");
    assert_eq!(truth.roll_changes as u32, run.steering().flips());
    let measured = tip.position.y - sc.target.deflection;
    assert!(measured.abs() < 1.0, "measured error {measured}");
    assert!(
        truth.target_error_mm.abs() < 1.0,
        "true error {}",
        truth.target_error_mm
    );
    let z = truth.tip_mm[2];
    assert!(
        z > sc.insertion.depth - 0.3 && z <= sc.insertion.depth + 1.0,
        "true depth {z}"
    );
    assert!(alarms(&trace).is_empty(), "{:?}", alarms(&trace));
    let s = run.stats();
    assert!(s.tracker_samples > 100 && s.commands_sent > 100, "{s:?}");
    assert_eq!(truth.malformed_commands, 0);
    assert!(truth.max_speed_applied <= sc.link.max_speed);
}

#[test]
fn the_arrival_law_through_the_rig_lands_on_the_target() {
    // The same `Steering` as in process: its tip filter on what the rig's tracker reports, its
    // rotations sent to the rig's robot, the rig's true tip at the end.
    let mut sc = short_scenario();
    sc.controller.law = needlesteer::scenario::SteeringLaw::Arrival;
    let (run, trace, truth) = through_the_rig(&sc, 1);
    assert!(alarms(&trace).is_empty(), "{:?}", alarms(&trace));
    assert!(run.steering().arrival_prediction().is_some());
    assert_eq!(truth.roll_changes as u32, run.steering().flips());
    assert!(
        truth.target_error_mm.abs() < 0.3,
        "true error {}",
        truth.target_error_mm
    );
}

#[test]
fn a_silent_tracker_stops_the_needle_within_stale_after_plus_one_period() {
    let peer = ScriptedPeer::start(|_, stream, stop| {
        let start = Instant::now();
        let mut i = 0u32;
        while !stop.load(Ordering::Acquire) && start.elapsed() < Duration::from_secs(3) {
            let t = start.elapsed().as_secs_f32();
            // The tracker streams for 1 s, then goes silent; the robot keeps reporting.
            if i.is_multiple_of(2) && t < 1.0 && !send(stream, &tip_frame(0.0, 6.0 + t)) {
                return;
            }
            if !send(stream, &base_frame(6.0 + t)) {
                return;
            }
            i += 1;
            std::thread::sleep(Duration::from_millis(25));
        }
    });
    let sc = linked_to(short_scenario(), peer.addr);
    let mut run = LinkedRun::new(&sc, Resume::AfterFresh).expect("linked");
    let mut trace = Trace::default();
    pump_for(&mut run, 2.0, 2.0, &mut trace);
    assert_stopped_when_stale(&run, &sc, &peer.received(), &trace, "the last sample");
}

/// The needle moved before the newest tracker sample, the first stop after it came within
/// `stale_after` + one command period (30 ms slack), nothing moved after that stop, and the
/// only alarm is *tracker-stale*. `what` names the last sample in the message.
fn assert_stopped_when_stale(
    run: &LinkedRun,
    sc: &Scenario,
    cmds: &[Received],
    trace: &Trace,
    what: &str,
) {
    let last_sample = run.last_sample().expect("samples").arrival;
    assert!(
        cmds.iter()
            .any(|c| c.at < last_sample && c.command.speed > 0.0)
    );
    let first_stop = cmds
        .iter()
        .find(|c| c.at > last_sample && c.command.speed == 0.0)
        .expect("a stop command");
    let delay = first_stop.at.duration_since(last_sample).as_secs_f64();
    let limit = sc.link.stale_after + sc.link.command_period;
    assert!(
        delay <= limit + 0.03,
        "stopped {delay:.3} s after {what} (limit {limit})"
    );
    assert!(
        cmds.iter()
            .filter(|c| c.at > first_stop.at)
            .all(|c| c.command.speed == 0.0),
        "no motion while stale"
    );
    assert_eq!(alarms(trace), vec![Alarm::TrackerStale]);
}

#[test]
fn past_the_pre_insertion_without_the_tracker_the_needle_stops() {
    let peer = ScriptedPeer::start(|_, stream, stop| {
        let start = Instant::now();
        while !stop.load(Ordering::Acquire) && start.elapsed() < Duration::from_secs(2) {
            let d = if start.elapsed() < Duration::from_millis(400) {
                3.0
            } else {
                6.5
            };
            if !send(stream, &base_frame(d)) {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    });
    let sc = linked_to(short_scenario(), peer.addr);
    let mut run = LinkedRun::new(&sc, Resume::AfterFresh).expect("linked");
    let mut trace = Trace::default();
    pump_for(&mut run, 2.0, 1.0, &mut trace);
    let cmds = peer.received();
    assert!(
        cmds.iter().any(|c| c.command.speed == 2.0),
        "blind insertion up to 5 mm"
    );
    assert_eq!(cmds.last().expect("commands").command.speed, 0.0);
    assert_eq!(alarms(&trace), vec![Alarm::NoTrackerPastPreInsertion]);
}

#[test]
fn a_lost_robot_stops_motion_and_the_link_reconnects() {
    let peer = ScriptedPeer::start(|n, stream, stop| {
        let start = Instant::now();
        // The first connection dies after 0.4 s; the second stays.
        let life = if n == 1 { 0.4 } else { 3.0 };
        while !stop.load(Ordering::Acquire) && start.elapsed().as_secs_f64() < life {
            if !send(stream, &base_frame(3.0)) {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    });
    let sc = linked_to(short_scenario(), peer.addr);
    let mut run = LinkedRun::new(&sc, Resume::AfterFresh).expect("linked");
    let mut trace = Trace::default();
    pump_for(&mut run, 2.0, 1.5, &mut trace);
    assert_eq!(*peer.accepted.lock().unwrap(), 2, "reconnected once");
    let status = run.connections();
    assert_eq!(status[0].counts.connects, 2);
    let a = alarms(&trace);
    assert!(a.contains(&Alarm::RobotDisconnected), "{a:?}");
    assert!(run.client().is_some_and(|c| c.robot_connected()));
    // Motion resumed after 0.25 s of fresh robot state on the new connection.
    assert_eq!(run.guard_output().map(|g| g.speed), Some(2.0));
}

#[test]
fn corrupt_frames_are_counted_and_ignored() {
    let peer = ScriptedPeer::start(|_, stream, stop| {
        let mut bad_crc = tip_frame(0.0, 7.0);
        let last = bad_crc.len() - 1;
        bad_crc[last] ^= 0x55;
        let unknown = igtl::encode_raw("GET_STATUS", "X", Timestamp::now(), &[]).expect("raw");
        let mut nan = tip_frame(0.0, 7.0);
        let body = igtl::HEADER_SIZE;
        nan[body..body + 4].copy_from_slice(&f32::NAN.to_be_bytes());
        // Re-seal the CRC so only the NaN is wrong.
        let crc = igtl::crc64(&nan[body..]);
        nan[50..58].copy_from_slice(&crc.to_be_bytes());
        for f in [&bad_crc, &unknown, &nan] {
            send(stream, f);
        }
        let start = Instant::now();
        while !stop.load(Ordering::Acquire) && start.elapsed() < Duration::from_secs(2) {
            let t = start.elapsed().as_secs_f32();
            send(stream, &tip_frame(0.0, 6.0 + t));
            send(stream, &base_frame(6.0 + t));
            std::thread::sleep(Duration::from_millis(50));
        }
    });
    let sc = linked_to(short_scenario(), peer.addr);
    let mut run = LinkedRun::new(&sc, Resume::AfterFresh).expect("linked");
    let mut trace = Trace::default();
    pump_for(&mut run, 2.0, 1.0, &mut trace);
    let c = run.connections()[0].counts;
    assert_eq!(
        (c.crc_mismatch, c.unknown_type, c.non_finite),
        (1, 1, 1),
        "{c:?}"
    );
    assert_eq!(c.connects, 1, "the connection survived");
    assert!(run.stats().tracker_samples >= 10);
    assert!(alarms(&trace).is_empty());
}

#[test]
fn an_oversized_body_closes_the_connection_without_allocating_it() {
    let peer = ScriptedPeer::start(|n, stream, stop| {
        if n == 1 {
            let h = Header {
                version: 1,
                type_name: "TRANSFORM".into(),
                device_name: "NeedleTipToReference".into(),
                timestamp: Timestamp::now(),
                body_size: 3 << 30,
                crc: 0,
            };
            let mut bytes = Vec::new();
            h.write(&mut bytes);
            let _ = stream.write_all(&bytes);
            // Keep the socket open: needlesteer must close it.
            let start = Instant::now();
            while !stop.load(Ordering::Acquire) && start.elapsed() < Duration::from_secs(2) {
                if !send(stream, &[0u8; 1024]) {
                    return;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        } else {
            std::thread::sleep(Duration::from_millis(300));
        }
    });
    let sc = linked_to(short_scenario(), peer.addr);
    let mut run = LinkedRun::new(&sc, Resume::AfterFresh).expect("linked");
    let mut trace = Trace::default();
    pump_for(&mut run, 2.0, 0.8, &mut trace);
    let c = run.connections()[0].counts;
    assert_eq!(c.fatal, 1, "{c:?}");
    assert!(
        *peer.accepted.lock().unwrap() >= 2,
        "reconnected after closing"
    );
}

#[test]
fn a_jump_of_the_tracker_clock_re_anchors_it_instead_of_refusing_every_later_sample() {
    let peer = ScriptedPeer::start(|_, stream, stop| {
        let start = Instant::now();
        let mut k = 0u32;
        while !stop.load(Ordering::Acquire) && start.elapsed() < Duration::from_secs(2) {
            // The tracker's clock steps back by an hour after 10 samples.
            let base = 1.7e9 + if k < 10 { 3600.0 } else { 0.0 };
            let stamp = Timestamp::from_secs_f64(base + f64::from(k) * 0.05);
            let z = 6.0 + 0.1 * k as f32;
            if !send(stream, &tip_frame_at(0.0, z, stamp)) || !send(stream, &base_frame(z)) {
                return;
            }
            k += 1;
            std::thread::sleep(Duration::from_millis(50));
        }
    });
    let sc = linked_to(short_scenario(), peer.addr);
    let mut run = LinkedRun::new(&sc, Resume::AfterFresh).expect("linked");
    let mut trace = Trace::default();
    pump_for(&mut run, 2.0, 1.5, &mut trace);
    let s = run.stats();
    assert_eq!(s.tracker_resyncs, 1, "{s:?}");
    assert_eq!(s.tracker_late, 0, "{s:?}");
    assert!(s.tracker_samples >= 20, "{s:?}");
    assert!(alarms(&trace).is_empty(), "{:?}", alarms(&trace));
}

#[test]
fn the_estimated_tip_and_the_target_are_published() {
    let slicer = ScriptedPeer::start(|_, _, stop| {
        while !stop.load(Ordering::Acquire) {
            std::thread::sleep(Duration::from_millis(10));
        }
    });
    let mut sc = short_scenario();
    sc.link.publish = Some(format!("igtl://{}", slicer.addr));
    let (run, _, _) = through_the_rig(&sc, 1);
    std::thread::sleep(Duration::from_millis(100));
    let got = slicer.others.lock().unwrap().clone();
    let tips: Vec<[f32; 3]> = got
        .iter()
        .filter_map(|m| match &m.content {
            Content::Transform(t)
                if m.device_name == needlesteer::link::client::ESTIMATE_DEVICE =>
            {
                Some(t.translation())
            }
            _ => None,
        })
        .collect();
    let targets: Vec<&PointElement> = got
        .iter()
        .filter(|m| m.device_name == "Target")
        .filter_map(|m| match &m.content {
            Content::Point(p) => p.first(),
            _ => None,
        })
        .collect();
    assert!(tips.len() > 100, "{} tip estimates", tips.len());
    assert_eq!(targets.len(), tips.len());
    let [_, ty, tz] = targets[0].position;
    assert_eq!(
        (ty, tz),
        (sc.target.deflection as f32, sc.insertion.depth as f32)
    );
    // The last estimate is where the run ended (identity frames).
    let last = tips[tips.len() - 1];
    let tip = run.last_sample().expect("sample").position;
    assert!(
        (f64::from(last[2]) - tip.z).abs() < 0.5,
        "{last:?} vs {tip}"
    );
}

#[test]
fn tracker_dropouts_reach_the_estimator_as_gaps_and_the_loop_still_closes() {
    let sc = short_scenario();
    let rig = Rig::start(
        &sc,
        &RigOptions {
            dropout: 0.3,
            ..rig_options()
        },
    )
    .expect("rig");
    let linked = linked_to(sc.clone(), rig.addr());
    let mut run = LinkedRun::new(&linked, Resume::AfterFresh).expect("linked");
    let mut trace = Trace::default();
    let finish = to_the_end(&mut run, &mut trace);
    let truth = rig.stop();
    assert_eq!(finish, LinkedFinish::TargetReached);
    let s = run.stats();
    assert!(truth.tracker_dropouts > 20, "{truth:?}");
    assert!(
        s.tracker_gaps >= truth.tracker_dropouts / 2,
        "{s:?} vs {truth:?}"
    );
    // 30 % of the frames lost: the target is still reached within twice its radius.
    assert!(truth.target_error_mm.abs() < 2.0, "{truth:?}");
}

#[test]
fn the_rig_stops_and_holds_when_commands_stop_coming() {
    let sc = short_scenario();
    let rig = Rig::start(&sc, &rig_options()).expect("rig");
    let mut stream = std::net::TcpStream::connect(rig.addr()).expect("connect");
    stream
        .set_read_timeout(Some(Duration::from_millis(20)))
        .expect("timeout");
    let cmd = igtl::encode(&igtl::Message {
        device_name: "NeedleCommand".into(),
        timestamp: Timestamp::now(),
        content: Content::String(igtl::IgtlString::new("seq=1 speed=5.000000 roll=0.000000")),
    })
    .expect("encode");
    send(&mut stream, &cmd);
    let sent = Instant::now();
    let mut depths: Vec<(f64, f64)> = Vec::new();
    let mut dec = igtl::Decoder::new();
    let mut buf = [0u8; 4096];
    while sent.elapsed() < Duration::from_millis(1200) {
        if let Ok(n) = std::io::Read::read(&mut stream, &mut buf) {
            dec.push(&buf[..n]);
        }
        while let Ok(Some(igtl::Decoded::Message(m))) = dec.next() {
            if let Content::Transform(t) = &m.content
                && m.device_name == "NeedleBaseToRobot"
            {
                depths.push((sent.elapsed().as_secs_f64(), f64::from(t.translation()[2])));
            }
        }
    }
    let at = |secs: f64| {
        depths
            .iter()
            .rev()
            .find(|(t, _)| *t <= secs)
            .map(|(_, d)| *d)
            .expect("a report")
    };
    assert!(at(0.4) > 1.5, "moving at 5 mm/s: {}", at(0.4));
    // Dead-man at 0.5 s: at most 0.5 s × 5 mm/s = 2.5 mm, then held.
    assert!(at(0.7) <= 2.5 + 0.1, "{}", at(0.7));
    assert_eq!(at(0.7), at(1.15), "held after the dead-man");
    drop(stream);
    let truth = rig.stop();
    assert_eq!(truth.deadman_stops, 1);
    assert_eq!(truth.commands, 1);
}

/// The one real-time run of a whole paper experiment (about a minute): paper-set1 through the
/// rig over loopback gives the in-process run's flips ±1 and final error within 0.2 mm.
#[test]
fn paper_set1_through_the_rig_matches_the_in_process_run() {
    let sc = needlesteer::scenario::load("paper-set1")
        .expect("bundled")
        .scenario;
    let seed = sc.monte_carlo.seed;
    let in_process = needlesteer::session::Session::simulate(&sc, seed, 0);
    let (run, trace, truth) = through_the_rig(&sc, seed);
    let (a, b) = (run.steering().flips(), in_process.rotations);
    assert!(a.abs_diff(b) <= 1, "linked {a} flips, in-process {b}");
    let (ea, eb) = (truth.target_error_mm, in_process.target_error_mm);
    eprintln!("linked {a} flips, error {ea:+.4} mm; in-process {b} flips, error {eb:+.4} mm");
    assert!(
        (ea - eb).abs() <= 0.2,
        "linked error {ea:+.3} mm, in-process {eb:+.3} mm"
    );
    assert!(alarms(&trace).is_empty(), "{:?}", alarms(&trace));
}

#[test]
fn an_off_plane_target_through_the_rig_matches_the_in_process_run() {
    // The 3D controller on the tracked pose's x and y; the rig steps the same plant with its
    // rolls of any angle.
    let mut sc = short_scenario();
    sc.controller.kind = needlesteer::scenario::ControllerKind::Sliding3d;
    sc.target.lateral = 1.5;
    sc.target.deflection = 1.0;
    // A 40 mm insertion at 5 mm/s: a lighter derivative gain reaches the point in time (mean
    // 3D error 0.37 mm over 40 trials in process, against 1.25 mm with the scenario's b = 16 s).
    sc.controller.b = 4.0;
    let in_process = needlesteer::session::Session::simulate(&sc, 1, 0);
    let (run, trace, truth) = through_the_rig(&sc, 1);
    let (a, b) = (run.steering().flips(), in_process.rotations);
    let linked_3d = truth
        .target_error_mm
        .hypot(truth.tip_mm[0] - sc.target.lateral);
    let local_3d = in_process
        .target_error_mm
        .hypot(in_process.target_lateral_mm);
    eprintln!(
        "3D through the rig: {a} rolls, 3D error {linked_3d:.4} mm; in process: {b} rolls, {local_3d:.4} mm"
    );
    assert!(
        a >= 1 && a.abs_diff(b) <= 2,
        "linked {a} rolls, in-process {b}"
    );
    assert!(
        (linked_3d - local_3d).abs() <= 0.3 && linked_3d < 0.8,
        "linked 3D error {linked_3d:.3} mm, in-process {local_3d:.3} mm"
    );
    assert!(alarms(&trace).is_empty(), "{:?}", alarms(&trace));
}

/// The scenario with the tip tracked in the rig's ultrasound frames (OpenIGTLink IMAGE).
fn with_images(mut sc: Scenario) -> Scenario {
    sc.link.image_device = Some("Image_Reference".into());
    sc
}

#[test]
fn ultrasound_frames_over_the_link_steer_the_needle_to_the_target() {
    let sc = with_images(short_scenario());
    let (run, trace, truth) = through_the_rig(&sc, 1);
    // The same trial in process with the same probe model (sensing.kind = "image").
    let mut in_process = sc.clone();
    in_process.sensing.kind = needlesteer::scenario::SensingKind::Image;
    let reference = needlesteer::session::Session::simulate(&in_process, 1, 0);
    let s = run.stats();
    assert!(truth.image_frames > 100, "{truth:?}");
    assert!(
        s.images > 100 && s.image_detections * 10 >= s.images * 9,
        "the needle is found in most frames: {s:?}"
    );
    assert_eq!(s.images_refused, 0, "{s:?}");
    // Every tracker sample came from a frame (the rig's tip poses are not used).
    assert!(s.tracker_samples <= s.image_detections, "{s:?}");
    let (a, b) = (run.steering().flips(), reference.rotations);
    assert!(
        a >= 1 && a.abs_diff(b) <= 1,
        "linked {a} flips, in-process {b}"
    );
    // This short, strongly curving insertion ends about 1.3 mm off with the image tracker in
    // process too: the frames over the link must do as well as the in-process probe.
    let (ea, eb) = (truth.target_error_mm, reference.target_error_mm);
    eprintln!(
        "images over the link: {a} flips, error {ea:+.4} mm, {}/{} frames with the needle; \
         in process: {b} flips, error {eb:+.4} mm",
        s.image_detections, s.images
    );
    assert!(
        (ea - eb).abs() <= 0.3,
        "linked error {ea:+.3} mm, in-process {eb:+.3} mm"
    );
    let (_, out) = run.last_image().expect("frames");
    let z = out.plane_z;
    assert!(
        (truth.inserted_mm - sc.ultrasound.plane_offset - z).abs() < 1.0,
        "the plane sits behind the tip: {z}"
    );
    assert!(alarms(&trace).is_empty(), "{:?}", alarms(&trace));
}

#[test]
fn frames_without_the_needle_stop_it_within_stale_after_plus_one_period() {
    use needlesteer::link::Frames;
    use needlesteer::link::image_frame::image_of_gray;
    use needlesteer::scenario::{IDENTITY_4X4, UltrasoundSpec};
    use needlesteer::sensing::image::{PlaneContent, Window, synthesize};

    let peer = ScriptedPeer::start(|_, stream, stop| {
        let p = UltrasoundSpec::default();
        let frames = Frames::from_row_major(&IDENTITY_4X4).expect("identity");
        let start = Instant::now();
        let mut i = 0u64;
        while !stop.load(Ordering::Acquire) && start.elapsed() < Duration::from_secs(3) {
            let t = start.elapsed().as_secs_f64();
            let depth = 5.0 + 2.0 * t;
            // The needle is in the frames for 1 s, then the probe loses it; frames keep coming.
            if i.is_multiple_of(2) {
                let content = PlaneContent {
                    needle: (t < 1.0).then_some([0.0, 0.0]),
                    echogenicity: 1.0,
                };
                let gray = synthesize(&p, 5, i, &content, Window::full(&p)).to_gray8(&p);
                let img = image_of_gray(gray, depth - p.plane_offset, &p, &frames).expect("frame");
                let msg = igtl::Message {
                    device_name: "Image_Reference".into(),
                    timestamp: Timestamp::now(),
                    content: Content::Image(img),
                };
                if !send(stream, &igtl::encode(&msg).expect("encode")) {
                    return;
                }
            }
            if !send(stream, &base_frame(depth as f32)) {
                return;
            }
            i += 1;
            std::thread::sleep(Duration::from_millis(25));
        }
    });
    let sc = with_images(linked_to(short_scenario(), peer.addr));
    let mut run = LinkedRun::new(&sc, Resume::AfterFresh).expect("linked");
    let mut trace = Trace::default();
    pump_for(&mut run, 2.0, 2.0, &mut trace);
    let s = run.stats().clone();
    assert!(
        s.images > s.image_detections && s.image_detections > 5,
        "{s:?}"
    );
    assert_stopped_when_stale(
        &run,
        &sc,
        &peer.received(),
        &trace,
        "the last frame with the needle",
    );
}

/// Once connected, the run's speed profile to its end through the one run interface.
fn to_the_end(run: &mut LinkedRun, trace: &mut Trace) -> LinkedFinish {
    run.wait_connected().expect("connected");
    needlesteer::insertion::run_to_end(run, trace).expect("ran");
    run.finish().expect("finished")
}

/// The guard before an obstacle on a linked rig (issue 24): the controller side sees the path
/// ahead enter a margin that no plan avoids, the speed guard raises the alarm and sends speed
/// 0, and the rig's true tip stops outside the margin.
#[test]
fn the_guard_stops_a_linked_needle_before_an_obstacle_no_plan_avoids() {
    let mut sc = short_scenario();
    sc.obstacles = vec![sphere("bone", [0.0, sc.target.deflection, 25.0], 6.0, 0.5)];
    assert!(needlesteer::scenario::violations(&sc).is_empty());
    let rig = Rig::start(&sc, &rig_options()).expect("rig");
    let linked = linked_to(sc.clone(), rig.addr());
    let mut run = LinkedRun::new(&linked, Resume::AfterFresh).expect("linked run");
    assert!(run.steering().plan().is_none(), "no way round it");
    run.wait_connected().expect("connected");
    let mut trace = Trace::default();
    let end = Instant::now() + Duration::from_secs(15);
    while Instant::now() < end && !alarms(&trace).contains(&Alarm::ObstacleAhead) {
        run.pump(sc.insertion.speed, Duration::from_millis(20), &mut trace);
    }
    // (A loaded machine may add a brief stale spell; the obstacle's alarm is what stands.)
    assert!(
        alarms(&trace).contains(&Alarm::ObstacleAhead),
        "{:?}",
        alarms(&trace)
    );
    pump_for(&mut run, sc.insertion.speed, 1.0, &mut trace);
    assert_eq!(
        run.guard_output().and_then(|g| g.alarm),
        Some(Alarm::ObstacleAhead)
    );
    assert_eq!(run.guard_output().map(|g| g.speed), Some(0.0));
    std::thread::sleep(Duration::from_millis(100));
    let truth = rig.stop();
    let tip = glam::DVec3::from_array(truth.tip_mm);
    let clearance = (tip - glam::DVec3::new(0.0, sc.target.deflection, 25.0)).length() - 6.5;
    assert!(
        (0.0..sc.planner.look_ahead + 1.0).contains(&clearance),
        "the true tip {tip:?} is {clearance:.2} mm from the margin"
    );
}

/// Re-planning off the control thread (issue 38): a re-plan the planner needs 1.5 s for (3D,
/// an obstacle just before the target that no arc gets round, the tree free to grow everywhere
/// else until the time budget) does not stop
/// the command heartbeat; the look-ahead holds the needle once the answer is a period late.
/// (That a refusal keeps the needle held is
/// `the_guard_stops_a_linked_needle_before_an_obstacle_no_plan_avoids`.)
#[test]
fn the_command_heartbeat_goes_on_while_the_planner_works() {
    use needlesteer::link::LinkRecord;
    let mut sc = short_scenario();
    sc.controller.kind = needlesteer::scenario::ControllerKind::Sliding3d;
    let before = sc.insertion.depth - 4.0;
    sc.obstacles = vec![sphere(
        "bone",
        [0.0, sc.target.deflection, before],
        1.5,
        0.5,
    )];
    sc.planner.time_budget = 1.5;
    // The look-ahead meets the margin 20 mm before it, where the target is still in reach.
    sc.planner.look_ahead = 20.0;
    sc.planner.max_nodes = 1_000_000;
    sc.planner.max_samples = 100_000_000;
    assert!(needlesteer::scenario::violations(&sc).is_empty());
    let rig = Rig::start(&sc, &rig_options()).expect("rig");
    let mut run =
        LinkedRun::new(&linked_to(sc.clone(), rig.addr()), Resume::AfterFresh).expect("run");
    run.keep_records();
    run.wait_connected().expect("connected");
    let mut trace = Trace::default();
    let mut records = Vec::new();
    let end = Instant::now() + Duration::from_secs(20);
    while Instant::now() < end
        && !records
            .iter()
            .any(|r| matches!(r, LinkRecord::PlanAnswered { .. }))
    {
        run.pump(sc.insertion.speed, Duration::from_millis(20), &mut trace);
        records.extend(run.take_records());
    }
    pump_for(&mut run, sc.insertion.speed, 0.5, &mut trace);
    records.extend(run.take_records());
    let _ = rig.stop();
    let answered = records
        .iter()
        .find_map(|r| match r {
            LinkRecord::PlanAnswered { at_ns, .. } => Some(*at_ns),
            _ => None,
        })
        .expect("the planner answered");
    let sent: Vec<u64> = records
        .iter()
        .filter_map(|r| match r {
            LinkRecord::Sent { at_ns, .. } => Some(*at_ns),
            _ => None,
        })
        .collect();
    // Commands went out all the while the planner worked (a plan on the control thread
    // would leave a gap of 1.5 s).
    let widest = sent.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
    assert!(
        widest < 500_000_000,
        "a {} ms gap between commands",
        widest / 1_000_000
    );
    let during = sent
        .iter()
        .filter(|&&t| t + 1_000_000_000 < answered)
        .count();
    assert!(
        during > 5,
        "{during} commands in the second before the answer"
    );
    // Held before the answer came.
    let alarm_at = trace.events.iter().find_map(|e| match e {
        Event::Alarm {
            alarm: Alarm::ObstacleAhead,
            time,
            ..
        } => Some(*time),
        _ => None,
    });
    let alarm_at = alarm_at.expect("the obstacle's alarm");
    assert!(
        alarm_at * 1e9 < answered as f64,
        "held at {alarm_at} s, answered at {answered} ns: {:?}",
        trace.events
    );
}

/// A tracked moving target through the rig (issue 24): the rig's tracker sends where the target
/// is (`TargetToReference`), the controller side steers to it, and the needle lands on the moved
/// target; a run that does not listen for it lands where the target was.
#[test]
fn a_tracked_target_that_steps_is_followed_through_the_rig() {
    let mut sc = short_scenario();
    sc.target.motion.kind = needlesteer::scenario::MotionKind::Step;
    sc.target.motion.at_depth = 8.0;
    sc.target.motion.by = [0.0, 0.8, 0.0];
    assert!(needlesteer::scenario::violations(&sc).is_empty());
    let (run, _, truth) = through_the_rig(&sc, 1);
    assert!(
        truth.target_frames > 50,
        "{} target frames",
        truth.target_frames
    );
    assert!(run.stats().target_samples > 50);
    let moved = glam::DVec3::from_array(truth.target_mm);
    assert!(
        (moved.y - (sc.target.deflection + 0.8)).abs() < 1e-6,
        "{moved:?}"
    );
    assert!((run.target() - moved).length() < 1e-3, "{:?}", run.target());
    let followed = truth.target_error_mm;
    // Not listening for the target (another device name): it steers to where it was.
    let mut deaf = sc.clone();
    deaf.link.target_device = "SomeOtherMarker".into();
    let rig = Rig::start(&sc, &rig_options()).expect("rig");
    let mut run = LinkedRun::new(&linked_to(deaf, rig.addr()), Resume::AfterFresh).expect("run");
    let mut trace = Trace::default();
    assert_eq!(
        to_the_end(&mut run, &mut trace),
        LinkedFinish::TargetReached
    );
    std::thread::sleep(Duration::from_millis(100));
    let ignored = rig.stop().target_error_mm;
    assert_eq!(run.stats().target_samples, 0);
    let planned = glam::DVec3::new(sc.target.lateral, sc.target.deflection, sc.insertion.depth);
    assert_eq!(run.target(), planned);
    // The same trial in process, where the session hands the target to the controller side.
    let in_process = needlesteer::session::Session::simulate(&sc, 1, 0).target_error_mm;
    eprintln!(
        "followed {followed:+.3} mm, ignored {ignored:+.3} mm, in process {in_process:+.3} mm"
    );
    // The link delivers what the session does: the same landing, to a few hundredths.
    assert!(
        (followed - in_process).abs() < 0.1 && ignored < followed - 0.05,
        "followed {followed:+.3} mm, ignored {ignored:+.3} mm, in process {in_process:+.3} mm"
    );
}
