//! The app: its state model without a window, the real UI under `egui_kittest`, the binary
//! under Xvfb, and "Stream to Rerun" against the real Rerun CLI. One test binary for all of it
//! (each binary links the whole crate).

#[cfg(feature = "gui")]
#[path = "../support/rerun_cli.rs"]
mod rerun_cli;

mod e2e;
mod model;
mod rerun;
mod ui;
