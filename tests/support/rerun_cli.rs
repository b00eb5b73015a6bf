//! Shared helpers of the headless tests: the real Rerun CLI (found on PATH), a gRPC server on a
//! free loopback port that is killed by a drop guard, the needlesteer binary with a time limit,
//! and a reader for recordings via `rerun rrd print` / `rerun rrd verify`.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

use needlesteer::events::{Event, Trace};
use needlesteer::plant::TrialDraw;
use needlesteer::scenario;
use needlesteer::session::Session;

/// The Rerun version the tests need.
pub const RERUN_VERSION: &str = "0.36.3";
/// The scenario of the tests.
pub const PAPER_SET1: &str = "assets/scenarios/paper-set1.toml";

/// `rerun` on PATH, checked to be the pinned version. Panics with instructions if missing:
/// these tests must fail, not pass silently, where the CLI is absent.
pub fn rerun_cli() -> PathBuf {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let found = std::env::split_paths(&path)
        .map(|d| d.join("rerun"))
        .find(|p| p.is_file());
    let Some(cli) = found else {
        panic!(
            "the Rerun CLI `rerun` {RERUN_VERSION} is not on PATH; run the tests through scripts/test.sh \
             (it installs rerun-sdk=={RERUN_VERSION} into .venv and puts .venv/bin on PATH), or \
             `pip install rerun-sdk=={RERUN_VERSION}` and add its bin/ to PATH"
        );
    };
    let out = Command::new(&cli)
        .arg("--version")
        .env("RERUN_ANALYTICS", "off")
        .output()
        .expect("run rerun --version");
    let version = String::from_utf8_lossy(&out.stdout);
    assert!(
        version.contains(RERUN_VERSION),
        "{} is Rerun `{}`, the tests need {RERUN_VERSION}",
        cli.display(),
        version.trim()
    );
    cli
}

/// A free TCP port on 127.0.0.1.
pub fn free_port() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").expect("bind a free port");
    l.local_addr().expect("local addr").port()
}

/// Wait until something listens on 127.0.0.1:`port`, at most `limit`.
pub fn wait_for_port(port: u16, limit: Duration) -> bool {
    let addr = SocketAddr::from(([127, 0, 0, 1], port));
    let start = Instant::now();
    while start.elapsed() < limit {
        if TcpStream::connect_timeout(&addr, Duration::from_millis(200)).is_ok() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    false
}

/// Signal a whole process group (the `rerun` launcher and the binary it starts).
fn kill_group(pgid: u32, signal: &str) {
    let _ = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg("--")
        .arg(format!("-{pgid}"))
        .status();
}

/// A process in its own process group, killed (the whole group) when dropped.
pub struct Guarded {
    pub child: Child,
    pub name: String,
    /// The leader has exited and been waited for: do not signal its (possibly reused) group.
    pub reaped: bool,
}

impl Guarded {
    /// Start `cmd` in a new process group.
    pub fn spawn(mut cmd: Command, name: &str) -> Self {
        cmd.process_group(0).stdin(Stdio::null());
        let child = cmd
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        Self {
            child,
            name: name.to_string(),
            reaped: false,
        }
    }

    /// Stop the group (SIGTERM, then SIGKILL after `grace`), waiting at most `grace` + 5 s.
    pub fn stop(&mut self, grace: Duration) {
        if self.reaped {
            return;
        }
        let pgid = self.child.id();
        kill_group(pgid, "TERM");
        let start = Instant::now();
        while start.elapsed() < grace {
            if matches!(self.child.try_wait(), Ok(Some(_))) {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        // The launcher may be gone while the binary it started lingers in the group.
        kill_group(pgid, "KILL");
        let _ = self.child.kill();
        let _ = self.child.wait();
        self.reaped = true;
    }
}

impl Drop for Guarded {
    fn drop(&mut self) {
        if !self.reaped {
            kill_group(self.child.id(), "KILL");
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// `rerun --serve-grpc --bind 127.0.0.1 --port P --save FILE`: a gRPC server on loopback that
/// writes what it receives.
pub struct RerunServer {
    pub process: Guarded,
    pub port: u16,
    pub save: PathBuf,
}

impl RerunServer {
    /// Start a server saving into `save`, listening on a free port; waits until it listens.
    pub fn start(save: &Path, log: &Path) -> Self {
        let cli = rerun_cli();
        let port = free_port();
        let mut cmd = Command::new(cli);
        cmd.args([
            "--serve-grpc",
            "--bind",
            "127.0.0.1",
            "--port",
            &port.to_string(),
            "--save",
        ])
        .arg(save)
        .env("RERUN_ANALYTICS", "off")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).expect("server log file"));
        let process = Guarded::spawn(cmd, "rerun --serve-grpc");
        assert!(
            wait_for_port(port, Duration::from_secs(30)),
            "the Rerun server did not listen on port {port} within 30 s"
        );
        Self {
            process,
            port,
            save: save.to_path_buf(),
        }
    }

    /// The URL to `--connect` to.
    pub fn url(&self) -> String {
        format!("rerun+http://127.0.0.1:{}/proxy", self.port)
    }

    /// Stop the server once its file has stopped growing (1 s unchanged, at most 20 s: on a
    /// loaded machine it writes what it received seconds after the client finished). It
    /// streams to disk until killed, so its file has no footer.
    pub fn stop(&mut self) {
        let size = || std::fs::metadata(&self.save).map_or(0, |m| m.len());
        let limit = Instant::now() + Duration::from_secs(20);
        let (mut last, mut since) = (size(), Instant::now());
        while Instant::now() < limit && since.elapsed() < Duration::from_secs(1) {
            std::thread::sleep(Duration::from_millis(100));
            let now = size();
            if now != last {
                (last, since) = (now, Instant::now());
            }
        }
        self.process.stop(Duration::from_secs(3));
    }
}

/// A finished run of the needlesteer binary.
pub struct Run {
    /// Exit status.
    pub status: ExitStatus,
    /// Where its standard output went.
    pub stdout: PathBuf,
    /// Its standard error.
    pub stderr: String,
    /// Wall-clock time of the run.
    pub wall: Duration,
}

impl Run {
    /// Standard output as text.
    pub fn stdout_text(&self) -> String {
        String::from_utf8_lossy(&std::fs::read(&self.stdout).unwrap_or_default()).into_owned()
    }
}

/// A running needlesteer binary.
pub struct Running {
    process: Guarded,
    args: Vec<String>,
    stdout: PathBuf,
    stderr: PathBuf,
    start: Instant,
}

/// Start the needlesteer binary with `args` in the crate root, standard output and error into
/// files in `dir`.
pub fn start_needlesteer(args: &[&str], dir: &Path) -> Running {
    let stdout = dir.join("needlesteer.stdout");
    let stderr = dir.join("needlesteer.stderr");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_needlesteer"));
    cmd.args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("RERUN_ANALYTICS", "off")
        .stdout(std::fs::File::create(&stdout).expect("stdout file"))
        .stderr(std::fs::File::create(&stderr).expect("stderr file"));
    let start = Instant::now();
    Running {
        process: Guarded::spawn(cmd, "needlesteer"),
        args: args.iter().map(|s| s.to_string()).collect(),
        stdout,
        stderr,
        start,
    }
}

impl Running {
    /// Wait for the exit; kill it (and fail) after `limit` from its start.
    pub fn finish(mut self, limit: Duration) -> Run {
        let status = loop {
            match self.process.child.try_wait() {
                Ok(Some(status)) => break status,
                Ok(None) if self.start.elapsed() > limit => {
                    self.process.stop(Duration::from_secs(1));
                    panic!(
                        "needlesteer {:?} did not finish within {limit:?}; stderr:\n{}",
                        self.args,
                        std::fs::read_to_string(&self.stderr).unwrap_or_default()
                    );
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(20)),
                Err(e) => panic!("waiting for needlesteer: {e}"),
            }
        };
        self.process.reaped = true;
        Run {
            status,
            stdout: self.stdout.clone(),
            stderr: std::fs::read_to_string(&self.stderr).unwrap_or_default(),
            wall: self.start.elapsed(),
        }
    }
}

/// Run the needlesteer binary (see [`start_needlesteer`]) to its end, at most `limit`.
pub fn needlesteer(args: &[&str], dir: &Path, limit: Duration) -> Run {
    start_needlesteer(args, dir).finish(limit)
}

/// What a recording holds, per `rerun rrd print -v`.
#[derive(Debug, Default)]
pub struct Recording {
    /// Rows per entity path (without the leading `/`), summed over chunks.
    pub rows: BTreeMap<String, u64>,
    /// Chunks per entity path.
    pub chunks: BTreeMap<String, u64>,
    /// Index (timeline) names seen in chunk headers.
    pub timelines: Vec<String>,
    /// The `events` text log lines.
    pub event_lines: Vec<String>,
}

fn rrd(args: &[&str], path: &Path) -> Output {
    Command::new(rerun_cli())
        .arg("rrd")
        .args(args)
        .arg(path)
        .env("RERUN_ANALYTICS", "off")
        .output()
        .expect("run rerun rrd")
}

/// The cells of `entity`'s chunks in `path` (and of the blueprint's, which `rerun rrd print`
/// lists with the recording's), as `rerun rrd print -vvv --entity ENTITY` prints them, one
/// string per table cell, trimmed.
pub fn entity_cells(path: &Path, entity: &str) -> Vec<String> {
    let out = rrd(&["print", "-vvv", "--entity", entity], path);
    assert!(
        out.status.success(),
        "rerun rrd print --entity {entity} {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .flat_map(|line| line.split('┆').map(str::to_string).collect::<Vec<_>>())
        .map(|cell| {
            cell.trim_matches(|c: char| c.is_whitespace() || c == '│')
                .to_string()
        })
        .filter(|cell| !cell.is_empty())
        .collect()
}

/// Everything `rerun rrd print -vvv` prints of `path` (recording and blueprint).
pub fn print_all(path: &Path) -> String {
    let out = rrd(&["print", "-vvv"], path);
    assert!(
        out.status.success(),
        "rerun rrd print {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `rerun rrd verify` (footers required unless `footers` is false) must pass.
pub fn verify(path: &Path, footers: bool) {
    let flag = if footers {
        "--check-footers=true"
    } else {
        "--check-footers=false"
    };
    let out = rrd(&["verify", flag], path);
    assert!(
        out.status.success(),
        "rerun rrd verify {flag} {} failed:\n{}{}",
        path.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

impl Recording {
    /// Read a recording's per-entity row counts, timelines and event lines.
    pub fn read(path: &Path) -> Self {
        let out = rrd(&["print", "-v"], path);
        assert!(
            out.status.success(),
            "rerun rrd print {}: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let mut rec = Recording::default();
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            // Chunk(chunk_…) with 16 rows (1.8 KiB) - /world/needle/path - data columns: […]
            let Some(rest) = line.strip_prefix("Chunk(") else {
                continue;
            };
            // Static styling of a plot (SeriesLines/SeriesPoints) is not a sample.
            if !line.contains("@Scalars:")
                && (line.contains("@SeriesLines:") || line.contains("@SeriesPoints:"))
            {
                continue;
            }
            let Some((_, after)) = rest.split_once(" with ") else {
                continue;
            };
            let Some((n, after)) = after.split_once(" rows") else {
                continue;
            };
            let Some(entity) = after.split(" - ").nth(1) else {
                continue;
            };
            let n: u64 = n
                .trim()
                .parse()
                .unwrap_or_else(|_| panic!("row count in `{line}`"));
            let entity = entity.trim_start_matches('/').to_string();
            *rec.chunks.entry(entity.clone()).or_default() += 1;
            *rec.rows.entry(entity).or_default() += n;
        }
        let out = rrd(&["print", "-vv"], path);
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            for part in line.split('┆') {
                if let Some(i) = part.find("index_name: ") {
                    let name = part[i + "index_name: ".len()..]
                        .trim_matches(|c: char| c.is_whitespace() || c == '│')
                        .to_string();
                    if !rec.timelines.contains(&name) {
                        rec.timelines.push(name);
                    }
                }
            }
        }
        let out = rrd(&["print", "-vvv", "--entity", "/events"], path);
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            for part in line.split('┆') {
                let cell = part.trim_matches(|c: char| c.is_whitespace() || c == '│');
                if cell.contains(" s ") && cell.contains(" mm ") {
                    // A one-element list cell prints as `[text]`.
                    let text = cell
                        .strip_prefix('[')
                        .and_then(|c| c.strip_suffix(']'))
                        .unwrap_or(cell);
                    rec.event_lines.push(text.to_string());
                }
            }
        }
        rec
    }

    /// Rows of `entity` (0 if absent).
    pub fn rows(&self, entity: &str) -> u64 {
        self.rows.get(entity).copied().unwrap_or(0)
    }
}

/// The same session in process: its trace, for expected counts.
pub struct Expected {
    pub trace: Trace,
    pub layer_names: Vec<String>,
    pub controller_ticks: u64,
    pub flips: u64,
}

/// Run `spec` (path or bundled name) in process with the scenario's seed, trial 0.
pub fn expected(spec: &str) -> Expected {
    let loaded = scenario::load(spec).expect("load scenario");
    let sc = loaded.scenario;
    let mut trace = Trace::default();
    Session::new(&sc, &TrialDraw::draw(&sc, sc.monte_carlo.seed, 0)).run_to_end(&mut trace);
    let controller_ticks = trace.ticks.iter().filter(|t| t.surface.is_some()).count() as u64;
    let flips = trace
        .events
        .iter()
        .filter(|e| matches!(e, Event::FlipStarted { .. }))
        .count() as u64;
    Expected {
        layer_names: sc.tissue.layers.iter().map(|l| l.name.clone()).collect(),
        trace,
        controller_ticks,
        flips,
    }
}

/// A scratch directory under the target dir (kept for inspection, cleaned at start).
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("headless")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}
