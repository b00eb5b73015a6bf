//! The app: its state model without a window, the real UI under `egui_kittest`, the binary
//! under Xvfb, and "Stream to Rerun" against the real Rerun CLI. One test binary for all of it
//! (each binary links the whole crate).

#[path = "../support/process.rs"]
mod process;
#[cfg(feature = "gui")]
#[path = "../support/rerun_cli.rs"]
mod rerun_cli;

mod e2e;
mod model;
mod rerun;
mod ui;

/// The teaching scenario cut to a short linked insertion: 40 mm at 5 mm/s with a strongly
/// curving needle, so flips come within seconds of wall-clock time.
pub fn short_linked_scenario() -> needlesteer::scenario::LoadedScenario {
    let mut loaded = needlesteer::scenario::load("teaching").expect("bundled scenario");
    let sc = &mut loaded.scenario;
    sc.insertion.depth = 40.0;
    sc.insertion.speed = 5.0;
    sc.needle.curvature = 0.006;
    sc.controller.holdoff = 1.0;
    loaded
}
