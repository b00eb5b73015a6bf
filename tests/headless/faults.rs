//! Faults of `needlesteer headless`: no viewer listening, a viewer that goes away mid-stream, an
//! unwritable `--save` path and bad flags: clear messages, bounded time, never a hang or panic.
#![cfg(feature = "rerun-sink")]

use std::time::Duration;

use crate::rerun_cli::*;
use needlesteer::rerun_sink::entities as e;

const LIMIT: Duration = Duration::from_secs(120);

fn no_panic(run: &Run) {
    assert!(
        !run.stderr.contains("panicked"),
        "needlesteer panicked:\n{}",
        run.stderr
    );
}

#[test]
fn connect_with_no_viewer_fails_within_seconds_with_a_clear_message() {
    let dir = scratch("no-viewer");
    let url = format!("rerun+http://127.0.0.1:{}/proxy", free_port());
    let run = needlesteer(
        &["headless", "--scenario", "paper-set1", "--connect", &url],
        &dir,
        LIMIT,
    );
    no_panic(&run);
    assert_eq!(
        run.status.code(),
        Some(2),
        "non-zero exit expected:\n{}",
        run.stderr
    );
    assert!(
        run.stderr.contains("no Rerun viewer reachable") && run.stderr.contains(&url),
        "unclear message:\n{}",
        run.stderr
    );
    assert!(
        run.stderr.contains("--keep-going"),
        "the message should say how to go on anyway:\n{}",
        run.stderr
    );
    assert!(
        !run.stderr.contains("simulated"),
        "the run must not start:\n{}",
        run.stderr
    );
    // "Within a few seconds": the connect timeout is 3 s; anything near the limit is a hang.
    assert!(run.wall < Duration::from_secs(20), "took {:?}", run.wall);
}

#[test]
fn keep_going_without_a_viewer_completes_and_reports_what_was_not_delivered() {
    let exp = expected(PAPER_SET1);
    let dir = scratch("keep-going");
    let url = format!("rerun+http://127.0.0.1:{}/proxy", free_port());
    let saved = dir.join("kept.rrd");
    let run = needlesteer(
        &[
            "headless",
            "--scenario",
            PAPER_SET1,
            "--connect",
            &url,
            "--keep-going",
            "--save",
            saved.to_str().unwrap(),
        ],
        &dir,
        LIMIT,
    );
    no_panic(&run);
    assert!(
        run.status.success(),
        "--keep-going must complete:\n{}",
        run.stderr
    );
    assert!(
        run.stderr.contains("could not be reached"),
        "no report of the unreachable viewer:\n{}",
        run.stderr
    );
    let missed = run
        .stderr
        .lines()
        .find(|l| l.contains("it missed"))
        .unwrap_or_else(|| panic!("no missed count:\n{}", run.stderr));
    // "it missed N of N messages": all of them.
    let nums: Vec<u64> = missed
        .split("it missed")
        .nth(1)
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    assert!(
        nums.len() >= 2 && nums[0] == nums[1] && nums[0] > 0,
        "all messages should be reported missed: {missed}"
    );
    verify(&saved, true);
    assert_eq!(
        Recording::read(&saved).rows(e::PLOT_SURFACE),
        exp.controller_ticks,
        "the saved copy is complete"
    );
}

#[test]
fn a_viewer_that_goes_away_mid_stream_leaves_a_complete_saved_copy_and_a_warning() {
    let exp = expected(PAPER_SET1);
    let dir = scratch("viewer-gone");
    let mut server = RerunServer::start(&dir.join("partial.rrd"), &dir.join("server.log"));
    let saved = dir.join("full.rrd");
    // 60 s of insertion at 10× real time: about 6 s, so the server can be killed in the middle.
    let running = start_needlesteer(
        &[
            "headless",
            "--scenario",
            PAPER_SET1,
            "--connect",
            &server.url(),
            "--save",
            saved.to_str().unwrap(),
            "--speedup",
            "10",
        ],
        &dir,
    );
    std::thread::sleep(Duration::from_secs(3));
    server.process.stop(Duration::from_millis(10));
    let run = running.finish(LIMIT);
    no_panic(&run);
    assert!(run.status.success(), "the run must finish:\n{}", run.stderr);
    assert!(
        run.stderr.contains("stopped receiving") && run.stderr.contains("it missed"),
        "no warning about the viewer:\n{}",
        run.stderr
    );
    assert!(
        run.stderr.contains("the complete recording is in"),
        "the warning should point at the saved copy:\n{}",
        run.stderr
    );
    verify(&saved, true);
    let rec = Recording::read(&saved);
    assert_eq!(
        rec.rows(e::PLOT_SURFACE),
        exp.controller_ticks,
        "the saved copy is complete"
    );
    assert!(
        rec.event_lines.iter().any(|l| l.contains("lost:")),
        "the saved copy notes the lost viewer: {:#?}",
        rec.event_lines
    );
}

#[test]
fn unwritable_save_paths_are_refused_before_the_run_starts() {
    let dir = scratch("unwritable");
    let dead = format!("rerun+http://127.0.0.1:{}/proxy", free_port());
    let missing_dir = dir.join("no/such/dir/x.rrd");
    // A directory whose name ends in .rrd, so the extension check passes and the kind is checked.
    let dir_named_rrd = dir.join("folder.rrd");
    std::fs::create_dir_all(&dir_named_rrd).unwrap();
    let cases: [(&str, &str); 3] = [
        (missing_dir.to_str().unwrap(), "--save: cannot write"),
        (dir_named_rrd.to_str().unwrap(), "is a directory"),
        ("out.txt", "must end in .rrd"),
    ];
    for (path, message) in cases {
        // With a dead --connect too: the path is refused first, without waiting for a viewer.
        let run = needlesteer(
            &[
                "headless",
                "--scenario",
                "paper-set1",
                "--save",
                path,
                "--connect",
                &dead,
            ],
            &dir,
            LIMIT,
        );
        no_panic(&run);
        assert_eq!(
            run.status.code(),
            Some(2),
            "{path}: non-zero exit expected:\n{}",
            run.stderr
        );
        assert!(
            run.stderr.contains(message),
            "{path}: expected `{message}` in:\n{}",
            run.stderr
        );
        assert!(
            !run.stderr.contains("simulated") && !run.stderr.contains("viewer"),
            "{path}: refused too late:\n{}",
            run.stderr
        );
        assert!(
            run.wall < Duration::from_secs(10),
            "{path}: refusal took {:?}",
            run.wall
        );
    }
    assert!(!std::path::Path::new("out.txt").exists());
}

#[test]
fn bad_flags_name_the_flag_and_the_allowed_range() {
    let dir = scratch("bad-flags");
    let out = dir.join("x.rrd");
    let out = out.to_str().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (&["--speed-profile", "0:2,10:x"], "--speed-profile: entry 2"),
        (
            &["--speed-profile", "0:2,10:80"],
            "allowed range [0, 50] mm/s",
        ),
        (
            &["--speed-profile", "0:2,10:0"],
            "before reaching the target depth",
        ),
        (&["--speedup", "0"], "--speedup is 0, allowed range"),
        (&["--connect-timeout=0"], "--connect-timeout is 0 s"),
        (&["--connect", "http://nowhere"], "is not a Rerun gRPC URL"),
    ];
    for (flags, message) in cases {
        let mut args = vec!["headless", "--scenario", "paper-set1", "--save", out];
        args.extend_from_slice(flags);
        let run = needlesteer(&args, &dir, LIMIT);
        no_panic(&run);
        assert_eq!(
            run.status.code(),
            Some(2),
            "{flags:?}: non-zero exit expected:\n{}",
            run.stderr
        );
        assert!(
            run.stderr.contains(message),
            "{flags:?}: expected `{message}` in:\n{}",
            run.stderr
        );
    }
    let run = needlesteer(&["headless", "--scenario", "paper-set1"], &dir, LIMIT);
    assert_eq!(run.status.code(), Some(2));
    assert!(run.stderr.contains("no sink"), "{}", run.stderr);
}
