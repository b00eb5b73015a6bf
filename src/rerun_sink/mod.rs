//! Headless streaming of an insertion to a Rerun viewer (feature `rerun-sink`): connect to a
//! running viewer, spawn one, save an .rrd file or write the stream to standard output, all
//! from the same [`crate::scene::SceneSnapshot`] the GPU renderer draws. Sits on top of the
//! core and only reads its state. Units: mm, s, rad.

mod blueprint;
mod colors;
pub mod entities;
mod ghost_log;
mod image_log;
mod obstacle_log;
mod stream;
pub use image_log::DEFAULT_IMAGE_RATE;
mod pacing;
mod scene_log;
mod setup;
mod side_log;
mod stream_linked;
mod viewer_sink;

pub use crate::session::stepping::next_tick_time;
pub use blueprint::{LayoutHints, send_default_layout, send_layout};
pub use pacing::{MAX_SPEED_MM_S, Pacer, Pacing, SpeedProfile};
pub use scene_log::{SceneLogger, depth_um, event_depth};
pub use setup::{
    DEFAULT_CONNECT_URL, OpenSinks, SinkRequest, ViewerHandle, check_writable, open, preflight,
};
pub use stream::{
    APPLICATION_ID, FLUSH_TIMEOUT, StreamOutcome, StreamSpec, ViewerReport, stream_session,
};
pub use stream_linked::stream_linked;
pub use viewer_sink::{STALL_TIMEOUT, ViewerLoss, ViewerSink, ViewerStats};
