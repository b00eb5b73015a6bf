//! Errors of the renderer (no adapter, bad sizes, device failures, files).

use thiserror::Error;

/// What can go wrong when rendering offscreen.
#[derive(Debug, Error)]
pub enum RenderError {
    /// No hardware or software adapter was found.
    #[error(
        "no GPU or software (CPU) graphics adapter found ({detail}); for software rendering install \
         a Vulkan driver, e.g. `sudo apt-get install mesa-vulkan-drivers libvulkan1` (lavapipe)"
    )]
    NoAdapter {
        /// What was tried.
        detail: String,
    },
    /// A zero-sized target was asked for.
    #[error(
        "render target size {width}x{height} is invalid: width and height must be at least 1 px"
    )]
    ZeroSize {
        /// Requested width, px.
        width: u32,
        /// Requested height, px.
        height: u32,
    },
    /// A size larger than the device allows.
    #[error(
        "render target size {width}x{height} is too large: at most {max} px per side on this adapter"
    )]
    TooLarge {
        /// Requested width, px.
        width: u32,
        /// Requested height, px.
        height: u32,
        /// The adapter's maximum texture side, px.
        max: u32,
    },
    /// The device could not be created or failed.
    #[error("graphics device error: {0}")]
    Device(String),
    /// Reading or writing a file failed. The cause is part of the message and not chained as
    /// a source, so `{:#}` (anyhow's chain) does not print it twice.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        cause: std::io::Error,
    },
    /// Encoding the PNG failed.
    #[error("{path}: could not encode PNG: {message}")]
    Png {
        /// The file.
        path: String,
        /// The cause.
        message: String,
    },
}
