//! Replaying a recorded recording folder: the scenario copy, seed and the clinician's inputs
//! rebuild the session exactly; a time slider seeks by re-running from the start (a whole
//! insertion takes milliseconds), so the scene, plots and guidance follow the slider.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::scenario::{LoadedScenario, Scenario};
use crate::scene::SceneStatic;

use crate::app::record::linked_replay::LinkedPlayback;
use crate::app::record::recording::{ClinicianInput, RecordingMeta, RecordingSummary};
use crate::app::run::clinician_run::ClinicianRun;
use crate::app::run::simulated_run::SimulatedRun;

/// A recorded session opened for replay.
pub struct Replay {
    /// The folder.
    pub dir: PathBuf,
    /// The scenario as recorded.
    pub loaded: LoadedScenario,
    /// Its static scene.
    pub scene: SceneStatic,
    /// Seed and trial.
    pub meta: RecordingMeta,
    /// The recorded inputs.
    pub inputs: Vec<ClinicianInput>,
    /// The recorded summary, if the run was closed.
    pub summary: Option<RecordingSummary>,
    /// Simulated duration of the recording, s.
    pub duration: f64,
    /// The replayed run at the slider's time.
    pub run: ReplayedRun,
    /// An exercise attempt's ghost (the controller on the same draws at the recorded speeds),
    /// drawn up to the slider's instant; empty for other recordings.
    pub ghost: Vec<crate::scene::PathPoint>,
    applied: usize,
}

/// What a recording replays.
pub enum ReplayedRun {
    /// A simulated session, rebuilt from the scenario, the seed and the clinician's inputs.
    Simulated(Box<SimulatedRun>),
    /// A linked run's journal, replayed through the controller side.
    Linked(Box<LinkedPlayback>),
}

impl Replay {
    /// Open a recording folder.
    pub fn open(dir: &Path) -> Result<Self> {
        let read = |name: &str| -> Result<String> {
            let p = dir.join(name);
            fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))
        };
        let source = read("scenario.toml")?;
        let file = dir.join("scenario.toml").display().to_string();
        let scenario = Scenario::from_toml(&source, &file)?;
        let meta: RecordingMeta = serde_json::from_str(&read("meta.json")?).with_context(|| {
            format!(
                "{}: not a session meta file",
                dir.join("meta.json").display()
            )
        })?;
        let text = read("inputs.csv")?;
        let mut inputs = Vec::new();
        for (i, line) in text.lines().enumerate().skip(1) {
            if line.trim().is_empty() {
                continue;
            }
            // A kill can cut the last line short: stop there.
            match ClinicianInput::from_csv(line) {
                Some(input) => inputs.push(input),
                None if i + 1 == text.lines().count() => break,
                None => anyhow::bail!(
                    "{}: line {}: cannot parse {line:?}",
                    dir.join("inputs.csv").display(),
                    i + 1
                ),
            }
        }
        let summary = read("summary.json")
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let duration: f64 = inputs
            .iter()
            .map(|i| {
                if let ClinicianInput::Step { dt, .. } = i {
                    dt.max(0.0)
                } else {
                    0.0
                }
            })
            .sum();
        let journal = dir.join(crate::link::JOURNAL_FILE);
        let (run, duration) = if journal.exists() {
            let linked = LinkedPlayback::open(&journal)?;
            let duration = linked.duration;
            (ReplayedRun::Linked(Box::new(linked)), duration)
        } else {
            let session = SimulatedRun::new(&scenario, meta.seed, meta.trial);
            (ReplayedRun::Simulated(Box::new(session)), duration)
        };
        let scene = SceneStatic::from_scenario(&scenario);
        let ghost = match (&run, &meta.exercise) {
            (ReplayedRun::Simulated(_), Some(_)) => {
                let mut profile = Vec::new();
                for i in &inputs {
                    if let ClinicianInput::Step { dt, speed } = i {
                        crate::teaching::push_step(&mut profile, *dt, *speed);
                    }
                }
                crate::teaching::ghost(&scenario, meta.seed, meta.trial, &profile, 1.0).path
            }
            _ => Vec::new(),
        };
        let loaded = LoadedScenario {
            scenario,
            source,
            origin: file,
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            loaded,
            scene,
            meta,
            inputs,
            summary,
            duration,
            run,
            ghost,
            applied: 0,
        })
    }

    /// The replayed run, behind the interface the views read.
    pub fn shown(&self) -> &dyn ClinicianRun {
        match &self.run {
            ReplayedRun::Simulated(s) => s.as_ref(),
            ReplayedRun::Linked(l) => l.as_ref(),
        }
    }

    /// A linked run's journal replay, if this is one.
    pub fn linked(&self) -> Option<&LinkedPlayback> {
        match &self.run {
            ReplayedRun::Linked(l) => Some(l.as_ref()),
            ReplayedRun::Simulated(_) => None,
        }
    }

    /// Replayed time, s (simulated; for a linked run, since the run started).
    pub fn time(&self) -> f64 {
        self.shown().time()
    }

    /// Move to time `t` (s): forward by applying inputs (a linked run: journal records),
    /// backward by re-running. Not a call of `insertion::drive`: what moves the run is the
    /// clinician's recorded inputs (steps, presses, flips, authority, edits of the world), not a
    /// pace of steps.
    pub fn seek(&mut self, t: f64) {
        let session = match &mut self.run {
            ReplayedRun::Linked(linked) => return linked.seek(t),
            ReplayedRun::Simulated(session) => session,
        };
        if t < session.session.time() {
            **session = SimulatedRun::new(&self.loaded.scenario, self.meta.seed, self.meta.trial);
            self.applied = 0;
        }
        while let Some(&input) = self.inputs.get(self.applied) {
            if let ClinicianInput::Step { dt, .. } = input
                && session.session.time() + dt > t + 1e-9
            {
                break;
            }
            session.apply(input, None);
            self.applied += 1;
        }
    }

    /// Replay everything.
    pub fn seek_end(&mut self) {
        self.seek(f64::INFINITY);
    }
}
