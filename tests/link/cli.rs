//! The link's commands as a user types them: `needlesteer rig` and `needlesteer headless
//! --tracker … --save run.rrd --json` end to end, and bad flags refused with the range.

use std::process::Command;

use super::support::{short_scenario, spawn_rig};

fn needlesteer() -> Command {
    Command::new(env!("CARGO_BIN_EXE_needlesteer"))
}

/// The Rerun CLI of the test virtualenv (scripts/test.sh puts it on PATH).
fn rerun() -> Command {
    let mut c = Command::new("rerun");
    c.env("RERUN_ANALYTICS", "off");
    c
}

/// What a linked run through the rig gave: headless's JSON and report, the rig's truth, and
/// the recording as `rerun rrd print` prints it (after `rerun rrd verify` passed).
struct LinkedRecording {
    json: serde_json::Value,
    stdout: String,
    truth: serde_json::Value,
    printed: String,
}

/// `needlesteer rig` (with `extra` flags, also given to headless) and `needlesteer headless
/// --tracker … --json --report --save` on the short scenario, to the end.
fn through_the_rig_with(extra: &[&str]) -> LinkedRecording {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("short.toml");
    std::fs::write(&file, short_scenario().to_toml()).expect("scenario");
    let mut args = vec!["--once"];
    args.extend_from_slice(extra);
    let (rig, _err, url) = spawn_rig(&file, &args);
    assert!(
        url.starts_with("igtl://127.0.0.1:"),
        "loopback by default: {url}"
    );
    let rrd = dir.path().join("linked.rrd");
    let out = needlesteer()
        .arg("headless")
        .arg("--scenario")
        .arg(&file)
        .args(["--tracker", &url, "--json", "--report", "--save"])
        .arg(&rrd)
        .args(extra)
        .output()
        .expect("headless");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let json = stdout
        .lines()
        .find(|l| l.starts_with('{'))
        .expect("JSON line");
    let json: serde_json::Value = serde_json::from_str(json).expect("JSON");
    let truth: serde_json::Value =
        serde_json::from_slice(&rig.wait_with_output().expect("rig exit").stdout)
            .expect("rig JSON");
    let verify = rerun()
        .args(["rrd", "verify"])
        .arg(&rrd)
        .output()
        .expect("rerun rrd verify");
    assert!(
        verify.status.success(),
        "{}",
        String::from_utf8_lossy(&verify.stderr)
    );
    let printed = rerun()
        .args(["rrd", "print"])
        .arg(&rrd)
        .output()
        .expect("print");
    LinkedRecording {
        json,
        stdout,
        truth,
        printed: String::from_utf8_lossy(&printed.stdout).into_owned(),
    }
}

#[test]
fn rig_and_headless_close_the_loop_and_the_recording_verifies() {
    let r = through_the_rig_with(&[]);
    assert!(
        r.stdout.contains("sample-to-command latency: p50"),
        "{}",
        r.stdout
    );
    let v = &r.json;
    assert_eq!(v["finish"], "target-reached", "{v}");
    assert!(v["latency_ms"]["p99"].as_f64().is_some(), "{v}");
    assert_eq!(
        v["connections"][0]["roles"],
        serde_json::json!(["tracker", "robot"])
    );
    let z = r.truth["tip_mm"][2].as_f64().expect("z");
    assert!((39.7..=41.0).contains(&z), "{}", r.truth);
    let text = &r.printed;
    assert!(text.contains("plots/sliding_surface"), "s is logged");
    assert!(
        !text
            .lines()
            .any(|l| l.contains("/plots/deflection_error/truth") && l.contains("Scalars")),
        "no truth samples on a linked run"
    );
    assert!(
        !text.contains("world/ultrasound/image"),
        "no frames without images"
    );
}

#[test]
fn with_ultrasound_frames_the_recording_holds_the_received_images_and_detections() {
    let r = through_the_rig_with(&["--image-device", "Image_Reference"]);
    let v = &r.json;
    assert_eq!(v["finish"], "target-reached", "{v}");
    let frames = v["stats"]["images"].as_u64().expect("images");
    assert!(frames > 100, "{v}");
    assert_eq!(v["stats"]["image_detections"].as_u64(), Some(frames), "{v}");
    assert!(
        r.truth["image_frames"]
            .as_u64()
            .is_some_and(|n| n >= frames)
    );
    let text = &r.printed;
    let rows = |entity: &str, archetype: &str| {
        text.lines()
            .filter(|l| l.contains(entity) && l.contains(archetype))
            .count()
    };
    assert!(
        rows("world/ultrasound/image", "EncodedImage") >= 1,
        "the received frames are in the recording"
    );
    assert!(
        rows("world/ultrasound/image/detection", "Points2D") >= 1,
        "and their detections"
    );
}

#[test]
fn bad_link_flags_are_refused_with_the_allowed_range() {
    for (args, says) in [
        (
            vec!["rig", "--scenario", "teaching", "--dropout", "2"],
            "allowed range [0, 1)",
        ),
        (
            vec!["rig", "--scenario", "teaching", "--latency", "-1"],
            "allowed range [0, 5]",
        ),
        (
            vec![
                "headless",
                "--scenario",
                "teaching",
                "--tracker",
                "http://x",
            ],
            "igtl://HOST:PORT",
        ),
        (
            vec![
                "headless",
                "--scenario",
                "teaching",
                "--tracker",
                "igtl://127.0.0.1:1",
                "--max-speed",
                "-3",
            ],
            "link.max_speed",
        ),
        (
            vec![
                "headless",
                "--scenario",
                "teaching",
                "--tracker",
                "igtl://127.0.0.1:1",
                "--link-connect-timeout",
                "0.2",
            ],
            "not connected after link.connect_timeout",
        ),
    ] {
        let out = needlesteer().args(&args).output().expect("run");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// Paper set 1 at 4 mm/s with a ball on the needle's path at 62 mm: no plan (the target needs
/// more than the needle bends after the committed arc), and the guard stops the needle before
/// the ball at about 55 mm; the time runs out at 18 s.
fn held_before_a_ball() -> needlesteer::scenario::Scenario {
    let mut sc = needlesteer::scenario::load("paper-set1")
        .expect("bundled")
        .scenario;
    sc.insertion.speed = 4.0;
    sc.insertion.max_time = Some(18.0);
    sc.obstacles = vec![needlesteer::scenario::ObstacleSpec::sphere(
        "ball",
        [0.0, 3.7, 62.0],
        1.5,
        0.5,
    )];
    sc
}

#[test]
fn a_linked_run_held_by_the_guard_warns_no_plan_at_the_start_and_exits_4_with_the_reason() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = dir.path().join("held.toml");
    std::fs::write(&scenario, held_before_a_ball().to_toml()).expect("scenario");
    let (rig, _err, url) = spawn_rig(&scenario, &["--once"]);
    let out = needlesteer()
        .arg("headless")
        .arg("--scenario")
        .arg(&scenario)
        .args(["--tracker", &url, "--json"])
        .output()
        .expect("headless");
    let _ = rig.wait_with_output();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stderr}");
    // The refusal, with the key to change, when the tracker first sees the tip, as `simulate`
    // says it; never "the last one is kept", as there never was one.
    let sees = stderr
        .find("tracker sees the tip")
        .expect("sensing started");
    let warned = stderr
        .find("WARNING: no plan around the obstacles")
        .unwrap_or_else(|| panic!("no NoPlan warning at the start: {stderr}"));
    assert!(warned > sees, "{stderr}");
    assert!(
        stderr[warned..].contains("design.curvature_estimate"),
        "{stderr}"
    );
    assert!(!stderr.contains("the last one is kept"), "{stderr}");
    // The reason on the last line.
    let last = stderr.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("error: stopped by the guard") && last.contains("\"ball\""),
        "{last}"
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(json["finish"], "timed-out", "{json}");
    assert_eq!(json["alarm_at_end"], "obstacle-ahead", "{json}");
    assert_eq!(json["exit_code"], 4, "{json}");
    assert!(
        json["unfinished_reason"]
            .as_str()
            .is_some_and(|r| r.contains("insertion.max_time")),
        "{json}"
    );
}
