//! `needlesteer rig`: the simulated tracker and robot server (`docs/link.md`).

mod plant;
mod server;

pub use plant::RigPlant;
pub use server::{Rig, RigOptions, RigSummary};
