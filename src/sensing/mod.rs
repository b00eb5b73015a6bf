//! Sensing: the ultrasound tracker's readings and the estimators that turn them into the
//! deflection and its derivatives the controller uses (mm, s).

mod depthfit;
mod estimator;
pub mod image;
mod polyfit;
pub mod rng;
mod tracker;
mod ultrasound;

pub use depthfit::{DepthFitValue, DepthPolyfit};
pub use estimator::{CaptureTruth, Estimate, Estimator, EstimatorOutput};
pub use polyfit::{FitValue, MAX_DEGREE, TimePolyfit};
pub use tracker::Tracker;
pub use ultrasound::{Reading, Ultrasound};
