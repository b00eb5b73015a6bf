//! The clinical link: OpenIGTLink to a tracker and a needle robot (`docs/link.md`). The
//! controller side ([`crate::steering`]) runs here on what the link reports ([`LinkedRun`]);
//! [`rig`] is a simulated tracker and robot speaking the same protocol. Only std networking:
//! no UI, GPU or Rerun import.

pub mod client;
pub mod command;
pub mod connection;
pub mod frames;
pub mod igtl;
pub mod image_frame;
pub mod journal;
pub mod linked;
pub mod received_image;
pub mod rig;
mod snapshot;

pub use client::{
    ConnectionStatus, ImageSample, LinkClient, LinkInput, RobotReport, TargetSample, TrackerSample,
};
pub use command::NeedleCommand;
pub use connection::{BACKOFF_MAX, BACKOFF_START, Connection, ConnectionCounts, Incoming};
pub use frames::Frames;
pub use journal::{JOURNAL_FILE, LinkRecord};
pub use linked::{LinkedFinish, LinkedRun, LinkedStats};
pub use received_image::{JournalImage, ReceivedImage};
pub use snapshot::MeasuredView;
