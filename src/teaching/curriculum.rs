//! The curriculum: the bundled exercises (`assets/exercises/`, in order of difficulty) and any a
//! teacher adds as TOML files in a folder the app reads (`--exercises DIR`, default
//! `$NEEDLESTEER_EXERCISES`, else `<data folder>/exercises`).

use std::path::{Path, PathBuf};

use super::exercise::{Exercise, ExerciseError};

/// `(file name, TOML text)` of every bundled exercise.
pub const BUNDLED: &[(&str, &str)] = &[
    (
        "01-first-insertion.toml",
        include_str!("../../assets/exercises/01-first-insertion.toml"),
    ),
    (
        "02-off-centre.toml",
        include_str!("../../assets/exercises/02-off-centre.toml"),
    ),
    (
        "03-own-speed.toml",
        include_str!("../../assets/exercises/03-own-speed.toml"),
    ),
    (
        "04-advisory.toml",
        include_str!("../../assets/exercises/04-advisory.toml"),
    ),
    (
        "05-manual.toml",
        include_str!("../../assets/exercises/05-manual.toml"),
    ),
    (
        "06-noisy-tracker.toml",
        include_str!("../../assets/exercises/06-noisy-tracker.toml"),
    ),
    (
        "07-layers.toml",
        include_str!("../../assets/exercises/07-layers.toml"),
    ),
    (
        "08-off-plane.toml",
        include_str!("../../assets/exercises/08-off-plane.toml"),
    ),
    (
        "09-obstacles.toml",
        include_str!("../../assets/exercises/09-obstacles.toml"),
    ),
    (
        "10-moving-target.toml",
        include_str!("../../assets/exercises/10-moving-target.toml"),
    ),
];

/// The per-user data folder: `$XDG_DATA_HOME/needlesteer`, else `~/.local/share/needlesteer`,
/// else `./needlesteer-data`.
pub fn data_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("XDG_DATA_HOME") {
        return PathBuf::from(d).join("needlesteer");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".local/share/needlesteer");
    }
    PathBuf::from("needlesteer-data")
}

/// The folder of a teacher's exercises: `$NEEDLESTEER_EXERCISES`, else `<data folder>/exercises`.
pub fn default_exercise_dir() -> PathBuf {
    std::env::var_os("NEEDLESTEER_EXERCISES")
        .map_or_else(|| data_dir().join("exercises"), PathBuf::from)
}

/// The exercises a trainee can choose from, in curriculum order, and the files that failed to
/// load (each error names its file, key and range).
#[derive(Debug, Clone, Default)]
pub struct Curriculum {
    /// Bundled first, then the folder's; ordered by `order`, then id.
    pub exercises: Vec<Exercise>,
    /// The folder's files that were refused.
    pub refused: Vec<ExerciseError>,
}

impl Curriculum {
    /// The bundled exercises only.
    pub fn bundled() -> Self {
        let mut c = Self::default();
        for (name, text) in BUNDLED {
            match Exercise::from_toml(text, &format!("bundled:{name}"), None) {
                Ok(e) => c.exercises.push(e),
                Err(e) => c.refused.push(e),
            }
        }
        c.sort();
        c
    }

    /// The bundled exercises and those of `dir` (a missing folder adds none). An exercise of
    /// the folder with a bundled one's id is refused, so an id names one exercise.
    pub fn with_folder(dir: &Path) -> Self {
        let mut c = Self::bundled();
        let Ok(entries) = std::fs::read_dir(dir) else {
            return c;
        };
        let mut files: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for f in files {
            match Exercise::load_path(&f) {
                Ok(e) if c.find(&e.spec.id).is_some() => c.refused.push(ExerciseError {
                    file: f.display().to_string(),
                    message: format!(
                        "`exercise.id` = {:?} is taken already (ids must be unique)",
                        e.spec.id
                    ),
                }),
                Ok(e) => c.exercises.push(e),
                Err(e) => c.refused.push(e),
            }
        }
        c.sort();
        c
    }

    fn sort(&mut self) {
        self.exercises
            .sort_by(|a, b| (a.spec.order, &a.spec.id).cmp(&(b.spec.order, &b.spec.id)));
    }

    /// The exercise with `id`.
    pub fn find(&self, id: &str) -> Option<&Exercise> {
        self.exercises.iter().find(|e| e.spec.id == id)
    }

    /// Every id, for messages.
    pub fn ids(&self) -> Vec<&str> {
        self.exercises.iter().map(|e| e.spec.id.as_str()).collect()
    }
}
