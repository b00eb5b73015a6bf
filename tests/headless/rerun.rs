//! `needlesteer headless` against the real Rerun CLI 0.36.3, on loopback only: a recording
//! streamed to `rerun --serve-grpc --save`, one written with `--save` and one written to
//! standard output all verify and hold the same, complete data.
#![cfg(feature = "rerun-sink")]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use crate::rerun_cli::*;
use needlesteer::events::Event;
use needlesteer::rerun_sink::entities as e;

const LIMIT: Duration = Duration::from_secs(180);

/// Everything the issue asks of a recording of paper set 1, trial 0.
fn check_complete(rec: &Recording, exp: &Expected, what: &str) {
    for entity in e::all_entities(&exp.layer_names) {
        assert!(
            rec.rows(&entity) > 0,
            "{what}: entity `{entity}` missing; have {:?}",
            rec.rows.keys()
        );
    }
    for timeline in [e::TIMELINE_TIME, e::TIMELINE_DEPTH] {
        assert!(
            rec.timelines.iter().any(|t| t == timeline),
            "{what}: timeline `{timeline}` missing; have {:?}",
            rec.timelines
        );
    }
    assert!(
        exp.controller_ticks > 100,
        "paper set 1 has many controller ticks"
    );
    assert_eq!(
        rec.rows(e::PLOT_SURFACE),
        exp.controller_ticks,
        "{what}: one s sample per controller tick"
    );
    assert_eq!(
        rec.rows(e::PLOT_THRESHOLD_UPPER),
        exp.controller_ticks,
        "{what}: +s_s beside every s"
    );
    assert_eq!(
        rec.rows(e::PLOT_THRESHOLD_LOWER),
        exp.controller_ticks,
        "{what}: −s_s beside every s"
    );
    assert_eq!(
        rec.rows(e::PLOT_ERROR_TRUE),
        exp.trace.ticks.len() as u64,
        "{what}: one true error per tick"
    );
    let measured = exp
        .trace
        .ticks
        .iter()
        .filter(|t| t.measured.is_some())
        .count() as u64;
    assert_eq!(
        rec.rows(e::PLOT_ERROR_MEASURED),
        measured,
        "{what}: one measured error per accepted reading"
    );
    // Every flip is in the event log with its number, depth and s, exactly as the session describes it.
    assert!(exp.flips > 0, "paper set 1 flips");
    for ev in exp
        .trace
        .events
        .iter()
        .filter(|e| matches!(e, Event::FlipStarted { .. }))
    {
        let line = ev.describe();
        assert!(
            rec.event_lines.iter().any(|l| l == &line),
            "{what}: event log lacks `{line}`; have {:#?}",
            rec.event_lines
        );
    }
    assert!(
        rec.event_lines.iter().any(|l| l.contains("final: error")),
        "{what}: final metrics line missing"
    );
    assert!(
        rec.rows(e::EVENTS) > exp.trace.events.len() as u64,
        "{what}: every session event plus the final metrics in `events`"
    );
}

/// The data rows of a recording, without per-run metadata.
fn data_rows(rec: &Recording) -> Vec<(String, u64)> {
    rec.rows
        .iter()
        .filter(|(k, _)| !k.starts_with("__"))
        .map(|(k, v)| (k.clone(), *v))
        .collect()
}

fn assert_ok(run: &Run, what: &str) {
    assert!(
        run.status.success(),
        "{what} failed ({:?}):\n{}",
        run.status,
        run.stderr
    );
}

#[test]
fn connect_save_and_stdout_recordings_verify_and_hold_the_same_complete_data() {
    let exp = expected(PAPER_SET1);
    let dir = scratch("complete");

    // --connect: the command, to a server on a free loopback port.
    let got = dir.join("got.rrd");
    let mut server = RerunServer::start(&got, &dir.join("server.log"));
    let url = server.url();
    let run = needlesteer(
        &[
            "headless",
            "--scenario",
            PAPER_SET1,
            "--connect",
            &url,
            "--fast",
        ],
        &dir,
        LIMIT,
    );
    assert_ok(&run, "headless --connect");
    assert!(
        run.stderr.contains("messages delivered"),
        "delivery report missing:\n{}",
        run.stderr
    );
    server.stop();
    // The server streams to disk until it is killed, so its file cannot have the RRD footer
    // (the chunk manifest written when a file is closed); the data itself must verify.
    verify(&got, false);
    let streamed = Recording::read(&got);
    check_complete(&streamed, &exp, "streamed to rerun --serve-grpc");

    // --save: our own file sink writes the footer too.
    let saved = dir.join("saved.rrd");
    let run = needlesteer(
        &[
            "headless",
            "--scenario",
            PAPER_SET1,
            "--save",
            saved.to_str().unwrap(),
        ],
        &dir,
        LIMIT,
    );
    assert_ok(&run, "headless --save");
    verify(&saved, true);
    let saved_rec = Recording::read(&saved);
    check_complete(&saved_rec, &exp, "--save");

    // --stdout into a file.
    let run = needlesteer(
        &["headless", "--scenario", PAPER_SET1, "--stdout"],
        &dir,
        LIMIT,
    );
    assert_ok(&run, "headless --stdout");
    let piped = dir.join("stdout.rrd");
    std::fs::rename(&run.stdout, &piped).expect("keep the stdout recording");
    verify(&piped, true);
    let stdout_rec = Recording::read(&piped);
    check_complete(&stdout_rec, &exp, "--stdout");

    assert_eq!(
        data_rows(&saved_rec),
        data_rows(&streamed),
        "--save and --connect hold the same rows per entity"
    );
    assert_eq!(
        data_rows(&saved_rec),
        data_rows(&stdout_rec),
        "--save and --stdout hold the same rows per entity"
    );
}

#[test]
fn stdout_pipes_into_the_rerun_cli() {
    let cli = rerun_cli();
    let dir = scratch("pipe");
    let mut producer = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
        .args(["headless", "--scenario", "teaching", "--stdout"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(dir.join("stderr")).expect("stderr file"))
        .spawn()
        .expect("start needlesteer");
    let stdin = producer.stdout.take().expect("piped stdout");
    let consumer = Command::new(cli)
        .args(["rrd", "verify"])
        .env("RERUN_ANALYTICS", "off")
        .stdin(stdin)
        .output()
        .expect("run rerun rrd verify on the pipe");
    let status = producer.wait().expect("wait needlesteer");
    assert!(
        status.success(),
        "needlesteer --stdout failed: {}",
        std::fs::read_to_string(dir.join("stderr")).unwrap_or_default()
    );
    assert!(
        consumer.status.success(),
        "`needlesteer headless --stdout | rerun rrd verify` failed:\n{}{}",
        String::from_utf8_lossy(&consumer.stdout),
        String::from_utf8_lossy(&consumer.stderr)
    );
}

/// Save `scenario` run with `profile` (and `pace` flags) to `name`.rrd in `dir`.
fn save_profile(dir: &Path, name: &str, profile: &str, pace: &[&str]) -> (PathBuf, Recording) {
    let out = dir.join(format!("{name}.rrd"));
    let mut args = vec![
        "headless",
        "--scenario",
        PAPER_SET1,
        "--speed-profile",
        profile,
        "--save",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(pace);
    assert_ok(&needlesteer(&args, dir, LIMIT), name);
    verify(&out, true);
    let rec = Recording::read(&out);
    (out, rec)
}

#[test]
fn a_needle_at_rest_costs_little_in_the_recording() {
    let dir = scratch("rest");
    let size = |p: &Path| std::fs::metadata(p).expect("rrd").len();
    let (base, base_rec) = save_profile(&dir, "base", "0:2", &["--fast"]);
    // An hour at rest before the same insertion: one tick a second is kept.
    let (idle, idle_rec) = save_profile(&dir, "idle", "0:0,3600:2", &["--fast"]);
    let extra = size(&idle) - size(&base);
    assert!(extra < 1_000_000, "an idle hour added {extra} bytes");
    let rest_rows = idle_rec.rows(e::PLOT_ERROR_TRUE) - base_rec.rows(e::PLOT_ERROR_TRUE);
    assert!(
        (3590..=3610).contains(&rest_rows),
        "{rest_rows} rows for an hour at rest"
    );
    // Paced: the resting ticks go out in bursts, not one chunk per entity per flush.
    let (_, paced) = save_profile(&dir, "paced", "0:0,1200:2", &["--speedup", "200"]);
    let (_, paced_base) = save_profile(&dir, "paced-base", "0:2", &["--speedup", "200"]);
    let rest_chunks =
        paced.chunks[e::PLOT_ERROR_TRUE] as i64 - paced_base.chunks[e::PLOT_ERROR_TRUE] as i64;
    assert!(
        rest_chunks <= 8,
        "20 min at rest took {rest_chunks} more chunks"
    );
}

#[test]
fn a_speed_profile_drives_the_commanded_speed_and_is_recorded() {
    let dir = scratch("profile");
    let out = dir.join("profile.rrd");
    let run = needlesteer(
        &[
            "headless",
            "--scenario",
            PAPER_SET1,
            "--speed-profile",
            "0:2,10:4,20:1",
            "--save",
            out.to_str().unwrap(),
        ],
        &dir,
        LIMIT,
    );
    assert_ok(&run, "headless --speed-profile");
    verify(&out, true);
    let speeds = scalar_values(&out, e::PLOT_SPEED);
    for v in [2.0, 4.0, 1.0] {
        assert!(
            speeds.iter().any(|s| (s - v).abs() < 1e-9),
            "speed {v} mm/s never commanded; saw {:?}",
            dedup(&speeds)
        );
    }
    assert!(
        speeds
            .iter()
            .all(|s| [2.0, 4.0, 1.0].iter().any(|v| (s - v).abs() < 1e-9)),
        "unexpected speeds {:?}",
        dedup(&speeds)
    );
    // 10 s at 2 mm/s + 10 s at 4 mm/s = 60 mm; the last 60 mm at 1 mm/s take 60 s more.
    assert!(
        run.stderr.contains("simulated 80."),
        "an 80 s insertion expected:\n{}",
        run.stderr
    );
}

fn dedup(v: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &x in v {
        if out.last() != Some(&x) {
            out.push(x);
        }
    }
    out
}

/// The scalar values of a time-series entity, via `rerun rrd print -vvv`.
fn scalar_values(path: &Path, entity: &str) -> Vec<f64> {
    let out = Command::new(rerun_cli())
        .args(["rrd", "print", "-vvv", "--entity", &format!("/{entity}")])
        .arg(path)
        .env("RERUN_ANALYTICS", "off")
        .output()
        .expect("rerun rrd print");
    let mut values = Vec::new();
    // Only the Scalars chunks: the static SeriesLines styling chunk holds widths, not samples.
    let mut in_scalars = false;
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        if line.starts_with("Chunk(") {
            in_scalars = false;
            continue;
        }
        if line.contains("Scalars:scalars") {
            in_scalars = true;
            continue;
        }
        if !in_scalars {
            continue;
        }
        let cells: Vec<&str> = line.split('┆').collect();
        if let Some(last) = cells.last() {
            let cell = last.trim_matches(|c: char| c.is_whitespace() || c == '│');
            if let Some(inner) = cell.strip_prefix('[').and_then(|c| c.strip_suffix(']'))
                && let Ok(v) = inner.trim().parse::<f64>()
            {
                values.push(v);
            }
        }
    }
    values
}

#[test]
fn an_image_tracker_run_streams_its_ultrasound_images_within_10_mb_per_minute() {
    let dir = tempfile::tempdir().unwrap();
    let text = needlesteer::scenario::bundled("paper-set1")
        .unwrap()
        .replace("[sensing]", "[sensing]\nkind = \"image\"")
        .replace("depth = 120.0", "depth = 40.0");
    let sc = dir.path().join("image.toml");
    std::fs::write(&sc, text).unwrap();
    let rrd = dir.path().join("image.rrd");
    let run = needlesteer(
        &[
            "headless",
            "--scenario",
            sc.to_str().unwrap(),
            "--save",
            rrd.to_str().unwrap(),
        ],
        dir.path(),
        LIMIT,
    );
    assert_ok(&run, "image headless");
    verify(&rrd, true);
    let rec = Recording::read(&rrd);
    // 40 mm at 2 mm/s: 20 s of insertion, images at 2 Hz, detections at the tracker's 20 Hz.
    let images = rec.rows(e::ULTRASOUND_IMAGE);
    assert!((30..=45).contains(&images), "{images} images");
    assert!(rec.rows(e::ULTRASOUND_DETECTION) > 250, "{:?}", rec.rows);
    let minutes = 20.0 / 60.0;
    let mb = std::fs::metadata(&rrd).unwrap().len() as f64 / 1e6;
    assert!(
        mb / minutes < 10.0,
        "{mb:.2} MB for {minutes:.2} min of insertion"
    );
    // --image-rate 0: no images, the detections still stream; out of range: refused.
    let none = dir.path().join("none.rrd");
    let args = |rate: &'static str, out: &Path| -> Vec<String> {
        vec![
            "headless".into(),
            "--scenario".into(),
            sc.to_string_lossy().into_owned(),
            "--save".into(),
            out.to_string_lossy().into_owned(),
            "--image-rate".into(),
            rate.into(),
        ]
    };
    let run0 = args("0", &none);
    let run0: Vec<&str> = run0.iter().map(String::as_str).collect();
    assert_ok(&needlesteer(&run0, dir.path(), LIMIT), "--image-rate 0");
    let rec = Recording::read(&none);
    assert_eq!(rec.rows(e::ULTRASOUND_IMAGE), 0);
    assert!(rec.rows(e::ULTRASOUND_DETECTION) > 250);
    let bad = args("50", &none);
    let bad: Vec<&str> = bad.iter().map(String::as_str).collect();
    let refused = needlesteer(&bad, dir.path(), LIMIT);
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        refused
            .stderr
            .contains("--image-rate is 50, allowed range [0, 20]"),
        "{}",
        refused.stderr
    );
}

/// `headless --scenario NAME --save DIR/NAME.rrd`, which must succeed and verify; its recording.
fn saved(dir: &Path, scenario: &str) -> Recording {
    let out = dir.join(format!("{scenario}.rrd"));
    let args = [
        "headless",
        "--scenario",
        scenario,
        "--save",
        out.to_str().unwrap(),
    ];
    assert_ok(&needlesteer(&args, dir, LIMIT), scenario);
    verify(&out, true);
    Recording::read(&out)
}

#[test]
fn a_twisting_shaft_and_a_pushed_target_are_in_the_stream() {
    let dir = scratch("physics");
    let rec = saved(&dir, "teaching-physics");
    let exp = expected("teaching-physics");
    let ticks = exp.trace.ticks.len() as u64;
    for entity in [e::PLOT_ROLL_BASE, e::PLOT_ROLL_TIP, e::TARGET_NOW] {
        assert_eq!(rec.rows(entity), ticks, "`{entity}`: one row per tick");
    }
    // The tip really lags in this scenario: the session says so at some tick.
    assert!(
        exp.trace
            .ticks
            .iter()
            .any(|t| (t.roll - t.tip_roll.unwrap()).abs() > 0.1),
        "teaching-physics shows no lag"
    );
    // Without the models none of it is logged.
    let rec = saved(&dir, "teaching");
    for entity in [e::PLOT_ROLL_BASE, e::PLOT_ROLL_TIP, e::TARGET_NOW] {
        assert_eq!(rec.rows(entity), 0, "`{entity}` logged without its model");
    }
}

/// The 2D side view (issue 26): its entities exist, the path, the measured points, the flips
/// and the final error are in it, the exaggeration is recorded (10, as the app's "y ×10"), the
/// layout has the side and top views, and the path goes out in segments (not one per tick).
#[test]
fn the_side_view_holds_the_exaggerated_path_the_target_and_the_flips() {
    let exp = expected(PAPER_SET1);
    let dir = scratch("side");
    let rrd = dir.join("side.rrd");
    let run = needlesteer(
        &[
            "headless",
            "--scenario",
            PAPER_SET1,
            "--save",
            rrd.to_str().unwrap(),
        ],
        &dir,
        LIMIT,
    );
    assert_ok(&run, "headless --save");
    verify(&rrd, true);
    let rec = Recording::read(&rrd);
    for entity in e::SIDE_ENTITIES
        .iter()
        .chain(&[e::TOP_PATH, e::TOP_TARGET, e::TOP_DESIRED_PATH])
        .chain(&[e::PLOT_ERROR_BAND_UPPER, e::PLOT_ERROR_BAND_LOWER])
    {
        assert!(
            rec.rows(entity) > 0,
            "entity `{entity}` missing; have {:?}",
            rec.rows.keys()
        );
    }
    assert!(exp.flips > 0, "paper set 1 flips");
    assert_eq!(rec.rows(e::SIDE_FLIPS), exp.flips, "one marker per flip");
    assert_eq!(rec.rows(e::SIDE_FINAL), 1, "the final error, once");
    // Segments of about 2 mm over 120 mm, not a row per tick (the size budget).
    let ticks = exp.trace.ticks.len() as u64;
    for path in [e::SIDE_PATH, e::TOP_PATH, e::NEEDLE_PATH] {
        let rows = rec.rows(path);
        assert!(
            (40..=ticks / 8).contains(&rows),
            "{path}: {rows} segments for {ticks} ticks"
        );
    }

    // The exaggeration, recorded on the side view's root, and the labels that show it.
    assert_eq!(e::EXAGGERATION, 10.0, "the app's default exaggeration");
    let side = entity_cells(&rrd, &format!("/{}", e::SIDE));
    assert!(
        side.iter().any(|c| c == "[10.0]") && side.iter().any(|c| c == "[y ×10]"),
        "the side view's exaggeration and scale label: {side:?}"
    );
    // (`rrd print` cuts long cells: the scale label is the first of the labels.)
    let labels = entity_cells(&rrd, &format!("/{}", e::SIDE_LABELS)).join(" ");
    assert!(
        labels.contains("[y ×10, depth true scale, 1 mm, 0 mm, 20 mm"),
        "the side view's labels: {labels}"
    );
    let final_label = entity_cells(&rrd, &format!("/{}", e::SIDE_FINAL)).join(" ");
    assert!(
        final_label.contains("final error"),
        "the final error's label: {final_label}"
    );
    let flips = entity_cells(&rrd, &format!("/{}", e::SIDE_FLIPS)).join(" ");
    for n in 1..=exp.flips {
        assert!(flips.contains(&format!("flip {n}")), "flip {n}: {flips}");
    }

    // The layout: the side and top views, with the scale label in their names.
    let all = print_all(&rrd);
    for needle in [
        "Side: depth z →, deflection y ↑ (y ×10)",
        "Top: depth z →, lateral x (x ×10)",
        "/side",
        "/top",
        "VisualBounds2D",
    ] {
        assert!(all.contains(needle), "the blueprint lacks `{needle}`");
    }
}

/// A 3D controller's transverse plane is in the stream: its scalars and its 2D view, at a row
/// per tick once both axes have an estimate; a planar run has none of it.
#[test]
fn a_3d_run_streams_its_transverse_plane() {
    let dir = scratch("steer3d");
    let rec = saved(&dir, "steer-3d");
    let exp = expected("steer-3d");
    let with_plane = exp
        .trace
        .ticks
        .iter()
        .filter(|t| t.transverse.is_some())
        .count() as u64;
    assert!(
        with_plane > 1000,
        "{with_plane} ticks with the transverse plane"
    );
    for entity in [
        e::PLOT_TRANSVERSE_ERROR_X,
        e::PLOT_TRANSVERSE_SURFACE_Y,
        e::PLOT_BEVEL_ANGLE,
        e::TRANSVERSE_TIP,
        e::TRANSVERSE_SURFACE,
        e::TRANSVERSE_BENDING,
    ] {
        assert_eq!(rec.rows(entity), with_plane, "`{entity}`: one row per tick");
    }
    let rec = saved(&dir, "teaching");
    for entity in [e::PLOT_TRANSVERSE_ERROR_X, e::TRANSVERSE_TIP] {
        assert_eq!(rec.rows(entity), 0, "`{entity}` logged by a planar law");
    }
}

/// Obstacles (issue 24): each obstacle static in the 3D, side and top views, the plan in all
/// three, and the tip's clearance as a series whose least value is the session's own.
#[test]
fn obstacles_the_plan_and_the_clearance_are_in_the_stream() {
    let dir = scratch("obstacles");
    let out = dir.join("avoid-obstacles.rrd");
    let rec = saved(&dir, "avoid-obstacles");
    for entity in [
        "world/obstacles/lesion",
        "world/obstacles/lesion/margin",
        "world/obstacles/vessel",
        "side/obstacles/lesion",
        "side/obstacles/vessel",
        "top/obstacles/vessel",
        e::WORLD_PLAN,
        e::SIDE_PLAN,
        e::TOP_PLAN,
    ] {
        assert!(rec.rows(entity) >= 1, "`{entity}` missing");
    }
    let sc = needlesteer::scenario::load("avoid-obstacles")
        .unwrap()
        .scenario;
    let m = needlesteer::session::Session::simulate(&sc, sc.monte_carlo.seed, 0);
    let tip = scalar_values(&out, e::PLOT_CLEARANCE_TIP);
    assert!(tip.len() > 500, "{} clearance samples", tip.len());
    let least = tip.iter().copied().fold(f64::INFINITY, f64::min);
    // The series samples the tip at each step; the session's least is over every move.
    let truth = m.min_clearance_mm.unwrap();
    assert!(
        least >= truth - 1e-9 && least - truth < 0.05,
        "{least} vs {truth}"
    );
    assert!(!scalar_values(&out, e::PLOT_CLEARANCE_AHEAD).is_empty());
    // Without obstacles none of it is logged.
    let rec = saved(&dir, "teaching");
    for entity in [e::WORLD_PLAN, e::SIDE_PLAN, e::PLOT_CLEARANCE_TIP] {
        assert_eq!(rec.rows(entity), 0, "`{entity}` logged without obstacles");
    }
}
