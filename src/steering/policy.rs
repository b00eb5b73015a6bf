//! Which law decides the rotations: the paper's controller (`crate::control`), or the arrival
//! law beside it (`controller.law = "arrival"`, [`ArrivalLaw`]), which steers to the predicted
//! landing and hands the decision back to the paper's surface on a plan until every path it
//! may take to the target clears the obstacles.

use super::*;

/// The arrival law as the controller side runs it: the law, the target's depth, and whether it
/// may leave the plan in hand for the target.
#[derive(Debug, Clone)]
pub(super) struct ArrivalSteering {
    pub(super) law: ArrivalLaw,
    pub(super) target_depth: f64,
    /// Every path the law may take from the tip to the target clears the obstacles (always
    /// true without a plan); checked every [`FUNNEL_PERIOD`] s, and cleared when the guard
    /// sees a margin ahead.
    pub(super) free: bool,
    pub(super) funnel_checked_at: f64,
}

/// How often the arrival law checks whether it may leave the plan for the target, s.
const FUNNEL_PERIOD: f64 = 0.1;

impl ArrivalSteering {
    /// The arrival law `sc` asks for, if it does.
    pub(super) fn for_scenario(sc: &Scenario) -> Option<Self> {
        (sc.controller.law == SteeringLaw::Arrival).then(|| {
            let roll = if sc.needle.initial_bevel >= 0 {
                0.0
            } else {
                std::f64::consts::PI
            };
            Self {
                law: ArrivalLaw::for_scenario(sc, !sc.controller.kind_is_3d(), roll),
                target_depth: sc.insertion.depth,
                free: sc.obstacles.is_empty(),
                funnel_checked_at: f64::NEG_INFINITY,
            }
        })
    }
}

impl Steering {
    /// The arrival law's last prediction of where the tip lands, with the law in use
    /// (`controller.law = "arrival"`).
    pub fn arrival_prediction(&self) -> Option<ArrivalPrediction> {
        self.arrival.as_ref().and_then(|a| a.law.prediction())
    }

    /// The arrival law's state, with the law in use.
    pub fn arrival_law(&self) -> Option<&ArrivalLaw> {
        self.arrival.as_ref().map(|a| &a.law)
    }

    /// The arrival law's decision at a reading delivered at `time` s, `since_sensing` s after
    /// sensing started, with the tip at `depth` mm inserting at `speed` mm/s: `None` without
    /// the law, in the hold-off, or while it follows a plan (the paper's surface then decides)
    /// because some path it could take to the target would cross an obstacle's margin.
    /// `watched`: someone shows its prediction at every reading.
    #[inline]
    pub(super) fn arrival_decision(
        &mut self,
        time: f64,
        since_sensing: f64,
        depth: f64,
        speed: f64,
        watched: bool,
    ) -> Option<(Action, Reason)> {
        if self.arrival.is_none() || since_sensing < self.controller.holdoff() {
            return None;
        }
        let target = self.target_now();
        let uncertainty = if self.route.tracked_target.is_some() {
            self.route.predictor.uncertainty()
        } else {
            0.0
        };
        // With a plan: whether every path to the target clears the obstacles, asked again
        // every period (the target moves, the tip runs on) and at once after the guard saw a
        // margin ahead.
        let checks = self.route.plan.is_some()
            && self
                .arrival
                .as_ref()
                .is_some_and(|a| time - a.funnel_checked_at >= FUNNEL_PERIOD);
        let tip = checks
            .then(|| self.estimated_pose(depth).map(|(p, _)| p))
            .flatten();
        let a = self.arrival.as_mut()?;
        if checks {
            a.funnel_checked_at = time;
            let goal = glam::DVec3::new(target.x, target.y, a.target_depth);
            let kappa = a.law.kappa().map_or(0.0, |(k, sigma)| k + 2.0 * sigma);
            let obstacles = self
                .route
                .replanner
                .as_ref()
                .map_or(&[][..], |r| &r.guarded[..]);
            a.free =
                tip.is_some_and(|tip| funnel_is_clear(tip, goal, kappa, uncertainty, obstacles));
        }
        if self.route.plan.is_some() && !a.free {
            return None;
        }
        let planar = self.estimation.lateral.is_none();
        Some(
            match a.law.decide(
                depth,
                speed,
                self.schedule.roll,
                target,
                a.target_depth,
                uncertainty,
                watched,
            )? {
                ArrivalDecision::Keep(reason) => (Action::Keep, reason),
                ArrivalDecision::Rotate(_) if planar => (Action::Flip, Reason::ArrivalRotateNow),
                ArrivalDecision::Rotate(angle) => {
                    (Action::Roll { angle }, Reason::ArrivalRotateNow)
                }
            },
        )
    }

    /// The guard saw a margin ahead: the arrival law follows the plan again until its funnel
    /// to the target is found clear, a period from now at the soonest.
    pub(super) fn leave_arrival_for_the_plan(&mut self, time: f64) {
        if let Some(a) = self.arrival.as_mut() {
            a.free = false;
            a.funnel_checked_at = time;
        }
    }
}
