//! One OpenIGTLink client connection that keeps itself up: a background thread connects (with
//! a timeout), reads and decodes frames into a shared inbox, and on any loss reconnects with
//! exponential back-off (0.1 s doubling to 2 s). Sending never blocks the caller for long and
//! never queues: a frame that cannot be written now is dropped (commands are idempotent and
//! resent every period). Hostile input closes the connection (oversized body, garbled header)
//! or drops the message (bad CRC, malformed content, non-finite numbers), counted per
//! connection ([`ConnectionCounts`]; a linked run's own counters are
//! [`LinkedStats`](super::LinkedStats)).

use std::io::{ErrorKind, Read, Write};
use std::net::{Shutdown, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::igtl::{Decoded, Decoder, DropReason, Message};
use crate::scenario::IgtlUrl;

/// Decoded messages waiting to be read, per link, before new ones are dropped.
pub const INBOX_CAPACITY: usize = 4096;
/// First reconnection delay, s.
pub const BACKOFF_START: f64 = 0.1;
/// Longest reconnection delay, s.
pub const BACKOFF_MAX: f64 = 2.0;
/// How long a send may wait for the socket, s.
const WRITE_TIMEOUT: Duration = Duration::from_millis(50);

/// A decoded message with its arrival instant.
#[derive(Debug, Clone)]
pub struct Incoming {
    /// Which connection it came from (index given at [`Connection::open`]).
    pub from: usize,
    /// When it was decoded.
    pub arrival: Instant,
    /// The message.
    pub message: Message,
}

/// The counters of one connection as its thread keeps them ([`ConnectionCounts`] is the copy
/// everyone else reads).
#[derive(Debug, Default)]
pub(crate) struct AtomicCounts {
    /// Successful connections.
    pub connects: AtomicU64,
    /// Failed connection attempts.
    pub failed_attempts: AtomicU64,
    /// Connections lost or closed by us.
    pub disconnects: AtomicU64,
    /// Messages decoded and handed on.
    pub messages: AtomicU64,
    /// Messages dropped for a CRC mismatch.
    pub crc_mismatch: AtomicU64,
    /// Messages dropped as malformed (wrong size for their type, bad v2 sizes).
    pub malformed: AtomicU64,
    /// Messages dropped for non-finite numbers.
    pub non_finite: AtomicU64,
    /// Messages of types needlesteer does not read (skipped).
    pub unknown_type: AtomicU64,
    /// Connections closed for a fatal stream error (oversized body, garbled header).
    pub fatal: AtomicU64,
    /// Frames sent.
    pub sent: AtomicU64,
    /// Frames that could not be sent (not connected, or the socket refused them).
    pub send_failed: AtomicU64,
    /// Bytes received.
    pub bytes_in: AtomicU64,
    /// Messages dropped because needlesteer had [`INBOX_CAPACITY`] unread.
    pub inbox_full: AtomicU64,
}

/// One connection's counters: what its thread counted, copied out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct ConnectionCounts {
    /// Successful connections.
    pub connects: u64,
    /// Failed connection attempts.
    pub failed_attempts: u64,
    /// Connections lost.
    pub disconnects: u64,
    /// Messages received.
    pub messages: u64,
    /// Dropped: CRC mismatch.
    pub crc_mismatch: u64,
    /// Dropped: malformed.
    pub malformed: u64,
    /// Dropped: non-finite numbers.
    pub non_finite: u64,
    /// Skipped: unknown type.
    pub unknown_type: u64,
    /// Closed for a fatal stream error.
    pub fatal: u64,
    /// Frames sent.
    pub sent: u64,
    /// Frames not sent.
    pub send_failed: u64,
    /// Bytes received.
    pub bytes_in: u64,
    /// Dropped: needlesteer's inbox was full.
    pub inbox_full: u64,
}

impl ConnectionCounts {
    /// Messages dropped as corrupt (CRC, malformed, non-finite).
    pub fn corrupt(&self) -> u64 {
        self.crc_mismatch + self.malformed + self.non_finite
    }
}

impl AtomicCounts {
    /// A snapshot of the counters.
    pub fn counts(&self) -> ConnectionCounts {
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        ConnectionCounts {
            connects: g(&self.connects),
            failed_attempts: g(&self.failed_attempts),
            disconnects: g(&self.disconnects),
            messages: g(&self.messages),
            crc_mismatch: g(&self.crc_mismatch),
            malformed: g(&self.malformed),
            non_finite: g(&self.non_finite),
            unknown_type: g(&self.unknown_type),
            fatal: g(&self.fatal),
            sent: g(&self.sent),
            send_failed: g(&self.send_failed),
            bytes_in: g(&self.bytes_in),
            inbox_full: g(&self.inbox_full),
        }
    }
}

fn bump(a: &AtomicU64) {
    a.fetch_add(1, Ordering::Relaxed);
}

struct Shared {
    url: IgtlUrl,
    connected: AtomicBool,
    stop: AtomicBool,
    /// Closing for good: the sending side is shut, the reader drains until the peer closes,
    /// and nothing reconnects.
    closing: AtomicBool,
    writer: Mutex<Option<TcpStream>>,
    last_error: Mutex<Option<String>>,
    stats: AtomicCounts,
}

/// A self-reconnecting client connection.
pub struct Connection {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl Connection {
    /// Start connecting to `url` in the background; decoded messages go to `inbox` tagged with
    /// `index`. Returns at once.
    pub fn open(
        url: IgtlUrl,
        index: usize,
        connect_timeout: Duration,
        inbox: SyncSender<Incoming>,
    ) -> Self {
        let shared = Arc::new(Shared {
            url,
            connected: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            closing: AtomicBool::new(false),
            writer: Mutex::new(None),
            last_error: Mutex::new(None),
            stats: AtomicCounts::default(),
        });
        let worker = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name(format!("igtl {}", shared.url))
            .spawn(move || run(&worker, index, connect_timeout, &inbox))
            .ok();
        if thread.is_none() {
            *lock(&shared.last_error) = Some("cannot start the connection thread".into());
        }
        Self { shared, thread }
    }

    /// The address.
    pub fn url(&self) -> &IgtlUrl {
        &self.shared.url
    }

    /// True while the TCP connection is up.
    pub fn is_connected(&self) -> bool {
        self.shared.connected.load(Ordering::Acquire)
    }

    /// The counters.
    pub fn counts(&self) -> ConnectionCounts {
        self.shared.stats.counts()
    }

    /// Why the last attempt or connection failed.
    pub fn last_error(&self) -> Option<String> {
        lock(&self.shared.last_error).clone()
    }

    /// Send one encoded frame now; false if not connected or the socket refused it (the
    /// connection is then dropped and re-established).
    pub fn send(&self, frame: &[u8]) -> bool {
        let mut guard = lock(&self.shared.writer);
        let Some(stream) = guard.as_mut() else {
            bump(&self.shared.stats.send_failed);
            return false;
        };
        match stream.write_all(frame) {
            Ok(()) => {
                bump(&self.shared.stats.sent);
                true
            }
            Err(e) => {
                bump(&self.shared.stats.send_failed);
                *lock(&self.shared.last_error) = Some(format!("send failed: {e}"));
                let _ = stream.shutdown(Shutdown::Both);
                *guard = None;
                false
            }
        }
    }

    /// Begin closing for good after what was sent: the sending side is shut (the peer reads
    /// every byte sent, then the end of the stream), the reader keeps draining what arrives so
    /// the close does not reset the connection, and nothing reconnects. Sends fail from now on.
    pub fn shut_sending(&self) {
        self.shared.closing.store(true, Ordering::Release);
        if let Some(s) = lock(&self.shared.writer).take() {
            let _ = s.shutdown(Shutdown::Write);
        }
    }

    /// True once the connection's thread has ended (after [`shut_sending`](Self::shut_sending):
    /// the peer closed its side too).
    pub fn is_closed(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Drop the current connection (it reconnects after the back-off).
    pub fn drop_connection(&self) {
        if let Some(s) = lock(&self.shared.writer).take() {
            let _ = s.shutdown(Shutdown::Both);
        }
    }

    /// Stop the connection's thread now and wait for it (the socket closes with it).
    pub fn end(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        self.drop_connection();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Connection {
    fn drop(&mut self) {
        self.end();
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Sleep up to `secs`, waking early when asked to stop; false when stopping.
fn pause(shared: &Shared, secs: f64) -> bool {
    let end = Instant::now() + Duration::from_secs_f64(secs);
    while Instant::now() < end {
        if shared.stop.load(Ordering::Acquire) {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    !shared.stop.load(Ordering::Acquire)
}

fn connect(url: &IgtlUrl, timeout: Duration) -> std::io::Result<TcpStream> {
    let mut last = std::io::Error::new(ErrorKind::NotFound, "the host resolves to no address");
    for addr in url.authority().to_socket_addrs()? {
        match TcpStream::connect_timeout(&addr, timeout) {
            Ok(s) => return Ok(s),
            Err(e) => last = e,
        }
    }
    Err(last)
}

fn run(shared: &Shared, index: usize, timeout: Duration, inbox: &SyncSender<Incoming>) {
    let mut backoff = BACKOFF_START;
    while !(shared.stop.load(Ordering::Acquire) || shared.closing.load(Ordering::Acquire)) {
        let stream = match connect(&shared.url, timeout) {
            Ok(s) => s,
            Err(e) => {
                bump(&shared.stats.failed_attempts);
                *lock(&shared.last_error) = Some(format!("cannot connect to {}: {e}", shared.url));
                if !pause(shared, backoff) {
                    return;
                }
                backoff = next_backoff(backoff);
                continue;
            }
        };
        backoff = BACKOFF_START;
        let _ = stream.set_nodelay(true);
        let _ = stream.set_write_timeout(Some(WRITE_TIMEOUT));
        let _ = stream.set_read_timeout(Some(Duration::from_millis(100)));
        match stream.try_clone() {
            Ok(w) => *lock(&shared.writer) = Some(w),
            Err(e) => {
                *lock(&shared.last_error) = Some(format!("cannot share the socket: {e}"));
                continue;
            }
        }
        bump(&shared.stats.connects);
        shared.connected.store(true, Ordering::Release);
        let why = read_until_lost(shared, index, stream, inbox);
        shared.connected.store(false, Ordering::Release);
        lock(&shared.writer).take();
        bump(&shared.stats.disconnects);
        *lock(&shared.last_error) = Some(why);
        if shared.closing.load(Ordering::Acquire) || !pause(shared, backoff) {
            return;
        }
        backoff = next_backoff(backoff);
    }
}

/// The delay after `current`: doubling from [`BACKOFF_START`] up to [`BACKOFF_MAX`].
pub fn next_backoff(current: f64) -> f64 {
    (current * 2.0).clamp(BACKOFF_START, BACKOFF_MAX)
}

/// Read and decode until the connection ends; returns why it ended.
fn read_until_lost(
    shared: &Shared,
    index: usize,
    mut stream: TcpStream,
    inbox: &SyncSender<Incoming>,
) -> String {
    let mut decoder = Decoder::new();
    let mut buf = vec![0u8; 64 * 1024];
    loop {
        if shared.stop.load(Ordering::Acquire) {
            return "closed".into();
        }
        if lock(&shared.writer).is_none() && !shared.closing.load(Ordering::Acquire) {
            return "connection dropped after a failed send".into();
        }
        let n = match stream.read(&mut buf) {
            Ok(0) if shared.closing.load(Ordering::Acquire) => return "closed".into(),
            Ok(0) => return format!("{} closed the connection", shared.url),
            Ok(n) => n,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => continue,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(e) => return format!("connection to {} lost: {e}", shared.url),
        };
        shared.stats.bytes_in.fetch_add(n as u64, Ordering::Relaxed);
        decoder.push(&buf[..n]);
        loop {
            match decoder.next() {
                Ok(None) => break,
                Ok(Some(Decoded::Message(message))) => {
                    bump(&shared.stats.messages);
                    let incoming = Incoming {
                        from: index,
                        arrival: Instant::now(),
                        message,
                    };
                    match inbox.try_send(incoming) {
                        Ok(()) => {}
                        // A peer faster than needlesteer reads: drop, never grow without bound.
                        Err(TrySendError::Full(_)) => bump(&shared.stats.inbox_full),
                        Err(TrySendError::Disconnected(_)) => {
                            return "nobody reads the connection any more".into();
                        }
                    }
                }
                Ok(Some(Decoded::Dropped(reason))) => bump(match reason {
                    DropReason::CrcMismatch { .. } => &shared.stats.crc_mismatch,
                    DropReason::NonFinite { .. } => &shared.stats.non_finite,
                    DropReason::UnknownType { .. } => &shared.stats.unknown_type,
                    _ => &shared.stats.malformed,
                }),
                Err(fatal) => {
                    bump(&shared.stats.fatal);
                    let _ = stream.shutdown(Shutdown::Both);
                    return format!("closed the connection to {}: {fatal}", shared.url);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reconnection_backs_off_from_0_1_s_doubling_to_2_s() {
        let mut d = BACKOFF_START;
        let mut seen = vec![d];
        for _ in 0..8 {
            d = next_backoff(d);
            seen.push(d);
        }
        assert_eq!(seen, [0.1, 0.2, 0.4, 0.8, 1.6, 2.0, 2.0, 2.0, 2.0]);
    }

    #[test]
    fn a_refused_connection_is_retried_without_blocking_the_caller() {
        // A port nobody listens on: open returns at once and keeps trying in the background.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map(|a| a.port())
            .unwrap();
        let (tx, _rx) = std::sync::mpsc::sync_channel(INBOX_CAPACITY);
        let started = Instant::now();
        let url = IgtlUrl::parse(&format!("igtl://127.0.0.1:{port}")).unwrap();
        let c = Connection::open(url, 0, Duration::from_secs(1), tx);
        assert!(started.elapsed() < Duration::from_millis(50));
        assert!(!c.send(b"x"), "nothing is sent while not connected");
        std::thread::sleep(Duration::from_millis(450));
        let n = c.counts();
        // Attempts at 0, 0.1, 0.3 s (then 0.7 s): three within 450 ms.
        assert!((2..=4).contains(&n.failed_attempts), "{n:?}");
        assert_eq!(n.send_failed, 1);
        assert!(c.last_error().is_some_and(|e| e.contains("cannot connect")));
    }
}
