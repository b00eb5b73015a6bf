//! A live viewer as a Rerun log sink that can never hold the run up: the SDK's gRPC client is
//! driven from a worker thread behind a bounded queue, so a viewer that is gone (the client
//! reports it disconnected) or stalled (no progress for [`STALL_TIMEOUT`]) only costs the
//! messages it misses, which are counted. The run, and any file sink beside it, go on.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rerun::external::crossbeam::channel::{self, Receiver, Sender, TrySendError};
use rerun::external::re_log_types::LogMsg;
use rerun::external::re_uri::ProxyUri;
use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};

/// How long a viewer may make no progress at all before it counts as stalled.
pub const STALL_TIMEOUT: Duration = Duration::from_secs(5);
/// Messages queued for the viewer before the logging side waits for it.
const QUEUE: usize = 256;
/// How long dropping the sink waits for the worker to hand its last messages over.
const DROP_WAIT: Duration = Duration::from_secs(5);

/// Why a viewer stopped receiving data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ViewerLoss {
    /// The connection closed or failed (the viewer quit, crashed or was unreachable).
    Disconnected(String),
    /// The viewer accepted nothing for [`STALL_TIMEOUT`].
    Stalled,
    /// The viewer could not be reached before the run (the run went on with `--keep-going`).
    Unreachable(String),
}

impl std::fmt::Display for ViewerLoss {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ViewerLoss::Disconnected(why) => write!(f, "the connection closed ({why})"),
            ViewerLoss::Stalled => {
                write!(f, "it accepted no data for {} s", STALL_TIMEOUT.as_secs())
            }
            ViewerLoss::Unreachable(why) => write!(f, "it could not be reached ({why})"),
        }
    }
}

/// Delivery counters of a viewer sink, readable while the run goes on.
#[derive(Debug, Default)]
pub struct ViewerStats {
    handed_over: AtomicU64,
    missed: AtomicU64,
    lost: AtomicBool,
    loss: Mutex<Option<ViewerLoss>>,
}

impl ViewerStats {
    /// Messages handed to the gRPC client.
    pub fn handed_over(&self) -> u64 {
        self.handed_over.load(Ordering::Relaxed)
    }
    /// Messages the viewer missed because it was gone or stalled.
    pub fn missed(&self) -> u64 {
        self.missed.load(Ordering::Relaxed)
    }
    /// Why the viewer stopped receiving, if it did.
    pub fn loss(&self) -> Option<ViewerLoss> {
        if self.lost.load(Ordering::Acquire) {
            lock(&self.loss).clone()
        } else {
            None
        }
    }
    /// Mark a viewer that was never reached.
    pub fn mark_unreachable(&self, why: String) {
        self.mark_lost(ViewerLoss::Unreachable(why));
    }
    /// Count one message the viewer missed.
    pub fn count_missed(&self) {
        self.missed.fetch_add(1, Ordering::Relaxed);
    }
    fn mark_lost(&self, why: ViewerLoss) {
        let mut loss = lock(&self.loss);
        if loss.is_none() {
            *loss = Some(why);
        }
        self.lost.store(true, Ordering::Release);
    }
    fn is_lost(&self) -> bool {
        self.lost.load(Ordering::Acquire)
    }
}

/// Lock, going on with the data if another thread panicked while holding it.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

enum Cmd {
    Msg(LogMsg),
    Flush(Duration, Sender<Result<(), String>>),
}

/// Wait until the gRPC client reaches the viewer at `uri`, for at most `timeout`.
/// Returns the connected sink, or why not.
pub fn connect(uri: &ProxyUri, timeout: Duration) -> Result<GrpcSink, String> {
    let sink = GrpcSink::new(uri.clone());
    let start = Instant::now();
    loop {
        match sink.status() {
            GrpcSinkConnectionState::Connected => return Ok(sink),
            GrpcSinkConnectionState::Disconnected(result) => {
                let why = match result {
                    Ok(()) => "the connection was closed".to_string(),
                    Err(e) => e.to_string(),
                };
                discard(sink);
                return Err(why);
            }
            GrpcSinkConnectionState::Connecting { .. } if start.elapsed() >= timeout => {
                discard(sink);
                return Err(format!(
                    "nothing accepted a connection within {:.0} s",
                    timeout.as_secs_f64()
                ));
            }
            GrpcSinkConnectionState::Connecting { .. } => {
                std::thread::sleep(Duration::from_millis(20))
            }
        }
    }
}

/// Drop a gRPC sink without waiting for it (its shutdown may wait for a connect timeout).
fn discard(sink: GrpcSink) {
    let _detached = std::thread::Builder::new()
        .name("viewer-discard".into())
        .spawn(move || drop(sink));
}

/// A connected viewer as a non-blocking [`LogSink`].
pub struct ViewerSink {
    tx: Mutex<Option<Sender<Cmd>>>,
    stats: Arc<ViewerStats>,
    worker: Mutex<Option<(JoinHandle<()>, Receiver<()>)>>,
}

impl ViewerSink {
    /// Wrap a connected gRPC sink.
    pub fn new(grpc: GrpcSink) -> std::io::Result<Self> {
        let (tx, rx) = channel::bounded::<Cmd>(QUEUE);
        let (done_tx, done_rx) = channel::bounded::<()>(1);
        let stats = Arc::new(ViewerStats::default());
        let worker_stats = stats.clone();
        let handle = std::thread::Builder::new()
            .name("viewer-sink".into())
            .spawn(move || {
                worker(grpc, rx, &worker_stats);
                let _ = done_tx.send(());
            })?;
        Ok(Self {
            tx: Mutex::new(Some(tx)),
            stats,
            worker: Mutex::new(Some((handle, done_rx))),
        })
    }

    /// The delivery counters, shared with the worker.
    pub fn stats(&self) -> Arc<ViewerStats> {
        self.stats.clone()
    }

    /// Queue `cmd`, waiting while the viewer makes progress; give up (marking the viewer
    /// stalled) after [`STALL_TIMEOUT`] without progress. Returns false if not queued.
    fn enqueue(&self, mut cmd: Cmd) -> bool {
        let tx = lock(&self.tx);
        let Some(tx) = tx.as_ref() else { return false };
        let mut progress = self.stats.handed_over();
        let mut since = Instant::now();
        loop {
            if self.stats.is_lost() {
                return false;
            }
            match tx.try_send(cmd) {
                Ok(()) => return true,
                Err(TrySendError::Disconnected(_)) => return false,
                Err(TrySendError::Full(back)) => cmd = back,
            }
            let now_progress = self.stats.handed_over();
            if now_progress != progress {
                progress = now_progress;
                since = Instant::now();
            } else if since.elapsed() >= STALL_TIMEOUT {
                self.stats.mark_lost(ViewerLoss::Stalled);
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

fn worker(grpc: GrpcSink, rx: Receiver<Cmd>, stats: &ViewerStats) {
    let check = |stats: &ViewerStats| {
        if let GrpcSinkConnectionState::Disconnected(result) = grpc.status() {
            let why = match result {
                Ok(()) => "closed by the viewer".to_string(),
                Err(e) => e.to_string(),
            };
            stats.mark_lost(ViewerLoss::Disconnected(why));
        }
    };
    loop {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(Cmd::Msg(msg)) => {
                check(stats);
                if stats.is_lost() {
                    stats.missed.fetch_add(1, Ordering::Relaxed);
                } else {
                    grpc.send(msg);
                    stats.handed_over.fetch_add(1, Ordering::Relaxed);
                }
            }
            Ok(Cmd::Flush(timeout, reply)) => {
                check(stats);
                let result = match stats.loss() {
                    Some(loss) => Err(format!("viewer lost: {loss}")),
                    None => grpc.flush_blocking(timeout).map_err(|e| e.to_string()),
                };
                if result.is_err() {
                    check(stats);
                }
                let _ = reply.try_send(result);
            }
            Err(channel::RecvTimeoutError::Timeout) => check(stats),
            Err(channel::RecvTimeoutError::Disconnected) => break,
        }
    }
    if stats.is_lost() {
        // The SDK client's own shutdown would wait for a flush that cannot succeed.
        discard(grpc);
    }
}

impl LogSink for ViewerSink {
    fn send(&self, msg: LogMsg) {
        if !self.enqueue(Cmd::Msg(msg)) {
            self.stats.missed.fetch_add(1, Ordering::Relaxed);
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        if let Some(loss) = self.stats.loss() {
            return Err(SinkFlushError::failed(format!("viewer lost: {loss}")));
        }
        let (reply_tx, reply_rx) = channel::bounded(1);
        if !self.enqueue(Cmd::Flush(timeout, reply_tx)) {
            let why = self
                .stats
                .loss()
                .map_or("viewer sink closed".to_string(), |l| {
                    format!("viewer lost: {l}")
                });
            return Err(SinkFlushError::failed(why));
        }
        match reply_rx.recv_timeout(timeout.saturating_add(Duration::from_secs(1))) {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(SinkFlushError::failed(e)),
            Err(_) => Err(SinkFlushError::Timeout),
        }
    }
}

impl Drop for ViewerSink {
    fn drop(&mut self) {
        // Closing the queue lets the worker hand over what is left and shut the client down.
        lock(&self.tx).take();
        if let Some((handle, done)) = lock(&self.worker).take()
            && done.recv_timeout(DROP_WAIT).is_ok()
        {
            let _ = handle.join();
        }
    }
}
