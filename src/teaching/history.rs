//! The history of attempts that lasts: an SQLite file (rusqlite's bundled SQLite, no system
//! package) in the per-user data folder or at `--db FILE`. Tables `trainees`, `exercises` (one
//! row per exercise id and scenario hash, so a changed exercise is a new one), `attempts` and
//! `metrics` (one row per attempt, who — the trainee or the ghost — and metric). The schema is
//! versioned (`PRAGMA user_version`, migrations applied in order) and the file is marked as
//! needlesteer's (`PRAGMA application_id`). Write-ahead logging and a busy timeout let two app
//! instances write at once; an attempt is one transaction, so a killed app loses at most the
//! attempt in progress. A file that is not SQLite, or another program's database, is refused
//! with a clear error and never written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use rusqlite::{Connection, OpenFlags, OptionalExtension, params};

use super::{AttemptOutcome, Exercise};

/// `PRAGMA application_id` of a needlesteer history ("NSTH").
const APPLICATION_ID: i64 = 0x4E53_5448;

/// How long a writer waits for another's lock, s.
const BUSY_TIMEOUT: Duration = Duration::from_secs(10);

/// The schema, one migration per version (`user_version` = how many are applied).
const MIGRATIONS: &[&str] = &[
    // 1: the tables.
    "CREATE TABLE trainees (
        id INTEGER PRIMARY KEY,
        name TEXT NOT NULL UNIQUE,
        created_unix INTEGER NOT NULL
    );
    CREATE TABLE exercises (
        id INTEGER PRIMARY KEY,
        exercise_id TEXT NOT NULL,
        hash TEXT NOT NULL,
        title TEXT NOT NULL,
        pass TEXT NOT NULL,
        UNIQUE (exercise_id, hash)
    );
    CREATE TABLE attempts (
        id INTEGER PRIMARY KEY,
        trainee INTEGER NOT NULL REFERENCES trainees(id),
        exercise INTEGER NOT NULL REFERENCES exercises(id),
        started_unix INTEGER NOT NULL,
        finished_unix INTEGER NOT NULL,
        seed INTEGER NOT NULL,
        trial INTEGER NOT NULL,
        mode TEXT NOT NULL,
        autopilot INTEGER NOT NULL,
        passed INTEGER NOT NULL,
        ghost_passed INTEGER NOT NULL,
        session_dir TEXT
    );
    CREATE TABLE metrics (
        attempt INTEGER NOT NULL REFERENCES attempts(id),
        who TEXT NOT NULL CHECK (who IN ('trainee', 'ghost')),
        name TEXT NOT NULL,
        value REAL NOT NULL,
        PRIMARY KEY (attempt, who, name)
    );",
    // 2: a trainee's attempts by exercise, quickly (the progress plot, the report).
    "CREATE INDEX attempts_by_trainee ON attempts (trainee, exercise, finished_unix);",
];

/// Why the history could not be opened or written.
#[derive(Debug, thiserror::Error)]
pub enum HistoryError {
    /// The file is not an SQLite database (or is damaged): it is left as it is.
    #[error(
        "{path}: not a needlesteer history (not an SQLite database, or a damaged one: {reason}); \
         it was left untouched: move it away or pass another --db FILE"
    )]
    NotADatabase {
        /// The file.
        path: String,
        /// SQLite's words.
        reason: String,
    },
    /// Another program's SQLite database.
    #[error(
        "{path}: an SQLite database of another program (application id {found:#x}, tables: \
         {tables}); it was left untouched: pass another --db FILE"
    )]
    Foreign {
        /// The file.
        path: String,
        /// Its application id.
        found: i64,
        /// Its tables.
        tables: String,
    },
    /// Written by a newer needlesteer.
    #[error(
        "{path}: a history of schema version {found}, newer than this needlesteer knows ({known}); \
         it was left untouched: use the newer needlesteer"
    )]
    Newer {
        /// The file.
        path: String,
        /// Its version.
        found: i64,
        /// The newest this build knows.
        known: usize,
    },
    /// SQLite failed otherwise (disk full, permissions).
    #[error("{path}: {source}")]
    Sqlite {
        /// The file.
        path: String,
        /// The error.
        #[source]
        source: rusqlite::Error,
    },
    /// The folder could not be made.
    #[error("{path}: cannot create its folder: {reason}")]
    Folder {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}

/// `f` again while SQLite answers busy, for up to [`BUSY_TIMEOUT`]: for the statements whose
/// lock SQLite will not wait for (a read lock promoted while another holds the write lock).
fn retry_busy<T>(mut f: impl FnMut() -> rusqlite::Result<T>) -> rusqlite::Result<T> {
    let start = std::time::Instant::now();
    loop {
        match f() {
            Err(e)
                if e.sqlite_error_code() == Some(rusqlite::ErrorCode::DatabaseBusy)
                    && start.elapsed() < BUSY_TIMEOUT =>
            {
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            r => return r,
        }
    }
}

/// Turns SQLite's errors on the file at `path` into the history's.
fn sql_error(path: &str) -> impl Fn(rusqlite::Error) -> HistoryError + Copy + '_ {
    move |source| HistoryError::Sqlite {
        path: path.to_string(),
        source,
    }
}

/// The default history file: `$NEEDLESTEER_DB`, else `<data folder>/history.sqlite`.
pub fn default_db_path() -> PathBuf {
    std::env::var_os("NEEDLESTEER_DB")
        .map_or_else(|| super::data_dir().join("history.sqlite"), PathBuf::from)
}

/// One attempt to record.
pub struct NewAttempt<'a> {
    /// The trainee's name (added on first use).
    pub trainee: &'a str,
    /// The exercise.
    pub exercise: &'a Exercise,
    /// When it started and ended, Unix s.
    pub started_unix: u64,
    /// When it ended, Unix s.
    pub finished_unix: u64,
    /// Its master seed and trial (the ghost's draws).
    pub seed: u64,
    /// Its trial number.
    pub trial: u64,
    /// Flown by the controller (`--autopilot`), not by a trainee.
    pub autopilot: bool,
    /// Its score and the ghost's.
    pub outcome: &'a AttemptOutcome,
    /// Its recording folder, if it was recorded (the history's column `session_dir`, named so
    /// before recordings were).
    pub recording_dir: Option<&'a Path>,
}

/// One recorded attempt.
#[derive(Debug, Clone, PartialEq)]
pub struct AttemptRow {
    /// Its row id.
    pub id: i64,
    /// The trainee's name.
    pub trainee: String,
    /// The exercise's id.
    pub exercise_id: String,
    /// The exercise's title.
    pub title: String,
    /// The exercise's hash (a changed exercise has another).
    pub hash: String,
    /// When it started, Unix s.
    pub started_unix: u64,
    /// When it ended, Unix s.
    pub finished_unix: u64,
    /// Master seed.
    pub seed: u64,
    /// Trial.
    pub trial: u64,
    /// Who flipped.
    pub mode: String,
    /// Flown by the controller.
    pub autopilot: bool,
    /// Passed.
    pub passed: bool,
    /// The ghost passed.
    pub ghost_passed: bool,
    /// Its recording folder (the column `session_dir`).
    pub recording_dir: Option<String>,
    /// The trainee's metrics by key.
    pub metrics: BTreeMap<String, f64>,
    /// The ghost's metrics by key.
    pub ghost: BTreeMap<String, f64>,
}

/// An open history.
pub struct History {
    conn: Connection,
    path: String,
}

impl History {
    /// Open the history at `path`, creating it (and its folder) if there is none; a file that
    /// is not one is refused and left as it is.
    pub fn open(path: &Path) -> Result<Self, HistoryError> {
        let p = path.display().to_string();
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| HistoryError::Folder {
                path: p.clone(),
                reason: e.to_string(),
            })?;
        }
        let sql = |source| HistoryError::Sqlite {
            path: p.clone(),
            source,
        };
        let mut conn = Connection::open_with_flags(
            path,
            OpenFlags::SQLITE_OPEN_READ_WRITE
                | OpenFlags::SQLITE_OPEN_CREATE
                | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(sql)?;
        conn.busy_timeout(BUSY_TIMEOUT).map_err(sql)?;
        // What the file is, read in one read transaction: another process may be creating the
        // history this instant, and its tables must not be seen without the application id
        // its same transaction sets. Read before anything writes: a file that is not SQLite
        // fails here untouched.
        let read = conn.transaction().map_err(|e| HistoryError::NotADatabase {
            path: p.clone(),
            reason: e.to_string(),
        })?;
        let probe = read.query_row("PRAGMA application_id", [], |r| r.get::<_, i64>(0));
        let app_id = match probe {
            Ok(id) => id,
            Err(e) => {
                return Err(HistoryError::NotADatabase {
                    path: p,
                    reason: e.to_string(),
                });
            }
        };
        let tables: Vec<String> = {
            let mut st = read
                .prepare("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")
                .map_err(|e| HistoryError::NotADatabase {
                    path: p.clone(),
                    reason: e.to_string(),
                })?;
            st.query_map([], |r| r.get(0))
                .and_then(|rows| rows.collect())
                .map_err(|e| HistoryError::NotADatabase {
                    path: p.clone(),
                    reason: e.to_string(),
                })?
        };
        if app_id != APPLICATION_ID && (app_id != 0 || !tables.is_empty()) {
            return Err(HistoryError::Foreign {
                path: p,
                found: app_id,
                tables: if tables.is_empty() {
                    "none".into()
                } else {
                    tables.join(", ")
                },
            });
        }
        let version: i64 = read
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(sql)?;
        read.commit().map_err(sql)?;
        if version > MIGRATIONS.len() as i64 {
            return Err(HistoryError::Newer {
                path: p,
                found: version,
                known: MIGRATIONS.len(),
            });
        }
        // Switching to WAL promotes a read lock; while another process holds the write lock
        // (creating the history this instant) SQLite answers busy at once rather than wait,
        // as waiting could deadlock. So: wait here, as the busy timeout would.
        retry_busy(|| conn.query_row("PRAGMA journal_mode = WAL", [], |r| r.get::<_, String>(0)))
            .map_err(sql)?;
        conn.execute_batch("PRAGMA foreign_keys = ON; PRAGMA synchronous = NORMAL;")
            .map_err(sql)?;
        let mut h = Self { conn, path: p };
        h.migrate(version)?;
        Ok(h)
    }

    fn sql(&self) -> impl Fn(rusqlite::Error) -> HistoryError + '_ {
        sql_error(&self.path)
    }

    /// Apply the migrations past `from`, each in its own transaction with its version.
    fn migrate(&mut self, from: i64) -> Result<(), HistoryError> {
        for (i, m) in MIGRATIONS.iter().enumerate().skip(from.max(0) as usize) {
            let path = self.path.clone();
            let sql = sql_error(&path);
            let tx = self
                .conn
                .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
                .map_err(sql)?;
            // Another instance may have migrated meanwhile.
            let now: i64 = tx
                .query_row("PRAGMA user_version", [], |r| r.get(0))
                .map_err(sql)?;
            if now > i as i64 {
                continue;
            }
            tx.execute_batch(m).map_err(sql)?;
            tx.execute_batch(&format!(
                "PRAGMA user_version = {}; PRAGMA application_id = {APPLICATION_ID};",
                i + 1
            ))
            .map_err(sql)?;
            tx.commit().map_err(sql)?;
        }
        Ok(())
    }

    /// The schema version of the open file.
    pub fn schema_version(&self) -> Result<i64, HistoryError> {
        self.conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(self.sql())
    }

    /// Record one finished attempt (the trainee and the exercise added on first use), all in
    /// one transaction; returns its id.
    pub fn record(&mut self, a: &NewAttempt) -> Result<i64, HistoryError> {
        let path = self.path.clone();
        let sql = sql_error(&path);
        let tx = self
            .conn
            .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
            .map_err(sql)?;
        tx.execute(
            "INSERT OR IGNORE INTO trainees (name, created_unix) VALUES (?1, ?2)",
            params![a.trainee, a.finished_unix as i64],
        )
        .map_err(sql)?;
        let trainee: i64 = tx
            .query_row(
                "SELECT id FROM trainees WHERE name = ?1",
                params![a.trainee],
                |r| r.get(0),
            )
            .map_err(sql)?;
        let spec = &a.exercise.spec;
        tx.execute(
            "INSERT OR IGNORE INTO exercises (exercise_id, hash, title, pass) VALUES (?1, ?2, ?3, ?4)",
            params![spec.id, a.exercise.hash, spec.title, a.exercise.pass_text()],
        )
        .map_err(sql)?;
        let exercise: i64 = tx
            .query_row(
                "SELECT id FROM exercises WHERE exercise_id = ?1 AND hash = ?2",
                params![spec.id, a.exercise.hash],
                |r| r.get(0),
            )
            .map_err(sql)?;
        tx.execute(
            "INSERT INTO attempts (trainee, exercise, started_unix, finished_unix, seed, trial, \
             mode, autopilot, passed, ghost_passed, session_dir) \
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)",
            params![
                trainee,
                exercise,
                a.started_unix as i64,
                a.finished_unix as i64,
                a.seed as i64,
                a.trial as i64,
                spec.mode.name(),
                a.autopilot,
                a.outcome.passed,
                a.outcome.ghost_passed,
                a.recording_dir.map(|d| d.display().to_string()),
            ],
        )
        .map_err(sql)?;
        let id = tx.last_insert_rowid();
        {
            let mut st = tx
                .prepare("INSERT INTO metrics (attempt, who, name, value) VALUES (?1, ?2, ?3, ?4)")
                .map_err(sql)?;
            for (who, score) in [
                ("trainee", &a.outcome.score),
                ("ghost", &a.outcome.ghost.score),
            ] {
                for (name, value) in score.values() {
                    st.execute(params![id, who, name, value]).map_err(sql)?;
                }
            }
        }
        tx.commit().map_err(sql)?;
        Ok(id)
    }

    /// Every trainee with their number of attempts, by name.
    pub fn trainees(&self) -> Result<Vec<(String, u64)>, HistoryError> {
        let mut st = self
            .conn
            .prepare(
                "SELECT t.name, COUNT(a.id) FROM trainees t LEFT JOIN attempts a ON a.trainee = t.id \
                 GROUP BY t.id ORDER BY t.name",
            )
            .map_err(self.sql())?;
        st.query_map([], |r| Ok((r.get(0)?, r.get::<_, i64>(1)? as u64)))
            .and_then(|rows| rows.collect())
            .map_err(self.sql())
    }

    /// The attempts, oldest first: of `trainee` only, when given.
    pub fn attempts(&self, trainee: Option<&str>) -> Result<Vec<AttemptRow>, HistoryError> {
        let mut st = self
            .conn
            .prepare(
                "SELECT a.id, t.name, e.exercise_id, e.title, e.hash, a.started_unix, \
                 a.finished_unix, a.seed, a.trial, a.mode, a.autopilot, a.passed, \
                 a.ghost_passed, a.session_dir \
                 FROM attempts a JOIN trainees t ON t.id = a.trainee \
                 JOIN exercises e ON e.id = a.exercise \
                 WHERE ?1 IS NULL OR t.name = ?1 ORDER BY a.finished_unix, a.id",
            )
            .map_err(self.sql())?;
        let mut rows: Vec<AttemptRow> = st
            .query_map(params![trainee], |r| {
                Ok(AttemptRow {
                    id: r.get(0)?,
                    trainee: r.get(1)?,
                    exercise_id: r.get(2)?,
                    title: r.get(3)?,
                    hash: r.get(4)?,
                    started_unix: r.get::<_, i64>(5)? as u64,
                    finished_unix: r.get::<_, i64>(6)? as u64,
                    seed: r.get::<_, i64>(7)? as u64,
                    trial: r.get::<_, i64>(8)? as u64,
                    mode: r.get(9)?,
                    autopilot: r.get(10)?,
                    passed: r.get(11)?,
                    ghost_passed: r.get(12)?,
                    recording_dir: r.get(13)?,
                    metrics: BTreeMap::new(),
                    ghost: BTreeMap::new(),
                })
            })
            .and_then(|rows| rows.collect())
            .map_err(self.sql())?;
        let mut index: BTreeMap<i64, usize> = BTreeMap::new();
        for (i, r) in rows.iter().enumerate() {
            index.insert(r.id, i);
        }
        let mut st = self
            .conn
            .prepare(
                "SELECT m.attempt, m.who, m.name, m.value FROM metrics m \
                 JOIN attempts a ON a.id = m.attempt JOIN trainees t ON t.id = a.trainee \
                 WHERE ?1 IS NULL OR t.name = ?1",
            )
            .map_err(self.sql())?;
        let metrics = st
            .query_map(params![trainee], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, f64>(3)?,
                ))
            })
            .and_then(|rows| rows.collect::<Result<Vec<_>, _>>())
            .map_err(self.sql())?;
        for (attempt, who, name, value) in metrics {
            if let Some(&i) = index.get(&attempt) {
                let row = &mut rows[i];
                match who.as_str() {
                    "ghost" => row.ghost.insert(name, value),
                    _ => row.metrics.insert(name, value),
                };
            }
        }
        Ok(rows)
    }

    /// Whether the trainee `name` exists.
    pub fn has_trainee(&self, name: &str) -> Result<bool, HistoryError> {
        self.conn
            .query_row(
                "SELECT 1 FROM trainees WHERE name = ?1",
                params![name],
                |_| Ok(()),
            )
            .optional()
            .map(|r| r.is_some())
            .map_err(self.sql())
    }

    /// SQLite's own check of the file (`PRAGMA integrity_check`): "ok" when sound.
    pub fn integrity(&self) -> Result<String, HistoryError> {
        self.conn
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))
            .map_err(self.sql())
    }
}
