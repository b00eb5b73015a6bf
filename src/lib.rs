//! needlesteer: image-guided steering of bevel-tip needles with the sliding-based switching
//! controller of Fallahi et al. (RA-L 2016).
//!
//! Units everywhere: lengths in mm, time in s, angles in rad, curvature in 1/mm, speeds in
//! mm/s, rotation speeds in rad/s.
//!
//! # The crate in layers
//!
//! Each layer uses only its own and the layers above it, and no two modules import each other
//! (both checked by `tests/core/architecture.rs`; the map with the data flow is `docs/architecture.md`).
//!
//! 1. **Inputs and utilities**: [`scenario`] (the TOML a run is made of, validated),
//!    [`palette`], [`shutdown`] (signals and panics as one stop request), [`process_memory`],
//!    [`gray_jpeg`], [`wall_clock`] (Unix seconds and their UTC date, for recordings and the
//!    teaching history).
//! 2. **Models**: [`kinematics`] (the needle tip's exact arcs), [`tissue`] (layers and their
//!    curvature), [`mechanics`] (the physics beyond the kinematic model), [`sensing`] (the
//!    trackers and the estimators), [`control`] (the flip controllers), [`design`] (eq. 11, 20
//!    and 21: the gains and s_s), [`planning`] (obstacles, exact arcs, the planner and why it
//!    refuses).
//! 3. **The event vocabulary**: [`events`] ([`events::Tick`], [`events::Event`],
//!    [`events::Observer`], [`events::Alarm`]), spoken by every insertion and heard by every
//!    sink; [`trial_metrics`] (what one insertion measured, whoever moved the needle) and
//!    [`stats`] (the metrics of many, under one set of names; the one percentile and median).
//! 4. **The controller side**: [`steering`] (estimate → decision → flip, the budget, the
//!    clinician's authority, the speed guard), whoever moves the needle.
//! 5. **What is shown**: [`scene`] (the renderer-agnostic snapshot every view reads).
//! 6. **Who moves the needle**: [`plant`] (the simulated world, once: needle, tissue,
//!    actuator), [`session`] (that plant with a tracker and the controller side on simulated
//!    time; its Monte Carlo lanes), [`link`] (the controller side on OpenIGTLink, on
//!    the wall clock, its journal and replay, and `rig`, the simulated tracker and robot), and
//!    [`insertion`], the one interface a front end drives either through.
//! 7. **Runs of many trials**: [`montecarlo`], [`bench`](mod@bench) (the paper's experiments
//!    and beyond), and [`teaching`] (exercises, scores, the ghost and the history of attempts).
//! 8. **Front ends**, behind cargo features: `render` (wgpu + WGSL), `rerun_sink` (the Rerun
//!    stream), `app` (the clinician's egui app), and [`cli`] (the command line over all of
//!    them).
//!
//! Layers 1–7 have no GUI, GPU or Rerun dependency.

#[cfg(feature = "gui")]
pub mod app;
pub mod bench;
pub mod cli;
pub mod control;
pub mod design;
pub mod events;
pub mod gray_jpeg;
pub mod insertion;
pub mod kinematics;
pub mod link;
pub mod mechanics;
pub mod montecarlo;
pub mod palette;
pub mod planning;
pub mod plant;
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
pub mod teaching;
pub mod tissue;
pub mod trial_metrics;
pub mod wall_clock;
