//! The controller's ghost: the trainee's exercise run again on the very same needle, tissue and
//! tracker draws (the same seed and trial), steered by the controller in automatic mode at the
//! trainee's own speed profile, and scored by the same [`ScoreKeeper`].

use crate::plant::TrialDraw;
use crate::scenario::Scenario;
use crate::scene::PathPoint;
use crate::session::{Session, TrialMetrics};
use crate::steering::Authority;

use super::{Score, ScoreKeeper};

/// Longest interactive session, s (24 h): a trainee may pause for as long as they like, so the
/// scenario's `insertion.max_time` (meant for unattended runs) is raised to this.
pub const INTERACTIVE_MAX_TIME: f64 = 86_400.0;

/// Step of the ghost once the trainee's profile has run out, s.
const TAIL_STEP: f64 = 0.05;

/// Most simulated time the ghost runs past the trainee's profile, s.
const TAIL_MAX: f64 = 3_600.0;

/// `sc` as an interactive session runs it: `insertion.max_time` raised to
/// [`INTERACTIVE_MAX_TIME`].
pub fn interactive(sc: &Scenario) -> Scenario {
    let mut sc = sc.clone();
    sc.insertion.max_time = Some(sc.max_time().max(INTERACTIVE_MAX_TIME));
    sc
}

/// The ghost's run: its metrics, its score and its path.
#[derive(Debug, Clone)]
pub struct GhostRun {
    /// The session's metrics.
    pub metrics: TrialMetrics,
    /// Its score, by the trainee's rules.
    pub score: Score,
    /// The tip's path, one point per step.
    pub path: Vec<PathPoint>,
}

/// Run the ghost of trial `trial` of `sc` under master seed `seed`: the controller flips, the
/// speed is the trainee's `steps` (`(dt s, speed mm/s)`, as recorded), then the scenario's
/// schedule if the trainee's ran out before the target depth. `tolerance` is the exercise's.
pub fn ghost(
    sc: &Scenario,
    seed: u64,
    trial: u64,
    steps: &[(f64, f64)],
    tolerance: f64,
) -> GhostRun {
    let sc = interactive(sc);
    let mut session = Session::new(&sc, &TrialDraw::draw(&sc, seed, trial));
    session.set_authority(Authority::Automatic);
    let entry = session.tip_position();
    let mut keeper = ScoreKeeper::new(entry);
    let mut path = vec![session.path_point()];
    for &(dt, speed) in steps {
        // While it moves, in pieces of at most TAIL_STEP for the path's points (the arcs are
        // exact either way); a rest is one step, however long.
        let pieces = if speed > 0.0 {
            (dt / TAIL_STEP).ceil().clamp(1.0, 1e7) as u64
        } else {
            1
        };
        for _ in 0..pieces {
            if session.is_finished() {
                break;
            }
            session.step(dt / pieces as f64, speed, &mut keeper);
            path.push(session.path_point());
        }
    }
    let tail_end = session.time() + TAIL_MAX;
    while !session.is_finished() && session.time() < tail_end {
        let speed = match sc.scheduled_speed(session.time()) {
            v if v > 0.0 => v,
            _ => sc.insertion.speed.max(0.5),
        };
        session.step(TAIL_STEP, speed, &mut keeper);
        path.push(session.path_point());
    }
    let metrics = session.metrics();
    let score = keeper.score(
        session.tip_position(),
        &metrics,
        session.target_position(),
        tolerance,
        &[],
    );
    GhostRun {
        metrics,
        score,
        path,
    }
}
