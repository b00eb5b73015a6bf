//! The offscreen renderer on real scenarios and the `render` subcommand. One test binary for
//! all of it (each binary links the whole crate).

mod cli;
mod image;
mod scene;
