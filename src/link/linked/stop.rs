//! Stopping a linked run from outside (a signal, the window closed, a panic) and whenever it
//! is dropped: speed 0 at the roll target, then the connections closed after the peers read it
//! (docs/link.md, "Stopping").

use super::{CLOSE_LINGER, LinkedFinish, LinkedRun};
use crate::events::{Event, Observer};
use crate::link::journal::LinkRecord;
use crate::shutdown::StopCause;

impl LinkedRun {
    /// Stop for good from outside (a signal, the window closed, a panic): speed 0 is sent at
    /// once with the roll target held (a flip under way completes: it does not move the tip
    /// through tissue, and a bevel left part-way would steer in an unknown direction), then the
    /// connections are closed after each peer read it. The run finishes as
    /// [`LinkedFinish::Stopped`] with a [`Event::Stopped`]. Idempotent.
    pub fn halt<O: Observer>(&mut self, cause: StopCause, obs: &mut O) {
        if self.ending.closed {
            return;
        }
        let now = self.now();
        self.record(|run| LinkRecord::Halt {
            at_ns: run.ns(now),
            cause,
        });
        self.ending.stop_cause.get_or_insert(cause);
        self.ending.finish = Some(LinkedFinish::Stopped);
        self.stop_motion();
        if let Some(j) = self.journal.as_mut() {
            j.flush();
        }
        if let Some(c) = self.client.as_mut() {
            c.close(CLOSE_LINGER);
        }
        self.ending.closed = true;
        let depth = self.depth_now();
        obs.on_event(&Event::Stopped {
            time: self.secs(now),
            depth,
            cause,
        });
    }

    /// Why the run was stopped from outside, if it was ([`halt`](Self::halt)).
    pub fn stop_cause(&self) -> Option<StopCause> {
        self.ending.stop_cause
    }
}

impl Drop for LinkedRun {
    /// However the run ends (a front end that returns, a panic unwinding through its owner),
    /// the robot gets speed 0 before the connections close, not the dead-man's 0.5 s of motion.
    fn drop(&mut self) {
        if !self.ending.closed && self.client.is_some() {
            self.stop_motion();
            if let Some(c) = self.client.as_mut() {
                c.close(CLOSE_LINGER);
            }
            self.ending.closed = true;
        }
        if let Some(j) = self.journal.as_mut() {
            j.flush();
        }
    }
}
