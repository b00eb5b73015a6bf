//! Every bundled scenario parses and runs; bad scenarios are refused with the file, the key and
//! the allowed range, by the library and by the CLI (non-zero exit, no panic).

use std::process::Command;

use needlesteer::scenario::{self, BUNDLED, Scenario, ScenarioError};
use needlesteer::session::Session;

#[test]
fn every_bundled_scenario_parses_and_runs() {
    for (name, text) in BUNDLED {
        let sc = Scenario::from_toml(text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let m = Session::simulate(&sc, 1, 0);
        assert!(m.reached, "{name} did not reach the target");
        assert!(
            m.target_error_mm.abs() < 3.0,
            "{name}: final error {}",
            m.target_error_mm
        );
    }
}

fn base() -> String {
    scenario::bundled("paper-set1").unwrap().to_string()
}

/// `text` with the first line assigning `key` replaced by `key = value`.
fn set_key(text: &str, key: &str, value: &str) -> String {
    let mut done = false;
    text.lines()
        .map(|line| {
            if !done && line.trim_start().starts_with(&format!("{key} =")) {
                done = true;
                format!("{key} = {value}")
            } else {
                line.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn refused(text: &str) -> String {
    match Scenario::from_toml(text, "bad.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_key_is_named() {
    let msg = refused(&base().replace("[insertion]", "[insertion]\nsped = 3.0"));
    assert!(msg.contains("bad.toml") && msg.contains("sped"), "{msg}");
}

#[test]
fn wrong_type_is_named() {
    let msg = refused(&set_key(&base(), "speed", "\"fast\""));
    assert!(msg.contains("bad.toml") && msg.contains("speed"), "{msg}");
}

#[test]
fn negative_and_zero_speed_give_the_range() {
    for v in ["-1.0", "0.0"] {
        let msg = refused(&set_key(&base(), "speed", v));
        assert!(
            msg.contains("insertion.speed") && msg.contains("(0, 50] mm/s"),
            "{msg}"
        );
    }
}

#[test]
fn nan_is_refused() {
    let msg = refused(&set_key(&base(), "noise", "nan"));
    assert!(
        msg.contains("sensing.noise") && msg.contains("NaN"),
        "{msg}"
    );
}

#[test]
fn layers_must_go_deeper() {
    let text = base().replace(
        "curvature_scale = 1.0",
        "curvature_scale = 1.0\n\n[[tissue.layers]]\nname = \"b\"\nstart = 50.0\n\n[[tissue.layers]]\nname = \"c\"\nstart = 40.0",
    );
    let msg = refused(&text);
    assert!(
        msg.contains("tissue.layers[2].start") && msg.contains("deeper"),
        "{msg}"
    );
}

#[test]
fn missing_file_names_the_path() {
    match scenario::load("/nonexistent/dir/x.toml") {
        Err(e @ ScenarioError::Read { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("/nonexistent/dir/x.toml") && msg.contains("paper-set1"),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// `simulate` on `text` written to a file `name`: it must exit 2; returns its stderr.
fn simulate_refuses(text: &str, name: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
        .args(["simulate", "--scenario"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn cli_refuses_bad_scenarios_with_non_zero_exit() {
    let err = simulate_refuses(&set_key(&base(), "speed", "-2.0"), "neg.toml");
    assert!(
        err.contains("neg.toml") && err.contains("insertion.speed") && err.contains("mm/s"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");

    let out = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
        .args(["simulate", "--scenario", "/no/such/file.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/file.toml"));
}

#[test]
fn ultrasound_keys_are_range_checked() {
    let with = |table: &str| base().replace("[sensing]", &format!("{table}\n\n[sensing]"));
    let msg = refused(&with("[ultrasound]\npixel = 0"));
    assert!(
        msg.contains("ultrasound.pixel") && msg.contains("[0.01, 1] mm"),
        "{msg}"
    );
    let msg = refused(&with("[ultrasound]\nwidth = 4"));
    assert!(
        msg.contains("ultrasound.width") && msg.contains("[16, 2048] px"),
        "{msg}"
    );
    let msg = refused(&with("[ultrasound]\nfit_degree = 7"));
    assert!(msg.contains("ultrasound.fit_degree"), "{msg}");
    let msg = refused(&with("[ultrasound]\nprobe = 3"));
    assert!(msg.contains("probe"), "unknown keys are named: {msg}");
    let msg = refused(&base().replace("[sensing]", "[sensing]\nkind = \"radar\""));
    assert!(
        msg.contains("radar") && msg.contains("noise"),
        "the allowed kinds: {msg}"
    );
}

#[test]
fn the_image_tracker_drives_paper_set1_to_the_target() {
    let text = base().replace("[sensing]", "[sensing]\nkind = \"image\"");
    let sc = Scenario::from_toml(&text, "image.toml").expect("valid");
    let m = Session::simulate(&sc, 1, 0);
    assert!(m.reached, "{m:?}");
    assert!(m.rotations >= 2, "{m:?}");
    assert!(
        m.target_error_mm.abs() < 1.0,
        "targeting error {}",
        m.target_error_mm
    );
    assert_eq!(
        m.dropouts, 0,
        "the needle is found in every frame after the tip enters"
    );
    assert_eq!(
        Session::simulate(&sc, 1, 0),
        m,
        "a seeded image run is reproducible"
    );
}

#[test]
fn an_unreachable_target_is_refused_with_the_shortfall_by_the_library_and_the_cli() {
    // paper-set1's needle bends with κ = 0.003 1/mm: at 120 mm one arc gets 22.3 mm off the
    // axis. 20 mm off is reachable; 25 mm, in or out of the plane, is not.
    let reachable = base().replace("[target]", "[target]\nlateral = 12.0");
    let reachable = set_key(&reachable, "deflection", "16.0");
    assert!(Scenario::from_toml(&reachable, "ok.toml").is_ok());
    let msg = refused(&set_key(&base(), "deflection", "25.0"));
    assert!(
        msg.contains("target.deflection")
            && msg.contains("not reachable")
            && msg.contains("reaches 22.35 mm")
            && msg.contains("short by 2.65 mm"),
        "{msg}"
    );
    let lateral = base().replace("[target]", "[target]\nlateral = -25.0");
    let msg = refused(&lateral);
    assert!(
        msg.contains("target.lateral") && msg.contains("not reachable"),
        "{msg}"
    );
    let err = simulate_refuses(&lateral, "far.toml");
    assert!(
        err.contains("far.toml") && err.contains("not reachable") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn the_3d_keys_are_range_checked() {
    let msg = refused(&base().replace("[target]", "[target]\nlateral = 80.0"));
    assert!(
        msg.contains("target.lateral") && msg.contains("[-50, 50] mm"),
        "{msg}"
    );
    let msg = refused(&base().replace(
        "initial_angle = 0.0",
        "initial_angle = 0.0\ninitial_roll = 4.0",
    ));
    assert!(msg.contains("needle.initial_roll"), "{msg}");
    let msg = refused(&set_key(&base(), "kind", "\"sliding3d\"").replace(
        "max_rotations = 20",
        "max_rotations = 20\nreorient_threshold = 0.0",
    ));
    assert!(
        msg.contains("controller.reorient_threshold") && msg.contains("(0, 3.14"),
        "{msg}"
    );
}

#[test]
fn obstacles_are_checked_and_named() {
    let with = |table: &str| format!("{}\n{table}", base());
    // A key the kind does not have, one it needs, a zero normal, a negative radius and margin.
    let e = refused(&with(
        "[[obstacles]]\nname = \"vessel\"\nkind = \"capsule\"\nfrom = [0.0, 3.0, 50.0]\ncenter = [0.0, 0.0, 1.0]\nradius = -1.0\nmargin = -0.5",
    ));
    assert!(
        e.contains("`obstacles[0].center` is not a key of a capsule"),
        "{e}"
    );
    assert!(
        e.contains("`obstacles[0].to` is missing: a capsule needs it"),
        "{e}"
    );
    assert!(
        e.contains("`obstacles[0].radius` is -1, allowed range (0, 500] mm"),
        "{e}"
    );
    assert!(
        e.contains("`obstacles[0].margin` is -0.5, allowed range [0, 50] mm"),
        "{e}"
    );
    let e = refused(&with(
        "[[obstacles]]\nkind = \"halfspace\"\npoint = [0.0, 5.0, 0.0]\nnormal = [0.0, 0.0, 0.0]",
    ));
    assert!(e.contains("`obstacles[0].normal` is zero"), "{e}");
    // One that holds the target or the entry point within its margin.
    let e = refused(&with(
        "[[obstacles]]\nname = \"node\"\nkind = \"sphere\"\ncenter = [0.0, 0.4, 120.0]\nradius = 0.5\nmargin = 0.5",
    ));
    assert!(
        e.contains(
            "`obstacles[0]` \"node\" holds the target (0.0, 0.0, 120.0) mm within its margin"
        ),
        "{e}"
    );
    let e = refused(&with(
        "[[obstacles]]\nkind = \"halfspace\"\npoint = [0.0, -0.2, 0.0]\nnormal = [0.0, -1.0, 0.0]\nmargin = 0.5",
    ));
    assert!(e.contains("halfspace #0 holds the entry point"), "{e}");
    let e = refused(&with("[planner]\ncurvature_safety = 1.5"));
    assert!(
        e.contains("`planner.curvature_safety` is 1.5, allowed range (0, 1]"),
        "{e}"
    );
}

#[test]
fn the_bundled_obstacle_scenario_plans_around_them_and_the_session_follows() {
    let sc = scenario::load("avoid-obstacles").unwrap().scenario;
    let planned = needlesteer::planning::plan_scenario(&sc).expect("a way round");
    assert!(planned.plan.clearance >= 0.0 && planned.plan.committed == 1);
    assert!(planned.plan.max_curvature() <= needlesteer::planning::kappa_max(&sc));
    // Followed by the sliding law in most trials without touching a margin, to the target.
    let trials: Vec<_> = (0..20)
        .map(|i| needlesteer::session::Session::simulate(&sc, 1, i))
        .collect();
    let entered = trials.iter().filter(|m| m.margin_entered).count();
    assert!(entered <= 1, "{entered} of 20 entered a margin");
    for m in &trials {
        assert!(m.reached && m.target_error_mm.abs() < 1.0, "{m:?}");
        assert!(m.min_clearance_mm.is_some());
    }
    // The run's statistics say the same.
    let stats = needlesteer::stats::TrialStats::from_trials(&trials)
        .obstacles
        .expect("among obstacles");
    assert_eq!(stats.trials_in_a_margin as usize, entered);
    let least = trials
        .iter()
        .filter_map(|m| m.min_clearance_mm)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(stats.min_clearance_mm, least);
    assert!(
        needlesteer::stats::TrialStats::from_trials(&[])
            .obstacles
            .is_none()
    );
}

#[test]
fn target_motion_keys_are_range_checked() {
    let with = |table: &str| format!("{}\n{table}", base());
    let e = refused(&with(
        "[target.motion]\nkind = \"sine\"\namplitude = [0.0, 60.0, 0.0]\nperiod = 0.0",
    ));
    assert!(
        e.contains("`target.motion.amplitude (y)` is 60, allowed range [-50, 50] mm"),
        "{e}"
    );
    assert!(
        e.contains("`target.motion.period` is 0, allowed range (0, 600] s"),
        "{e}"
    );
    let e = refused(&with("[target.motion]\nkind = \"step\"\nat_depth = 200.0"));
    assert!(e.contains("`target.motion.at_depth` is 200"), "{e}");
    let e = refused(&with("[target.motion]\nkind = \"wobble\""));
    assert!(e.contains("wobble"), "{e}");
}
