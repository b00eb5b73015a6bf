//! Opening the sinks of a headless run: `--connect` (a running viewer), `--spawn` (start one),
//! `--save` (an .rrd file) and `--stdout` (the stream on standard output), fanned out into one
//! recording stream. Everything that can be refused is refused before the run starts.

use std::io::IsTerminal;
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rerun::external::re_log_types::LogMsg;
use rerun::external::re_uri::ProxyUri;
use rerun::sink::{FileSink, LogSink, SinkFlushError};

use super::viewer_sink::{self, ViewerLoss, ViewerSink, ViewerStats};

/// The URL `--connect` uses when given without one.
pub const DEFAULT_CONNECT_URL: &str = rerun::DEFAULT_CONNECT_URL;

/// Which sinks to open.
#[derive(Debug, Clone)]
pub struct SinkRequest {
    /// `--connect`: gRPC URLs of running viewers.
    pub connect: Vec<String>,
    /// `--spawn`: start a viewer (`rerun` on PATH) listening on this port, on 127.0.0.1 only.
    pub spawn: Option<u16>,
    /// `--save`: write a recording here.
    pub save: Option<PathBuf>,
    /// `--stdout`: write the stream to standard output.
    pub stdout: bool,
    /// `--keep-going`: run even if a viewer cannot be reached.
    pub keep_going: bool,
    /// How long to wait for a viewer to accept the connection.
    pub connect_timeout: Duration,
    /// How long a spawned viewer may take to start listening.
    pub spawn_timeout: Duration,
}

impl Default for SinkRequest {
    fn default() -> Self {
        Self {
            connect: Vec::new(),
            spawn: None,
            save: None,
            stdout: false,
            keep_going: false,
            connect_timeout: Duration::from_secs(3),
            spawn_timeout: Duration::from_secs(20),
        }
    }
}

impl SinkRequest {
    /// True if any viewer (connected or spawned) is asked for.
    pub fn has_viewer(&self) -> bool {
        !self.connect.is_empty() || self.spawn.is_some()
    }
    /// True if a file-like sink (`--save`, `--stdout`) is asked for.
    pub fn has_file(&self) -> bool {
        self.save.is_some() || self.stdout
    }
}

/// A viewer the run streams to (or tried to).
pub struct ViewerHandle {
    /// `viewer at rerun+http://…` or `spawned viewer on port …`.
    pub label: String,
    /// Delivery counters.
    pub stats: Arc<ViewerStats>,
}

/// The opened sinks.
pub struct OpenSinks {
    /// The sinks to fan out to, in order: files, then viewers.
    pub sinks: Vec<Box<dyn LogSink>>,
    /// The viewers, for delivery reports.
    pub viewers: Vec<ViewerHandle>,
    /// Where complete copies go (`recording.rrd`, `standard output`).
    pub files: Vec<String>,
}

/// Counts the messages meant for a viewer that could not be reached (with `--keep-going`).
struct Unreachable(Arc<ViewerStats>);

impl LogSink for Unreachable {
    fn send(&self, _msg: LogMsg) {
        self.0.count_missed();
    }
    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        Ok(())
    }
}

/// Check everything that can be checked without side effects: URLs, the `--save` path, that
/// standard output is not a terminal, that there is at least one sink.
pub fn preflight(req: &SinkRequest) -> Result<Vec<ProxyUri>, String> {
    if req.connect.is_empty() && req.spawn.is_none() && req.save.is_none() && !req.stdout {
        return Err(
            "no sink: give at least one of --connect [URL], --spawn, --save FILE.rrd, --stdout"
                .to_string(),
        );
    }
    let uris = req
        .connect
        .iter()
        .map(|url| {
            url.parse::<ProxyUri>().map_err(|e| {
                format!("--connect: `{url}` is not a Rerun gRPC URL ({e}); expected e.g. {DEFAULT_CONNECT_URL}")
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(path) = &req.save {
        check_writable(path)?;
    }
    if req.stdout && std::io::stdout().is_terminal() {
        return Err(
            "--stdout: standard output is a terminal; pipe it into a viewer (`needlesteer headless … --stdout | rerun -`) or a file"
                .to_string(),
        );
    }
    Ok(uris)
}

/// Refuse a `--save` path that cannot be written, without truncating an existing file.
pub fn check_writable(path: &Path) -> Result<(), String> {
    let shown = path.display();
    if path.extension().and_then(|x| x.to_str()) != Some("rrd") {
        return Err(format!(
            "--save: `{shown}` must end in .rrd (the Rerun recording format)"
        ));
    }
    if path.is_dir() {
        return Err(format!(
            "--save: `{shown}` is a directory; give a file name ending in .rrd"
        ));
    }
    let existed = path.exists();
    let opened = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path);
    match opened {
        Ok(_) => {
            if !existed {
                let _ = std::fs::remove_file(path);
            }
            Ok(())
        }
        Err(e) => Err(format!("--save: cannot write `{shown}`: {e}")),
    }
}

/// Open every requested sink. A viewer that cannot be reached is an error, unless
/// `keep_going`, in which case its share of the stream is counted as undelivered.
pub fn open(req: &SinkRequest) -> Result<OpenSinks, String> {
    let uris = preflight(req)?;
    let mut viewers: Vec<(String, Result<ViewerSink, String>)> = Vec::new();
    for uri in &uris {
        let label = format!("viewer at {uri}");
        let sink = viewer_sink::connect(uri, req.connect_timeout).and_then(|g| {
            ViewerSink::new(g).map_err(|e| format!("cannot start the viewer sink thread: {e}"))
        });
        viewers.push((label, sink));
    }
    if let Some(port) = req.spawn {
        let label = format!("spawned viewer on port {port}");
        viewers.push((label, spawn(port, req)));
    }
    let mut out = OpenSinks {
        sinks: Vec::new(),
        viewers: Vec::new(),
        files: Vec::new(),
    };
    for (label, sink) in viewers {
        match sink {
            Ok(sink) => {
                out.viewers.push(ViewerHandle {
                    label,
                    stats: sink.stats(),
                });
                out.sinks.push(Box::new(sink));
            }
            Err(why) if req.keep_going => {
                let stats = Arc::new(ViewerStats::default());
                stats.mark_unreachable(why);
                out.viewers.push(ViewerHandle {
                    label,
                    stats: stats.clone(),
                });
                out.sinks.push(Box::new(Unreachable(stats)));
            }
            Err(why) => {
                let hint = if label.starts_with("spawned") {
                    "check that `rerun` (Rerun 0.36.3) is on PATH, or add --keep-going to run anyway"
                } else {
                    "start one with `rerun` (or use --spawn), or add --keep-going to run anyway"
                };
                return Err(format!("no Rerun viewer reachable: {label}: {why}; {hint}"));
            }
        }
    }
    if let Some(path) = &req.save {
        let sink = FileSink::new(path)
            .map_err(|e| format!("--save: cannot write `{}`: {e}", path.display()))?;
        out.files.push(path.display().to_string());
        out.sinks.insert(0, Box::new(sink));
    }
    if req.stdout {
        let sink = FileSink::stdout().map_err(|e| format!("--stdout: {e}"))?;
        out.files.push("standard output".to_string());
        out.sinks.insert(0, Box::new(sink));
    }
    Ok(out)
}

/// The address a spawned viewer listens on: this machine only. The Rerun CLI's own default,
/// 0.0.0.0, would let every machine on the hospital network read the stream.
pub const SPAWN_BIND: &str = "127.0.0.1";

/// Start a viewer on `port` (on [`SPAWN_BIND`]) and connect to it.
fn spawn(port: u16, req: &SinkRequest) -> Result<ViewerSink, String> {
    let opts = rerun::SpawnOptions {
        port,
        hide_welcome_screen: true,
        extra_args: vec!["--bind".into(), SPAWN_BIND.into()],
        ..Default::default()
    };
    rerun::spawn(&opts).map_err(|e| format!("--spawn: {e}"))?;
    let addr = SocketAddr::from(([127, 0, 0, 1], port));
    let start = Instant::now();
    while TcpStream::connect_timeout(&addr, Duration::from_millis(500)).is_err() {
        if start.elapsed() >= req.spawn_timeout {
            return Err(format!(
                "--spawn: the viewer did not listen on port {port} within {:.0} s",
                req.spawn_timeout.as_secs_f64()
            ));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let uri: ProxyUri = format!("rerun+http://127.0.0.1:{port}/proxy")
        .parse()
        .map_err(|e| format!("--spawn: {e}"))?;
    let grpc = viewer_sink::connect(&uri, req.connect_timeout)?;
    ViewerSink::new(grpc).map_err(|e| format!("cannot start the viewer sink thread: {e}"))
}

impl ViewerHandle {
    /// Why the viewer stopped receiving, if it did.
    pub fn loss(&self) -> Option<ViewerLoss> {
        self.stats.loss()
    }
}
