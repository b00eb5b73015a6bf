//! The experiment bench: the paper's Table II as Monte Carlo next to the paper's own numbers,
//! every controller on the same trials, parameter sweeps with their error/rotation trade-off,
//! and (feature `figures`) Fig. 5-like PNG figures. Core code: no GUI, GPU or Rerun import.
//! Units everywhere: mm, s, rad.

pub mod accuracy;
pub mod compare;
#[cfg(feature = "figures")]
pub mod figures;
pub mod grid3d;
pub mod latency;
pub mod obstacles;
pub mod output;
pub mod paper;
pub mod param;
pub mod report;
pub mod sets;
pub mod stats;
pub mod sweep;
pub mod table;
pub mod traces;
pub mod tracker_stats;
pub mod trends;

pub use compare::{BudgetPolicy, CompareResult, Variant};
pub use paper::{PaperRow, TABLE_II, paper_row};
pub use report::{BenchReport, SetResult};
pub use sets::{BenchSet, paper_sets, physics_sets, run_sets};
pub use stats::BatchStats;
pub use sweep::{Axis, Grid, SweepResult};
