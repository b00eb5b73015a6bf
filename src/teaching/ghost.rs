//! The controller's ghost: the trainee's exercise run again on the very same needle, tissue and
//! tracker draws (the same seed and trial), steered by the controller in automatic mode at the
//! trainee's own speed profile, and scored by the same [`ScoreKeeper`].

use crate::insertion::{Pace, Step, drive};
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
    let mut pace = GhostPace {
        sc: &sc,
        steps: steps.iter(),
        piece: (0.0, 0.0, 0),
        tail_end: None,
    };
    drive(&mut session, &mut pace, &mut keeper, |s, _| {
        path.push(s.path_point());
        Ok(())
    })
    .expect("a session's steps always move");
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

/// The ghost's speeds: the trainee's steps, each while it moves in pieces of at most
/// [`TAIL_STEP`] for the path's points (the arcs are exact either way; a rest is one step,
/// however long), then the scenario's schedule (at least 0.5 mm/s) for up to [`TAIL_MAX`].
struct GhostPace<'a, I: Iterator<Item = &'a (f64, f64)>> {
    sc: &'a Scenario,
    steps: I,
    /// The trainee's step being run: each piece's length, its speed and the pieces left.
    piece: (f64, f64, u64),
    /// When the tail ends, s, once the trainee's steps have run out.
    tail_end: Option<f64>,
}

impl<'a, I: Iterator<Item = &'a (f64, f64)>> Pace<Session> for GhostPace<'a, I> {
    fn next(&mut self, s: &Session) -> Option<Step> {
        while self.piece.2 == 0 && self.tail_end.is_none() {
            match self.steps.next() {
                Some(&(dt, speed)) => {
                    let pieces = if speed > 0.0 {
                        (dt / TAIL_STEP).ceil().clamp(1.0, 1e7) as u64
                    } else {
                        1
                    };
                    self.piece = (dt / pieces as f64, speed, pieces);
                }
                None => self.tail_end = Some(s.time() + TAIL_MAX),
            }
        }
        if self.piece.2 > 0 {
            self.piece.2 -= 1;
            let (dt, speed, _) = self.piece;
            return Some(Step::Commanded { dt, speed });
        }
        let tail_end = self.tail_end?;
        (s.time() < tail_end).then(|| Step::Commanded {
            dt: TAIL_STEP,
            speed: match self.sc.scheduled_speed(s.time()) {
                v if v > 0.0 => v,
                _ => self.sc.insertion.speed.max(0.5),
            },
        })
    }
}
