//! An attempt's end: its score next to the ghost's, and whether each passes. The app scores
//! the trainee's run as it goes ([`ScoreKeeper`] among its views); the autopilot attempt
//! (`--autopilot`, `trainee attempt`) is flown by the controller itself, for demos and tests,
//! and is marked so in the history.

use crate::insertion::{Step, drive};
use crate::plant::TrialDraw;
use crate::session::Session;
use crate::steering::Authority;

use super::{Exercise, GhostRun, Score, ScoreKeeper, ghost, interactive};

/// Step of an autopilot attempt, s (the app's frames are about this long).
const AUTOPILOT_STEP: f64 = 1.0 / 30.0;

/// How an attempt ended: its score, the ghost's, and the verdicts.
#[derive(Debug, Clone)]
pub struct AttemptOutcome {
    /// The trainee's (or the autopilot's) score.
    pub score: Score,
    /// The controller's ghost on the same draws at the same speed profile.
    pub ghost: GhostRun,
    /// The attempt passes the exercise's rule.
    pub passed: bool,
    /// The ghost passes it.
    pub ghost_passed: bool,
}

impl AttemptOutcome {
    /// The outcome of an attempt at `exercise` (trial `trial` under master seed `seed`) that
    /// scored `score` at speed profile `profile` (`(dt s, speed mm/s)`): runs the ghost.
    pub fn of(
        exercise: &Exercise,
        seed: u64,
        trial: u64,
        score: Score,
        profile: &[(f64, f64)],
    ) -> Self {
        let tolerance = exercise.spec.pass.error_mm;
        let ghost = ghost(&exercise.loaded.scenario, seed, trial, profile, tolerance);
        Self {
            passed: exercise.passes(&score),
            ghost_passed: exercise.passes(&ghost.score),
            score,
            ghost,
        }
    }
}

/// An attempt flown by the controller (automatic mode) at the scenario's speed schedule, in
/// app-sized steps, and its outcome (the ghost at the same speeds).
pub fn run_autopilot_attempt(exercise: &Exercise, seed: u64, trial: u64) -> AttemptOutcome {
    let sc = interactive(&exercise.loaded.scenario);
    let mut session = Session::new(&sc, &TrialDraw::draw(&sc, seed, trial));
    session.set_authority(Authority::Automatic);
    let mut keeper = ScoreKeeper::new(session.tip_position());
    let mut profile: Vec<(f64, f64)> = Vec::new();
    let end = exercise.loaded.scenario.max_time();
    // The app's frames, at the speed the schedule gives: what the ghost will fly again.
    let mut autopilot = |s: &Session| {
        (s.time() < end).then(|| {
            let speed = sc.scheduled_speed(s.time());
            push_step(&mut profile, AUTOPILOT_STEP, speed);
            Step::Commanded {
                dt: AUTOPILOT_STEP,
                speed,
            }
        })
    };
    drive(&mut session, &mut autopilot, &mut keeper, |_, _| Ok(()))
        .expect("a session's steps always move");
    let metrics = session.metrics();
    let score = keeper.score(
        session.tip_position(),
        &metrics,
        session.target_position(),
        exercise.spec.pass.error_mm,
        &[],
    );
    AttemptOutcome::of(exercise, seed, trial, score, &profile)
}

/// Add a step to a run-length speed profile: a step at the last entry's speed lengthens it
/// (the session moves on exact arcs, so one long step is the many short ones).
pub fn push_step(profile: &mut Vec<(f64, f64)>, dt: f64, speed: f64) {
    match profile.last_mut() {
        Some((t, v)) if *v == speed => *t += dt,
        _ => profile.push((dt, speed)),
    }
}
