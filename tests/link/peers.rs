//! Against implementations nobody here wrote: a pyigtl 0.3.4 tracker + robot (tests/peers/
//! pyigtl_rig.py) closing the loop with `needlesteer headless --tracker`, and a peer built on
//! the OpenIGTLink C++ reference library (tests/peers/cpp) that parses needlesteer's commands
//! and sends the transforms needlesteer reads. Both are installed by scripts/test.sh.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::support::*;
use needlesteer::events::Trace;
use needlesteer::link::{LinkedRun, NeedleCommand};
use needlesteer::steering::Resume;

pub(super) fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Python with pyigtl 0.3.4: `PYIGTL_PYTHON` or the test virtualenv. Panics with instructions.
pub(super) fn python() -> PathBuf {
    let p = std::env::var_os("PYIGTL_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"));
    let ok = Command::new(&p)
        .args(["-c", "import pyigtl"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        ok,
        "{} cannot import pyigtl: run the tests through scripts/test.sh (it installs pyigtl==0.3.4 \
         into .venv), or set PYIGTL_PYTHON",
        p.display()
    );
    p
}

/// The C++ peer: `NEEDLESTEER_IGTL_PEER` or target/igtl-peer/igtl_peer. Panics with instructions.
fn cpp_peer() -> PathBuf {
    let p = std::env::var_os("NEEDLESTEER_IGTL_PEER")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target/igtl-peer/igtl_peer"));
    assert!(
        p.is_file(),
        "{} is missing: run the tests through scripts/test.sh (it builds tests/peers/cpp against \
         Debian's libopenigtlink-dev), or `tests/peers/build_cpp_peer.sh target/igtl-peer`",
        p.display()
    );
    p
}

/// The C++ peer on a free port sending `pairs` transform pairs: the child and its port.
fn start_cpp_peer(pairs: u32) -> (std::process::Child, u16) {
    let mut peer = Command::new(cpp_peer())
        .args(["0", &pairs.to_string(), "10"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the C++ peer");
    let mut err = BufReader::new(peer.stderr.take().expect("stderr"));
    let mut line = String::new();
    let port = loop {
        line.clear();
        assert!(
            err.read_line(&mut line).expect("read") > 0,
            "peer ended early"
        );
        if let Some(p) = line.trim().strip_prefix("LISTENING ") {
            break p.parse::<u16>().expect("port");
        }
    };
    // The rest of stderr is drained, so the peer never blocks on a full pipe.
    std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
    (peer, port)
}

pub(super) fn wait_for_file(path: &Path, limit: Duration) -> String {
    let start = Instant::now();
    while start.elapsed() < limit {
        if let Ok(s) = std::fs::read_to_string(path)
            && !s.trim().is_empty()
        {
            return s;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("{} did not appear within {limit:?}", path.display());
}

/// The pyigtl tracker + robot (`tests/peers/pyigtl_rig.py`) on a free port, with the short
/// scenario's needle and `extra` flags: the child and its `igtl://` URL.
pub(super) fn start_pyigtl_peer(
    dir: &Path,
    extra: &[&std::ffi::OsStr],
) -> (std::process::Child, String) {
    let port_file = dir.join("port");
    let peer = Command::new(python())
        .arg(root().join("tests/peers/pyigtl_rig.py"))
        .args(["--port", "0", "--port-file"])
        .arg(&port_file)
        .args(["--curvature", "0.006", "--noise", "0.05", "--seed", "3"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start the pyigtl peer");
    let port = wait_for_file(&port_file, Duration::from_secs(20));
    (peer, format!("igtl://127.0.0.1:{}", port.trim()))
}

#[test]
fn headless_closes_the_loop_through_a_pyigtl_peer() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = short_scenario();
    let scenario_file = dir.path().join("short.toml");
    std::fs::write(&scenario_file, sc.to_toml()).expect("write scenario");
    let (peer, url) = start_pyigtl_peer(
        dir.path(),
        &[
            "--exit-on-disconnect".as_ref(),
            "--duration".as_ref(),
            "60".as_ref(),
        ],
    );
    let out = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
        .arg("headless")
        .arg("--scenario")
        .arg(&scenario_file)
        .args(["--tracker", &url, "--json"])
        .output()
        .expect("run needlesteer headless");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "headless failed:\n{stderr}");
    let result: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {stderr}"));
    assert_eq!(result["finish"], "target-reached", "{result}");
    let flips = result["rotations"].as_u64().expect("rotations");
    assert!(flips >= 1, "{result}");
    let err = result["final_measured_error_mm"].as_f64().expect("error");
    assert!(err.abs() < 1.0, "measured error {err}");
    let peer_out = peer.wait_with_output().expect("peer exit");
    let summary: serde_json::Value = serde_json::from_slice(
        peer_out
            .stdout
            .split(|b| *b == b'\n')
            .rfind(|l| l.starts_with(b"{"))
            .expect("peer summary line"),
    )
    .expect("peer JSON");
    let z = summary["z"].as_f64().expect("z");
    assert!(
        z > 39.7 && z <= 41.0,
        "true depth at the peer {z}: {summary}"
    );
    assert_eq!(summary["flips"].as_u64(), Some(flips), "{summary}");
    assert_eq!(summary["malformed_commands"].as_u64(), Some(0), "{summary}");
    assert!(
        summary["commands_received"].as_u64().unwrap_or(0) > 100,
        "{summary}"
    );
}

#[test]
fn the_openigtlink_reference_library_reads_our_commands_and_we_read_its_transforms() {
    let (peer, port) = start_cpp_peer(40);
    let sc = linked_to(short_scenario(), ([127, 0, 0, 1], port).into());
    let mut run = LinkedRun::new(&sc, Resume::AfterFresh).expect("linked");
    let mut trace = Trace::default();
    let end = Instant::now() + Duration::from_millis(2400);
    while Instant::now() < end {
        run.pump(1.0, Duration::from_millis(20), &mut trace);
    }
    let samples = run.stats().tracker_samples;
    assert!(samples >= 30, "{samples} tip transforms read");
    let last = run.last_sample().expect("a sample").position;
    let want = [0.0, 0.1 * 39.0, 5.0 + 0.1 * 39.0];
    for (got, want) in last.to_array().iter().zip(want) {
        assert!((got - want).abs() < 1e-4, "{last} vs {want:?}");
    }
    assert_eq!(run.robot_state().0.map(|d| (d * 10.0).round()), Some(89.0));
    drop(run);
    let out = peer.wait_with_output().expect("peer exit");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        !stdout.contains("CRCFAIL") && !stdout.contains("BADHEADER"),
        "{stdout}"
    );
    let commands: Vec<NeedleCommand> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("NeedleCommand "))
        .map(|c| NeedleCommand::parse(c).expect("the library's copy of our text parses"))
        .collect();
    assert!(commands.len() >= 20, "{stdout}");
    assert!(commands.windows(2).all(|w| w[1].seq > w[0].seq));
    assert!(commands.iter().any(|c| c.speed == 1.0));
}

/// A short scenario with a lesion beside the way: it has a plan (the committed arc, then one
/// arc to the target), published to `publish`.
fn with_a_lesion_beside_the_way(publish: String) -> needlesteer::scenario::Scenario {
    let mut sc = short_scenario();
    // Beside the way (a 40 mm insertion has no room to go round one in it).
    sc.obstacles = vec![sphere(
        "lesion",
        [0.0, sc.target.deflection + 2.5, 25.0],
        0.6,
        0.3,
    )];
    sc.link.publish = Some(publish);
    sc
}

/// The plan published for 3D Slicer as the OpenIGTLink C++ library reads it: `POINT` (what
/// Slicer's OpenIGTLinkIF turns into a markups list), its points in order along the plan.
#[test]
fn the_openigtlink_reference_library_reads_the_published_plan() {
    let (peer, port) = start_cpp_peer(30);
    // One connection: the tracker's, the robot's and the publish URL are the same.
    let url = format!("igtl://127.0.0.1:{port}");
    let sc = linked_to(
        with_a_lesion_beside_the_way(url),
        ([127, 0, 0, 1], port).into(),
    );
    let mut run = LinkedRun::new(&sc, Resume::AfterFresh).expect("linked");
    let want = run.steering().plan().expect("a plan").polyline(2.0);
    let mut trace = Trace::default();
    let end = Instant::now() + Duration::from_millis(1800);
    while Instant::now() < end {
        run.pump(1.0, Duration::from_millis(20), &mut trace);
    }
    drop(run);
    let out = peer.wait_with_output().expect("peer exit");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!stdout.contains("CRCFAIL"), "{stdout}");
    let plan = stdout
        .lines()
        .find(|l| l.starts_with("POINT Plan "))
        .unwrap_or_else(|| panic!("no plan read by the library:\n{stdout}"));
    let f: Vec<&str> = plan.split_whitespace().collect();
    assert_eq!(f[2].parse::<usize>().unwrap(), want.len(), "{plan}");
    assert_eq!(
        (f[3], f[7]),
        ("Plan-000", format!("Plan-{:03}", want.len() - 1).as_str())
    );
    let at = |i: usize| {
        glam::DVec3::new(
            f[i].parse().unwrap(),
            f[i + 1].parse().unwrap(),
            f[i + 2].parse().unwrap(),
        )
    };
    assert!(
        (at(4) - want[0]).length() < 1e-3 && (at(8) - want[want.len() - 1]).length() < 1e-3,
        "{plan}"
    );
}

/// The plan published for 3D Slicer (issue 24) as pyigtl reads it: a `POINT` list from the
/// entry to the target along the plan the controller follows, with the target beside it.
#[test]
fn pyigtl_reads_the_published_plan_as_a_point_list_along_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let port_file = dir.path().join("port");
    let slicer = Command::new(python())
        .arg(root().join("tests/peers/pyigtl_slicer.py"))
        .args(["--port", "0", "--timeout", "30", "--port-file"])
        .arg(&port_file)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the pyigtl Slicer stand-in");
    let port = wait_for_file(&port_file, Duration::from_secs(20));
    let sc = with_a_lesion_beside_the_way(format!("igtl://127.0.0.1:{}", port.trim()));
    let rig = needlesteer::link::rig::Rig::start(
        &sc,
        &needlesteer::link::rig::RigOptions {
            port: 0,
            ..Default::default()
        },
    )
    .expect("rig");
    let mut run =
        LinkedRun::new(&linked_to(sc.clone(), rig.addr()), Resume::AfterFresh).expect("linked run");
    let plan = run
        .steering()
        .plan()
        .unwrap_or_else(|| panic!("no plan: {:?}", run.steering().no_plan()))
        .clone();
    run.wait_connected().expect("connected");
    let mut trace = Trace::default();
    let end = Instant::now() + Duration::from_secs(8);
    while Instant::now() < end && run.finish().is_none() {
        run.pump(sc.insertion.speed, Duration::from_millis(20), &mut trace);
    }
    run.halt(needlesteer::shutdown::StopCause::Interrupt, &mut trace);
    rig.stop();
    let out = slicer.wait_with_output().expect("slicer exit");
    let got: serde_json::Value = serde_json::from_slice(
        out.stdout
            .split(|b| *b == b'\n')
            .rfind(|l| l.starts_with(b"{"))
            .unwrap_or_else(|| panic!("{}", String::from_utf8_lossy(&out.stderr))),
    )
    .expect("JSON");
    let positions = got["plan"]["positions"].as_array().expect("plan points");
    let want = plan.polyline(2.0);
    assert_eq!(positions.len(), want.len(), "{got}");
    let at = |v: &serde_json::Value| {
        let p: Vec<f64> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        glam::DVec3::new(p[0], p[1], p[2])
    };
    for (p, q) in positions.iter().zip(&want) {
        assert!((at(p) - *q).length() < 1e-3, "{} vs {q}", at(p));
    }
    assert_eq!(got["plan"]["names"][0], "Plan-000");
    let target = at(&got["target"]["positions"][0]);
    assert!((target - *want.last().unwrap()).length() < 1e-3, "{target}");
}
