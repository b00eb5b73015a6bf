//! The app's top-level flags: `needlesteer [--scenario FILE] [--autopilot] [--exit-after S]
//! [--screenshot PNG] [--fps-report] ...` opens the interactive app (feature `gui`).

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};

/// Controller mode at start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    /// The controller flips.
    Automatic,
    /// The controller shows FLIP; the clinician confirms with F.
    Advisory,
    /// The clinician flips; the advice is shown.
    Manual,
}

/// A long-session soak (with `--time-scale 100`, 24 h of session time take 14.4 min).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Soak {
    /// Autopilot insertions one after another, a reset between them.
    Insertions,
    /// The app left open, the needle at rest.
    Idle,
}

/// Flags of the interactive app (used when no subcommand is given).
#[derive(Debug, Clone, Args)]
pub struct AppArgs {
    /// Scenario file or bundled name.
    #[arg(long, default_value = "paper-set1")]
    pub scenario: String,
    /// Start with the autopilot on (the scenario's speed schedule).
    #[arg(long)]
    pub autopilot: bool,
    /// Controller mode at start.
    #[arg(long, value_enum, default_value = "automatic")]
    pub mode: Mode,
    /// Close the app after this many wall-clock seconds (0 < S ≤ 86400).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub exit_after: Option<f64>,
    /// Save a PNG of the whole window just before exit (needs --exit-after or a window close).
    #[arg(long, value_name = "PNG")]
    pub screenshot: Option<PathBuf>,
    /// Print frame statistics at exit: frames, presented fps, work p50/p95 (ms).
    #[arg(long)]
    pub fps_report: bool,
    /// Turn the 3D view's camera every frame, as a user orbiting it (with --fps-report: the
    /// frame cost while the view moves).
    #[arg(long)]
    pub orbit_camera: bool,
    /// Soak test: repeat autopilot insertions, or idle; implies --fps-report, which then also
    /// prints resident memory and frame work every wall-clock minute (docs/app.md).
    #[arg(long, value_enum, value_name = "KIND")]
    pub soak: Option<Soak>,
    /// Folder for the recordings (default $NEEDLESTEER_RECORDINGS or
    /// ~/.local/share/needlesteer/sessions; `--sessions-dir` and $NEEDLESTEER_SESSIONS, their
    /// names before, still work).
    #[arg(long, value_name = "DIR", alias = "sessions-dir")]
    pub recordings_dir: Option<PathBuf>,
    /// Do not record the session.
    #[arg(long)]
    pub no_record: bool,
    /// Open a recorded recording folder (simulated or linked) for replay at start, the time
    /// slider at its end.
    #[arg(long, value_name = "DIR")]
    pub replay: Option<PathBuf>,
    /// Simulated seconds per wall-clock second (0 < X ≤ 100; 1 = real time).
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "X",
        allow_negative_numbers = true
    )]
    pub time_scale: f64,
    /// Master seed of the trial's random draws.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Window size in logical pixels, WxH (e.g. 1280x800).
    #[arg(long, default_value = "1280x800")]
    pub size: String,
    /// Link the app to a tracker and a robot (--tracker igtl://HOST:PORT …; docs/link.md).
    #[command(flatten)]
    pub link: super::LinkArgs,
    /// Train as this trainee (teaching; docs/teaching.md).
    #[arg(long, value_name = "NAME")]
    pub trainee: Option<String>,
    /// Start straight into this exercise (needs --trainee; with --autopilot the controller
    /// flies it, and the attempt is marked so).
    #[arg(long, value_name = "ID", requires = "trainee")]
    pub exercise: Option<String>,
    /// The teaching history file (default $NEEDLESTEER_DB, else
    /// ~/.local/share/needlesteer/history.sqlite).
    #[arg(long, value_name = "FILE")]
    pub db: Option<PathBuf>,
    /// A folder of a teacher's exercise files (default $NEEDLESTEER_EXERCISES, else
    /// ~/.local/share/needlesteer/exercises).
    #[arg(long, value_name = "DIR")]
    pub exercises: Option<PathBuf>,
}

/// Parse `WxH`.
#[cfg(feature = "gui")]
pub fn parse_size(s: &str) -> Result<[f32; 2]> {
    let err =
        || anyhow::anyhow!("--size {s:?}: expected WxH with 320 ≤ W, H ≤ 8192, e.g. 1280x800");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(err)?;
    let (w, h): (f32, f32) = (
        w.trim().parse().map_err(|_| err())?,
        h.trim().parse().map_err(|_| err())?,
    );
    anyhow::ensure!(
        (320.0..=8192.0).contains(&w) && (320.0..=8192.0).contains(&h),
        err()
    );
    Ok([w, h])
}

/// Open the app.
#[cfg(feature = "gui")]
pub fn open_app(args: AppArgs) -> Result<()> {
    use crate::steering::Authority;
    if let Some(s) = args.exit_after {
        anyhow::ensure!(
            s.is_finite() && s > 0.0 && s <= 86_400.0,
            "--exit-after {s}: allowed range (0, 86400] s"
        );
    }
    // Linked at start: the scenario's [link] table with the flags applied, checked here.
    let link = if args.link.tracker.is_some() {
        let mut sc = crate::scenario::load(&args.scenario)?.scenario;
        args.link.apply(&mut sc)?;
        Some(sc.link)
    } else {
        None
    };
    args.link.inject_faults()?;
    let opts = crate::app::AppOptions {
        scenario: args.scenario,
        autopilot: args.autopilot || args.soak == Some(Soak::Insertions),
        repeat_insertions: args.soak == Some(Soak::Insertions),
        authority: match args.mode {
            Mode::Automatic => Authority::Automatic,
            Mode::Advisory => Authority::Advisory,
            Mode::Manual => Authority::Manual,
        },
        exit_after: args.exit_after,
        screenshot: args.screenshot,
        fps_report: args.fps_report || args.soak.is_some(),
        orbit_camera: args.orbit_camera,
        recordings_dir: if args.no_record {
            None
        } else {
            Some(
                args.recordings_dir
                    .unwrap_or_else(crate::app::record::recording::default_recordings_dir),
            )
        },
        time_scale: args.time_scale,
        seed: args.seed,
        size: parse_size(&args.size)?,
        link,
        replay: args.replay,
        teaching: crate::app::teaching::TeachingOptions {
            trainee: args.trainee,
            exercise: args.exercise,
            db: args.db,
            exercises: args.exercises,
        },
    };
    if let Err(e) = crate::shutdown::install() {
        eprintln!("warning: {e}; Ctrl-C will leave a linked robot to its dead-man");
    }
    crate::app::open_window(opts)?;
    match crate::shutdown::requested() {
        Some(cause) if cause != crate::shutdown::StopCause::WindowClosed => {
            Err(super::interrupt::Stopped { cause }.into())
        }
        _ => Ok(()),
    }
}

/// Without the `gui` feature there is no app: print the help.
#[cfg(not(feature = "gui"))]
pub fn open_app(_args: AppArgs) -> Result<()> {
    use clap::CommandFactory;
    let _ = super::Cli::command().print_help();
    eprintln!("\n(this build has no interactive app: rebuild with the `gui` feature)");
    Ok(())
}
