//! Running a session to a given depth for a still frame (used by `render`, tests, benches).

use crate::scenario::Scenario;
use crate::scene::PathRecorder;
use crate::session::{Session, TrialDraw};

/// Trial 0 of `sc` under `seed`, run with the scenario's speed schedule until the tip reaches
/// `depth_mm` (or the run ends), with its recorded path. The last path point is the exact tip.
pub fn run_to_depth(sc: &Scenario, seed: u64, depth_mm: f64) -> (Session, PathRecorder) {
    let mut session = Session::new(sc, &TrialDraw::draw(sc, seed, 0));
    let mut path = PathRecorder::new();
    let period = 1.0 / sc.sensing.rate.max(1e-3);
    let max_time = sc.max_time();
    while !session.is_finished() && session.tip_position().z < depth_mm && session.time() < max_time
    {
        let z = session.tip_position().z;
        let v = sc.scheduled_speed(session.time());
        // Land on the depth rather than overshoot by up to one tracker period.
        let dt = if v > 1e-9 {
            ((depth_mm - z) / v).clamp(1e-6, period)
        } else {
            period
        };
        session.advance_to(session.time() + dt, &mut path);
    }
    path.push_session(&session);
    (session, path)
}

/// The end time (s) of a full run of trial 0 of `sc` under `seed`.
pub fn full_run_time(sc: &Scenario, seed: u64) -> f64 {
    let mut session = Session::new(sc, &TrialDraw::draw(sc, seed, 0));
    session.run(&mut ());
    session.time()
}
