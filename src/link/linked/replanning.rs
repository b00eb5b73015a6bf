//! Re-planning off the control thread: the controller side's re-plans are answered on the
//! planner's own thread ([`PlanWorker`]), so the command heartbeat never waits for a plan; each
//! answer is taken between two inputs and journaled, and a replay plans the same request at the
//! same point (docs/planning.md, "Re-planning").

use std::time::Duration;

use super::LinkedRun;
use crate::events::Observer;
use crate::link::journal::LinkRecord;
use crate::planning::PlanWorker;

/// How long the pump waits for input at most while a re-plan is being answered, so the answer
/// is taken within this of being ready.
pub(super) const ANSWER_POLL: Duration = Duration::from_millis(2);

impl LinkedRun {
    /// A live run among obstacles plans on its own thread; without obstacles, or if the thread
    /// cannot start (then it plans at once, as before), none.
    pub(super) fn start_planner(&mut self) {
        if self.steer.guards_obstacles()
            && let Ok(w) = PlanWorker::start()
        {
            self.steer.defer_replans();
            self.planner = Some(w);
        }
    }

    /// Hand the controller side's newest re-plan to the planner's thread (in a replay, keep it
    /// for its answer's record); a thread that is gone is replaced by planning at once.
    pub(super) fn hand_over_plan_request(&mut self) {
        let Some(request) = self.steer.take_plan_request() else {
            return;
        };
        match &self.planner {
            Some(w) if self.replay.now.is_none() => {
                if let Some(request) = w.submit(request) {
                    self.planner = None;
                    self.replay.plan_request = Some(request);
                }
            }
            _ => self.replay.plan_request = Some(request),
        }
    }

    /// Take the planner's answer if it is ready: journaled, then applied now. A run whose
    /// planner's thread is gone answers its request here. A run that has ended takes none.
    pub(super) fn take_plan_answer<O: Observer>(&mut self, obs: &mut O) {
        if self.ending.finish.is_some() {
            return;
        }
        self.hand_over_plan_request();
        let answer = match &self.planner {
            Some(w) => w.try_answer(),
            None => self.replay.plan_request.take().map(|r| (r.id, r.answer())),
        };
        let Some((id, answer)) = answer else {
            return;
        };
        let now = self.now();
        self.record(|run| LinkRecord::PlanAnswered {
            at_ns: run.ns(now),
            id,
        });
        let (time, depth) = (self.secs(now), self.depth_now());
        self.steer.on_plan_answer(id, answer, time, depth, obs);
    }

    /// A replay at a [`LinkRecord::PlanAnswered`]: the same request planned here, applied now.
    pub(super) fn replay_plan_answer<O: Observer>(&mut self, id: u64, obs: &mut O) {
        self.hand_over_plan_request();
        let Some(request) = self.replay.plan_request.take_if(|r| r.id == id) else {
            return;
        };
        let answer = request.answer();
        let (time, depth) = (self.time(), self.depth_now());
        self.steer.on_plan_answer(id, answer, time, depth, obs);
    }
}
