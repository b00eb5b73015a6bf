//! One way to stop the whole process cleanly. Ctrl-C (SIGINT), SIGTERM, SIGHUP, a closed app
//! window and a panic in any thread all become one [`StopCause`], asked for once
//! ([`request`]). Whoever moves a needle polls [`requested`] at its command period and, when it
//! is set, commands speed 0, flushes and closes its connections (`LinkedRun`, the rig); the
//! front end then says why it stopped and exits with [`StopCause::exit_code`]. A second signal
//! exits at once.
//!
//! Nothing here is installed until a front end calls [`install`]: a library user (a test, the
//! bench) keeps the default signal and panic behaviour.

use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Mutex, OnceLock};

/// Why the process is stopping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopCause {
    /// SIGINT (Ctrl-C in the terminal).
    Interrupt,
    /// SIGTERM (`kill`, a service manager).
    Terminate,
    /// SIGHUP (the terminal went away).
    Hangup,
    /// The app's window was closed.
    WindowClosed,
    /// A thread panicked ([`panic_message`] says where and why).
    Panic,
}

impl StopCause {
    /// The process exit status for this cause: 128 + the signal number for a signal (the
    /// shell's convention: 130 for SIGINT), 0 for a closed window, 101 for a panic (Rust's).
    pub fn exit_code(self) -> u8 {
        match self {
            StopCause::Interrupt => 130,
            StopCause::Terminate => 143,
            StopCause::Hangup => 129,
            StopCause::WindowClosed => 0,
            StopCause::Panic => 101,
        }
    }

    /// A short description for the user ("interrupted by SIGINT (Ctrl-C)").
    pub fn describe(self) -> String {
        match self {
            StopCause::Interrupt => "interrupted by SIGINT (Ctrl-C)".into(),
            StopCause::Terminate => "terminated by SIGTERM".into(),
            StopCause::Hangup => "hung up (SIGHUP)".into(),
            StopCause::WindowClosed => "the window was closed".into(),
            StopCause::Panic => format!(
                "a thread panicked ({})",
                panic_message().unwrap_or_else(|| "no message".into())
            ),
        }
    }

    fn code(self) -> u8 {
        match self {
            StopCause::Interrupt => 1,
            StopCause::Terminate => 2,
            StopCause::Hangup => 3,
            StopCause::WindowClosed => 4,
            StopCause::Panic => 5,
        }
    }

    fn from_code(c: u8) -> Option<Self> {
        Some(match c {
            1 => StopCause::Interrupt,
            2 => StopCause::Terminate,
            3 => StopCause::Hangup,
            4 => StopCause::WindowClosed,
            5 => StopCause::Panic,
            _ => return None,
        })
    }
}

static CAUSE: AtomicU8 = AtomicU8::new(0);
static ANY: AtomicBool = AtomicBool::new(false);
static PANIC_MESSAGE: Mutex<Option<String>> = Mutex::new(None);
type Waker = Box<dyn Fn(StopCause) + Send + Sync>;
static WAKERS: Mutex<Vec<Waker>> = Mutex::new(Vec::new());
static INSTALLED: OnceLock<()> = OnceLock::new();

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Ask the process to stop. The first cause wins and wakes every registered waker
/// ([`on_request`]); later requests are ignored. Returns true for the first.
pub fn request(cause: StopCause) -> bool {
    let first = CAUSE
        .compare_exchange(0, cause.code(), Ordering::SeqCst, Ordering::SeqCst)
        .is_ok();
    if first {
        ANY.store(true, Ordering::SeqCst);
        for w in lock(&WAKERS).iter() {
            w(cause);
        }
    }
    first
}

/// The stop asked for, if any.
pub fn requested() -> Option<StopCause> {
    StopCause::from_code(CAUSE.load(Ordering::SeqCst))
}

/// The flag that turns true on the first request (for loops that poll an `AtomicBool`).
pub fn flag() -> &'static AtomicBool {
    &ANY
}

/// Call `f` with the cause when a stop is asked for (at once if one already was): a front end
/// wakes its loop with it (the app asks egui for a repaint).
pub fn on_request(f: impl Fn(StopCause) + Send + Sync + 'static) {
    if let Some(c) = requested() {
        f(c);
    }
    lock(&WAKERS).push(Box::new(f));
}

/// Where and why the first panic happened ("thread 'linked rig' at src/x.rs:10: boom").
pub fn panic_message() -> Option<String> {
    lock(&PANIC_MESSAGE).clone()
}

/// Install the signal handlers (SIGINT, SIGTERM, SIGHUP: the first asks for a stop, a second
/// exits at once with its status) and a panic hook that asks for a stop after printing the
/// panic as usual. Idempotent. Returns an error if the handlers could not be installed.
pub fn install() -> Result<(), String> {
    let mut result = Ok(());
    INSTALLED.get_or_init(|| {
        install_panic_hook();
        result = install_signals();
    });
    result
}

fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        default(info);
        let thread = std::thread::current();
        let name = thread.name().unwrap_or("unnamed").to_string();
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".into());
        let place = info
            .location()
            .map_or(String::new(), |l| format!(" at {}:{}", l.file(), l.line()));
        {
            let mut m = lock(&PANIC_MESSAGE);
            if m.is_none() {
                *m = Some(format!("thread '{name}'{place}: {what}"));
            }
        }
        request(StopCause::Panic);
    }));
}

#[cfg(unix)]
fn install_signals() -> Result<(), String> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
        .map_err(|e| format!("cannot install the signal handlers: {e}"))?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            for sig in signals.forever() {
                let cause = match sig {
                    SIGINT => StopCause::Interrupt,
                    SIGTERM => StopCause::Terminate,
                    _ => StopCause::Hangup,
                };
                if !request(cause) {
                    eprintln!("\n{}: exiting now", cause.describe());
                    std::process::exit(i32::from(cause.exit_code()));
                }
            }
        })
        .map(|_| ())
        .map_err(|e| format!("cannot start the signal thread: {e}"))
}

#[cfg(not(unix))]
fn install_signals() -> Result<(), String> {
    Ok(())
}
