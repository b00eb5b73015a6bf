//! Per-trial metrics (the columns behind the paper's Table II), of a simulated session and a
//! linked run alike. Errors are the true
//! e = y − y_d sampled at every controller tick from sensing start to the target depth.

use serde::{Deserialize, Serialize};

/// The metrics of one insertion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TrialMetrics {
    /// Trial index within its Monte Carlo run.
    pub trial: u64,
    /// True if the tip reached the target depth (false: insertion.max_time ran out).
    pub reached: bool,
    /// Number of 180° rotations (a duty-cycle turn counts as two).
    pub rotations: u32,
    /// Depth of each flip's start, mm.
    pub flip_depths_mm: Vec<f64>,
    /// Signed targeting error y − y_d at the target depth, mm.
    pub target_error_mm: f64,
    /// Lateral error x − x_d at the target depth, mm (x itself for a target in the
    /// plane).
    #[serde(alias = "target_out_of_plane_mm")]
    pub target_lateral_mm: f64,
    /// The trial steered in 3D (`Scenario::is_3d`): its statistics add the 3D targeting error.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub three_d: bool,
    /// Mean of |e| over the controller ticks, mm.
    pub path_mean_abs_error_mm: f64,
    /// Root mean square of e over the controller ticks, mm.
    pub path_rmse_mm: f64,
    /// Largest |e| over the insertion, mm.
    pub path_max_abs_error_mm: f64,
    /// Largest |θ|, rad.
    pub max_abs_angle_rad: f64,
    /// Largest |x| (lateral), mm.
    #[serde(alias = "max_out_of_plane_mm")]
    pub max_lateral_mm: f64,
    /// Sum of |axial rotation angles|, rad (a proxy for tissue trauma).
    pub total_rotation_rad: f64,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Controller ticks that contributed to the error statistics.
    pub samples: u32,
    /// Missing or non-finite tracker samples.
    pub dropouts: u32,
    /// Readings refused by the outlier gate.
    pub outliers_rejected: u32,
    /// The trial's initial tip angle, rad.
    pub initial_angle_rad: f64,
    /// The trial's curvature scale.
    pub curvature_scale: f64,
    /// The least clearance of the tip to any obstacle's margin over the insertion, mm
    /// (negative: it went inside one); none without obstacles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_clearance_mm: Option<f64>,
    /// The tip entered an obstacle's margin.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub margin_entered: bool,
    /// Re-plans the controller side made (the target moved, or the tip left the plan's tube).
    #[serde(default, skip_serializing_if = "is_zero_u32")]
    pub replans: u32,
    /// Times the guard's look-ahead stopped the needle before an obstacle's margin.
    #[serde(default, skip_serializing_if = "is_zero_u32")]
    pub obstacle_stops: u32,
    /// Time the sliding surface spent past the Table I band |s| > s_s (3D: the sliding
    /// vector's length), s: how long the paper's sliding condition did not hold.
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub outside_band_s: f64,
}

fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

fn is_zero_u32(v: &u32) -> bool {
    *v == 0
}

/// Running sums behind [`TrialMetrics`].
#[derive(Debug, Clone, Default)]
pub struct MetricsAccumulator {
    pub(super) sum_abs: f64,
    pub(super) sum_sq: f64,
    pub(super) n: u32,
    pub(super) max_abs: f64,
    pub(super) max_tan_theta: f64,
    pub(super) max_x: f64,
    /// Time of the controller ticks with the surface past the band, s.
    pub(super) outside_band: f64,
}

impl MetricsAccumulator {
    /// Record one controller tick's true error (mm).
    #[inline]
    pub fn error_sample(&mut self, e: f64) {
        let a = e.abs();
        self.sum_abs += a;
        self.sum_sq += e * e;
        self.n += 1;
        self.max_abs = self.max_abs.max(a);
    }

    /// Record whether one controller tick's surface was past the band, the tick lasting
    /// `period` s.
    #[inline]
    pub fn band_sample(&mut self, outside: bool, period: f64) {
        if outside {
            self.outside_band += period;
        }
    }

    /// Record the pose at any instant: |tan θ| of the tip angle and lateral x (mm).
    #[inline]
    pub fn pose_sample(&mut self, abs_tan_theta: f64, x: f64) {
        self.max_tan_theta = self.max_tan_theta.max(abs_tan_theta);
        self.max_x = self.max_x.max(x.abs());
    }

    /// Write the accumulated statistics into `m`.
    pub fn fill(&self, m: &mut TrialMetrics) {
        let n = self.n.max(1) as f64;
        m.samples = self.n;
        m.path_mean_abs_error_mm = self.sum_abs / n;
        m.path_rmse_mm = (self.sum_sq / n).sqrt();
        m.path_max_abs_error_mm = self.max_abs;
        m.max_abs_angle_rad = self.max_tan_theta.atan();
        m.max_lateral_mm = self.max_x;
        m.outside_band_s = self.outside_band;
    }
}
