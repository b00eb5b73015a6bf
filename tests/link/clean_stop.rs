//! A clean stop of a linked run (docs/link.md, "Stopping"): SIGINT, SIGTERM and a panic in any
//! thread of `needlesteer headless --tracker …` all command speed 0 with the roll held before
//! the connections close, checked at peers that record the last command they received (the
//! pyigtl robot's command log, the rig's summary); `needlesteer rig` stops its needle on SIGINT.

use std::io::BufRead;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use super::peers::start_pyigtl_peer;
use super::process::wait_bounded;
use super::support::{linked_to, rig_on_a_free_port, short_scenario, spawn_rig};
use needlesteer::link::rig::RigOptions;

fn needlesteer() -> Command {
    Command::new(env!("CARGO_BIN_EXE_needlesteer"))
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "kill {sig} failed");
}

fn wall_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

fn log_lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

fn scenario_file(dir: &Path) -> std::path::PathBuf {
    let file = dir.join("short.toml");
    std::fs::write(&file, short_scenario().to_toml()).expect("scenario");
    file
}

/// headless linked to the pyigtl robot, mid-insertion, gets `sig`: it must exit with `code`,
/// and the robot's last command must be speed 0 at the roll target, before the dead-man.
fn headless_stops_on(sig: &str, code: i32, cause: &str) {
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("peer.log");
    let (mut peer, url) = start_pyigtl_peer(
        dir.path(),
        &[
            "--log".as_ref(),
            log.as_os_str(),
            "--duration".as_ref(),
            "60".as_ref(),
        ],
    );
    let mut headless = needlesteer()
        .arg("headless")
        .arg("--scenario")
        .arg(scenario_file(dir.path()))
        .args(["--tracker", &url, "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start headless");
    // Mid-insertion: the robot has been moving for a second.
    let t0 = Instant::now();
    let moving_since = loop {
        let moving = log_lines(&log)
            .into_iter()
            .find(|l| l["event"] == "command" && l["speed"].as_f64().is_some_and(|v| v > 0.0));
        if let Some(m) = moving {
            break m["t"].as_f64().expect("t");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the robot never moved"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    while wall_now() < moving_since + 1.5 {
        std::thread::sleep(Duration::from_millis(20));
    }
    let signalled = wall_now();
    signal(&headless, sig);
    let status = wait_bounded(&mut headless, Duration::from_secs(10));
    let out = headless.wait_with_output().expect("output");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(status.code(), Some(code), "exit status; stderr:\n{stderr}");
    assert!(
        stderr.contains("stopped:") && stderr.contains("speed 0 sent"),
        "headless says why it stopped:\n{stderr}"
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}\n{stderr}", String::from_utf8_lossy(&out.stdout)));
    assert_eq!(json["finish"], "stopped", "{json}");
    assert_eq!(json["stop_cause"], cause, "{json}");
    // Give the peer a moment past its dead-man to log a trip, if there were one.
    std::thread::sleep(Duration::from_millis(700));
    signal(&peer, "-TERM");
    let _ = wait_bounded(&mut peer, Duration::from_secs(10));
    let lines = log_lines(&log);
    let commands: Vec<&serde_json::Value> =
        lines.iter().filter(|l| l["event"] == "command").collect();
    let last = commands.last().expect("commands");
    assert_eq!(last["speed"].as_f64(), Some(0.0), "last command {last}");
    let roll_target = json["roll_target_rad"].as_f64().expect("roll target");
    let roll = last["roll"].as_f64().expect("roll");
    assert!(
        (roll - roll_target).abs() < 1e-5,
        "the roll is held: {roll} vs {roll_target}"
    );
    let first_stop = commands
        .iter()
        .filter(|c| c["t"].as_f64().is_some_and(|t| t >= signalled))
        .find(|c| c["speed"].as_f64() == Some(0.0))
        .expect("a stop after the signal");
    let delay = first_stop["t"].as_f64().expect("t") - signalled;
    eprintln!(
        "{sig}: speed 0 at the robot {:.1} ms after the signal",
        delay * 1e3
    );
    // Well inside the dead-man (0.5 s): the stop is the command's, not the dead-man's.
    assert!(delay < 0.4, "stop {delay} s after the signal");
    // The dead-man trips once commands stop, but it must find the robot already at rest: the
    // applied speed when it fires (the last speed change before it) is 0.
    let deadman = lines
        .iter()
        .position(|l| l["event"] == "state" && l["what"] == "deadman")
        .unwrap_or(lines.len());
    let speed_before = lines[..deadman]
        .iter()
        .rev()
        .find(|l| l["event"] == "state" && l["what"] == "speed")
        .and_then(|l| l["speed"].as_f64());
    assert_eq!(
        speed_before,
        Some(0.0),
        "the robot was still moving when the dead-man fired"
    );
}

#[test]
fn sigint_stops_the_robot_before_headless_exits_130() {
    headless_stops_on("-INT", 130, "interrupt");
}

#[test]
fn sigterm_stops_the_robot_before_headless_exits_143() {
    headless_stops_on("-TERM", 143, "terminate");
}

#[test]
fn a_panic_in_any_thread_stops_the_robot_and_the_recording_is_kept() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = short_scenario();
    let rig = rig_on_a_free_port(&sc, RigOptions::default());
    let url = format!("igtl://{}", rig.addr());
    let rrd = dir.path().join("linked.rrd");
    let out = needlesteer()
        .arg("headless")
        .arg("--scenario")
        .arg(scenario_file(dir.path()))
        .args(["--tracker", &url, "--json", "--panic-after", "2.5"])
        .arg("--save")
        .arg(&rrd)
        .output()
        .expect("run headless");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(101), "stderr:\n{stderr}");
    assert!(
        stderr.contains("injected fault") && stderr.contains("stopped:"),
        "{stderr}"
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(json["stop_cause"], "panic", "{json}");
    assert!(
        rrd.metadata().is_ok_and(|m| m.len() > 0),
        "the recording is saved"
    );
    assert!(stderr.contains("saved"), "{stderr}");
    std::thread::sleep(Duration::from_millis(100));
    let summary = rig.stop();
    let last = summary.last_command.expect("commands");
    assert_eq!(last.speed, 0.0, "{summary:?}");
    assert_eq!(summary.speed_at_end, 0.0, "{summary:?}");
    assert!(
        summary.max_speed_applied > 0.0,
        "it was moving: {summary:?}"
    );
}

#[test]
fn the_rig_stops_its_needle_on_sigint() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (mut rig, err, url) = spawn_rig(&scenario_file(dir.path()), &[]);
    // A client that keeps commanding 2 mm/s.
    let mut sc = short_scenario();
    sc.link.tracker = Some(url);
    sc.link.robot = sc.link.tracker.clone();
    let mut run = needlesteer::link::LinkedRun::new(&sc, needlesteer::steering::Resume::AfterFresh)
        .expect("linked");
    let mut trace = needlesteer::events::Trace::default();
    let end = Instant::now() + Duration::from_millis(1500);
    while Instant::now() < end {
        run.pump(2.0, Duration::from_millis(20), &mut trace);
    }
    signal(&rig, "-INT");
    let status = wait_bounded(&mut rig, Duration::from_secs(10));
    let mut rest = String::new();
    for l in err.lines().map_while(Result::ok) {
        rest.push_str(&l);
        rest.push('\n');
    }
    assert_eq!(status.code(), Some(130), "{rest}");
    assert!(
        rest.contains("interrupted by SIGINT") && rest.contains("needle stopped"),
        "the rig says so:\n{rest}"
    );
    let mut stdout = String::new();
    std::io::Read::read_to_string(&mut rig.stdout.take().expect("stdout"), &mut stdout)
        .expect("stdout");
    let summary: serde_json::Value = serde_json::from_str(stdout.trim()).expect("summary");
    assert!(
        summary["inserted_mm"].as_f64().is_some_and(|d| d > 0.0),
        "{summary}"
    );
    drop(run);
}

#[test]
fn a_panic_unwinding_through_the_runs_owner_stops_the_robot() {
    let rig = rig_on_a_free_port(&short_scenario(), RigOptions::default());
    let sc = linked_to(short_scenario(), rig.addr());
    let worker = std::thread::spawn(move || {
        let mut run =
            needlesteer::link::LinkedRun::new(&sc, needlesteer::steering::Resume::AfterFresh)
                .expect("linked");
        let mut trace = needlesteer::events::Trace::default();
        let end = Instant::now() + Duration::from_millis(1500);
        while Instant::now() < end {
            run.pump(2.0, Duration::from_millis(20), &mut trace);
        }
        panic!("the owner of the run panics mid-insertion");
    });
    assert!(worker.join().is_err(), "the worker panicked");
    let summary = rig.stop();
    assert!(summary.max_speed_applied > 0.0, "it moved: {summary:?}");
    let last = summary.last_command.expect("commands");
    assert_eq!(last.speed, 0.0, "{summary:?}");
    assert_eq!(summary.speed_at_end, 0.0, "{summary:?}");
}
