//! `needlesteer trainee`: the curriculum, the history of attempts, its CSV export and a
//! trainee's HTML report (docs/teaching.md); `trainee attempt` has the controller fly
//! attempts (marked as such), for demos and tests.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use crate::teaching::{
    Curriculum, History, METRICS, NewAttempt, class_report_html, default_db_path,
    default_exercise_dir, report_html, run_autopilot_attempt,
};

/// Arguments of `trainee`.
#[derive(Debug, Args)]
pub struct TraineeArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: TraineeCommand,
}

/// Where the history and a teacher's exercises are.
#[derive(Debug, Clone, Args)]
pub struct Places {
    /// The history file (default $NEEDLESTEER_DB, else ~/.local/share/needlesteer/history.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// A folder of a teacher's exercise files (default $NEEDLESTEER_EXERCISES, else
    /// ~/.local/share/needlesteer/exercises).
    #[arg(long)]
    pub exercises: Option<PathBuf>,
}

impl Places {
    fn db(&self) -> PathBuf {
        self.db.clone().unwrap_or_else(default_db_path)
    }

    fn curriculum(&self) -> Curriculum {
        let dir = self.exercises.clone().unwrap_or_else(default_exercise_dir);
        let c = Curriculum::with_folder(&dir);
        for e in &c.refused {
            eprintln!("warning: exercise refused: {e}");
        }
        c
    }
}

/// `trainee` subcommands.
#[derive(Debug, Subcommand)]
pub enum TraineeCommand {
    /// The curriculum: every exercise in order, with its pass rule.
    Exercises {
        /// A JSON list of objects (id, title, order, mode, pass, text, hash, scenario).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        places: Places,
    },
    /// The trainees and their attempts.
    List {
        #[command(flatten)]
        places: Places,
    },
    /// Every attempt as CSV (one row per attempt, the trainee's and the ghost's metrics).
    Export {
        /// Write CSV (the only format).
        #[arg(long)]
        csv: bool,
        /// Write here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        places: Places,
    },
    /// One trainee's report, or with `--all` the teacher's page across trainees: a
    /// self-contained HTML page.
    #[command(group(clap::ArgGroup::new("who").required(true).args(["trainee", "all"])))]
    Report {
        /// The trainee.
        #[arg(long)]
        trainee: Option<String>,
        /// Every trainee: each one's state at each exercise, and each exercise's across the
        /// class (the trainees' own attempts; the controller's demos apart).
        #[arg(long)]
        all: bool,
        /// The page to write.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        places: Places,
    },
    /// Attempts flown by the controller (automatic, the scenario's speed), recorded as the
    /// autopilot's: for demos and tests.
    Attempt {
        /// The trainee the attempts are recorded for.
        #[arg(long)]
        trainee: String,
        /// The exercise's id.
        #[arg(long)]
        exercise: String,
        /// How many attempts (trials 0, 1, …).
        #[arg(long, default_value_t = 1)]
        repeat: u64,
        /// Master seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        places: Places,
    },
}

/// Run `trainee`.
pub fn trainee(args: TraineeArgs) -> Result<()> {
    match args.command {
        TraineeCommand::Exercises { json, places } => exercises(&places.curriculum(), json),
        TraineeCommand::List { places } => list(&places),
        TraineeCommand::Export { csv, out, places } => export(csv, out.as_deref(), &places),
        TraineeCommand::Report {
            trainee,
            all,
            out,
            places,
        } => report(trainee, all, &out, &places),
        TraineeCommand::Attempt {
            trainee,
            exercise,
            repeat,
            seed,
            places,
        } => attempt(&trainee, &exercise, repeat, seed, &places),
    }
}

/// `trainee list`: each trainee with the number of attempts.
fn list(places: &Places) -> Result<()> {
    let h = History::open(&places.db())?;
    let t = h.trainees()?;
    if t.is_empty() {
        println!("no trainees yet in {}", places.db().display());
    }
    for (name, n) in t {
        println!("{name:<24} {n} attempts");
    }
    Ok(())
}

/// `trainee export --csv`: every attempt, to `out` or standard output.
fn export(csv: bool, out: Option<&std::path::Path>, places: &Places) -> Result<()> {
    if !csv {
        bail!("say the format: `trainee export --csv` (the only one)");
    }
    let h = History::open(&places.db())?;
    let mut w: Box<dyn Write> = match out {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("cannot write {}", p.display()))?,
        )),
        None => Box::new(std::io::stdout().lock()),
    };
    export_csv(&h, &mut w)?;
    w.flush()?;
    Ok(())
}

/// `trainee report`: one trainee's page, or the class page (`all`, or no trainee), to `out`.
fn report(
    trainee: Option<String>,
    all: bool,
    out: &std::path::Path,
    places: &Places,
) -> Result<()> {
    let h = History::open(&places.db())?;
    let Some(trainee) = trainee.filter(|_| !all) else {
        let t0 = std::time::Instant::now();
        let attempts = h.attempts(None)?;
        let page = class_report_html(&attempts, &places.curriculum());
        std::fs::write(out, page).with_context(|| format!("cannot write {}", out.display()))?;
        let n = h.trainees()?.len();
        println!(
            "{}: {} attempts of {n} trainee{} in {:.0} ms",
            out.display(),
            attempts.len(),
            if n == 1 { "" } else { "s" },
            t0.elapsed().as_secs_f64() * 1e3
        );
        return Ok(());
    };
    if !h.has_trainee(&trainee)? {
        let names: Vec<String> = h.trainees()?.into_iter().map(|(n, _)| n).collect();
        bail!(
            "no trainee {trainee:?} in {} (trainees: {})",
            places.db().display(),
            if names.is_empty() {
                "none".into()
            } else {
                names.join(", ")
            }
        );
    }
    let t0 = std::time::Instant::now();
    let attempts = h.attempts(Some(&trainee))?;
    let page = report_html(&trainee, &attempts, &places.curriculum());
    std::fs::write(out, page).with_context(|| format!("cannot write {}", out.display()))?;
    println!(
        "{}: {} attempts of {trainee} ({} of them the controller's demos) in {:.0} ms",
        out.display(),
        attempts.len(),
        attempts.iter().filter(|a| a.autopilot).count(),
        t0.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}

/// `trainee attempt`: `repeat` demo attempts of `exercise` by the controller, recorded for
/// `trainee`.
fn attempt(trainee: &str, exercise: &str, repeat: u64, seed: u64, places: &Places) -> Result<()> {
    let c = places.curriculum();
    let Some(ex) = c.find(exercise) else {
        bail!(
            "no exercise {exercise:?} (exercises: {})",
            c.ids().join(", ")
        );
    };
    if trainee.trim().is_empty() {
        bail!("--trainee is empty: give a name");
    }
    let mut h = History::open(&places.db())?;
    for trial in 0..repeat {
        let started = crate::teaching::unix_now();
        let outcome = run_autopilot_attempt(ex, seed, trial);
        let id = h.record(&NewAttempt {
            trainee,
            exercise: ex,
            started_unix: started,
            finished_unix: crate::teaching::unix_now(),
            seed,
            trial,
            autopilot: true,
            outcome: &outcome,
            recording_dir: None,
        })?;
        println!(
            "attempt {id}: {} trial {trial}: |e| {:.3} mm, {} rotations, damage {:.0} mm², {} (ghost {:.3} mm)",
            ex.spec.id,
            outcome.score.error_mm.abs(),
            outcome.score.rotations,
            outcome.score.tissue_damage_mm2,
            if outcome.passed { "passed" } else { "failed" },
            outcome.ghost.score.error_mm.abs(),
        );
    }
    Ok(())
}

fn exercises(c: &Curriculum, json: bool) -> Result<()> {
    if json {
        let list: Vec<serde_json::Value> = c
            .exercises
            .iter()
            .map(|e| {
                serde_json::json!({
                    "id": e.spec.id,
                    "title": e.spec.title,
                    "order": e.spec.order,
                    "mode": e.spec.mode.name(),
                    "pass": e.pass_text(),
                    "pass_rule": e.spec.pass,
                    "text": e.spec.text,
                    "hash": e.hash,
                    "scenario": e.loaded.scenario.name,
                    "origin": e.origin,
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(());
    }
    for e in &c.exercises {
        println!(
            "{:>2}. {:<18} {:<10} {}\n    pass: {}",
            e.spec.order,
            e.spec.id,
            e.spec.mode.name(),
            e.spec.title,
            e.pass_text()
        );
    }
    Ok(())
}

fn export_csv(h: &History, w: &mut dyn Write) -> Result<()> {
    let mut header = vec![
        "attempt",
        "trainee",
        "exercise",
        "hash",
        "started_unix",
        "finished_unix",
        "seed",
        "trial",
        "mode",
        "autopilot",
        "passed",
        "ghost_passed",
    ]
    .into_iter()
    .map(String::from)
    .collect::<Vec<_>>();
    for m in METRICS {
        header.push(m.key.to_string());
    }
    for m in METRICS {
        header.push(format!("ghost_{}", m.key));
    }
    let mut out = csv::Writer::from_writer(w);
    out.write_record(&header)?;
    for a in h.attempts(None)? {
        let mut row = vec![
            a.id.to_string(),
            a.trainee.clone(),
            a.exercise_id.clone(),
            a.hash.clone(),
            a.started_unix.to_string(),
            a.finished_unix.to_string(),
            a.seed.to_string(),
            a.trial.to_string(),
            a.mode.clone(),
            a.autopilot.to_string(),
            a.passed.to_string(),
            a.ghost_passed.to_string(),
        ];
        for values in [&a.metrics, &a.ghost] {
            for m in METRICS {
                row.push(
                    values
                        .get(m.key)
                        .map_or(String::new(), |v| format!("{v:?}")),
                );
            }
        }
        out.write_record(&row)?;
    }
    out.flush()?;
    Ok(())
}
