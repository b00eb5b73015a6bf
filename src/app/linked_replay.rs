//! Replaying a linked session folder: its link journal (`link.jsonl.gz`, what the controller side
//! took in) through a replayer of the same controller side, with no connection. The ticks and
//! events feed the replay's [`AppSession`] (path, plots, event list) as the live feed did; the
//! slider seeks forward by applying records and backward by starting again (replaying a
//! journal takes milliseconds per minute of session).

use std::path::Path;

use anyhow::Result;

use super::app_session::AppSession;
use super::linked_rig::Feed;
use crate::events::{Event, Observer, Tick};
use crate::link::journal::read_journal;
use crate::link::{LinkRecord, LinkedRun, MeasuredView};
use crate::scenario::Scenario;
use crate::steering::Resume;

/// A linked session's journal opened for replay.
pub struct LinkedPlayback {
    records: Vec<LinkRecord>,
    scenario: Scenario,
    resume: Resume,
    run: LinkedRun,
    applied: usize,
    /// Seconds from the first to the last record.
    pub duration: f64,
}

struct FeedInto<'a>(&'a mut AppSession);

impl Observer for FeedInto<'_> {
    fn on_tick(&mut self, tick: &Tick) {
        self.0.absorb(Feed::Tick(*tick), None);
    }
    fn on_event(&mut self, event: &Event) {
        self.0.absorb(Feed::Event(event.clone()), None);
    }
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

    /// Replay to `t` s into the session, feeding `session` (rebuilt by `fresh` when going back).
    pub fn seek(&mut self, t: f64, session: &mut AppSession, fresh: impl FnOnce() -> AppSession) {
        if self.applied > 0 && t < self.run.time() {
            self.run = LinkedRun::replayer(&self.scenario, self.resume);
            self.applied = 0;
            *session = fresh();
        }
        let mut obs = FeedInto(session);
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
