//! The real binary under Xvfb with software Vulkan (lavapipe): an autopilot screenshot that
//! shows the viewport and the plots, and a recording that survives `kill -9`.
#![cfg(feature = "gui")]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::process::wait_bounded;

const BIN: &str = env!("CARGO_BIN_EXE_needlesteer");

fn xvfb(args: &[&str]) -> Command {
    let mut c = Command::new("xvfb-run");
    c.args(["-a", "-s", "-screen 0 1280x800x24", BIN])
        .args(args);
    c
}

fn read_png(path: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).expect("open png"),
    ));
    let mut r = dec.read_info().expect("png header");
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).expect("png frame");
    let ch = info.color_type.samples();
    let px = buf[..info.buffer_size()]
        .chunks(ch)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width as usize, info.height as usize, px)
}

/// (distinct colours, mean luminance spread) of a region given as fractions of the image.
fn region_stats(img: &(usize, usize, Vec<[u8; 3]>), x: (f64, f64), y: (f64, f64)) -> (usize, f64) {
    let (w, h, px) = img;
    let mut colours = std::collections::HashSet::new();
    let (mut sum, mut sum2, mut n) = (0.0, 0.0, 0.0);
    for j in (y.0 * *h as f64) as usize..(y.1 * *h as f64) as usize {
        for i in (x.0 * *w as f64) as usize..(x.1 * *w as f64) as usize {
            let p = px[j * w + i];
            colours.insert(p);
            let l = 0.3 * f64::from(p[0]) + 0.59 * f64::from(p[1]) + 0.11 * f64::from(p[2]);
            sum += l;
            sum2 += l * l;
            n += 1.0;
        }
    }
    let mean = sum / n;
    (colours.len(), (sum2 / n - mean * mean).max(0.0).sqrt())
}

#[test]
fn autopilot_screenshot_shows_the_viewport_and_the_plots() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("out.png");
    let mut child = xvfb(&[
        "--autopilot",
        "--exit-after",
        "8",
        "--screenshot",
        out.to_str().expect("utf8"),
        "--no-record",
        "--fps-report",
    ])
    .stdout(Stdio::piped())
    .spawn()
    .expect("xvfb-run (apt install xvfb) must be installed: scripts/test.sh installs it");
    let status = wait_bounded(&mut child, Duration::from_secs(180));
    let mut report = String::new();
    if let Some(mut so) = child.stdout.take() {
        use std::io::Read;
        let _ = so.read_to_string(&mut report);
    }
    assert!(status.success(), "the app failed: {status}");
    assert!(
        report.contains("frames,") && report.contains("work p50"),
        "fps report: {report:?}"
    );
    let img = read_png(&out);
    assert!(
        img.0 >= 1000 && img.1 >= 600,
        "window size {}x{}",
        img.0,
        img.1
    );
    // The viewport (centre, right of the side panel) and the plots (bottom) both have content.
    let (vc, vs) = region_stats(&img, (0.30, 0.95), (0.10, 0.60));
    let (pc, ps) = region_stats(&img, (0.02, 0.98), (0.75, 0.98));
    assert!(
        vc > 30 && vs > 5.0,
        "viewport looks blank: {vc} colours, spread {vs}"
    );
    assert!(
        pc > 30 && ps > 5.0,
        "plots look blank: {pc} colours, spread {ps}"
    );
    // The needle has advanced: the bevel-mode colours of the path are in the viewport.
    let (w, h, px) = &img;
    let needle = (h / 10..h * 6 / 10)
        .flat_map(|j| (w * 3 / 10..w * 95 / 100).map(move |i| (i, j)))
        .filter(|&(i, j)| {
            let p = px[j * w + i];
            (p[2] > 200 && p[0] < 140 && p[1] > 130)
                || (p[0] > 220 && p[1] > 110 && p[1] < 190 && p[2] < 110)
        })
        .count();
    assert!(needle > 20, "no needle pixels in the viewport ({needle})");
}

fn last_complete_tick(path: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(path).ok()?;
    let complete = text.rsplit_once('\n')?.0;
    complete
        .lines()
        .skip(1)
        .last()?
        .split(',')
        .next()?
        .parse()
        .ok()
}

fn recording_dir(root: &Path) -> Option<PathBuf> {
    std::fs::read_dir(root)
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| p.join("ticks.csv").is_file())
}

#[test]
fn recording_survives_a_kill() {
    use std::os::unix::process::CommandExt;
    let tmp = tempfile::tempdir().expect("tempdir");
    let root = tmp.path().join("sessions");
    let mut child = xvfb(&[
        "--autopilot",
        "--recordings-dir",
        root.to_str().expect("utf8"),
        "--exit-after",
        "120",
    ])
    .process_group(0)
    .stdout(Stdio::null())
    .spawn()
    .expect("xvfb-run must be installed");
    let pgid = child.id();
    let t0 = Instant::now();
    // Watch ticks.csv grow while the app runs: each growth is a flush.
    let mut seen: Vec<(Instant, f64)> = Vec::new();
    while t0.elapsed() < Duration::from_secs(90) {
        if let Some(t) = recording_dir(&root).and_then(|d| last_complete_tick(&d.join("ticks.csv")))
            && seen.last().is_none_or(|&(_, last)| t > last)
        {
            seen.push((Instant::now(), t));
        }
        if seen.len() >= 2 && seen[seen.len() - 1].1 - seen[0].1 >= 4.0 {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let before_kill = seen.last().map(|s| s.1);
    let _ = Command::new("kill")
        .args(["-KILL", "--", &format!("-{pgid}")])
        .status();
    let _ = wait_bounded(&mut child, Duration::from_secs(10));
    assert!(
        seen.len() >= 3,
        "ticks.csv did not grow while the app ran: {seen:?}"
    );
    // Flushed at least every second: between observed growths no more than ~1 s wall passed.
    let gaps: Vec<f64> = seen
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).as_secs_f64())
        .collect();
    assert!(gaps.iter().all(|&g| g < 1.3), "flush gaps {gaps:?}");
    let dir = recording_dir(&root).expect("recording folder");
    assert!(
        !dir.join("summary.json").exists(),
        "the run was killed mid-way: no summary"
    );
    let last = last_complete_tick(&dir.join("ticks.csv")).expect("ticks after the kill");
    assert!(
        last >= before_kill.unwrap_or(f64::INFINITY),
        "ticks lost by the kill: {last} < {before_kill:?}"
    );
    assert!(dir.join("scenario.toml").is_file() && dir.join("meta.json").is_file());
}

/// The pid of the `needlesteer` process in process group `pgid` (xvfb-run's children).
fn app_pid_in_group(pgid: u32) -> Option<u32> {
    std::fs::read_dir("/proc").ok()?.find_map(|e| {
        let e = e.ok()?;
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
        // pid (comm) state ppid pgrp …: comm may hold spaces, so split after the last ')'.
        let (head, tail) = stat.rsplit_once(')')?;
        let comm = head.split_once('(')?.1;
        let pgrp: u32 = tail.split_whitespace().nth(2)?.parse().ok()?;
        (pgrp == pgid && comm == "needlesteer").then_some(pid)
    })
}

/// A rig on loopback for the linked app, with the short linked scenario's needle.
fn linked_app_rig() -> needlesteer::link::rig::Rig {
    let sc = needlesteer::scenario::load("teaching")
        .expect("bundled")
        .scenario;
    needlesteer::link::rig::Rig::start(
        &sc,
        &needlesteer::link::rig::RigOptions {
            port: 0,
            ..Default::default()
        },
    )
    .expect("rig")
}

/// Wait (bounded) until the rig has been commanded to move for `for_s` seconds.
fn wait_until_moving(rig: &needlesteer::link::rig::Rig, child: &mut Child, for_s: f64) {
    let t0 = Instant::now();
    while !rig.last_command().is_some_and(|c| c.speed > 0.0) {
        assert!(
            child.try_wait().expect("try_wait").is_none(),
            "the app exited before it moved the needle"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the linked app never moved the needle"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_secs_f64(for_s));
}

fn assert_stopped_cleanly(rig: needlesteer::link::rig::Rig) {
    std::thread::sleep(Duration::from_millis(100));
    let summary = rig.stop();
    let last = summary.last_command.expect("commands");
    assert!(summary.max_speed_applied > 0.0, "it moved: {summary:?}");
    assert_eq!(last.speed, 0.0, "the last command is a stop: {summary:?}");
    assert_eq!(summary.speed_at_end, 0.0, "{summary:?}");
}

/// The app under Xvfb linked to `url` with the autopilot on, closing after `exit_after` s.
fn linked_app(url: &str, exit_after: &str) -> Command {
    let mut c = xvfb(&[
        "--scenario",
        "teaching",
        "--tracker",
        url,
        "--autopilot",
        "--no-record",
        "--exit-after",
        exit_after,
    ]);
    c.stdout(Stdio::null());
    c
}

#[test]
fn closing_the_linked_app_stops_the_robot() {
    let rig = linked_app_rig();
    let url = format!("igtl://{}", rig.addr());
    let mut child = linked_app(&url, "10")
        .spawn()
        .expect("xvfb-run must be installed");
    let status = wait_bounded(&mut child, Duration::from_secs(180));
    assert!(status.success(), "the app failed: {status}");
    assert_stopped_cleanly(rig);
}

/// The linked app in its own process group (for signals and its environment), once the rig
/// has moved the needle for a second: the rig, xvfb-run and the app's pid.
fn linked_app_moving(stderr: Stdio) -> (needlesteer::link::rig::Rig, Child, u32) {
    use std::os::unix::process::CommandExt;
    let rig = linked_app_rig();
    let url = format!("igtl://{}", rig.addr());
    let mut child = linked_app(&url, "120")
        .process_group(0)
        .stderr(stderr)
        .spawn()
        .expect("xvfb-run must be installed");
    wait_until_moving(&rig, &mut child, 1.0);
    let pid = app_pid_in_group(child.id()).expect("the app's process");
    (rig, child, pid)
}

#[test]
fn sigint_to_the_linked_app_stops_the_robot_and_exits_130() {
    let (rig, mut child, pid) = linked_app_moving(Stdio::piped());
    let _ = Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status();
    let status = wait_bounded(&mut child, Duration::from_secs(30));
    let mut stderr = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut stderr);
    }
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted by SIGINT"), "{stderr}");
    assert_stopped_cleanly(rig);
}

/// `KEY=value` of process `pid`'s environment.
fn env_of(pid: u32, key: &str) -> Option<String> {
    let environ = std::fs::read(format!("/proc/{pid}/environ")).ok()?;
    environ.split(|&b| b == 0).find_map(|kv| {
        let kv = std::str::from_utf8(kv).ok()?;
        kv.strip_prefix(key)?.strip_prefix('=').map(str::to_string)
    })
}

#[test]
fn the_window_managers_close_button_on_the_linked_app_stops_the_robot() {
    let (rig, mut child, pid) = linked_app_moving(Stdio::inherit());
    // Xvfb has no window manager: send the WM_DELETE_WINDOW message a close button sends.
    let display = env_of(pid, "DISPLAY").expect("the app's DISPLAY");
    let mut close = Command::new("python3");
    close
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/support/wm_close.py"
        ))
        .arg("needlesteer")
        .env("DISPLAY", &display);
    if let Some(auth) = env_of(pid, "XAUTHORITY") {
        close.env("XAUTHORITY", auth);
    }
    // The window may be mapped a moment after the link moves the needle: a few tries.
    let mut out = close.output().expect("python3");
    for _ in 0..20 {
        if out.status.code() != Some(1) {
            break;
        }
        std::thread::sleep(Duration::from_millis(250));
        out = close.output().expect("python3");
    }
    assert!(
        out.status.success(),
        "wm_close.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let status = wait_bounded(&mut child, Duration::from_secs(30));
    assert!(status.success(), "the app failed: {status}");
    assert_stopped_cleanly(rig);
}
