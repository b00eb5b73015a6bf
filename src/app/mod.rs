//! The clinician's app (feature `gui`): eframe + the GPU scene renderer. The clinician commands
//! the insertion speed; the controller decides and performs the 180° bevel flips (automatic),
//! asks for confirmation (advisory) or only advises (manual). Units: mm, s, rad.
//!
//! The state lives in [`model::AppModel`] (no GUI types, driven directly by the tests); the
//! GUI (`gui`, `panels`, `viewport`) only reads it and feeds it one [`model::OperatorControls`] per
//! frame. The session runs on simulated time advanced by each frame's wall-clock time: it
//! never waits for a frame.

pub mod design_check;
pub mod gamepad;
pub mod gui;
pub mod model;
mod panels;
pub mod record;
pub mod run;
pub mod teaching;
pub mod tradeoff;
mod view;

pub use gui::{AppOptions, open_window};
