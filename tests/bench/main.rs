//! The bench: the metrics of a run, sweeps, the outputs end to end and the paper's trends.
//! One test binary for all of it (each binary links the whole crate).

mod accuracy;
mod grid3d;
mod obstacles;
mod outputs;
mod stats;
mod sweep;
mod trends;
