//! The journal of a linked run: what its controller side took in (tracker samples, robot
//! reports, the guard's evaluations with the robot connection's state, the clinician's
//! actions), what it sent, and the ultrasound frames as shown at the recording's image rate,
//! with each instant in nanoseconds since the run started. A
//! replayer ([`LinkedRun::replayer`](super::LinkedRun::replayer)) applies the records in order
//! and gives the same estimates, decisions, events and commands bit for bit: times are whole
//! nanoseconds, the numbers JSON round-trip exactly. One JSON object a line, gzip-compressed
//! when the file name ends in `.gz` (the app's `link.jsonl.gz`; `zcat` reads it).

use std::io::{BufRead, Write};

use serde::{Deserialize, Serialize};

use super::command::NeedleCommand;
use super::received_image::JournalImage;
use crate::scenario::Scenario;
use crate::shutdown::StopCause;
use crate::steering::{Authority, Resume};

/// File name of the journal in an app recording folder.
pub const JOURNAL_FILE: &str = "link.jsonl.gz";

/// One record of the journal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum LinkRecord {
    /// The run started; the wall clock then, s since 1970 (for latencies against the
    /// tracker's timestamps).
    Started {
        /// s since 1970.
        wall: f64,
        /// The scenario the run used, its `[link]` settings (the guard's limits) included.
        scenario: Box<Scenario>,
        /// How motion resumed after a latched alarm (the app: on a press; headless: after fresh
        /// data). With the scenario, all a replay needs.
        resume: Resume,
        /// Re-plans were answered off the control thread, each taken at its
        /// [`LinkRecord::PlanAnswered`] (false in journals written before: planned at once).
        #[serde(default)]
        plans_off_thread: bool,
    },
    /// A tracker sample as the controller side took it (for ultrasound frames: the shape fit's
    /// sample), in the insertion frame.
    Tracker {
        /// Arrival, ns since the start.
        at_ns: u64,
        /// Acquisition time from the header, s since 1970.
        acquired: Option<f64>,
        /// Tip position, mm.
        position: [f64; 3],
        /// Tip direction (unit).
        direction: Option<[f64; 3]>,
    },
    /// Where the tracker saw the target (`link.target_device`), in the insertion frame.
    Target {
        /// Arrival, ns since the start.
        at_ns: u64,
        /// Target position, mm.
        position: [f64; 3],
    },
    /// A robot state report.
    Robot {
        /// Arrival, ns since the start.
        at_ns: u64,
        /// Inserted length, mm.
        depth: f64,
        /// Roll modulo 2π, rad.
        roll_wrapped: f64,
    },
    /// The speed guard evaluated (and a command may have gone out).
    Guard {
        /// ns since the start.
        at_ns: u64,
        /// The speed asked for, mm/s.
        requested: f64,
        /// Whether the robot's connection was up.
        robot_connected: bool,
        /// Whether it answered a tracker sample (a command then always goes out).
        answers: bool,
    },
    /// The clinician pressed again (clears a latched alarm once the data is fresh).
    Release {
        /// ns since the start.
        at_ns: u64,
    },
    /// The clinician asked for a flip.
    Flip {
        /// ns since the start.
        at_ns: u64,
    },
    /// Who flips changed.
    Authority {
        /// ns since the start.
        at_ns: u64,
        /// The new authority.
        authority: Authority,
    },
    /// Speed 0 was sent three times (the end of a run, a disconnect).
    StopMotion {
        /// ns since the start.
        at_ns: u64,
    },
    /// Stopped from outside.
    Halt {
        /// ns since the start.
        at_ns: u64,
        /// Why.
        cause: StopCause,
    },
    /// An ultrasound frame as shown (for the replay's picture only: the tracker sample the
    /// frame gave is its own record). Kept at the recording's image rate, not every frame.
    Image {
        /// Arrival, ns since the start.
        at_ns: u64,
        /// The frame, its pixels a JPEG.
        image: Box<JournalImage>,
    },
    /// The planner's thread answered re-plan `id` and the controller side took the answer (a
    /// replay plans the same request then, on its own thread).
    PlanAnswered {
        /// ns since the start.
        at_ns: u64,
        /// The request's id ([`crate::planning::PlanRequest::id`]).
        id: u64,
    },
    /// A command went out (an output: a replay checks its own against these).
    Sent {
        /// ns since the start.
        at_ns: u64,
        /// The command.
        command: NeedleCommand,
    },
}

impl LinkRecord {
    /// The record's instant, ns since the start (None for [`LinkRecord::Started`]).
    pub fn at_ns(&self) -> Option<u64> {
        match *self {
            LinkRecord::Started { .. } => None,
            LinkRecord::Tracker { at_ns, .. }
            | LinkRecord::Target { at_ns, .. }
            | LinkRecord::Robot { at_ns, .. }
            | LinkRecord::Guard { at_ns, .. }
            | LinkRecord::Release { at_ns }
            | LinkRecord::Flip { at_ns }
            | LinkRecord::Authority { at_ns, .. }
            | LinkRecord::StopMotion { at_ns }
            | LinkRecord::Halt { at_ns, .. }
            | LinkRecord::Image { at_ns, .. }
            | LinkRecord::PlanAnswered { at_ns, .. }
            | LinkRecord::Sent { at_ns, .. } => Some(at_ns),
        }
    }

    /// The record's instant, s since the start (0 for [`LinkRecord::Started`]).
    pub fn time(&self) -> f64 {
        self.at_ns().map_or(0.0, |ns| ns as f64 * 1e-9)
    }
}

/// Write records as JSON lines.
pub fn write_records(out: &mut impl Write, records: &[LinkRecord]) -> std::io::Result<()> {
    for r in records {
        serde_json::to_writer(&mut *out, r)?;
        out.write_all(b"\n")?;
    }
    Ok(())
}

/// Read a journal file, plain or gzip-compressed (found by its first bytes).
pub fn read_journal(path: &std::path::Path) -> Result<Vec<LinkRecord>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let named = |e: String| format!("{}: {e}", path.display());
    if bytes.starts_with(&[0x1f, 0x8b]) {
        read_records(std::io::BufReader::new(flate2::read::GzDecoder::new(
            bytes.as_slice(),
        )))
        .map_err(named)
    } else {
        read_records(bytes.as_slice()).map_err(named)
    }
}

/// Read a journal; a last line cut short by a crash (or a compressed stream cut short) ends
/// it, any other bad line is an error naming its number.
pub fn read_records(input: impl BufRead) -> Result<Vec<LinkRecord>, String> {
    let mut lines: Vec<String> = Vec::new();
    for line in input.lines() {
        match line {
            Ok(l) => lines.push(l),
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => break,
            Err(e) => return Err(format!("cannot read the journal: {e}")),
        }
    }
    let mut out = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str(line) {
            Ok(r) => out.push(r),
            Err(_) if i + 1 == lines.len() => break,
            Err(e) => return Err(format!("line {}: not a journal record: {e}", i + 1)),
        }
    }
    Ok(out)
}

/// Where a live run's journal goes: kept in memory for the owner to drain, or written to a file
/// as it grows (buffered, flushed every [`FLUSH_EVERY`] and when the run ends).
pub(crate) enum JournalSink {
    /// In memory.
    Memory(Vec<LinkRecord>),
    /// To a file.
    File {
        /// The buffered (and, for a `.gz` name, compressed) file.
        out: Box<dyn Write + Send>,
        /// The last flush.
        flushed: std::time::Instant,
        /// The first write error, after which nothing more is written.
        error: Option<String>,
    },
}

/// Longest time journal lines stay in memory before they are written out.
pub const FLUSH_EVERY: std::time::Duration = std::time::Duration::from_millis(500);

impl JournalSink {
    /// Append one record.
    pub(crate) fn push(&mut self, r: LinkRecord) {
        match self {
            JournalSink::Memory(v) => v.push(r),
            JournalSink::File {
                out,
                flushed,
                error,
            } => {
                if error.is_some() {
                    return;
                }
                let written = serde_json::to_writer(&mut *out, &r)
                    .map_err(std::io::Error::from)
                    .and_then(|()| out.write_all(b"\n"));
                let written = written.and_then(|()| {
                    if flushed.elapsed() >= FLUSH_EVERY {
                        *flushed = std::time::Instant::now();
                        out.flush()
                    } else {
                        Ok(())
                    }
                });
                if let Err(e) = written {
                    *error = Some(format!("the link journal stopped: {e}"));
                }
            }
        }
    }

    /// Write out what is buffered.
    pub(crate) fn flush(&mut self) {
        if let JournalSink::File { out, error, .. } = self
            && error.is_none()
            && let Err(e) = out.flush()
        {
            *error = Some(format!("the link journal stopped: {e}"));
        }
    }

    /// Why the journal stopped being written, if it did.
    pub(crate) fn error(&self) -> Option<&str> {
        match self {
            JournalSink::Memory(_) => None,
            JournalSink::File { error, .. } => error.as_deref(),
        }
    }
}

/// Open `path` for a journal: gzip-compressed when its name ends in `.gz`.
pub(crate) fn create_journal_file(
    path: &std::path::Path,
) -> std::io::Result<Box<dyn Write + Send>> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    Ok(if path.extension().is_some_and(|e| e == "gz") {
        Box::new(flate2::write::GzEncoder::new(
            file,
            flate2::Compression::default(),
        ))
    } else {
        Box::new(file)
    })
}
