//! What a lock-step Monte Carlo lane (`session/lanes/arrival.rs`) takes of the arrival law:
//! the planar filter and the constants of its step while nothing happens but readings (the
//! rotation over, one tissue layer, no plan, a fixed target, no latency to compensate). The
//! lane runs [`TipFilter::predict`] and [`TipFilter::update`]'s arithmetic itself; each
//! decision past a kept one comes back here, to [`Steering::arrival_lane_decision`], so the
//! law decides exactly as it does reading by reading.

use super::{ArrivalLaw, Filter, TipFilter};
use crate::control::{Action, Controller, Decision, Reason};
use crate::scenario::SurfaceKind;
use crate::steering::Steering;

/// What a lane takes of the arrival law when it is loaded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ArrivalLane {
    /// The filter as of its last reading.
    pub(crate) filter: TipFilter<3>,
    /// The depth of that reading, mm.
    pub(crate) at_depth: f64,
    /// The curvature scale of the tissue and the speed for readings at depths in
    /// [`layer_start`, `layer_end`) mm.
    pub(crate) scale: f64,
    pub(crate) layer_start: f64,
    pub(crate) layer_end: f64,
    /// The bending direction's y component (the last rotation is over).
    pub(crate) bend: f64,
    /// The kept decision's depth, mm (−∞: none), and its reason.
    pub(crate) kept_until: f64,
    pub(crate) kept_reason: Reason,
    /// What every lane of a batch shares.
    pub(crate) constants: ArrivalLaneConstants,
}

/// The arrival law's constants that the lanes of one batch share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ArrivalLaneConstants {
    /// How far behind the tip the tracker reads, mm.
    pub(crate) behind: f64,
    /// The tracker's variance on y, mm².
    pub(crate) variance: f64,
    /// The filter's process noise per mm on the slope and on the curvature.
    pub(crate) noise_slope: f64,
    pub(crate) noise_curvature: f64,
    /// y_d, mm.
    pub(crate) want_y: f64,
    /// The paper's surface (time domain) and band, for s and the time past the band.
    pub(crate) b: f64,
    pub(crate) c: f64,
    pub(crate) s_s: f64,
    /// The hold-off, s.
    pub(crate) holdoff: f64,
}

impl Steering {
    /// The arrival law's lane at the tip's depth `depth` mm inserting at `speed` mm/s, if its
    /// readings can run in a lane now: a planar law with a filter, the last rotation over, the
    /// paper's sliding controller on the time surface beside it, no plan, no tracked or
    /// predicted target, no lateral channel and no latency to compensate.
    pub(crate) fn arrival_lane(&self, depth: f64, speed: f64) -> Option<ArrivalLane> {
        let a = self.arrival.as_ref()?;
        let law = &a.law;
        let (Some(Filter::Planar(filter)), Some((t0, at_depth))) = (law.filter, law.at) else {
            return None;
        };
        let Controller::Sliding(ctl) = self.controller else {
            return None;
        };
        let e = &self.estimation;
        let r = &self.route;
        if !law.planar
            || t0 < law.ramp.start + law.ramp.duration
            || ctl.surface.kind != SurfaceKind::Time
            || e.lateral.is_some()
            || e.pending_lateral.is_some()
            || e.latency_compensation > 0.0
            || r.plan.is_some()
            || r.aim.is_some()
            || r.tracked_target.is_some()
        {
            return None;
        }
        let (layer_start, layer_end) = law.layer_around(depth);
        let (kept_until, kept_reason) = law
            .kept_until
            .unwrap_or((f64::NEG_INFINITY, Reason::ArrivalKeepIsBest));
        Some(ArrivalLane {
            filter,
            at_depth,
            scale: law.scale(depth, speed),
            layer_start,
            layer_end,
            bend: law.ramp.to_bend.y,
            kept_until,
            kept_reason,
            constants: ArrivalLaneConstants {
                behind: law.behind,
                variance: law.variance[0],
                noise_slope: law.noise.slope,
                noise_curvature: law.noise.curvature,
                want_y: r.target_deflection,
                b: ctl.surface.b,
                c: ctl.surface.c,
                s_s: ctl.switching_threshold,
                holdoff: ctl.holdoff,
            },
        })
    }

    /// The arrival law's decision at a lane's reading delivered at `time` s (`since` s after
    /// sensing started) with the tip at `depth` mm inserting at `speed` mm/s, the filter
    /// after that reading being `filter`: what [`Steering::on_arrival_reading`] decides there
    /// after the hold-off (the action and its reason), with the decision it now keeps (its
    /// depth, −∞ for none, and reason).
    pub(crate) fn arrival_lane_decision(
        &mut self,
        filter: TipFilter<3>,
        time: f64,
        since: f64,
        depth: f64,
        speed: f64,
    ) -> (Action, Reason, f64, Reason) {
        if let Some(a) = self.arrival.as_mut() {
            a.law.filter = Some(Filter::Planar(filter));
            a.law.at = Some((time, depth));
        }
        let (action, reason) = self
            .arrival_decision(time, since, depth, speed, false)
            .expect("a lane's law has a filter and is past its hold-off");
        let (until, kept) = self
            .arrival
            .as_ref()
            .and_then(|a| a.law.kept_until)
            .unwrap_or((f64::NEG_INFINITY, reason));
        (action, reason, until, kept)
    }

    /// A lane hands the law back its filter and, if it took a reading, that reading: its
    /// delivery `time` s, the tip's `depth` mm, the value `measured` mm, the `speed` mm/s
    /// and the decision, exactly as [`Steering::on_arrival_reading`] leaves them.
    pub(crate) fn leave_arrival_lane(
        &mut self,
        filter: TipFilter<3>,
        last: Option<(f64, f64, f64, f64, Decision)>,
    ) {
        let Some(a) = self.arrival.as_mut() else {
            return;
        };
        a.law.filter = Some(Filter::Planar(filter));
        let Some((time, depth, measured, speed, decision)) = last else {
            return;
        };
        a.law.at = Some((time, depth));
        self.estimation.last_measured = Some(measured);
        self.estimation.last_estimate = Some(crate::sensing::Estimate {
            y: filter.position(0),
            dy_dt: filter.slope(0) * speed,
            dy_dz: filter.slope(0),
        });
        self.last_depth = depth;
        self.last_speed = speed;
        self.last_decision = Some(decision);
    }
}

impl ArrivalLaw {
    /// The depths (mm) between which the tissue layer at `depth` lies: the same curvature
    /// scale holds for every depth in [start, end).
    fn layer_around(&self, depth: f64) -> (f64, f64) {
        // Whatever the layers' order: no layer starts in between.
        self.known.layers.iter().fold(
            (f64::NEG_INFINITY, f64::INFINITY),
            |(start, end), &(s, _)| {
                if s <= depth {
                    (start.max(s), end)
                } else {
                    (start, end.min(s))
                }
            },
        )
    }
}
