//! The app's live Rerun stream and the outbox of what the views collect for it.

use super::*;

impl AppModel {
    /// Start streaming the live run to a Rerun viewer, or stop; a failure is kept in
    /// [`rerun`](Self::rerun)'s `error`, never a panic.
    pub fn toggle_rerun(&mut self, target: &StreamTarget) {
        if let Some(s) = self.rerun.stream.take() {
            self.set_collect_outbox(false);
            s.stop();
            return;
        }
        match RerunStream::start(target, &self.loaded, self.live_scene(), self.next_run.trial) {
            Ok(s) => {
                self.set_collect_outbox(true);
                self.rerun.stream = Some(s);
                self.rerun.error = None;
            }
            Err(e) => self.rerun.error = Some(e),
        }
    }

    /// The live run's Rerun stream and its last failure.
    pub fn rerun(&self) -> &RerunOutput {
        &self.rerun
    }

    /// Log the frame's new state to the Rerun stream; a viewer that goes away stops it with a
    /// message.
    pub(super) fn stream_frame(&mut self) {
        let Some(mut s) = self.rerun.stream.take() else {
            return;
        };
        let outbox = self.take_outbox();
        let frame = LiveFrame {
            trial: self.next_run.trial,
            loaded: &self.loaded,
            scene: self.live_scene(),
            outbox: &outbox,
            snapshot: self.live_snapshot(),
        };
        match s.after_frame(&frame) {
            Ok(()) => self.rerun.stream = Some(s),
            Err(e) => {
                self.rerun.error = Some(e);
                self.set_collect_outbox(false);
                s.stop();
            }
        }
    }

    /// Collect the live run's ticks and events for [`AppModel::take_outbox`] (a stream).
    pub fn set_collect_outbox(&mut self, on: bool) {
        self.collect_outbox = on;
        self.live.views_mut().outbox = on.then(Outbox::default);
    }

    /// The ticks and events of the live run since the last call (empty unless collecting).
    pub fn take_outbox(&mut self) -> Outbox {
        match self.live.views_mut().outbox.as_mut() {
            Some(o) => std::mem::take(o),
            None => Outbox::default(),
        }
    }
}
