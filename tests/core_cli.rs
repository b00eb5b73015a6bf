//! The core's CLI: `design` reproduces the paper's numbers, `simulate --json` has the documented
//! fields, `scenarios` lists the bundled sets.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

#[test]
fn design_reproduces_1_34_and_1_74() {
    let v = json(&[
        "design",
        "--theta-max",
        "0.03",
        "--b",
        "15",
        "--c",
        "1",
        "--speed",
        "2",
        "--curvature",
        "1e-3",
        "--json",
    ]);
    let s = v["switching_threshold_max"].as_f64().unwrap();
    assert_eq!((s * 100.0).floor() / 100.0, 1.34, "{s}");
    assert!(v["eq20_holds"].as_bool().unwrap());
    assert!(v["ratio"].as_f64().unwrap() > 0.0299);
    for key in ["eq11_holds", "speed_min", "speed_max"] {
        assert!(!v[key].is_null(), "{key}");
    }
    let v = json(&[
        "design",
        "--theta-max",
        "0.05",
        "--b",
        "25",
        "--c",
        "1",
        "--target-deflection",
        "-2",
        "--json",
    ]);
    let s = v["switching_threshold_max"].as_f64().unwrap();
    assert_eq!((s * 100.0).floor() / 100.0, 1.74, "{s}");
    let v = json(&["design", "--scenario", "paper-set5", "--json"]);
    assert!((v["switching_threshold_max"].as_f64().unwrap() - s).abs() < 1e-12);
}

#[test]
fn design_rejects_out_of_range_flags() {
    let (code, _, err) = run(&["design", "--theta-max", "2"]);
    assert_eq!(code, 2);
    assert!(err.contains("--theta-max") && err.contains("rad"), "{err}");
    // A negative number is a value out of range, not an unexpected argument.
    let (code, _, err) = run(&["design", "--curvature", "-1"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--curvature") && err.contains("allowed range"),
        "{err}"
    );
    let (code, _, err) = run(&["simulate", "--scenario", "paper-set1", "--trials", "-5"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("'-5'") && !err.contains("unexpected argument"),
        "{err}"
    );
}

#[test]
fn simulate_json_has_the_documented_fields() {
    let v = json(&[
        "simulate",
        "--scenario",
        "paper-set1",
        "--trials",
        "8",
        "--seed",
        "3",
        "--json",
    ]);
    let trials = v["trials"].as_array().unwrap();
    assert_eq!(trials.len(), 8);
    for key in [
        "rotations",
        "flip_depths_mm",
        "final_error_mm",
        "mean_abs_error_mm",
        "rmse_mm",
        "max_abs_error_mm",
        "max_abs_angle_rad",
        "max_out_of_plane_mm",
    ] {
        assert!(!trials[0][key].is_null(), "{key}");
    }
    assert!(v["summary"]["trials"].as_u64() == Some(8));
    assert!(v["trials_per_second"].as_f64().unwrap() > 0.0);
    let again = json(&[
        "simulate",
        "--scenario",
        "paper-set1",
        "--trials",
        "8",
        "--seed",
        "3",
        "--json",
        "--threads",
        "1",
    ]);
    assert_eq!(v["trials"], again["trials"]);
    let short = json(&[
        "simulate",
        "--scenario",
        "paper-set1",
        "--trials",
        "8",
        "--json",
        "--summary-only",
    ]);
    assert!(short.get("trials").is_none());
}

#[test]
fn scenarios_lists_every_bundled_set() {
    let (code, out, _) = run(&["scenarios"]);
    assert_eq!(code, 0);
    for i in 1..=6 {
        assert!(out.contains(&format!("paper-set{i}")), "{out}");
    }
    let (code, out, _) = run(&["scenarios", "--show", "teaching"]);
    assert_eq!(code, 0);
    assert!(out.contains("[controller]"));
}
