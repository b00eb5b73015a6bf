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
        "target_error_mm",
        "path_mean_abs_error_mm",
        "path_rmse_mm",
        "path_max_abs_error_mm",
        "max_abs_angle_rad",
        "max_lateral_mm",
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

/// paper-set1 cut short (12 mm at 10 mm/s): a trial costs a few dozen ticks, so a test can run
/// hundreds of thousands.
fn short_scenario(dir: &std::path::Path) -> String {
    let (code, toml, err) = run(&["scenarios", "--show", "paper-set1"]);
    assert_eq!(code, 0, "{err}");
    let short: String = toml
        .lines()
        .map(|l| match l.split('=').next().map(str::trim) {
            Some("depth") => "depth = 12.0".to_string(),
            Some("speed") => "speed = 10.0".to_string(),
            Some("pre_insertion") => "pre_insertion = 1.0".to_string(),
            Some("holdoff") => "holdoff = 0.2".to_string(),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join("short.toml");
    std::fs::write(&path, short).unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn summary_only_runs_in_constant_memory() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let peak = |trials: &str| {
        let v = json(&[
            "simulate",
            "--scenario",
            &sc,
            "--trials",
            trials,
            "--summary-only",
            "--json",
        ]);
        assert_eq!(
            v["summary"]["trials"].as_u64().unwrap(),
            trials.parse::<u64>().unwrap()
        );
        v["peak_rss_kib"].as_u64().expect("peak RSS on Linux")
    };
    let (small, large) = (peak("20000"), peak("400000"));
    // Keeping 400 000 trials would take about 75 MB more; streaming holds one chunk.
    assert!(
        large < small + 4096,
        "peak RSS {small} KiB for 20 000 trials, {large} KiB for 400 000"
    );
}

#[test]
fn streamed_and_kept_runs_and_the_bench_agree_on_every_metric() {
    let args = ["--trials", "12", "--seed", "5", "--json"];
    let kept = json(&[&["simulate", "--scenario", "paper-set1"][..], &args].concat());
    let streamed = json(
        &[
            &["simulate", "--scenario", "paper-set1", "--summary-only"][..],
            &args,
        ]
        .concat(),
    );
    assert_eq!(kept["summary"], streamed["summary"]);
    let bench = json(&[&["bench", "--sets", "paper-set1"][..], &args].concat());
    let set = &bench["sets"][0];
    let summary = kept["summary"].as_object().unwrap();
    assert!(summary.len() >= 18, "{summary:?}");
    for (key, value) in summary {
        assert_eq!(&set[key], value, "bench and simulate disagree on {key}");
    }
}

#[test]
fn runs_that_keep_every_trial_refuse_an_impossible_size_with_one_message() {
    for args in [
        &[
            "simulate",
            "--scenario",
            "paper-set1",
            "--trials",
            "100000000000",
            "--json",
        ][..],
        &["bench", "--sets", "paper", "--trials", "2000000"][..],
        &["bench", "--compare", "paper-set1", "--trials", "5000000"][..],
    ] {
        let (code, _, err) = run(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains("at most 10000000 trials are kept")
                && err.contains("allowed --trials range"),
            "{args:?}: {err}"
        );
    }
    for cmd in [
        &["simulate", "--scenario", "paper-set1"][..],
        &["bench", "--sets", "paper"][..],
        &["sweep", "--scenario", "paper-set1", "--param", "b=10,15"][..],
    ] {
        let (code, _, err) = run(&[cmd, &["--threads", "0"]].concat());
        assert_eq!(code, 2);
        assert!(
            err.contains("--threads is 0, allowed range [1, 1024]"),
            "{err}"
        );
        let (code, _, err) = run(&[cmd, &["--trials", "0"]].concat());
        assert_eq!(code, 2);
        assert!(err.contains("--trials is 0, allowed range [1, "), "{err}");
    }
}

#[test]
fn ctrl_c_prints_the_summary_of_the_trials_run_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let child = Command::new(env!("CARGO_BIN_EXE_needlesteer"))
        .args([
            "simulate",
            "--scenario",
            &sc,
            "--trials",
            "100000000000",
            "--summary-only",
            "--json",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted by Ctrl-C after"), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let done = v["summary"]["trials"].as_u64().unwrap();
    assert!(done > 0 && done < 100_000_000_000, "{done}");
    assert_eq!(v["trials_asked"].as_u64(), Some(100_000_000_000));
}

#[test]
fn simulate_out_streams_every_trial_to_disk() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let out = dir.path().join("run");
    let (code, stdout, err) = run(&[
        "simulate",
        "--scenario",
        &sc,
        "--trials",
        "5000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("5000 trials in"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5001, "a header and one row per trial");
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .contains("path_mean_abs_error_mm")
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["summary"]["trials"].as_u64(), Some(5000));
}

#[test]
fn tracker_stats_characterise_the_image_tracker() {
    let v = json(&[
        "bench",
        "--tracker-stats",
        "paper-set1",
        "--trials",
        "2",
        "--json",
    ]);
    let s = &v["stats"];
    assert_eq!(s["trials"].as_u64(), Some(2));
    let frames = s["frames"].as_u64().unwrap();
    assert!(frames > 2000, "{s}");
    assert!(s["readings"].as_u64().unwrap() <= frames);
    let sigma = s["sigma_mm"].as_f64().unwrap();
    assert!(sigma > 0.0 && sigma < 1.0, "{s}");
    assert!(s["bias_mm"].as_f64().unwrap().abs() < 0.5, "{s}");
    for key in [
        "lag_s",
        "outlier_rate",
        "dropout_rate",
        "std_mm",
        "max_abs_error_mm",
    ] {
        assert!(s[key].as_f64().is_some(), "{key}: {s}");
    }
}

#[test]
fn design_predicts_the_residual_at_the_target_and_warns_past_half_its_radius() {
    // Set 1 at 4 mm/s: the hold-off of 8 s ends at 37 mm, the needle bent to 0.5·κ·37² there,
    // and b·v/c = 60 mm of decay over the 83 mm to go leaves 25 % of it: past r/2 = 0.5 mm.
    let v = json(&[
        "design",
        "--scenario",
        "paper-set1",
        "--speed",
        "4",
        "--json",
    ]);
    let r = &v["residual"];
    let e0 = 0.5 * 0.003 * 37.0 * 37.0;
    let expected = e0 * (-83.0f64 / 60.0).exp();
    let got = r["residual_mm"].as_f64().expect("residual_mm");
    assert!((got - expected).abs() < 1e-9, "{got} vs {expected}");
    assert_eq!(r["bound_mm"].as_f64(), Some(0.5));
    let b_max = r["b_max_for_bound"].as_f64().expect("a bound on b");
    assert!((e0 * (-83.0 / (4.0 * b_max)).exp() - 0.5).abs() < 1e-9);
    assert!(
        v["suggested"]["residual"]["residual_mm"]
            .as_f64()
            .expect("suggested")
            < got
    );
    let (code, out, _) = run(&["design", "--scenario", "paper-set1", "--speed", "4"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("WARNING: more than half the target's radius"),
        "{out}"
    );
}
