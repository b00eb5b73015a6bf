//! The app's teaching state, without any GUI type: the curriculum, the trainee, the history
//! (opened on first use), the attempt under way and the last attempt's result (its score, the
//! ghost's, the verdicts and the trainee's past attempts at the exercise). The model starts
//! and ends attempts; the Trainee panel and the result card read this.

use std::path::PathBuf;

use crate::teaching::{
    AttemptOutcome, AttemptRow, Curriculum, Exercise, History, default_db_path,
    default_exercise_dir,
};

/// Where the history and a teacher's exercises are, and what to start with
/// (`--db`, `--exercises`, `--trainee`, `--exercise`).
#[derive(Debug, Clone, Default)]
pub struct TeachingOptions {
    /// The trainee to start as.
    pub trainee: Option<String>,
    /// The exercise to start straight into.
    pub exercise: Option<String>,
    /// The history file (default: the per-user one).
    pub db: Option<PathBuf>,
    /// A teacher's exercise folder (default: the per-user one).
    pub exercises: Option<PathBuf>,
}

/// An attempt under way.
#[derive(Debug, Clone)]
pub struct ActiveAttempt {
    /// Its exercise.
    pub exercise: Exercise,
    /// The live run's number it is (a reset starts the attempt again on the next).
    pub trial: u64,
    /// When it started, Unix s.
    pub started_unix: u64,
    /// Flown by the controller (`--autopilot`), marked so in the history.
    pub autopilot: bool,
}

/// How the last attempt ended.
#[derive(Debug, Clone)]
pub struct AttemptResult {
    /// Its exercise.
    pub exercise: Exercise,
    /// The trainee it was recorded for.
    pub trainee: String,
    /// Its score, the ghost's, the verdicts.
    pub outcome: AttemptOutcome,
    /// The live run's number it was.
    pub trial: u64,
    /// Flown by the controller.
    pub autopilot: bool,
    /// Its id in the history, or why it could not be recorded.
    pub recorded: Result<i64, String>,
    /// The trainee's attempts at this exercise so far, oldest first (this one last).
    pub past: Vec<AttemptRow>,
    /// From the run's end to the score and the ghost ready, ms.
    pub scored_in_ms: f64,
}

/// The teaching state.
pub struct Teaching {
    /// The exercises to choose from.
    pub curriculum: Curriculum,
    /// The trainee's name (the panel's text field).
    pub trainee: String,
    /// The exercise picked in the panel.
    pub picked: Option<String>,
    db_path: PathBuf,
    history: Option<History>,
    /// Why the history could not be opened (shown by the panel; attempts still score).
    pub history_error: Option<String>,
    /// The attempt under way.
    pub attempt: Option<ActiveAttempt>,
    /// The exercise whose scenario the live run is, and whether the controller flies it: a
    /// reset (R) starts another attempt at it.
    pub exercise_run: Option<(Exercise, bool)>,
    /// The last attempt's result (the result card).
    pub result: Option<AttemptResult>,
    /// The result card is shown.
    pub card_open: bool,
    /// The trainees as last read, and when (the panel asks every frame).
    trainees: Option<(std::time::Instant, Vec<(String, u64)>)>,
    /// The folder the curriculum's own exercises were read from.
    exercise_dir: PathBuf,
}

/// How often the panel's list of trainees is read again.
const TRAINEES_REFRESH: std::time::Duration = std::time::Duration::from_secs(2);

impl Teaching {
    /// The teaching state for `opts`: the bundled exercises and the folder's; the history is
    /// opened when first needed.
    pub fn new(opts: &TeachingOptions) -> Self {
        let dir = opts.exercises.clone().unwrap_or_else(default_exercise_dir);
        let curriculum = Curriculum::with_folder(&dir);
        Self::with_curriculum(opts, dir, curriculum)
    }

    /// Make this state over for `opts`: as [`new`](Self::new), but the exercises already read
    /// are kept when the folder is the same one (the app reads them once at start).
    pub fn reconfigure(&mut self, opts: &TeachingOptions) {
        let dir = opts.exercises.clone().unwrap_or_else(default_exercise_dir);
        *self = if dir == self.exercise_dir {
            let curriculum = std::mem::take(&mut self.curriculum);
            Self::with_curriculum(opts, dir, curriculum)
        } else {
            Self::new(opts)
        };
    }

    fn with_curriculum(opts: &TeachingOptions, dir: PathBuf, curriculum: Curriculum) -> Self {
        Self {
            exercise_dir: dir,
            curriculum,
            trainee: opts.trainee.clone().unwrap_or_default(),
            picked: opts.exercise.clone(),
            db_path: opts.db.clone().unwrap_or_else(default_db_path),
            history: None,
            history_error: None,
            attempt: None,
            exercise_run: None,
            result: None,
            card_open: false,
            trainees: None,
        }
    }

    /// The history file.
    pub fn db_path(&self) -> &std::path::Path {
        &self.db_path
    }

    /// The history, opened on first use (`None` with the reason in `history_error`).
    pub fn history(&mut self) -> Option<&mut History> {
        if self.history.is_none() && self.history_error.is_none() {
            match History::open(&self.db_path) {
                Ok(h) => self.history = Some(h),
                Err(e) => self.history_error = Some(e.to_string()),
            }
        }
        self.history.as_mut()
    }

    /// The trainees in the history, by name (read again every 2 s, and after an attempt).
    pub fn trainees(&mut self) -> Vec<(String, u64)> {
        if let Some((at, list)) = &self.trainees
            && at.elapsed() < TRAINEES_REFRESH
        {
            return list.clone();
        }
        let list = self
            .history()
            .and_then(|h| h.trainees().ok())
            .unwrap_or_default();
        self.trainees = Some((std::time::Instant::now(), list.clone()));
        list
    }

    /// Read the trainees again at the next ask (an attempt was kept).
    pub fn forget_trainees(&mut self) {
        self.trainees = None;
    }
}
