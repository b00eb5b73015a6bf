//! Recording a session as it happens: a recording folder with the scenario copy
//! (`scenario.toml`), `meta.json`, the ticks (`ticks.csv`), the events (`events.jsonl`), the
//! clinician's inputs (`inputs.csv`, enough to replay the run exactly) and, at the end,
//! `summary.json`. Files are flushed at least every `FLUSH_PERIOD`, so a crash loses at most
//! that much. Units: mm, s, rad.
//!
//! The recording grows with what happened, not with how long the app stays open: while the
//! needle rests (no insertion, no rotation), `ticks.csv` keeps one tick per
//! [`REST_TICK_EVERY`](crate::events::rest_thinning::REST_TICK_EVERY)
//! plus the first and the last of the rest, and consecutive resting steps are one
//! `inputs.csv` row (merged only where the merged step reproduces the session bit for bit).

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::events::rest_thinning::RestThinner;
use crate::events::{Event, Observer, Tick};
use crate::session::TrialMetrics;
use crate::steering::Authority;

/// Longest time written data may stay in memory (wall clock).
pub const FLUSH_PERIOD: Duration = Duration::from_millis(500);

/// Header of `ticks.csv`.
pub const TICKS_HEADER: &str = "time_s,x_mm,y_mm,z_mm,theta_rad,roll_rad,bevel,rotating,speed_mm_s,error_mm,sensed,measured_mm,surface_mm,flips,tip_roll_rad,target_x_mm,target_y_mm";

/// One clinician input, applied to the session in order; replaying them reproduces the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ClinicianInput {
    /// `session.step(dt, speed)`: dt in s, speed in mm/s.
    Step {
        /// s.
        dt: f64,
        /// mm/s.
        speed: f64,
    },
    /// `session.clinician_flip()`.
    Flip,
    /// `session.set_authority(..)`.
    Authority(Authority),
    /// A teaching edit of the world (`session.on_world_edited(..)`): the target or an
    /// obstacle moved with the mouse.
    Edit(crate::scenario::WorldEdit),
}

impl ClinicianInput {
    /// One `inputs.csv` row (`kind,a,b`, an edit's up to five numbers; f64 written
    /// round-trip exact).
    pub fn to_csv(&self) -> String {
        match self {
            ClinicianInput::Step { dt, speed } => format!("step,{dt:?},{speed:?}"),
            ClinicianInput::Flip => "flip,,".to_string(),
            ClinicianInput::Authority(a) => format!("authority,{},", authority_name(*a)),
            ClinicianInput::Edit(e) => e.to_fields(),
        }
    }

    /// Parse one `inputs.csv` row.
    pub fn from_csv(line: &str) -> Option<Self> {
        let mut f = line.trim_end().split(',');
        match f.next()? {
            "step" => Some(ClinicianInput::Step {
                dt: f.next()?.parse().ok()?,
                speed: f.next()?.parse().ok()?,
            }),
            "flip" => Some(ClinicianInput::Flip),
            "authority" => parse_authority(f.next()?).map(ClinicianInput::Authority),
            kind => crate::scenario::WorldEdit::from_fields(kind, f).map(ClinicianInput::Edit),
        }
    }
}

/// The kebab-case name of a controller mode.
pub fn authority_name(a: Authority) -> &'static str {
    a.name()
}

/// Parse a controller mode name.
pub fn parse_authority(s: &str) -> Option<Authority> {
    match s {
        "automatic" => Some(Authority::Automatic),
        "advisory" => Some(Authority::Advisory),
        "manual" => Some(Authority::Manual),
        _ => None,
    }
}

/// `meta.json`: what is needed to rebuild the session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordingMeta {
    /// Where the scenario came from (file path or `bundled:NAME`).
    pub origin: String,
    /// Master seed, trial index of the random draws.
    pub seed: u64,
    /// Trial index.
    pub trial: u64,
    /// Wall-clock start, seconds since the Unix epoch.
    pub started_unix_s: u64,
    /// needlesteer version.
    pub version: String,
    /// The exercise this run was an attempt at (teaching), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exercise: Option<String>,
}

/// `summary.json`, written when the run ends (or the app closes it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordingSummary {
    /// True when the tip reached the target depth.
    pub finished: bool,
    /// The run's metrics.
    pub metrics: TrialMetrics,
    /// Reaction times to advised flips (advisory mode), s.
    pub reaction_times_s: Vec<f64>,
}

/// An app-level line of `events.jsonl` beside the session's events.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
enum AppEvent<'a> {
    ClinicianFlip {
        time: f64,
        depth: f64,
        reaction_s: Option<f64>,
    },
    ModeChanged {
        time: f64,
        mode: &'a str,
    },
}

/// Writes one recording folder as the run goes.
pub struct RecordingWriter {
    dir: PathBuf,
    ticks: BufWriter<File>,
    events: BufWriter<File>,
    inputs: BufWriter<File>,
    last_flush: Instant,
    error: Option<String>,
    closed: bool,
    /// Resting steps not yet written, merged into one.
    rest: Option<RestRun>,
    /// Thins the ticks of a needle at rest.
    thinner: RestThinner,
}

/// Consecutive zero-speed steps from `start` to `stop` (s), replayed as one step of `dt`.
#[derive(Debug, Clone, Copy)]
struct RestRun {
    start: f64,
    stop: f64,
    dt: f64,
}

/// UTC `YYYY-MM-DDTHH-MM-SS` of a Unix time.
fn utc_stamp(unix: u64) -> String {
    let [y, m, d, hh, mm, ss] = crate::wall_clock::civil_utc(unix);
    format!("{y:04}-{m:02}-{d:02}T{hh:02}-{mm:02}-{ss:02}")
}

fn slug(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    s.split('-')
        .filter(|p| !p.is_empty())
        .take(6)
        .collect::<Vec<_>>()
        .join("-")
}

impl RecordingWriter {
    /// Create a new recording folder under `root` and write the scenario copy and meta.
    pub fn create(
        root: &Path,
        scenario_name: &str,
        scenario_source: &str,
        meta: &RecordingMeta,
    ) -> Result<Self> {
        fs::create_dir_all(root)
            .with_context(|| format!("cannot create the recordings folder {}", root.display()))?;
        let base = format!("{}-{}", utc_stamp(meta.started_unix_s), slug(scenario_name));
        let mut dir = root.join(&base);
        let mut n = 2;
        while dir.exists() {
            dir = root.join(format!("{base}-{n}"));
            n += 1;
        }
        fs::create_dir(&dir)
            .with_context(|| format!("cannot create the recording folder {}", dir.display()))?;
        let open = |name: &str| -> Result<BufWriter<File>> {
            let p = dir.join(name);
            Ok(BufWriter::new(File::create(&p).with_context(|| {
                format!("cannot write {}", p.display())
            })?))
        };
        fs::write(dir.join("scenario.toml"), scenario_source)
            .with_context(|| format!("cannot write {}", dir.join("scenario.toml").display()))?;
        fs::write(dir.join("meta.json"), serde_json::to_string_pretty(meta)?)
            .with_context(|| format!("cannot write {}", dir.join("meta.json").display()))?;
        let mut ticks = open("ticks.csv")?;
        writeln!(ticks, "{TICKS_HEADER}")?;
        let events = open("events.jsonl")?;
        let mut inputs = open("inputs.csv")?;
        writeln!(inputs, "kind,a,b,c,d,e")?;
        Ok(Self {
            dir,
            ticks,
            events,
            inputs,
            last_flush: Instant::now(),
            error: None,
            closed: false,
            rest: None,
            thinner: RestThinner::new(),
        })
    }

    /// The recording folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The first write error, if any (recording stops at the first error; the app keeps running).
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    fn guard(&mut self, r: std::io::Result<()>) {
        if let Err(e) = r
            && self.error.is_none()
        {
            self.error = Some(format!("recording to {} failed: {e}", self.dir.display()));
        }
    }

    /// Record one clinician input.
    pub fn input(&mut self, input: &ClinicianInput) {
        if self.error.is_some() || self.closed {
            return;
        }
        self.write_rest();
        let r = writeln!(self.inputs, "{}", input.to_csv());
        self.guard(r);
    }

    /// Record `session.step(dt, speed)` taken at simulated time `start` (s). Zero-speed steps
    /// that follow each other are merged while `start + merged dt` is exactly the step's stop
    /// time, which is all a resting session's evolution depends on.
    pub fn step(&mut self, start: f64, dt: f64, speed: f64) {
        if self.error.is_some() || self.closed {
            return;
        }
        let stop = start + dt.max(0.0);
        if speed == 0.0 && dt > 0.0 {
            if let Some(run) = self.rest.as_mut()
                && run.stop == start
            {
                let merged = stop - run.start;
                if run.start + merged == stop {
                    run.stop = stop;
                    run.dt = merged;
                    return;
                }
            }
            self.write_rest();
            self.rest = Some(RestRun { start, stop, dt });
            return;
        }
        self.input(&ClinicianInput::Step { dt, speed });
    }

    fn write_rest(&mut self) {
        if let Some(run) = self.rest.take() {
            let row = ClinicianInput::Step {
                dt: run.dt,
                speed: 0.0,
            };
            let r = writeln!(self.inputs, "{}", row.to_csv());
            self.guard(r);
        }
    }

    /// Record a clinician flip (with the reaction time to the advice, s).
    pub fn clinician_flip(&mut self, time: f64, depth: f64, reaction_s: Option<f64>) {
        self.app_event(&AppEvent::ClinicianFlip {
            time,
            depth,
            reaction_s,
        });
    }

    /// Record a change of controller mode.
    pub fn mode_changed(&mut self, time: f64, mode: Authority) {
        self.app_event(&AppEvent::ModeChanged {
            time,
            mode: authority_name(mode),
        });
    }

    fn app_event(&mut self, e: &AppEvent<'_>) {
        if self.error.is_some() || self.closed {
            return;
        }
        let r = serde_json::to_string(e)
            .map_err(std::io::Error::other)
            .and_then(|l| writeln!(self.events, "{l}"));
        self.guard(r);
    }

    /// Flush if `FLUSH_PERIOD` has passed since the last flush (call once per frame).
    pub fn maybe_flush(&mut self) {
        if self.last_flush.elapsed() >= FLUSH_PERIOD {
            self.flush();
        }
    }

    /// Flush all files now (a resting run so far is written as one step).
    pub fn flush(&mut self) {
        self.last_flush = Instant::now();
        if self.error.is_some() {
            return;
        }
        if !self.closed {
            self.write_rest();
        }
        let r = self
            .ticks
            .flush()
            .and(self.events.flush())
            .and(self.inputs.flush());
        self.guard(r);
    }

    /// Write `summary.json` and flush; later writes are ignored.
    pub fn finish(&mut self, summary: &RecordingSummary) {
        if self.closed {
            return;
        }
        if let Some(t) = self.thinner.finish() {
            self.write_tick(&t);
        }
        self.flush();
        self.closed = true;
        if self.error.is_some() {
            return;
        }
        let r = serde_json::to_string_pretty(summary)
            .map_err(std::io::Error::other)
            .and_then(|t| fs::write(self.dir.join("summary.json"), t));
        self.guard(r);
    }

    /// True once `finish` ran.
    pub fn is_closed(&self) -> bool {
        self.closed
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:?}"))
}

impl RecordingWriter {
    fn write_tick(&mut self, t: &Tick) {
        let r = writeln!(
            self.ticks,
            "{:?},{:?},{:?},{:?},{:?},{:?},{},{},{:?},{},{},{},{},{},{},{},{}",
            t.time,
            t.position.x,
            t.position.y,
            t.position.z,
            t.theta,
            t.roll,
            t.bevel,
            u8::from(t.rotating),
            t.speed,
            opt(t.error),
            u8::from(t.sensed),
            opt(t.measured),
            opt(t.surface),
            t.flips,
            // Empty when the tip turns with the base (no torsion): the common case costs nothing.
            opt(t.tip_roll.filter(|&r| r != t.roll)),
            opt(t.target.map(|p| p.x)),
            opt(t.target.map(|p| p.y))
        );
        self.guard(r);
    }
}

impl Observer for RecordingWriter {
    fn on_tick(&mut self, t: &Tick) {
        if self.error.is_some() || self.closed {
            return;
        }
        let kept = self.thinner.admit(t);
        for k in kept.iter() {
            self.write_tick(k);
        }
    }

    fn on_event(&mut self, event: &Event) {
        if self.error.is_some() || self.closed {
            return;
        }
        let r = serde_json::to_string(event)
            .map_err(std::io::Error::other)
            .and_then(|l| writeln!(self.events, "{l}"));
        self.guard(r);
    }
}

impl Drop for RecordingWriter {
    fn drop(&mut self) {
        self.flush();
    }
}

/// Seconds since the Unix epoch now.
pub fn unix_now() -> u64 {
    crate::wall_clock::unix_now()
}

/// The default recordings folder: `$NEEDLESTEER_RECORDINGS` (or `$NEEDLESTEER_SESSIONS`, its
/// name before), else `$XDG_DATA_HOME/needlesteer/sessions`, else
/// `~/.local/share/needlesteer/sessions`, else `./sessions`. The folder on disk keeps its name
/// from before recordings were called so, where earlier recordings are.
pub fn default_recordings_dir() -> PathBuf {
    for var in ["NEEDLESTEER_RECORDINGS", "NEEDLESTEER_SESSIONS"] {
        if let Some(d) = std::env::var_os(var) {
            return PathBuf::from(d);
        }
    }
    if let Some(d) = std::env::var_os("XDG_DATA_HOME") {
        return PathBuf::from(d).join("needlesteer/sessions");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".local/share/needlesteer/sessions");
    }
    PathBuf::from("sessions")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamp_known_dates() {
        assert_eq!(utc_stamp(0), "1970-01-01T00-00-00");
        assert_eq!(utc_stamp(1_700_000_000), "2023-11-14T22-13-20");
    }

    #[test]
    fn inputs_round_trip_exactly() {
        for i in [
            ClinicianInput::Step {
                dt: 0.016_666_666_666_666_666,
                speed: 2.0,
            },
            ClinicianInput::Flip,
            ClinicianInput::Authority(Authority::Advisory),
            ClinicianInput::Edit(crate::scenario::WorldEdit::MoveObstacle {
                index: 2,
                to: [0.1, -0.25, 61.0],
            }),
        ] {
            assert_eq!(ClinicianInput::from_csv(&i.to_csv()), Some(i));
        }
        assert_eq!(ClinicianInput::from_csv("bogus,1,2"), None);
    }
}
