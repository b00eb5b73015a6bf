//! One interface for an insertion in progress, whoever moves the needle: the simulated
//! [`Session`] on simulated time and the [`LinkedRun`] on the wall clock (a rig or a real
//! robot), and one driver for both ([`drive`], `drive.rs`): a [`Pace`] says each [`Step`], the
//! run takes it, observers hear its ticks and events. Every loop that moves a run to its end
//! or to a depth is a call of it (the Rerun stream, [`run_to_end`], [`run_to_depth`], the
//! teaching attempt and its ghost; `docs/architecture.md` names the few that are not, and
//! why). The controller side is the same `Steering` in both, so what differs is only who moves
//! the needle and what is known of it (the truth in simulation, the measurements over the
//! link).

mod drive;

pub use drive::{Pace, Schedule, Step, drive, run_to_depth, run_to_end};

use std::time::Duration;

use crate::events::{Event, Observer};
use crate::link::LinkedRun;
use crate::scene::{PathPoint, SceneSnapshot, SceneStatic};
use crate::session::{Session, TrialMetrics};

/// How long one step of a linked run waits for what the tracker and the robot send (its pump
/// keeps the command heartbeat meanwhile).
pub const LINKED_STEP: Duration = Duration::from_millis(20);

/// The longest one step of a linked run waits, s: a step asked for longer (or for no finite
/// time) pumps this long, and the driver asks again.
const LONGEST_LINKED_STEP_S: f64 = 60.0;

/// A linked run's step of `seconds`, as a pump's budget: 0 for none (or NaN), at most
/// [`LONGEST_LINKED_STEP_S`].
fn budget(seconds: f64) -> Duration {
    Duration::from_secs_f64(if seconds > 0.0 {
        seconds.min(LONGEST_LINKED_STEP_S)
    } else {
        0.0
    })
}

/// An insertion in progress.
pub trait Insertion {
    /// Seconds since the insertion started (simulated, or the wall clock of a linked run).
    fn time(&self) -> f64;

    /// Take one step (see [`Step`]). Ticks and events go to `obs`; an error means time did
    /// not move (a bug, reported, not hidden).
    fn take_step<O: Observer>(&mut self, step: Step, obs: &mut O) -> Result<(), String>;

    /// What is to be shown now (a linked run's with its newest received ultrasound frame).
    fn snapshot<'a>(&'a self, scene: &'a SceneStatic, path: &'a [PathPoint]) -> SceneSnapshot<'a>;

    /// The tip now as a point of the drawn path, where the path gets points between ticks (the
    /// session's exact end point); `None` where the ticks are the path (a linked run's tracked
    /// tip).
    fn path_point(&self) -> Option<PathPoint>;

    /// Whether the insertion ended.
    fn is_finished(&self) -> bool;

    /// At the end: make sure the needle is stopped (a linked run sends speed 0 again before
    /// its connections close; a session has nothing to do).
    fn stop(&mut self);

    /// The insertion's metrics: a session's from the truth, a linked run's from what was
    /// measured (`events`: those it emitted, for the flip depths).
    fn metrics(&self, events: &[Event]) -> TrialMetrics;
}

impl Insertion for Session {
    fn time(&self) -> f64 {
        Session::time(self)
    }

    fn take_step<O: Observer>(&mut self, step: Step, obs: &mut O) -> Result<(), String> {
        match step {
            Step::Scheduled => self.advance_one_tick(obs),
            Step::ScheduledUntil(t) => {
                self.advance_to(t, obs);
                Ok(())
            }
            Step::Commanded { dt, speed } => {
                Session::step(self, dt, speed, obs);
                Ok(())
            }
        }
    }

    fn snapshot<'a>(&'a self, scene: &'a SceneStatic, path: &'a [PathPoint]) -> SceneSnapshot<'a> {
        Session::snapshot(self, scene, path)
    }

    fn path_point(&self) -> Option<PathPoint> {
        Some(Session::path_point(self))
    }

    fn is_finished(&self) -> bool {
        Session::is_finished(self)
    }

    fn stop(&mut self) {}

    fn metrics(&self, _events: &[Event]) -> TrialMetrics {
        Session::metrics(self)
    }
}

impl Insertion for LinkedRun {
    fn time(&self) -> f64 {
        LinkedRun::time(self)
    }

    fn take_step<O: Observer>(&mut self, step: Step, obs: &mut O) -> Result<(), String> {
        match step {
            Step::Scheduled => self.step_profile(LINKED_STEP, obs),
            Step::ScheduledUntil(t) => self.step_profile(budget(t - self.time()), obs),
            Step::Commanded { dt, speed } => self.pump(speed, budget(dt), obs),
        }
        Ok(())
    }

    fn snapshot<'a>(&'a self, scene: &'a SceneStatic, path: &'a [PathPoint]) -> SceneSnapshot<'a> {
        self.snapshot_with_image(scene, path)
    }

    fn path_point(&self) -> Option<PathPoint> {
        None
    }

    fn is_finished(&self) -> bool {
        self.finish().is_some()
    }

    fn stop(&mut self) {
        self.stop_motion();
    }

    fn metrics(&self, events: &[Event]) -> TrialMetrics {
        TrialMetrics {
            flip_depths_mm: events
                .iter()
                .filter_map(|e| match e {
                    Event::FlipStarted { depth, .. } => Some(*depth),
                    _ => None,
                })
                .collect(),
            ..self.measured_view().metrics(self.finish())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linked_steps_budget_is_bounded_whatever_it_is_asked() {
        assert_eq!(budget(0.005), Duration::from_millis(5));
        assert_eq!(budget(-1.0), Duration::ZERO);
        assert_eq!(budget(f64::NAN), Duration::ZERO);
        assert_eq!(budget(f64::INFINITY), Duration::from_secs(60));
        assert_eq!(budget(1e300), Duration::from_secs(60));
    }
}
