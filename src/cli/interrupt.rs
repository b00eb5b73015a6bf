//! Ctrl-C during a long run: the first press asks the run to stop after its current chunk (the
//! command then prints what it has, and exits 130); a second press exits at once. The signals
//! are [`crate::shutdown`]'s, shared with the linked run and the app.

use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;

use crate::shutdown;

static ANNOUNCED: OnceLock<()> = OnceLock::new();

/// The flag Ctrl-C (or SIGTERM) sets (the handlers are installed on the first call).
pub fn stop_on_ctrl_c() -> &'static AtomicBool {
    if let Err(e) = shutdown::install() {
        eprintln!("warning: {e}; Ctrl-C will end the run without its results");
    }
    ANNOUNCED.get_or_init(|| {
        shutdown::on_request(|cause| {
            eprintln!(
                "\n{}: finishing the current chunk (Ctrl-C again to quit now)",
                cause.describe()
            );
        });
    });
    shutdown::flag()
}

/// The error a command returns after it printed the results of an interrupted run.
#[derive(Debug, thiserror::Error)]
#[error("interrupted by Ctrl-C after {done} of {asked} trials (the results above cover those)")]
pub struct Interrupted {
    /// Trials run.
    pub done: u64,
    /// Trials asked for.
    pub asked: u64,
}

/// The error a linked command returns after it stopped from outside (a signal, a panic) and
/// printed what it had: the process exits with the cause's status (130 for SIGINT).
#[derive(Debug, thiserror::Error)]
#[error("stopped: {}", cause.describe())]
pub struct Stopped {
    /// Why.
    pub cause: shutdown::StopCause,
}

/// The error a linked command returns after a run that ended without reaching the target
/// depth (and printed what it had): the process exits with `code` (docs/link.md, *Exit
/// status*), the reason on one line.
#[derive(Debug, thiserror::Error)]
#[error("{reason}")]
pub struct Unfinished {
    /// The exit status: [`TIMED_OUT`], or [`HELD`] when an alarm held the needle at the end.
    pub code: u8,
    /// Why, in one line.
    pub reason: String,
}

/// Exit status of a linked run that timed out (`insertion.max_time`) with no alarm in force.
pub const TIMED_OUT: u8 = 3;
/// Exit status of a linked run that timed out while an alarm held the needle (the guard before
/// an obstacle, a stale tracker or robot).
#[cfg_attr(not(feature = "rerun-sink"), allow(dead_code))] // linked headless needs the sink
pub const HELD: u8 = 4;
