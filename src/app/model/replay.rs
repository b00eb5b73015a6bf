//! Replaying a recording in the app: opened beside the live run, sought, closed.

use super::*;

impl AppModel {
    /// The open replay.
    pub fn replay(&self) -> Option<&Replay> {
        self.replay.as_ref()
    }

    /// Open a recorded recording folder for replay (the live run is kept, paused).
    pub fn open_replay(&mut self, dir: &Path) -> bool {
        match Replay::open(dir) {
            Ok(r) => {
                self.replay = Some(r);
                self.teleop.paused = true;
                true
            }
            Err(e) => {
                self.notice = Some(format!(
                    "could not open the recording {}: {e:#}",
                    dir.display()
                ));
                false
            }
        }
    }

    /// Move the replay's time slider to `t` (s).
    pub fn seek_replay(&mut self, t: f64) {
        if let Some(r) = self.replay.as_mut() {
            r.seek(t);
        }
    }

    /// Leave the replay and go back to the live run.
    pub fn close_replay(&mut self) {
        self.replay = None;
    }
}
