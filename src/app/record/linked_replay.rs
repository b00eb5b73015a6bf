//! Replaying a linked recording folder: its link journal (`link.jsonl.gz`, what the controller side
//! took in) through a replayer of the same controller side, with no connection. The ticks and
//! events feed the replay's [`RunViews`] (path, plots, event list) as the live feed did; the
//! slider seeks forward by applying records and backward by starting again (replaying a
//! journal takes milliseconds per minute of session).

use std::path::Path;
use std::sync::Arc;

use anyhow::Result;

use crate::app::record::recording::RecordingWriter;
use crate::app::run::clinician_run::{ClinicianRun, RunInput};
use crate::app::run::run_views::RunViews;
use crate::link::journal::read_journal;
use crate::link::{LinkRecord, LinkedRun, MeasuredView, ReceivedImage};
use crate::scenario::Scenario;
use crate::scene::{SceneSnapshot, SceneStatic};
use crate::session::TrialMetrics;
use crate::steering::{Authority, Resume};

/// A linked run's journal opened for replay.
pub struct LinkedPlayback {
    records: Vec<LinkRecord>,
    scenario: Scenario,
    resume: Resume,
    run: LinkedRun,
    applied: usize,
    /// The path, plots and events the replayed records gave.
    views: RunViews,
    /// Seconds from the first to the last record.
    pub duration: f64,
}

impl LinkedPlayback {
    /// Open `path` (a link journal): its first record holds the scenario the run used.
    pub fn open(path: &Path) -> Result<Self> {
        let records = read_journal(path).map_err(anyhow::Error::msg)?;
        let (scenario, resume) = match records.first() {
            Some(LinkRecord::Started {
                scenario, resume, ..
            }) => ((**scenario).clone(), *resume),
            _ => anyhow::bail!(
                "{}: not a link journal (its first record is not `started`)",
                path.display()
            ),
        };
        let duration = records.iter().map(LinkRecord::time).fold(0.0, f64::max);
        let run = LinkedRun::replayer(&scenario, resume);
        Ok(Self {
            views: RunViews::new(scenario.target.deflection),
            records,
            scenario,
            resume,
            run,
            applied: 0,
            duration,
        })
    }

    /// Seconds replayed.
    pub fn time(&self) -> f64 {
        self.run.time()
    }

    /// Replay to `t` s into the session (from the start again when going back). Not a call of
    /// `insertion::drive`: what moves the run is its journal's records, each as it was taken.
    pub fn seek(&mut self, t: f64) {
        if self.applied > 0 && t < self.run.time() {
            self.run = LinkedRun::replayer(&self.scenario, self.resume);
            self.applied = 0;
            self.views = RunViews::new(self.scenario.target.deflection);
        }
        let mut obs = self.views.fanout(None);
        while let Some(r) = self.records.get(self.applied) {
            if r.time() > t + 1e-9 {
                break;
            }
            self.run.replay(r, &mut obs);
            self.applied += 1;
        }
    }

    /// What the controller side showed at the replayed instant.
    pub fn view(&self) -> MeasuredView {
        self.run.measured_view()
    }

    /// The replayed run (its controller side, guard and counters).
    pub fn run(&self) -> &LinkedRun {
        &self.run
    }
}

impl ClinicianRun for LinkedPlayback {
    fn views(&self) -> &RunViews {
        &self.views
    }

    fn views_mut(&mut self) -> &mut RunViews {
        &mut self.views
    }

    fn time(&self) -> f64 {
        self.run.time()
    }

    fn is_finished(&self) -> bool {
        self.run.finish().is_some()
    }

    /// A replay moves only with its slider.
    fn advance(&mut self, _frame: &RunInput, _recorder: Option<&mut RecordingWriter>) -> f64 {
        0.0
    }

    fn flip(&mut self, _recorder: Option<&mut RecordingWriter>) -> Option<f64> {
        None
    }

    fn set_authority(&mut self, _authority: Authority, _recorder: Option<&mut RecordingWriter>) {}

    fn snapshot<'a>(&'a self, scene: &'a SceneStatic) -> SceneSnapshot<'a> {
        let image = self.run.received_image().map(|i| i.view());
        self.view()
            .snapshot_with_image(scene, &self.views.path.points, image)
    }

    fn summary(&self) -> (bool, TrialMetrics) {
        (self.is_finished(), self.view().metrics(self.run.finish()))
    }

    fn received_image(&self) -> Option<Arc<ReceivedImage>> {
        self.run.received_image().cloned()
    }
}
