//! Needle-tip kinematics: the paper's planar unicycle and Webster's spatial bevel-tip model,
//! both integrated in closed form between events (mm, s, rad).

mod arc;
mod planar;
mod spatial;

pub use arc::{ArcStep, arc_displacement, arc_length_to_depth_gain, planar_arc_length_to_depth};
pub use planar::PlanarTip;
pub use spatial::{SpatialTip, twist_exponential};
