//! The command line: `needlesteer [SUBCOMMAND]`. With no subcommand it opens the interactive
//! app (feature `gui`; the app's flags are top-level flags).

mod app_cmd;
mod bench_cmd;
mod design_cmd;
#[cfg(feature = "rerun-sink")]
mod headless;
#[cfg(feature = "rerun-sink")]
mod headless_args;
#[cfg(feature = "rerun-sink")]
mod headless_linked;
mod interrupt;
mod link_args;
mod plan_cmd;
mod progress;
#[cfg(feature = "render")]
mod render_cmd;
mod replay_cmd;
mod rig_cmd;
mod scenarios_cmd;
mod simulate;
mod sweep_cmd;
mod trainee_cmd;
mod trial_args;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub use link_args::LinkArgs;
pub use progress::progress_bar;

/// needlesteer: image-guided steering of bevel-tip needles (mm, s, rad).
#[derive(Debug, Parser)]
#[command(name = "needlesteer", version, about, long_about = None, args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// What to do; without a subcommand the interactive app opens.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// The app's flags (used when no subcommand is given).
    #[command(flatten)]
    pub app: app_cmd::AppArgs,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run Monte Carlo trials of a scenario and print a summary.
    Simulate(simulate::SimulateArgs),
    /// Check b, c, s_s against eq. 11, 20, 21 and suggest values.
    Design(design_cmd::DesignArgs),
    /// The path the planner finds around a scenario's obstacles (docs/planning.md).
    Plan(plan_cmd::PlanArgs),
    /// List the bundled scenarios (or print one).
    Scenarios(scenarios_cmd::ScenariosArgs),
    /// Experiment bench: Table II as Monte Carlo next to the paper, or every controller compared.
    Bench(bench_cmd::BenchArgs),
    /// Sweep scenario parameters: error/rotation trade-off, Pareto front, heat maps.
    Sweep(sweep_cmd::SweepArgs),
    /// Stream one insertion to a Rerun viewer (--connect, --spawn) or recording (--save, --stdout).
    #[cfg(feature = "rerun-sink")]
    Headless(Box<headless_args::HeadlessArgs>),
    /// Draw the scene offscreen to a PNG (software Vulkan works), or benchmark the renderer.
    #[cfg(feature = "render")]
    Render(render_cmd::RenderArgs),
    /// Serve a simulated tracker and needle robot over OpenIGTLink (docs/link.md).
    Rig(rig_cmd::RigArgs),
    /// Replay a link journal through the controller side and check it against the live run.
    Replay(replay_cmd::ReplayArgs),
    /// Teaching: the curriculum, trainees' attempts, their export and report (docs/teaching.md).
    Trainee(trainee_cmd::TraineeArgs),
}

/// Parse the command line and run; errors are printed and turned into a non-zero exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Simulate(args)) => simulate::simulate(args),
        Some(Command::Design(args)) => design_cmd::run(args),
        Some(Command::Plan(args)) => plan_cmd::plan(args),
        Some(Command::Scenarios(args)) => scenarios_cmd::scenarios(args),
        Some(Command::Trainee(args)) => trainee_cmd::trainee(args),
        Some(Command::Bench(args)) => bench_cmd::bench(args),
        Some(Command::Sweep(args)) => sweep_cmd::sweep(args),
        #[cfg(feature = "rerun-sink")]
        Some(Command::Headless(args)) => headless::headless(*args),
        #[cfg(feature = "render")]
        Some(Command::Render(args)) => render_cmd::render(args),
        Some(Command::Rig(args)) => rig_cmd::serve_rig(args),
        Some(Command::Replay(args)) => replay_cmd::replay(args),
        None => app_cmd::open_app(cli.app),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<interrupt::Interrupted>() => {
            eprintln!("{e}");
            ExitCode::from(130)
        }
        Err(e) if e.is::<interrupt::Unfinished>() => {
            eprintln!("error: {e}");
            e.downcast_ref::<interrupt::Unfinished>()
                .map_or(ExitCode::from(interrupt::TIMED_OUT), |u| {
                    ExitCode::from(u.code)
                })
        }
        Err(e) if e.is::<interrupt::Stopped>() => {
            eprintln!("{e}");
            e.downcast_ref::<interrupt::Stopped>()
                .map_or(ExitCode::from(130), |s| ExitCode::from(s.cause.exit_code()))
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
