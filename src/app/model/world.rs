//! The world the clinician steers in: the scenario, its teaching edits (the target and obstacles moved with the mouse), loading another, the design assistant's change.

use super::*;

impl AppModel {
    /// The scenario of the run shown as the clinician's edits left it.
    pub fn world(&self) -> &Scenario {
        match self.shown().edited_world() {
            Some((world, _)) => world,
            None => &self.loaded().scenario,
        }
    }

    /// Make a teaching edit of the live simulated world (the target or an obstacle moved with
    /// the mouse): recorded, and the plan follows at once. Refused (with why in `notice`)
    /// while a replay is open, over a link, after the run ended, or where the scenario's rules
    /// forbid it (an obstacle over the entry point or the target, a target out of reach).
    pub fn edit_world(&mut self, edit: crate::scenario::WorldEdit) -> bool {
        if self.replay.is_some() {
            self.notice = Some("close the replay to edit the live run".into());
            return false;
        }
        if self.teaching.attempt.is_some() {
            self.notice = Some(format!(
                "{REFUSED_EDIT}an exercise's world is the exercise's: edit it in free play"
            ));
            return false;
        }
        match self.live.edit_world(edit, self.recording.writer.as_mut()) {
            Ok(()) => {
                if self
                    .notice
                    .as_deref()
                    .is_some_and(|n| n.starts_with(REFUSED_EDIT))
                {
                    self.notice = None;
                }
                true
            }
            Err(e) => {
                self.notice = Some(format!("{REFUSED_EDIT}{e}"));
                false
            }
        }
    }

    /// Load another scenario (a path or a bundled name). On failure the previous scenario
    /// stays loaded and the error is kept in `notice`.
    pub fn load_scenario(&mut self, spec: &str) -> bool {
        match scenario::load(spec) {
            Ok(l) => {
                self.teaching.attempt = None;
                self.teaching.exercise_run = None;
                self.replace_scenario(l);
                true
            }
            Err(e) => {
                self.notice = Some(format!("could not load {spec}: {e}"));
                false
            }
        }
    }

    pub(super) fn replace_scenario(&mut self, l: LoadedScenario) {
        self.scene = SceneStatic::from_scenario(&l.scenario);
        self.design = DesignState::from_scenario(&l.scenario);
        self.teleop.set_speed = l.scenario.insertion.speed.clamp(0.0, MAX_SPEED);
        self.loaded = l;
        self.notice = None;
        self.replay = None;
        self.reset();
    }

    /// Use the design assistant's values in a new session of the current scenario.
    pub fn apply_design(&mut self) {
        self.teaching.exercise_run = None;
        self.teaching.attempt = None;
        let mut l = self.loaded.clone();
        self.design.apply_to(&mut l.scenario);
        l.source = l.scenario.to_toml();
        l.origin = format!("{} (design edited)", self.loaded.origin);
        let design = self.design;
        self.replace_scenario(l);
        self.design = design;
    }
}
