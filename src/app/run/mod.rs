//! The runs the clinician drives: the one interface ([`clinician_run::ClinicianRun`]), the
//! simulated run in process, the live run over the link with its worker thread, and what the
//! views draw from a run's ticks and events (the path, the live plots, the reaction times).

pub mod clinician_run;
pub mod link_worker;
pub mod linked_live;
pub mod live_plots;
pub mod run_views;
pub mod simulated_run;
