//! Waiting for a child process in tests, bounded: a test never hangs on a process that does not
//! exit.

use std::process::{Child, ExitStatus};
use std::time::{Duration, Instant};

/// Wait for `child` at most `limit`; past it the child is killed and the test fails.
pub fn wait_bounded(child: &mut Child, limit: Duration) -> ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().expect("try_wait") {
            return s;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("the process did not exit within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
