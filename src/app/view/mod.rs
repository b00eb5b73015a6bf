//! The 3D view: the viewport with its overlay and toolbar, the mouse's edits of the world in
//! it, and the frame-time measurement.

pub mod perf;
pub(super) mod viewport;
pub(super) mod world_drag;
