//! `headless --spawn` under Xvfb (software Vulkan): the viewer it starts listens on 127.0.0.1
//! only, never on an address another machine on the network can reach, and takes the stream.
#![cfg(feature = "rerun-sink")]

use std::process::Command;
use std::time::{Duration, Instant};

use crate::rerun_cli::*;

/// The local addresses (hex, as the kernel writes them) of the TCP sockets listening on `port`.
fn listeners(port: u16) -> Vec<String> {
    let mut out = Vec::new();
    for table in ["/proc/net/tcp", "/proc/net/tcp6"] {
        let Ok(text) = std::fs::read_to_string(table) else {
            continue;
        };
        for line in text.lines().skip(1) {
            let cols: Vec<&str> = line.split_whitespace().collect();
            // Column 3 is the state; 0A is LISTEN.
            if let [_, local, _, state, ..] = cols.as_slice()
                && *state == "0A"
                && let Some((addr, p)) = local.rsplit_once(':')
                && u16::from_str_radix(p, 16) == Ok(port)
            {
                out.push(addr.to_string());
            }
        }
    }
    out
}

/// 127.0.0.1 in /proc/net/tcp, and ::1 in /proc/net/tcp6.
fn is_loopback(hex: &str) -> bool {
    hex == "0100007F" || hex == "00000000000000000000000001000000"
}

/// Kill every process whose command line holds `--port <port>` (the detached viewer).
fn kill_viewers_on(port: u16) {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return;
    };
    let want = format!("--port\0{port}\0");
    for e in dir.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        let cmdline = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
        if String::from_utf8_lossy(&cmdline).contains(&want) {
            let _ = Command::new("kill")
                .args(["-KILL", &pid.to_string()])
                .status();
        }
    }
}

#[test]
fn the_spawned_viewer_listens_on_loopback_only() {
    rerun_cli();
    let port = free_port();
    let dir = scratch("spawn");
    let mut cmd = Command::new("xvfb-run");
    cmd.args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_needlesteer"))
        .args(["headless", "--scenario", PAPER_SET1, "--spawn", "--port"])
        .arg(port.to_string())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("RERUN_ANALYTICS", "off")
        .stdout(std::fs::File::create(dir.join("stdout")).expect("file"))
        .stderr(std::fs::File::create(dir.join("stderr")).expect("file"));
    let mut run = Guarded::spawn(cmd, "xvfb-run needlesteer headless --spawn");
    let start = Instant::now();
    let mut seen = Vec::new();
    while start.elapsed() < Duration::from_secs(90) {
        seen = listeners(port);
        if !seen.is_empty() {
            break;
        }
        if let Ok(Some(status)) = run.child.try_wait() {
            run.reaped = true;
            kill_viewers_on(port);
            panic!(
                "headless --spawn exited ({status}) before a viewer listened on {port}:\n{}",
                std::fs::read_to_string(dir.join("stderr")).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    // Let the stream start, then look again: the viewer may open more sockets on the port.
    std::thread::sleep(Duration::from_secs(2));
    seen.extend(listeners(port));
    let streaming = run.child.try_wait().ok().flatten().is_none();
    run.stop(Duration::from_secs(2));
    kill_viewers_on(port);
    let stderr = std::fs::read_to_string(dir.join("stderr")).unwrap_or_default();
    assert!(!seen.is_empty(), "no viewer listened on {port}:\n{stderr}");
    assert!(
        seen.iter().all(|a| is_loopback(a)),
        "the spawned viewer listens beyond loopback on port {port}: {seen:?}"
    );
    assert!(streaming, "headless stopped while streaming:\n{stderr}");
}
