//! What a linked run counts and times: its samples, commands, alarms, frames and the
//! sample-to-command latency.

/// How many sample-to-command latencies are kept for the quantiles (about 2.8 h at 20 Hz).
pub const LATENCY_WINDOW: usize = 200_000;

/// Counters and timings of a linked run.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct LinkedStats {
    /// Tracker samples used.
    pub tracker_samples: u64,
    /// Tracker samples refused as late or out of order (same or older clock slot).
    pub tracker_late: u64,
    /// Clock slots with no sample between two samples (dropouts).
    pub tracker_gaps: u64,
    /// Times the tracker's timestamps jumped by more than 1 s and its clock was re-anchored.
    pub tracker_resyncs: u64,
    /// Tracked target positions received (`link.target_device`).
    pub target_samples: u64,
    /// Robot state reports.
    pub robot_reports: u64,
    /// Commands sent.
    pub commands_sent: u64,
    /// Commands that could not be sent.
    pub commands_failed: u64,
    /// Alarms raised.
    pub alarms: u64,
    /// Messages of a device or type the link does not use (e.g. other tools of a PlusServer).
    pub ignored_messages: u64,
    /// Ultrasound frames received (with `link.image_device`).
    pub images: u64,
    /// Ultrasound frames in which the needle was found.
    pub image_detections: u64,
    /// Ultrasound frames that could not be used (not a 2D frame, degenerate matrix), or that
    /// came before the robot reported the inserted length.
    pub images_refused: u64,
    /// Why the last refused frame was refused.
    pub last_image_problem: Option<String>,
    /// The tracker latency compensated, s (`link.tracker_latency`, or measured).
    pub latency_compensated_s: f64,
    /// With `link.clock_synced`: the latency measured from the first samples' timestamps, s.
    pub latency_measured_s: Option<f64>,
    /// With `link.clock_synced`: why the measured latency was not used.
    pub latency_problem: Option<String>,
    /// Seconds from a tracker sample's arrival to the command that answers it, one per sample
    /// (the newest [`LATENCY_WINDOW`] at most, so a long session stays bounded).
    #[serde(skip)]
    pub latencies: Vec<f64>,
}

impl LinkedStats {
    /// The `q` quantile (0–1, nearest rank) of the sample-to-command latency, s.
    pub fn latency_quantile(&self, q: f64) -> Option<f64> {
        (!self.latencies.is_empty()).then(|| crate::stats::percentile(&self.latencies, q))
    }
}
