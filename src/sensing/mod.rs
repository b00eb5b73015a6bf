//! Sensing: the ultrasound tracker's readings and the estimators that turn them into the
//! deflection and its derivatives the controller uses (mm, s).

mod depthfit;
mod estimator;
mod gaussian;
pub mod image;
mod polyfit;
pub mod rng;
mod tracker;

pub use depthfit::{DepthFitValue, DepthPolyfit};
pub use estimator::{CaptureTruth, Estimate, Estimator, EstimatorOutput};
pub use gaussian::{GaussianTracker, Reading};
pub use polyfit::{FitValue, MAX_DEGREE, TimePolyfit};
pub use tracker::{LateralNoise, Tracker};
