//! Teaching in the app: the exercise, the attempt and its end (scored next to the controller's ghost), the ghost's path shown.

use super::*;

impl AppModel {
    /// The controller's ghost path to show with the run shown at `time` s: the last attempt's
    /// while its run is the live one, a replayed attempt's up to the slider's instant.
    pub(super) fn ghost_path(&self, time: f64) -> &[crate::scene::PathPoint] {
        if let Some(r) = &self.replay {
            let g = r.ghost.as_slice();
            return &g[..g.partition_point(|p| p.time <= time + 1e-9)];
        }
        self.live_ghost()
    }

    /// The ghost of the last attempt while its run is the live one.
    pub(super) fn live_ghost(&self) -> &[crate::scene::PathPoint] {
        match &self.teaching.result {
            Some(res) if res.trial == self.next_run.trial && !self.is_linked() => {
                &res.outcome.ghost.path
            }
            _ => &[],
        }
    }

    /// Use `opts` for teaching (the history file, a teacher's exercise folder, the trainee);
    /// with an exercise, start it (flown by the controller when `autopilot`).
    pub fn set_teaching(&mut self, opts: &TeachingOptions, autopilot: bool) -> bool {
        self.teaching.reconfigure(opts);
        for e in &self.teaching.curriculum.refused {
            eprintln!("warning: exercise refused: {e}");
        }
        match &opts.exercise {
            Some(id) => self.start_exercise(id, autopilot),
            None => true,
        }
    }

    /// Start exercise `id` for the trainee named in [`Teaching::trainee`]: its scenario in a new
    /// run, its mode; `autopilot`: the controller flies it (marked so in the history).
    /// Refused with a notice for an unknown exercise or without a trainee.
    pub fn start_exercise(&mut self, id: &str, autopilot: bool) -> bool {
        let Some(exercise) = self.teaching.curriculum.find(id).cloned() else {
            self.notice = Some(format!(
                "no exercise {id:?} (exercises: {})",
                self.teaching.curriculum.ids().join(", ")
            ));
            return false;
        };
        if self.teaching.trainee.trim().is_empty() {
            self.notice = Some("type the trainee's name first (Trainee panel)".into());
            return false;
        }
        if self.is_linked() {
            self.notice = Some("exercises run simulated: disconnect the rig first".into());
            return false;
        }
        self.teaching.picked = Some(id.to_string());
        // The reset in `replace_scenario` begins the attempt on the new run.
        self.teaching.exercise_run = Some((exercise.clone(), autopilot));
        self.replace_scenario(exercise.loaded.clone());
        self.set_authority(if autopilot {
            Authority::Automatic
        } else {
            exercise.spec.mode
        });
        self.teleop.autopilot = autopilot;
        true
    }

    /// Score the attempt whose run just ended, run its ghost, record both and open the card.
    pub(super) fn finish_attempt(&mut self) {
        let Some(a) = self.teaching.attempt.take() else {
            return;
        };
        if a.trial != self.next_run.trial || self.is_linked() {
            return;
        }
        let t0 = std::time::Instant::now();
        let Some(session) = self.live.session() else {
            return;
        };
        let views = self.live.views();
        let score = views.score.score(
            session.tip_position(),
            &session.metrics(),
            session.target_position(),
            a.exercise.spec.pass.error_mm,
            &views.reaction_times,
        );
        let outcome = crate::teaching::AttemptOutcome::of(
            &a.exercise,
            self.config.seed,
            a.trial,
            score,
            self.live.speed_profile(),
        );
        let scored_in_ms = t0.elapsed().as_secs_f64() * 1e3;
        let trainee = self.teaching.trainee.trim().to_string();
        let recording_dir = self.recording_dir().map(Path::to_path_buf);
        let recorded = match self.teaching.history() {
            Some(h) => h
                .record(&crate::teaching::NewAttempt {
                    trainee: &trainee,
                    exercise: &a.exercise,
                    started_unix: a.started_unix,
                    finished_unix: unix_now(),
                    seed: self.config.seed,
                    trial: a.trial,
                    autopilot: a.autopilot,
                    outcome: &outcome,
                    recording_dir: recording_dir.as_deref(),
                })
                .map_err(|e| e.to_string()),
            None => Err(self.teaching.history_error.clone().unwrap_or_default()),
        };
        let past = self
            .teaching
            .history()
            .and_then(|h| h.attempts(Some(&trainee)).ok())
            .unwrap_or_default()
            .into_iter()
            .filter(|r| r.exercise_id == a.exercise.spec.id)
            .collect();
        self.teaching.forget_trainees();
        self.teaching.result = Some(AttemptResult {
            exercise: a.exercise,
            trainee,
            outcome,
            trial: a.trial,
            autopilot: a.autopilot,
            recorded,
            past,
            scored_in_ms,
        });
        self.teaching.card_open = true;
    }
}
