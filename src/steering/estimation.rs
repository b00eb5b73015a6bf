//! What the controller side estimates of the tip from the tracker's readings: the estimator
//! of y (and x for a 3D law), the shaft's lookback, the latency it compensates, and the arrival
//! law's tip filter taking the readings in its place.

use super::*;

/// The lateral channel of the controller side: x's own estimator, on the same fit as y's.
#[derive(Debug, Clone)]
pub struct Lateral {
    pub(super) estimator: Estimator,
    pub(super) target: f64,
    /// The target's depth, mm.
    pub(super) target_depth: f64,
    pub(super) last_estimate: Option<Estimate>,
    pub(super) last_measured: Option<f64>,
}

impl Lateral {
    /// The latest estimate of x (its `y` field is x, mm; its derivatives are x's).
    pub fn last_estimate(&self) -> Option<Estimate> {
        self.last_estimate
    }

    /// The latest accepted x reading, mm.
    pub fn last_measured(&self) -> Option<f64> {
        self.last_measured
    }

    /// x_d, mm.
    pub fn target(&self) -> f64 {
        self.target
    }

    /// The target's depth, mm (the depth to go is measured to it).
    pub fn target_depth(&self) -> f64 {
        self.target_depth
    }
}

/// The estimation's state.
pub(crate) struct Estimation {
    pub(crate) estimator: Estimator,
    pub(crate) last_estimate: Option<Estimate>,
    pub(crate) last_measured: Option<f64>,
    /// The lateral channel, for a 3D controller.
    pub(super) lateral: Option<Lateral>,
    /// For a 3D controller with a tracker behind the tip: each axis's carry from the shaft to
    /// the tip, x then y.
    pub(super) lookback: Option<[ShaftLookback; 2]>,
    /// The x reading [`Steering::on_reading`] takes before its own, as
    /// [`Steering::on_lateral_reading`] left it.
    pub(super) pending_lateral: Option<(Option<f64>, CaptureTruth)>,
    /// Nobody reads the state until the run ends (a Monte Carlo trial run to its end).
    pub(super) unwatched_to_the_end: bool,
    /// The tracker's latency the controller compensates, s (0: none).
    pub(super) latency_compensation: f64,
}

impl Estimation {
    /// What `sc` estimates with.
    pub(super) fn for_scenario(sc: &Scenario) -> Self {
        Self {
            estimator: Estimator::for_scenario(sc),
            last_estimate: None,
            last_measured: None,
            lateral: sc.controller.kind_is_3d().then(|| Lateral {
                estimator: Estimator::for_scenario(sc),
                target: sc.target.lateral,
                target_depth: sc.insertion.depth,
                last_estimate: None,
                last_measured: None,
            }),
            lookback: (sc.controller.kind_is_3d()
                && sc.sensing.behind_tip > 0.0
                && sc.controller.law == SteeringLaw::Paper)
                .then(|| {
                    let k = sc.sensing.shaft_curvature.unwrap_or(sc.needle.curvature);
                    [ShaftLookback::new(sc.sensing.behind_tip, k); 2]
                }),
            pending_lateral: None,
            unwatched_to_the_end: false,
            latency_compensation: if sc.sensing.compensate_latency {
                sc.sensing.latency
            } else {
                0.0
            },
        }
    }
}

impl Steering {
    /// Whether the run goes to its end with nobody reading the state in between (a Monte Carlo
    /// trial): then the hold-off's readings go into the fits without solving for estimates no
    /// decision needs, and [`last_estimate`](Self::last_estimate) and
    /// [`last_decision`](Self::last_decision) are `None` until the hold-off ends.
    pub fn set_unwatched_to_the_end(&mut self, on: bool) {
        self.estimation.unwatched_to_the_end = on;
    }

    /// Compensate a tracker latency of `secs` s: each decision is taken on the estimate
    /// predicted forward by it, y + ẏ·latency (the fitted derivative), so the controller acts
    /// on where the tip is when the command lands rather than where it was imaged. Negative or
    /// non-finite values turn it off.
    pub fn set_latency_compensation(&mut self, secs: f64) {
        self.estimation.latency_compensation = if secs.is_finite() { secs.max(0.0) } else { 0.0 };
    }

    /// The latency compensated, s.
    pub fn latency_compensation(&self) -> f64 {
        self.estimation.latency_compensation
    }

    /// The estimate at command time: `est` (at acquisition) predicted forward by the latency.
    pub fn predicted(&self, est: Estimate) -> Estimate {
        if self.estimation.latency_compensation > 0.0 {
            Estimate {
                y: est.y + est.dy_dt * self.estimation.latency_compensation,
                ..est
            }
        } else {
            est
        }
    }

    /// The estimate the 3D controller acts on for axis `axis` (0: x, 1: y):
    /// [`predicted`](Self::predicted) by the latency, then carried from the tracked point on
    /// the shaft to the tip ([`ShaftLookback`]; its slope is what the rolls aim by, so a lag
    /// there overshoots).
    pub(super) fn at_tip(&self, est: Estimate, axis: usize) -> Estimate {
        let est = self.predicted(est);
        match &self.estimation.lookback {
            Some(l) => l[axis].at_tip(est),
            None => est,
        }
    }

    /// The reading the estimator of axis `axis` fits: `value` as read, or carried by the
    /// shaft's lookback.
    pub(super) fn reading_to_fit(
        &mut self,
        value: Option<f64>,
        depth: f64,
        axis: usize,
    ) -> Option<f64> {
        let roll = self.schedule.roll;
        match &mut self.estimation.lookback {
            Some(l) => l[axis].reading_to_fit(value, depth, bend(roll, axis)),
            None => value,
        }
    }

    /// Whether the controller steers out of the plane: it wants each reading's x
    /// ([`on_lateral_reading`](Self::on_lateral_reading)) before the reading itself.
    pub fn wants_lateral(&self) -> bool {
        self.estimation.lateral.is_some()
    }

    /// The lateral channel, for a 3D controller.
    pub fn lateral(&self) -> Option<&Lateral> {
        self.estimation.lateral.as_ref()
    }

    /// Whether a reading `since_sensing` s after sensing started is fitted with its estimate
    /// solved (or only taken into the fit: in an unwatched run's hold-off, where no decision
    /// needs it).
    #[inline]
    pub(super) fn solves<O: Observer>(&self, since_sensing: f64) -> bool {
        self.solves_in_holdoff::<O>() || since_sensing >= self.controller.holdoff()
    }

    /// Whether readings in the hold-off are fitted with their estimates solved: unless the run
    /// goes to its end unwatched ([`set_unwatched_to_the_end`](Self::set_unwatched_to_the_end))
    /// under automatic control and `O` wants neither ticks nor events.
    #[inline]
    pub(crate) fn solves_in_holdoff<O: Observer>(&self) -> bool {
        !self.estimation.unwatched_to_the_end
            || O::WANTS_TICKS
            || O::WANTS_EVENTS
            || self.schedule.authority != Authority::Automatic
    }

    /// For the 3D fast path: x's and y's plain time fits, when each fit's estimate reaches the
    /// controller as it is (no shaft lookback, no latency compensation) and no x reading is
    /// pending.
    pub(crate) fn plain_time_fits_3d(&mut self) -> Option<(&mut TimePolyfit, &mut TimePolyfit)> {
        if self.estimation.lookback.is_some()
            || self.estimation.latency_compensation != 0.0
            || self.estimation.pending_lateral.is_some()
        {
            return None;
        }
        let x = self
            .estimation
            .lateral
            .as_mut()?
            .estimator
            .plain_time_fit()?;
        let y = self.estimation.estimator.plain_time_fit()?;
        Some((x, y))
    }

    /// What a reading leaves of x for the display (the 3D fast path's exit): the accepted x
    /// reading and x's estimate.
    pub(crate) fn set_lateral_last(&mut self, measured: Option<f64>, estimate: Option<Estimate>) {
        if let Some(l) = self.estimation.lateral.as_mut() {
            l.last_measured = measured;
            l.last_estimate = estimate;
        }
    }

    /// Take the x (mm) of the reading [`on_reading`](Self::on_reading) takes next, captured
    /// at `capture` (its `y` and `tan_theta` the truth's x and dx/dz, for the exact
    /// estimator). `None`: not found. Nothing without a 3D controller. x's estimator takes it
    /// in `on_reading`, just before y's takes its reading.
    pub fn on_lateral_reading(&mut self, value: Option<f64>, capture: &CaptureTruth) {
        if self.estimation.lateral.is_some() {
            self.estimation.pending_lateral = Some((value, *capture));
        }
    }

    /// Take the pending x reading into x's estimator; `solve`: with its estimate.
    pub(super) fn take_lateral(&mut self, solve: bool) {
        let Some((value, capture)) = self.estimation.pending_lateral.take() else {
            return;
        };
        let value = value.filter(|v| v.is_finite());
        let fit = self.reading_to_fit(value, capture.z, 0);
        let Some(lat) = self.estimation.lateral.as_mut() else {
            return;
        };
        let out = if solve {
            lat.estimator.push(fit, &capture)
        } else {
            lat.estimator.push_unsolved(fit, &capture)
        };
        lat.last_measured = value.filter(|_| !out.rejected);
        lat.last_estimate = out.estimate;
    }

    /// The arrival law takes a reading (y's `value`, and x's pending one in 3D) captured at
    /// `capture`, `time` s being its delivery: its filter's estimates replace the estimator's.
    #[inline]
    pub(super) fn observe_arrival(
        &mut self,
        time: f64,
        value: Option<f64>,
        capture: &CaptureTruth,
    ) -> crate::sensing::EstimatorOutput {
        let x = self
            .estimation
            .pending_lateral
            .take()
            .and_then(|(v, _)| v.filter(|v| v.is_finite()));
        let captured_at = time - self.estimation.latency_compensation;
        let Some(a) = self.arrival.as_mut() else {
            return crate::sensing::EstimatorOutput {
                estimate: None,
                rejected: false,
            };
        };
        let seen = a.law.observe(
            captured_at,
            capture.z,
            capture.speed,
            value.filter(|v| v.is_finite()),
            x,
        );
        let (estimate, lateral, rejected) = match seen {
            Some((e, l, r)) => (Some(e), l, r),
            None => (None, None, false),
        };
        if let Some(l) = self.estimation.lateral.as_mut() {
            l.last_measured = x;
            l.last_estimate = lateral;
        }
        crate::sensing::EstimatorOutput { estimate, rejected }
    }

    /// Forget the estimator's samples (the tracker was gone for longer than the fit's window).
    pub fn reset_estimate(&mut self) {
        self.estimation.estimator.reset();
        self.estimation.last_estimate = None;
        self.estimation.last_measured = None;
    }

    /// How many missing tracker slots in a row clear the estimate.
    pub fn estimate_window_slots(&self) -> u64 {
        self.estimation.estimator.window_slots()
    }

    /// The tip's estimated position and unit tangent at `depth` (mm), once there is an
    /// estimate.
    pub(crate) fn estimated_pose(&self, depth: f64) -> Option<(glam::DVec3, glam::DVec3)> {
        let est = self.estimation.last_estimate?;
        let lat = self
            .estimation
            .lateral
            .as_ref()
            .and_then(|l| l.last_estimate);
        let start = glam::DVec3::new(lat.map_or(0.0, |e| e.y), est.y, depth);
        let tangent = glam::DVec3::new(lat.map_or(0.0, |e| e.dy_dz), est.dy_dz, 1.0).normalize();
        Some((start, tangent))
    }

    /// The latest estimate.
    pub fn last_estimate(&self) -> Option<Estimate> {
        self.estimation.last_estimate
    }

    /// The latest accepted reading, mm.
    pub fn last_measured(&self) -> Option<f64> {
        self.estimation.last_measured
    }
}
