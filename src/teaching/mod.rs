//! Teaching: a curriculum of exercises ([`Curriculum`]), the score of an attempt
//! ([`Score`], kept by [`ScoreKeeper`]), the controller's ghost on the same draws
//! ([`ghost()`]), and the history of attempts that lasts ([`History`], SQLite). No UI here: the
//! app's Trainee panel and the `trainee` command sit on top (`docs/teaching.md`).

mod attempt;
mod class_report;
mod curriculum;
mod exercise;
mod ghost;
mod history;
mod report;
mod score;

pub use attempt::{AttemptOutcome, push_step, run_autopilot_attempt};
pub use class_report::class_report_html;
pub use curriculum::{BUNDLED, Curriculum, data_dir, default_exercise_dir};
pub use exercise::{Exercise, ExerciseError, ExerciseSpec, PassRule};
pub use ghost::{GhostRun, INTERACTIVE_MAX_TIME, ghost, interactive};
pub use history::{AttemptRow, History, HistoryError, NewAttempt, default_db_path};
pub use report::report_html;
pub use score::{METRICS, MetricInfo, Score, ScoreKeeper};

pub use crate::wall_clock::unix_now;
