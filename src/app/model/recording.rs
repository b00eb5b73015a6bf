//! The app's recording of what the clinician does: opened with each run, closed (its summary written) at its end.

use super::*;

impl AppModel {
    pub(super) fn start_recording(&mut self) {
        let Some(root) = self.config.recordings_dir.clone() else {
            return;
        };
        let meta = RecordingMeta {
            origin: self.loaded.origin.clone(),
            seed: self.config.seed,
            trial: self.next_run.trial,
            started_unix_s: unix_now(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            exercise: self
                .teaching
                .attempt
                .as_ref()
                .map(|a| a.exercise.spec.id.clone()),
        };
        match RecordingWriter::create(
            &root,
            &self.loaded.scenario.name,
            &self.loaded.source,
            &meta,
        ) {
            Ok(r) => {
                self.recording.warning = None;
                self.recording.writer = Some(r);
            }
            Err(e) => {
                self.recording.writer = None;
                self.recording.warning =
                    Some(format!("not recording: {e:#} (tried {})", root.display()));
            }
        }
    }

    pub(super) fn close_recording(&mut self) {
        let (finished, metrics) = self.live.summary();
        if let Some(r) = self.recording.writer.as_mut() {
            r.finish(&RecordingSummary {
                finished,
                metrics,
                reaction_times_s: self.live.views().reaction_times.clone(),
            });
        }
    }

    /// The recording folder being written, if recording.
    pub fn recording_dir(&self) -> Option<&Path> {
        self.recording
            .writer
            .as_ref()
            .filter(|r| r.error().is_none())
            .map(|r| r.dir())
    }

    /// Why the run is not (or no longer) recorded, if so.
    pub fn recording_warning(&self) -> Option<String> {
        self.recording.warning.clone().or_else(|| {
            self.recording
                .writer
                .as_ref()
                .and_then(|r| r.error().map(str::to_string))
        })
    }
}
