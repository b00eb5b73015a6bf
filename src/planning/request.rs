//! A re-plan as a value: everything the planner needs, owned, so that it can be answered on
//! another thread ([`PlanWorker`]) while the control loop goes on, or at once where
//! determinism matters more than the loop's pace (a simulation, a replay).

use std::sync::Arc as Shared;
use std::sync::mpsc::{Receiver, Sender, channel};

use glam::DVec3;

use super::{Arc, CLEARANCE_SPACING, NoPlan, Obstacle, Plan, Problem, plan};
use crate::scenario::PlannerSpec;

/// One re-plan: from the tip's estimated pose to a target, around obstacles.
#[derive(Debug, Clone)]
pub struct PlanRequest {
    /// Which request this is (counted by whoever asks), so a late answer is matched to it.
    pub id: u64,
    /// The tip's estimated position, mm.
    pub start: DVec3,
    /// The tip's estimated unit tangent.
    pub tangent: DVec3,
    /// Where the plan is to end, mm.
    pub target: DVec3,
    /// The obstacles, margins widened for following (shared, not copied per request).
    pub obstacles: Shared<[Obstacle]>,
    /// The plan's curvature bound, 1/mm.
    pub kappa_max: f64,
    /// The needle's own curvature, 1/mm: a target past the plan's bound but within one clear
    /// arc of this is steered to directly.
    pub needle_kappa: f64,
    /// Keep the plan in one plane (a planar controller).
    pub planar: bool,
    /// The planner's settings.
    pub spec: PlannerSpec,
}

/// What a re-plan found.
#[derive(Debug, Clone)]
pub enum PlanAnswer {
    /// A plan to follow.
    Plan(Plan),
    /// No plan within the plan's bound, but one clear arc the needle can bend reaches the
    /// target: steer straight at it (why the planner refused, for the record).
    Straight(NoPlan),
    /// No way from here, and why.
    Refused(NoPlan),
}

impl PlanAnswer {
    /// Whether it found a way (a plan, or one clear arc straight at the target).
    pub fn found_a_way(&self) -> bool {
        !matches!(self, Self::Refused(_))
    }
}

impl PlanRequest {
    /// Plan now, on this thread (deterministic: the same request gives the same answer, unless
    /// `planner.time_budget` runs out first).
    pub fn answer(&self) -> PlanAnswer {
        let problem = Problem {
            start: self.start,
            tangent: self.tangent,
            target: self.target,
            obstacles: &self.obstacles,
            kappa_max: self.kappa_max,
            planar: self.planar,
        };
        match plan(&problem, &self.spec) {
            Ok(p) => PlanAnswer::Plan(p.plan),
            Err(e) => {
                let straight =
                    Arc::through(self.start, self.tangent, self.target).is_some_and(|a| {
                        a.kappa <= self.needle_kappa && a.clears(&self.obstacles, CLEARANCE_SPACING)
                    });
                if straight {
                    PlanAnswer::Straight(e)
                } else {
                    PlanAnswer::Refused(e)
                }
            }
        }
    }
}

/// A planner on its own thread: requests go in, answers come out when they are ready, and the
/// thread that asked never waits for one. It ends when the worker is dropped (after the plan
/// under way, which `planner.time_budget` bounds; nobody waits for that either).
pub struct PlanWorker {
    requests: Sender<PlanRequest>,
    answers: Receiver<(u64, PlanAnswer)>,
}

impl PlanWorker {
    /// Start the planner's thread; the error says why the thread could not start.
    pub fn start() -> Result<Self, String> {
        let (requests, inbox) = channel::<PlanRequest>();
        let (outbox, answers) = channel();
        std::thread::Builder::new()
            .name("needlesteer-planner".into())
            .spawn(move || {
                while let Ok(request) = inbox.recv() {
                    // Only the newest request matters: ones queued behind it are stale.
                    let request = inbox_newest(request, &inbox);
                    if outbox.send((request.id, request.answer())).is_err() {
                        return;
                    }
                }
            })
            .map_err(|e| format!("cannot start the planner's thread: {e}"))?;
        Ok(Self { requests, answers })
    }

    /// Ask for a plan; the answer comes from [`try_answer`](Self::try_answer). Hands the
    /// request back when the planner's thread is gone (it panicked): the caller then plans
    /// itself.
    pub fn submit(&self, request: PlanRequest) -> Option<PlanRequest> {
        self.requests.send(request).err().map(|e| e.0)
    }

    /// The newest answer that is ready, with its request's id; never blocks.
    pub fn try_answer(&self) -> Option<(u64, PlanAnswer)> {
        self.answers.try_iter().last()
    }

    /// Wait at most `timeout` for an answer (tests, and a front end that has nothing else to
    /// do).
    pub fn wait_answer(&self, timeout: std::time::Duration) -> Option<(u64, PlanAnswer)> {
        self.answers.recv_timeout(timeout).ok()
    }
}

/// `first`, or the newest request already queued behind it.
fn inbox_newest(first: PlanRequest, inbox: &Receiver<PlanRequest>) -> PlanRequest {
    inbox.try_iter().last().unwrap_or(first)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::Shape;
    use std::time::Duration;

    fn request(id: u64, obstacles: Vec<Obstacle>) -> PlanRequest {
        PlanRequest {
            id,
            start: DVec3::ZERO,
            tangent: DVec3::Z,
            target: DVec3::new(0.0, 0.0, 100.0),
            obstacles: obstacles.into(),
            kappa_max: 0.002,
            needle_kappa: 0.003,
            planar: true,
            spec: PlannerSpec::default(),
        }
    }

    fn sphere(y: f64, z: f64) -> Obstacle {
        Obstacle {
            name: "o".into(),
            shape: Shape::Sphere {
                center: DVec3::new(0.0, y, z),
                radius: 1.0,
            },
            margin: 0.5,
        }
    }

    #[test]
    fn the_worker_answers_what_planning_here_answers() {
        let worker = PlanWorker::start().unwrap();
        let r = request(7, vec![sphere(0.0, 50.0)]);
        let here = r.answer();
        assert!(worker.submit(r).is_none());
        let (id, there) = worker.wait_answer(Duration::from_secs(10)).unwrap();
        assert_eq!(id, 7);
        match (here, there) {
            (PlanAnswer::Plan(a), PlanAnswer::Plan(b)) => assert_eq!(a.arcs, b.arcs),
            other => panic!("expected two equal plans, got {other:?}"),
        }
    }

    #[test]
    fn a_target_in_an_obstacle_is_refused_and_a_free_line_is_one_arc() {
        let blocked = request(1, vec![sphere(0.0, 100.0)]);
        assert!(!blocked.answer().found_a_way());
        let free = request(2, vec![sphere(10.0, 50.0)]);
        match free.answer() {
            PlanAnswer::Plan(p) => assert_eq!(p.arcs.len(), 1),
            other => panic!("expected a plan, got {other:?}"),
        }
    }
}
