//! What the app keeps of a run and plays back: the recording folder (the clinician's inputs,
//! the summary), the replays of a simulated and of a linked run, the live Rerun stream and the
//! screenshots.

pub mod linked_replay;
pub mod recording;
pub mod replay;
pub mod rerun_stream;
pub(super) mod screenshot;
