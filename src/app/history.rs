//! What the live plots and the event list show: one sample per tracker tick and the flips.
//! Units: mm, s, rad.

use crate::session::{Event, Observer, Tick};

/// One tracker tick as plotted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotSample {
    /// Simulated time, s.
    pub time: f64,
    /// Tip depth, mm.
    pub depth: f64,
    /// Sliding surface s, mm (when the controller ran).
    pub surface: Option<f64>,
    /// True error e = y − y_d, mm (`None` on a linked rig).
    pub error_true: Option<f64>,
    /// Measured error (reading − y_d), mm.
    pub error_measured: Option<f64>,
    /// Estimated error e = ŷ − y_d, mm.
    pub error_estimated: Option<f64>,
    /// Estimated ė, mm/s.
    pub error_rate: Option<f64>,
    /// Estimated de/dz (dimensionless).
    pub error_slope: Option<f64>,
    /// Tip angle θ, rad.
    pub theta: f64,
}

/// A flip as marked on the plots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlipMark {
    /// Flip number (1-based).
    pub number: u32,
    /// s.
    pub time: f64,
    /// mm.
    pub depth: f64,
    /// Sliding surface at the decision, mm.
    pub surface: f64,
}

/// Plot samples, flip markers and the event log of one run.
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Desired deflection y_d, mm (to turn readings into errors).
    pub target_deflection: f64,
    /// One sample per tracker tick.
    pub samples: Vec<PlotSample>,
    /// Every flip started.
    pub flips: Vec<FlipMark>,
    /// Every session event, in order.
    pub events: Vec<Event>,
    /// Time of the latest dropout, s.
    pub last_dropout: Option<f64>,
}

impl History {
    /// An empty history for a target at deflection `y_d` (mm).
    pub fn new(target_deflection: f64) -> Self {
        Self {
            target_deflection,
            ..Self::default()
        }
    }
}

impl Observer for History {
    fn on_tick(&mut self, tick: &Tick) {
        let yd = self.target_deflection;
        self.samples.push(PlotSample {
            time: tick.time,
            depth: tick.depth(),
            surface: tick.surface,
            error_true: tick.error,
            error_measured: tick.measured.map(|m| m - yd),
            error_estimated: tick.estimate.map(|e| e.y - yd),
            error_rate: tick.estimate.map(|e| e.dy_dt),
            error_slope: tick.estimate.map(|e| e.dy_dz),
            theta: tick.theta,
        });
    }

    fn on_event(&mut self, event: &Event) {
        match *event {
            Event::FlipStarted {
                number,
                time,
                depth,
                surface,
                ..
            } => self.flips.push(FlipMark {
                number,
                time,
                depth,
                surface,
            }),
            Event::Dropout { time, .. } => self.last_dropout = Some(time),
            _ => {}
        }
        self.events.push(event.clone());
    }
}
