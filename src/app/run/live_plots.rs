//! What the live plots and the event list show, in memory bounded by what happened rather than
//! by how long the app stayed open: the tracker ticks folded into depth columns (each keeps
//! its first, last, lowest and highest values, which is all a plot against depth can show),
//! the flips, and a ring of the latest events. Every tick still goes to the recording.
//! Units: mm, s, rad.

use std::collections::VecDeque;

use crate::events::{Event, Observer, Tick};

/// Width of one depth column, mm: a twentieth of a millimetre, ten times finer than a pixel of
/// the plots over a whole insertion, so zooming in still shows every wiggle that matters.
pub const COLUMN_WIDTH_MM: f64 = 0.05;

/// Events kept in memory for the event list (the recording keeps them all).
pub const EVENTS_KEPT: usize = 2000;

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
    /// How far the tip's roll lags the base's, rad (`None` where the tip's roll is unknown).
    pub roll_lag: Option<f64>,
    /// A 3D controller's estimated lateral error e_x = x − x_d, mm.
    pub lateral_error: Option<f64>,
}

impl PlotSample {
    /// Field by field `pick` of two samples (a field missing in one takes the other's).
    fn combine(&self, o: &PlotSample, pick: fn(f64, f64) -> f64) -> PlotSample {
        let f = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => Some(pick(a, b)),
            (a, b) => a.or(b),
        };
        PlotSample {
            time: pick(self.time, o.time),
            depth: pick(self.depth, o.depth),
            surface: f(self.surface, o.surface),
            error_true: f(self.error_true, o.error_true),
            error_measured: f(self.error_measured, o.error_measured),
            error_estimated: f(self.error_estimated, o.error_estimated),
            error_rate: f(self.error_rate, o.error_rate),
            error_slope: f(self.error_slope, o.error_slope),
            theta: pick(self.theta, o.theta),
            roll_lag: f(self.roll_lag, o.roll_lag),
            lateral_error: f(self.lateral_error, o.lateral_error),
        }
    }
}

/// The ticks whose depth fell in one [`COLUMN_WIDTH_MM`] column, consecutively.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthColumn {
    /// The column's index: ⌊depth / width⌋.
    pub index: i64,
    /// Its first tick.
    pub first: PlotSample,
    /// Its latest tick.
    pub last: PlotSample,
    /// Field-wise minimum over its ticks.
    pub low: PlotSample,
    /// Field-wise maximum over its ticks.
    pub high: PlotSample,
    /// Ticks folded into it.
    pub count: u32,
}

impl DepthColumn {
    fn new(index: i64, s: PlotSample) -> Self {
        Self {
            index,
            first: s,
            last: s,
            low: s,
            high: s,
            count: 1,
        }
    }

    fn add(&mut self, s: PlotSample) {
        self.last = s;
        self.low = self.low.combine(&s, f64::min);
        self.high = self.high.combine(&s, f64::max);
        self.count = self.count.saturating_add(1);
    }

    /// The points a line through this column needs: the first value, then the extremes, then
    /// the latest (as many as are distinct), at their depths.
    fn push_points(&self, out: &mut Vec<[f64; 2]>, f: impl Fn(&PlotSample) -> Option<f64>) {
        let Some(first) = f(&self.first) else {
            if let Some(v) = f(&self.last) {
                out.push([self.last.depth, v]);
            }
            return;
        };
        out.push([self.first.depth, first]);
        if self.count > 2 {
            let mid = 0.5 * (self.first.depth + self.last.depth);
            for v in [f(&self.low), f(&self.high)].into_iter().flatten() {
                out.push([mid, v]);
            }
        }
        if self.count > 1
            && let Some(v) = f(&self.last)
        {
            out.push([self.last.depth, v]);
        }
    }
}

/// Plot columns, flip markers and the latest events of one run.
#[derive(Debug, Clone, Default)]
pub struct LivePlots {
    /// Desired deflection y_d, mm (to turn readings into errors).
    pub target_deflection: f64,
    /// The ticks folded by depth, in the order they came.
    pub columns: Vec<DepthColumn>,
    /// Ticks seen.
    pub ticks: u64,
    /// Ticks where the controller ran (s was computed).
    pub surface_ticks: u64,
    /// Every flip started.
    pub flips: Vec<FlipMark>,
    /// The latest [`EVENTS_KEPT`] session events, in order.
    pub events: VecDeque<Event>,
    /// Events seen (kept or not).
    pub events_seen: u64,
    /// Time of the latest dropout, s.
    pub last_dropout: Option<f64>,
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

impl LivePlots {
    /// An empty history for a target at deflection `y_d` (mm).
    pub fn new(target_deflection: f64) -> Self {
        Self {
            target_deflection,
            ..Self::default()
        }
    }

    /// One series against depth, as a line needs it: per column the first, lowest, highest and
    /// latest value of `f` (ticks where `f` is `None` are left out).
    pub fn depth_series(&self, f: impl Fn(&PlotSample) -> Option<f64>) -> Vec<[f64; 2]> {
        let mut out = Vec::with_capacity(2 * self.columns.len());
        for c in &self.columns {
            c.push_points(&mut out, &f);
        }
        out
    }

    /// A trajectory of two values (the phase portrait): each column's first and latest tick.
    pub fn trajectory(&self, f: impl Fn(&PlotSample) -> Option<[f64; 2]>) -> Vec<[f64; 2]> {
        let mut out = Vec::with_capacity(2 * self.columns.len());
        for c in &self.columns {
            out.extend(f(&c.first));
            if c.count > 1 {
                out.extend(f(&c.last));
            }
        }
        out
    }

    /// Fold one plotted tick in.
    fn push(&mut self, s: PlotSample) {
        self.ticks += 1;
        self.surface_ticks += u64::from(s.surface.is_some());
        let index = (s.depth / COLUMN_WIDTH_MM).floor() as i64;
        match self.columns.last_mut() {
            Some(c) if c.index == index => c.add(s),
            _ => self.columns.push(DepthColumn::new(index, s)),
        }
    }

    /// The latest tick, as plotted.
    pub fn latest(&self) -> Option<&PlotSample> {
        self.columns.last().map(|c| &c.last)
    }
}

impl Observer for LivePlots {
    fn on_tick(&mut self, tick: &Tick) {
        let yd = self.target_deflection;
        let s = PlotSample {
            time: tick.time,
            depth: tick.depth(),
            surface: tick.surface,
            error_true: tick.error,
            error_measured: tick.measured.map(|m| m - yd),
            error_estimated: tick.estimate.map(|e| e.y - yd),
            error_rate: tick.estimate.map(|e| e.dy_dt),
            error_slope: tick.estimate.map(|e| e.dy_dz),
            theta: tick.theta,
            roll_lag: tick.tip_roll.map(|t| tick.roll - t),
            lateral_error: tick.transverse.map(|t| t.error[0]),
        };
        self.push(s);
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
        if self.events.len() == EVENTS_KEPT {
            self.events.pop_front();
        }
        self.events.push_back(event.clone());
        self.events_seen += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(depth: f64, e: f64) -> PlotSample {
        PlotSample {
            time: 0.0,
            depth,
            surface: Some(e),
            error_true: None,
            error_measured: Some(e),
            error_estimated: None,
            error_rate: None,
            error_slope: None,
            theta: 0.0,
            roll_lag: None,
            lateral_error: None,
        }
    }

    #[test]
    fn a_needle_at_rest_keeps_one_column_with_its_extremes() {
        let mut h = LivePlots::new(0.0);
        for i in 0..100_000 {
            h.push(sample(0.0, (f64::from(i) * 0.7).sin()));
        }
        assert_eq!(h.columns.len(), 1);
        let pts = h.depth_series(|s| s.error_measured);
        assert_eq!(pts.len(), 4, "first, low, high, last");
        assert_eq!(pts[0][1], 0.0);
        assert!(pts[1][1] < -0.999 && pts[2][1] > 0.999, "{pts:?}");
        assert_eq!(pts[3][1], (99_999.0f64 * 0.7).sin());
    }

    #[test]
    fn a_moving_needle_keeps_every_tick_a_column_apart() {
        let mut h = LivePlots::new(0.0);
        for i in 0..1000 {
            h.push(sample(f64::from(i) * 0.1, f64::from(i)));
        }
        let pts = h.depth_series(|s| s.error_measured);
        assert_eq!(pts.len(), 1000);
        assert_eq!(pts[999], [99.9, 999.0]);
        assert_eq!(h.trajectory(|s| Some([s.depth, s.theta])).len(), 1000);
    }

    #[test]
    fn the_event_list_is_a_ring() {
        let mut h = LivePlots::new(0.0);
        for i in 0..EVENTS_KEPT + 10 {
            h.on_event(&Event::Dropout {
                time: i as f64,
                depth: 0.0,
                non_finite: false,
            });
        }
        assert_eq!(h.events.len(), EVENTS_KEPT);
        assert_eq!(h.events_seen, (EVENTS_KEPT + 10) as u64);
        assert_eq!(h.last_dropout, Some((EVENTS_KEPT + 9) as f64));
    }
}
