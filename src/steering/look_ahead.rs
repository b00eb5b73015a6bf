//! The guard's rule for obstacles (`docs/planning.md`): on every reading, the tip's path over
//! the next `planner.look_ahead` mm with the bevel kept, from the estimated pose, against every
//! obstacle's own margin. When it enters one, the controller side tries a re-plan from here;
//! when none avoids it, it holds the needle ([`Steering::obstacle_hold`]) until the path ahead
//! is clear again (a flip, a moved target) or a re-plan finds a way. Whoever moves the needle
//! stops it: the session in process, the speed guard of a linked rig.

use super::Steering;
use super::route::Replanned;
use crate::events::{Observer, ReplanReason};
use crate::planning::{Arc, look_ahead_with};

/// How far clear the path ahead must be before a hold is released, mm: at rest the estimate
/// moves by the tracker's noise only, and a hold should not flicker with it.
const RELEASE_CLEARANCE: f64 = 0.2;

/// What the look-ahead last found: the obstacle the path ahead comes nearest.
#[derive(Debug, Clone, PartialEq)]
pub struct AheadView {
    /// The obstacle's name.
    pub obstacle: String,
    /// Its index in the scenario's `[[obstacles]]`.
    pub index: usize,
    /// The least clearance to its margin along the path ahead, mm (negative: it enters it).
    pub clearance: f64,
    /// How far ahead the least clearance is, mm.
    pub at: f64,
}

/// Why the needle is held before an obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleHold {
    /// The obstacle whose margin the path ahead enters.
    pub obstacle: String,
    /// The least clearance ahead when the hold began, mm (negative).
    pub clearance: f64,
    /// When the hold began, s.
    pub since: f64,
    /// The roll (rad) and tracked target (mm) at the last try: a new try waits until one of
    /// them changes, since nothing else can open a way while the needle stands.
    tried_with: (f64, Option<glam::DVec3>),
}

impl Steering {
    /// The look-ahead's last finding, once there is an estimate and obstacles.
    pub fn ahead(&self) -> Option<&AheadView> {
        self.route.ahead.as_ref()
    }

    /// Whether the controller side keeps clear of obstacles (the scenario has some).
    pub fn guards_obstacles(&self) -> bool {
        self.route.replanner.is_some()
    }

    /// Why the needle must not advance now, if the path ahead enters an obstacle's margin and
    /// no re-plan avoids it.
    pub fn obstacle_hold(&self) -> Option<&ObstacleHold> {
        self.route.hold.as_ref()
    }

    /// The rule, on a reading with the tip's estimate at `depth` mm.
    pub(super) fn check_ahead<O: Observer>(&mut self, time: f64, depth: f64, obs: &mut O) {
        let (Some(r), Some((start, tangent))) = (&self.route.replanner, self.estimated_pose(depth))
        else {
            return;
        };
        // The bevel kept: bending toward (−sin φ, cos φ, 0) of the roll ordered, ⟂ the tangent.
        let (sin, cos) = self.schedule.roll.sin_cos();
        let toward = glam::DVec3::new(-sin, cos, 0.0);
        let normal = (toward - tangent * toward.dot(tangent))
            .try_normalize()
            .unwrap_or(glam::DVec3::Y);
        let path = Arc {
            start,
            tangent,
            normal,
            kappa: r.needle_kappa,
            length: r.spec.look_ahead,
        };
        let Some(found) = look_ahead_with(&path, &r.guarded, &r.ahead_samples) else {
            return;
        };
        self.route.ahead = Some(AheadView {
            obstacle: r.guarded[found.obstacle].name.clone(),
            index: found.obstacle,
            clearance: found.clearance,
            at: found.at,
        });
        let release = if self.route.hold.is_some() {
            RELEASE_CLEARANCE
        } else {
            0.0
        };
        if found.clearance >= release {
            self.route.hold = None;
            return;
        }
        // The arrival law's way runs into a margin: the plan decides until the funnel to the
        // target is clear again.
        self.leave_arrival_for_the_plan(time);
        let Some(r) = &self.route.replanner else {
            return;
        };
        let now_with = (self.schedule.roll, self.route.tracked_target);
        // At most `planner.rate` tries a second, whichever rule made the last one (this one, a
        // moved target, the tube): the path ahead is `look_ahead` mm long, so the tip is
        // still short of the margin at the next. Held, a new try also waits for the roll or
        // the target to change.
        let recently = r.spec.rate > 0.0 && !r.due(time);
        if recently
            || self
                .route
                .hold
                .as_ref()
                .is_some_and(|h| h.tried_with == now_with)
        {
            return;
        }
        let target = self.route.aim.unwrap_or(r.planned_target);
        let replanned = if r.spec.rate > 0.0 {
            self.replan(time, depth, target, ReplanReason::ObstacleAhead, obs)
        } else {
            Replanned::Refused
        };
        match replanned {
            Replanned::Found => self.route.hold = None,
            // The answer decides (`Steering::on_plan_answer`); the tip is still short of the
            // margin, as after a try made recently.
            Replanned::Asked => {}
            // Refused, or asked of the planner at least one period ago and not answered yet:
            // the tip may not go on towards the margin on a way nobody has checked.
            Replanned::Refused | Replanned::Pending => self.hold_if_ahead_enters(time, now_with),
        }
    }

    /// Hold the needle if the look-ahead's last finding enters a margin (kept from `since` if
    /// already held), after a try with the roll and tracked target `tried_with`.
    pub(super) fn hold_if_ahead_enters(
        &mut self,
        time: f64,
        tried_with: (f64, Option<glam::DVec3>),
    ) {
        let release = if self.route.hold.is_some() {
            RELEASE_CLEARANCE
        } else {
            0.0
        };
        let Some(a) = self.route.ahead.as_ref().filter(|a| a.clearance < release) else {
            return;
        };
        self.route.hold = Some(ObstacleHold {
            obstacle: a.obstacle.clone(),
            clearance: a.clearance,
            since: self.route.hold.as_ref().map_or(time, |h| h.since),
            tried_with,
        });
    }
}
