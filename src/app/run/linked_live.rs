//! A live linked run as the app drives it, behind [`ClinicianRun`]: the link's worker
//! ([`LinkWorker`], on its own thread), its newest status, and the views' data its ticks and
//! events fill. There is no truth here: the summary and the snapshot are what was measured.

use std::sync::Arc;

use crate::link::ReceivedImage;
use crate::scene::{SceneSnapshot, SceneStatic};
use crate::session::TrialMetrics;
use crate::steering::Authority;

use crate::app::record::recording::RecordingWriter;
use crate::app::run::clinician_run::{ClinicianRun, RunInput};
use crate::app::run::link_worker::{LinkStatus, LinkWorker};
use crate::app::run::run_views::RunViews;

/// The app's live run over the link.
pub struct LiveLinkedRun {
    worker: LinkWorker,
    status: LinkStatus,
    views: RunViews,
}

impl LiveLinkedRun {
    /// The run of a started link worker `worker`, drawn toward deflection `target_deflection` (mm).
    pub fn new(worker: LinkWorker, target_deflection: f64) -> Self {
        Self {
            status: worker.status(),
            worker,
            views: RunViews::new(target_deflection),
        }
    }
}

impl ClinicianRun for LiveLinkedRun {
    fn views(&self) -> &RunViews {
        &self.views
    }

    fn views_mut(&mut self) -> &mut RunViews {
        &mut self.views
    }

    fn time(&self) -> f64 {
        self.status.view.time
    }

    fn is_finished(&self) -> bool {
        self.status.finish.is_some()
    }

    fn advance(&mut self, frame: &RunInput, mut recorder: Option<&mut RecordingWriter>) -> f64 {
        if frame.pressed && !frame.paused {
            self.worker.press();
        }
        self.worker
            .request(if frame.paused { 0.0 } else { frame.speed });
        for feed in self.worker.drain() {
            self.views.absorb(feed, recorder.as_deref_mut());
        }
        self.status = self.worker.status();
        frame.wall_dt.max(0.0)
    }

    fn flip(&mut self, _recorder: Option<&mut RecordingWriter>) -> Option<f64> {
        // The reaction time comes back with the worker's next report.
        self.worker.flip();
        None
    }

    fn set_authority(&mut self, authority: Authority, _recorder: Option<&mut RecordingWriter>) {
        self.worker.set_authority(authority);
    }

    fn snapshot<'a>(&'a self, scene: &'a SceneStatic) -> SceneSnapshot<'a> {
        self.status.snapshot(scene, &self.views.path.points)
    }

    fn stop(&mut self) {
        self.worker.stop();
    }

    fn summary(&self) -> (bool, TrialMetrics) {
        (
            self.is_finished(),
            self.status.view.metrics(self.status.finish),
        )
    }

    fn link_status(&self) -> Option<&LinkStatus> {
        Some(&self.status)
    }

    fn link_urls(&self) -> Option<(&str, &str)> {
        Some((self.worker.tracker.as_str(), self.worker.robot.as_str()))
    }

    fn received_image(&self) -> Option<Arc<ReceivedImage>> {
        self.status.image.clone()
    }
}
