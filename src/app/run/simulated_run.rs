//! One simulated run as the app shows it: the session and its views' data (path, plots,
//! reaction times), advanced together, behind [`ClinicianRun`]. Used for the live session and
//! for a simulated recording's replay.

use crate::insertion::{Insertion, Step};
use crate::plant::TrialDraw;
use crate::scenario::{Scenario, WorldEdit};
use crate::scene::{SceneSnapshot, SceneStatic};
use crate::session::{Session, TrialMetrics};
use crate::steering::Authority;

use crate::app::record::recording::{ClinicianInput, RecordingWriter};
use crate::app::run::clinician_run::{ClinicianRun, RunInput};
use crate::app::run::run_views::RunViews;

/// Longest interactive run, s (24 h).
pub const INTERACTIVE_MAX_TIME: f64 = 86_400.0;

/// Longest simulated step one frame may take, s (a frame after the machine slept).
const MAX_FRAME_STEP: f64 = 60.0;

/// A simulated run as the app shows it: the session with its views' data.
pub struct SimulatedRun {
    /// The session.
    pub session: Session,
    /// Its path, plots and reaction times.
    pub views: RunViews,
    /// The scenario as the clinician's edits left it (its `insertion.max_time` as loaded).
    world: Scenario,
    /// The static scene of `world`, once an edit changed it.
    edited: Option<SceneStatic>,
    /// The speeds it was stepped at, run-length (`(dt s, speed mm/s)`), while `keep_profile`:
    /// a teaching attempt's ghost runs at them.
    profile: Vec<(f64, f64)>,
    keep_profile: bool,
}

impl SimulatedRun {
    /// A fresh run of trial `trial` of `sc` under master seed `seed`. The clinician may pause
    /// for as long as they like: the scenario's `insertion.max_time` (meant for unattended
    /// runs) is raised to [`INTERACTIVE_MAX_TIME`] unless it is already longer.
    pub fn new(sc: &Scenario, seed: u64, trial: u64) -> Self {
        let world = sc.clone();
        let mut sc = sc.clone();
        sc.insertion.max_time = Some(sc.max_time().max(INTERACTIVE_MAX_TIME));
        let sc = &sc;
        Self {
            session: Session::new(sc, &TrialDraw::draw(sc, seed, trial)),
            views: RunViews::new(sc.target.deflection),
            world,
            edited: None,
            profile: Vec::new(),
            keep_profile: false,
        }
    }

    /// Make a teaching edit of the world, recording it first when a recorder is given; an
    /// edit the scenario's rules refuse changes nothing and says why.
    pub fn edit(
        &mut self,
        edit: WorldEdit,
        mut recorder: Option<&mut RecordingWriter>,
    ) -> Result<(), String> {
        let next = edit.applied(&self.world)?;
        if let Some(r) = recorder.as_deref_mut() {
            r.input(&ClinicianInput::Edit(edit));
        }
        let change = edit.describe(&self.world);
        let mut obs = self.views.fanout(recorder);
        self.session.on_world_edited(&next, &change, &mut obs);
        self.edited = Some(SceneStatic::from_scenario(&next));
        self.world = next;
        Ok(())
    }

    /// Apply one clinician input (recording it first when a recorder is given). Returns the
    /// reaction time for a flip that answered advice.
    pub fn apply(
        &mut self,
        input: ClinicianInput,
        mut recorder: Option<&mut RecordingWriter>,
    ) -> Option<f64> {
        if let ClinicianInput::Edit(edit) = input {
            // Recorded only if kept (a replay's edits were kept when they were made).
            let _ = self.edit(edit, recorder);
            return None;
        }
        if let Some(r) = recorder.as_deref_mut() {
            match input {
                ClinicianInput::Step { dt, speed } => r.step(self.session.time(), dt, speed),
                _ => r.input(&input),
            }
        }
        let mut obs = self.views.fanout(recorder);
        match input {
            ClinicianInput::Step { dt, speed } => {
                // Through the one run interface, as every driver steps a run.
                let step = Step::Commanded { dt, speed };
                self.session
                    .take_step(step, &mut obs)
                    .expect("a session's steps always move");
                if self.keep_profile {
                    crate::teaching::push_step(&mut self.profile, dt, speed);
                }
                self.views.path.push_point(self.session.path_point());
                None
            }
            ClinicianInput::Flip => {
                let result = self.session.clinician_flip(&mut obs);
                let reaction = result.flatten();
                if result.is_some() {
                    let (t, z) = (self.session.time(), self.session.tip_position().z);
                    if let Some(r) = obs.recorder.as_deref_mut() {
                        r.clinician_flip(t, z, reaction);
                    }
                }
                if let Some(rt) = reaction {
                    self.views.reaction_times.push(rt);
                }
                reaction
            }
            ClinicianInput::Edit(_) => unreachable!("taken above"),
            ClinicianInput::Authority(a) => {
                self.session.set_authority(a);
                if let Some(r) = obs.recorder.as_deref_mut() {
                    r.mode_changed(self.session.time(), a);
                }
                None
            }
        }
    }
}

impl ClinicianRun for SimulatedRun {
    fn views(&self) -> &RunViews {
        &self.views
    }

    fn views_mut(&mut self) -> &mut RunViews {
        &mut self.views
    }

    fn time(&self) -> f64 {
        self.session.time()
    }

    fn is_finished(&self) -> bool {
        self.session.is_finished()
    }

    fn advance(&mut self, frame: &RunInput, recorder: Option<&mut RecordingWriter>) -> f64 {
        let dt = (frame.wall_dt.max(0.0) * frame.time_scale).min(MAX_FRAME_STEP);
        if !frame.paused && !self.session.is_finished() && dt > 0.0 {
            self.apply(
                ClinicianInput::Step {
                    dt,
                    speed: frame.speed,
                },
                recorder,
            );
        }
        dt
    }

    fn flip(&mut self, recorder: Option<&mut RecordingWriter>) -> Option<f64> {
        if self.session.is_finished() {
            return None;
        }
        self.apply(ClinicianInput::Flip, recorder)
    }

    fn set_authority(&mut self, authority: Authority, recorder: Option<&mut RecordingWriter>) {
        self.apply(ClinicianInput::Authority(authority), recorder);
    }

    fn snapshot<'a>(&'a self, scene: &'a SceneStatic) -> SceneSnapshot<'a> {
        let scene = self.edited.as_ref().unwrap_or(scene);
        self.session.snapshot(scene, &self.views.path.points)
    }

    fn edit_world(
        &mut self,
        edit: WorldEdit,
        recorder: Option<&mut RecordingWriter>,
    ) -> Result<(), String> {
        if self.session.is_finished() {
            return Err("the insertion has ended: reset (R) to edit the next one".into());
        }
        self.edit(edit, recorder)
    }

    fn speed_profile(&self) -> &[(f64, f64)] {
        &self.profile
    }

    fn keep_speed_profile(&mut self) {
        self.keep_profile = true;
    }

    fn edited_world(&self) -> Option<(&Scenario, &SceneStatic)> {
        self.edited.as_ref().map(|scene| (&self.world, scene))
    }

    fn summary(&self) -> (bool, TrialMetrics) {
        (self.session.is_finished(), self.session.metrics())
    }

    fn session(&self) -> Option<&Session> {
        Some(&self.session)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pedal that changes the speed every frame: only an attempt keeps the profile, so a
    /// day-long free session does not grow by an entry a frame.
    #[test]
    fn only_an_attempt_keeps_the_speed_profile() {
        let sc = crate::scenario::load("paper-set1").unwrap().scenario;
        let mut run = SimulatedRun::new(&sc, 1, 0);
        let pedal = |run: &mut SimulatedRun| {
            for i in 0..50u32 {
                let speed = 1.0 + f64::from(i % 7) * 0.25;
                run.apply(ClinicianInput::Step { dt: 0.02, speed }, None);
            }
        };
        pedal(&mut run);
        assert!(run.speed_profile().is_empty());
        run.keep_speed_profile();
        pedal(&mut run);
        assert_eq!(run.speed_profile().len(), 50);
        let kept: f64 = run.speed_profile().iter().map(|(dt, _)| dt).sum();
        assert!((kept - 1.0).abs() < 1e-9, "{kept}");
    }
}
