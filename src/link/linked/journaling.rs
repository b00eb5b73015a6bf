//! The journal of a linked run and its replay: what the controller side takes in and sends,
//! recorded as [`LinkRecord`]s, and a replayer that applies them to the same controller side
//! with no connection (docs/link.md, "Replay").

use std::time::{Duration, Instant};

use glam::DVec3;

use super::LinkedRun;
use crate::events::Observer;
use crate::link::client::{RobotReport, TrackerSample};
use crate::link::command::NeedleCommand;
use crate::link::journal::{JournalSink, LinkRecord, create_journal_file};
use crate::scenario::Scenario;
use crate::steering::Resume;

impl LinkedRun {
    /// A run that opens no connection and replays a journal ([`replay`](Self::replay)): the
    /// same controller side, estimates, decisions, events and commands as the live run that
    /// wrote it, given the scenario of the journal's first record.
    pub fn replayer(sc: &Scenario, resume: Resume) -> Self {
        let mut run = Self::with_client(sc, resume, None);
        run.replay.now = Some(run.clock.started);
        // As a live run among obstacles does; a journal that planned at once says so first.
        if run.steer.guards_obstacles() {
            run.steer.defer_replans();
        }
        run
    }

    pub(super) fn record(&mut self, r: impl FnOnce(&Self) -> LinkRecord) {
        if self.journal.is_some() {
            let rec = r(self);
            if let Some(j) = self.journal.as_mut() {
                j.push(rec);
            }
        }
    }

    /// Keep a journal of what the controller side takes in (tracker samples, robot reports,
    /// guard evaluations, the clinician's actions) and sends, for the owner to drain with
    /// [`take_records`](Self::take_records): replaying it reproduces the run bit for bit.
    pub fn keep_records(&mut self) {
        self.start_journal(JournalSink::Memory(Vec::new()));
    }

    /// Write the journal ([`keep_records`](Self::keep_records)) to `path` as it grows (JSON
    /// lines, gzip-compressed for a `.gz` name, flushed every half second and when the run
    /// ends); the error names the file.
    pub fn journal_to(&mut self, path: &std::path::Path) -> Result<(), String> {
        let out = create_journal_file(path)
            .map_err(|e| format!("cannot write the link journal {}: {e}", path.display()))?;
        self.start_journal(JournalSink::File {
            out,
            flushed: Instant::now(),
            error: None,
        });
        Ok(())
    }

    fn start_journal(&mut self, mut sink: JournalSink) {
        if self.journal.is_none() {
            sink.push(LinkRecord::Started {
                wall: self.clock.started_wall,
                scenario: self.scenario.clone(),
                resume: self.speed_guard.guard.resume(),
                plans_off_thread: self.steer.plans_deferred(),
            });
            self.journal = Some(sink);
        }
    }

    /// Why the journal file stopped being written, if it did.
    pub fn journal_error(&self) -> Option<&str> {
        self.journal.as_ref().and_then(JournalSink::error)
    }

    /// The in-memory journal's records since the last call (empty unless
    /// [`keep_records`](Self::keep_records)).
    pub fn take_records(&mut self) -> Vec<LinkRecord> {
        match self.journal.as_mut() {
            Some(JournalSink::Memory(v)) => std::mem::take(v),
            _ => Vec::new(),
        }
    }

    /// Replay one journal record (a replayer's, see [`replayer`](Self::replayer)): its clock moves
    /// to the record's instant and the record is applied as the live run applied it. Returns
    /// the commands it sent.
    pub fn replay<O: Observer>(&mut self, r: &LinkRecord, obs: &mut O) -> Vec<NeedleCommand> {
        let started = self.clock.started;
        let at = move |ns: u64| started + Duration::from_nanos(ns);
        self.replay.now = Some(r.at_ns().map_or(self.now(), at));
        self.replay.sent.clear();
        match r {
            LinkRecord::Started {
                wall,
                plans_off_thread,
                ..
            } => {
                self.clock.started_wall = *wall;
                if !plans_off_thread {
                    self.steer.plan_replans_at_once();
                }
            }
            LinkRecord::Tracker {
                at_ns,
                acquired,
                position,
                direction,
            } => self.take_tracker(
                TrackerSample {
                    arrival: at(*at_ns),
                    acquired: *acquired,
                    position: DVec3::from_array(*position),
                    direction: direction.map(DVec3::from_array),
                },
                obs,
            ),
            LinkRecord::Target { at_ns, position } => self.take_target(
                crate::link::TargetSample {
                    arrival: at(*at_ns),
                    position: DVec3::from_array(*position),
                },
                obs,
            ),
            LinkRecord::Robot {
                at_ns,
                depth,
                roll_wrapped,
            } => self.take_robot(&RobotReport {
                arrival: at(*at_ns),
                depth: *depth,
                roll_wrapped: *roll_wrapped,
            }),
            LinkRecord::Guard {
                requested,
                robot_connected,
                answers,
                ..
            } => {
                let answers = answers.then(|| self.now());
                self.evaluate(*requested, *robot_connected, answers, obs);
            }
            LinkRecord::Release { .. } => self.release(),
            LinkRecord::Flip { .. } => {
                self.clinician_flip(obs);
            }
            LinkRecord::Authority { authority, .. } => self.set_authority(*authority),
            LinkRecord::StopMotion { .. } => self.stop_motion(),
            LinkRecord::Halt { cause, .. } => self.halt(*cause, obs),
            LinkRecord::Image { image, .. } => {
                // Decoded only if a view shows it (a seek passes many).
                self.images.journaled = Some(image.clone());
                self.images.shown = std::cell::OnceCell::new();
            }
            LinkRecord::PlanAnswered { id, .. } => self.replay_plan_answer(*id, obs),
            LinkRecord::Sent { .. } => {}
        }
        self.hand_over_plan_request();
        std::mem::take(&mut self.replay.sent)
    }
}
