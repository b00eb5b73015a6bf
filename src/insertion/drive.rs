//! The one driver of a run: [`drive`] asks a [`Pace`] for each [`Step`], the run takes it and
//! the observers hear its ticks and events, until the pace ends the drive or the run ends. The
//! paces of needlesteer's loops live with them: [`Schedule`] (the scenario's speed schedule, tick
//! by tick: [`run_to_end`], the Rerun stream), the landing on a depth ([`run_to_depth`]:
//! `needlesteer render`, the render tests), the teaching autopilot and the ghost's replay of a trainee's speeds
//! (`teaching`). A closure `FnMut(&I) -> Option<Step>` is a pace too.

use super::Insertion;
use crate::events::Observer;
use crate::plant::TrialDraw;
use crate::scenario::Scenario;
use crate::scene::PathRecorder;
use crate::session::Session;

/// One step of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// At the scenario's speed schedule: a session to its next tracker tick (or its end), a
    /// linked run for [`LINKED_STEP`](super::LINKED_STEP) of its speed profile.
    Scheduled,
    /// At the speed the run follows, until time `t` s (a session lands on it exactly; a linked
    /// run pumps its profile until then).
    ScheduledUntil(f64),
    /// At `speed` mm/s for `dt` s, the command of a clinician or an autopilot (a session
    /// ignores its schedule from then on).
    Commanded {
        /// Seconds.
        dt: f64,
        /// mm/s.
        speed: f64,
    },
}

/// What a drive asks before each step: the next one, or `None` to end the drive (the run may
/// go on later).
pub trait Pace<I: ?Sized> {
    /// The next step of `run`.
    fn next(&mut self, run: &I) -> Option<Step>;
}

impl<I: ?Sized, F: FnMut(&I) -> Option<Step>> Pace<I> for F {
    fn next(&mut self, run: &I) -> Option<Step> {
        self(run)
    }
}

/// The scenario's speed schedule, tick by tick, to the end.
#[derive(Debug, Clone, Copy, Default)]
pub struct Schedule;

impl<I: ?Sized> Pace<I> for Schedule {
    fn next(&mut self, _: &I) -> Option<Step> {
        Some(Step::Scheduled)
    }
}

/// Drive `run` with `pace` until the pace ends the drive or the run ends: before each step
/// `pace` says it, `run` takes it with ticks and events to `obs`, then `after` sees the run
/// and the observer (it may end the drive with an error, as may a step that does not move).
pub fn drive<I, P, O, A>(run: &mut I, pace: &mut P, obs: &mut O, mut after: A) -> Result<(), String>
where
    I: Insertion,
    P: Pace<I>,
    O: Observer,
    A: FnMut(&mut I, &mut O) -> Result<(), String>,
{
    while !run.is_finished() {
        let Some(step) = pace.next(run) else {
            break;
        };
        run.take_step(step, obs)?;
        after(run, obs)?;
    }
    Ok(())
}

/// Drive `insertion` to its end at the scenario's speed schedule, then stop it.
pub fn run_to_end<I: Insertion, O: Observer>(insertion: &mut I, obs: &mut O) -> Result<(), String> {
    drive(insertion, &mut Schedule, obs, |_, _| Ok(()))?;
    insertion.stop();
    Ok(())
}

/// Trial 0 of `sc` under `seed`, run with the scenario's speed schedule until the tip reaches
/// `depth_mm` (or the run ends), with its recorded path. The last path point is the exact tip.
pub fn run_to_depth(sc: &Scenario, seed: u64, depth_mm: f64) -> (Session, PathRecorder) {
    let mut session = Session::new(sc, &TrialDraw::draw(sc, seed, 0));
    let mut path = PathRecorder::new();
    let period = 1.0 / sc.sensing.rate.max(1e-3);
    let max_time = sc.max_time();
    let mut to_depth = |s: &Session| {
        let z = s.tip_position().z;
        if z >= depth_mm || s.time() >= max_time {
            return None;
        }
        let v = sc.scheduled_speed(s.time());
        // Land on the depth rather than overshoot by up to one tracker period.
        let dt = if v > 1e-9 {
            ((depth_mm - z) / v).clamp(1e-6, period)
        } else {
            period
        };
        Some(Step::ScheduledUntil(s.time() + dt))
    };
    drive(&mut session, &mut to_depth, &mut path, |_, _| Ok(()))
        .expect("a session's steps always move");
    path.push_point(session.path_point());
    (session, path)
}
