//! `needlesteer headless` against the real Rerun CLI: streamed, saved and piped recordings,
//! and its faults. One test binary for all of it (each binary links the whole crate).

#[cfg(feature = "rerun-sink")]
#[path = "../support/rerun_cli.rs"]
mod rerun_cli;

mod faults;
mod rerun;
mod spawn;
