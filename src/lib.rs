//! needlesteer: image-guided steering of bevel-tip needles with the sliding-based switching
//! controller of Fallahi et al. (RA-L 2016).
//!
//! Units everywhere: lengths in mm, time in s, angles in rad, curvature in 1/mm, speeds in
//! mm/s, rotation speeds in rad/s.
//!
//! The core (`kinematics`, `tissue`, `sensing`, `control`, `design`, `session`, `scenario`,
//! `montecarlo`, `scene`) has no GUI, GPU or Rerun dependency; the renderer, the app and the
//! Rerun sink sit on top behind cargo features and only read the core's state.

#[cfg(feature = "gui")]
pub mod app;
pub mod bench;
pub mod cli;
pub mod control;
pub mod design;
pub mod events;
pub mod gray_jpeg;
pub mod kinematics;
pub mod link;
pub mod mechanics;
pub mod montecarlo;
pub mod palette;
pub mod process_memory;
#[cfg(feature = "render")]
pub mod render;
#[cfg(feature = "rerun-sink")]
pub mod rerun_sink;
pub mod scenario;
pub mod scene;
pub mod sensing;
pub mod session;
pub mod shutdown;
pub mod stats;
pub mod steering;
pub mod tissue;
