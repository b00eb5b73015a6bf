//! Ctrl-C during a long run: the first press asks the run to stop after its current chunk (the
//! command then prints what it has, and exits 130); a second press exits at once.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<bool> = OnceLock::new();

/// The flag Ctrl-C sets (the handler is installed on the first call).
pub fn stop_on_ctrl_c() -> &'static AtomicBool {
    INSTALLED.get_or_init(|| {
        ctrlc::set_handler(|| {
            if STOP.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\ninterrupted: finishing the current chunk (Ctrl-C again to quit now)");
        })
        .is_ok()
    });
    &STOP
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
