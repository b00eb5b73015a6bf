//! `[ultrasound]`: the synthetic transverse B-mode probe and its image tracker (used when
//! `sensing.kind = "image"`). Lengths in mm.

use serde::{Deserialize, Serialize};

/// How the probe images, where it sits and how the tracker reads its images. Lengths in mm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UltrasoundSpec {
    /// Pixel size, mm.
    pub pixel: f64,
    /// Image width (lateral, x), pixels.
    pub width: u32,
    /// Image height (axial, away from the probe), pixels.
    pub height: u32,
    /// Axial distance from the probe face to the needle axis (y = 0), mm.
    pub standoff: f64,
    /// Lateral PSF width (Gaussian σ), mm.
    pub psf_lateral: f64,
    /// Axial PSF width (Gaussian σ), mm.
    pub psf_axial: f64,
    /// Round-trip attenuation, dB per mm of axial depth.
    pub attenuation_db_per_mm: f64,
    /// Needle echo over the mean tissue echo (linear amplitude ratio).
    pub needle_echo: f64,
    /// Spacing of the reverberation echoes behind the needle, mm.
    pub reverberation_spacing: f64,
    /// Amplitude ratio of each reverberation echo to the one before.
    pub reverberation_decay: f64,
    /// Displayed dynamic range of the log-compressed image, dB.
    pub dynamic_range_db: f64,
    /// The image plane sits this far behind the estimated tip depth, mm.
    pub plane_offset: f64,
    /// Fastest the probe stage moves, mm/s.
    pub stage_speed: f64,
    /// A detection needs its peak this many times the local tissue echo.
    pub detection_threshold: f64,
    /// Half size of the window the tracker reads around its prediction, mm (the whole image
    /// while it has none).
    pub search_radius: f64,
    /// Depth span of the detections the shape fit uses, mm.
    pub fit_span: f64,
    /// Polynomial degree of the shape fits x(z), y(z).
    pub fit_degree: usize,
    /// RANSAC iterations per fit.
    pub ransac_iterations: u32,
    /// RANSAC inlier distance, mm.
    pub ransac_threshold: f64,
}

impl Default for UltrasoundSpec {
    fn default() -> Self {
        Self {
            pixel: 0.1,
            width: 256,
            height: 256,
            standoff: 15.0,
            psf_lateral: 0.25,
            psf_axial: 0.12,
            attenuation_db_per_mm: 0.5,
            needle_echo: 20.0,
            reverberation_spacing: 0.9,
            reverberation_decay: 0.45,
            dynamic_range_db: 50.0,
            plane_offset: 5.0,
            stage_speed: 10.0,
            detection_threshold: 6.0,
            search_radius: 1.5,
            fit_span: 30.0,
            fit_degree: 2,
            ransac_iterations: 25,
            ransac_threshold: 0.25,
        }
    }
}

impl UltrasoundSpec {
    /// The lateral coordinate x (mm) of the centre of pixel column `c`.
    pub fn x_of(&self, c: f64) -> f64 {
        (c + 0.5 - 0.5 * self.width as f64) * self.pixel
    }

    /// The deflection y (mm) at the centre of pixel row `r` (row 0 touches the probe).
    pub fn y_of(&self, r: f64) -> f64 {
        self.standoff - (r + 0.5) * self.pixel
    }

    /// The (fractional) column of lateral position `x`.
    pub fn col_of(&self, x: f64) -> f64 {
        x / self.pixel + 0.5 * self.width as f64 - 0.5
    }

    /// The (fractional) row of deflection `y`.
    pub fn row_of(&self, y: f64) -> f64 {
        (self.standoff - y) / self.pixel - 0.5
    }
}
