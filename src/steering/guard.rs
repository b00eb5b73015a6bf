//! The speed guard of a linked rig: the one place that decides what insertion speed may be sent
//! to a robot. Every safety rule of `docs/link.md` is a branch here, evaluated on each command
//! period, and each has a test. Units: mm, s.

use crate::events::Alarm;

/// The guard's fixed limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardLimits {
    /// Depth the needle may be inserted before the tracker first sees the tip, mm.
    pub pre_insertion: f64,
    /// How far past `pre_insertion` the blind insertion may go while the first sample is on its
    /// way (the tracker sees the tip only once it reaches the image plane), mm.
    pub blind_margin: f64,
    /// The target depth, mm.
    pub target_depth: f64,
    /// Within this distance of the target depth the insertion is done, mm.
    pub target_tolerance: f64,
    /// The needle must never go further than this past the target depth, mm.
    pub max_overshoot: f64,
    /// Hard speed limit, mm/s.
    pub max_speed: f64,
    /// Data older than this is stale, s.
    pub stale_after: f64,
    /// The command period, s: the speed is capped so one period cannot pass the target.
    pub command_period: f64,
    /// With [`Resume::AfterFresh`], how long the data must be fresh again, s.
    pub resume_after: f64,
}

/// How the needle moves again after a latched alarm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Resume {
    /// Only when the clinician presses again ([`SpeedGuard::release`]), with fresh data (the app).
    OnPress,
    /// After `resume_after` s of fresh data (headless).
    AfterFresh,
}

/// What the guard knows at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardInput {
    /// Now, s (any monotonic clock).
    pub now: f64,
    /// The speed asked for (the clinician's pedal or the scenario's profile), mm/s.
    pub requested: f64,
    /// True while connected to the robot.
    pub robot_connected: bool,
    /// Age of the robot's newest state, s (`None`: none yet: the guard waits, without an alarm).
    pub robot_age: Option<f64>,
    /// The robot's reported inserted length, mm.
    pub robot_depth: Option<f64>,
    /// Age of the tracker's newest sample, s (`None`: none yet).
    pub tracker_age: Option<f64>,
    /// The tracked tip depth in the insertion frame, mm.
    pub tracker_depth: Option<f64>,
    /// The controller side holds the needle before an obstacle ([`super::Steering::obstacle_hold`]):
    /// the path ahead enters a margin and no re-plan avoids it.
    pub obstacle_ahead: bool,
}

/// The guard's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardOutput {
    /// The speed to send, mm/s: in [0, max_speed].
    pub speed: f64,
    /// The alarm in force, if any.
    pub alarm: Option<Alarm>,
    /// True when flip decisions may be made on the tracker's data (it is fresh).
    pub may_decide: bool,
    /// True once the target depth is reached.
    pub at_target: bool,
    /// True until the robot's first state report: no motion, no alarm.
    pub waiting: bool,
    /// The depth the guard went by (the larger of the robot's and the tracker's), mm.
    pub depth: Option<f64>,
}

/// What changed at one evaluation, for the event log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GuardChange {
    /// An alarm was raised.
    Raised(Alarm),
    /// The alarm cleared and motion may resume.
    Cleared(Alarm),
}

/// The speed guard: stateful because alarms latch.
#[derive(Debug, Clone)]
pub struct SpeedGuard {
    limits: GuardLimits,
    resume: Resume,
    alarm: Option<Alarm>,
    fresh_since: Option<f64>,
    released: bool,
}

impl SpeedGuard {
    /// A guard with `limits` and a resume policy.
    pub fn new(limits: GuardLimits, resume: Resume) -> Self {
        Self {
            limits,
            resume,
            alarm: None,
            fresh_since: None,
            released: false,
        }
    }

    /// The limits.
    pub fn limits(&self) -> &GuardLimits {
        &self.limits
    }

    /// How motion resumes after a latched alarm.
    pub fn resume(&self) -> Resume {
        self.resume
    }

    /// The clinician pressed again: clears a latched alarm once the data is fresh.
    pub fn release(&mut self) {
        self.released = true;
    }

    /// The alarm in force.
    pub fn alarm(&self) -> Option<Alarm> {
        self.alarm
    }

    /// Everything an evaluation can change (the latched alarm, the fresh-data timer, a pending
    /// press): equal before and after means the evaluation changed nothing.
    pub fn state(&self) -> (Option<Alarm>, Option<f64>, bool) {
        (self.alarm, self.fresh_since, self.released)
    }

    /// Decide the speed for `input`; returns the answer and what changed.
    pub fn evaluate(&mut self, input: &GuardInput) -> (GuardOutput, Option<GuardChange>) {
        let l = self.limits;
        let fresh = |age: Option<f64>| age.is_some_and(|a| a.is_finite() && a <= l.stale_after);
        let depth = match (input.robot_depth, input.tracker_depth) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        let tracker_fresh = fresh(input.tracker_age);
        // The condition now, before latching.
        // Before the robot's first report the needle waits without an alarm: nothing is lost.
        let waiting = input.robot_age.is_none();
        let now_alarm = if waiting {
            None
        } else if !input.robot_connected {
            Some(Alarm::RobotDisconnected)
        } else if !fresh(input.robot_age) {
            Some(Alarm::RobotStale)
        } else if depth.is_some_and(|d| d > l.target_depth + l.max_overshoot) {
            Some(Alarm::PastTarget)
        } else if input.tracker_age.is_none() {
            depth
                .filter(|d| *d >= l.pre_insertion + l.blind_margin)
                .map(|_| Alarm::NoTrackerPastPreInsertion)
        } else if !tracker_fresh {
            Some(Alarm::TrackerStale)
        } else if input.obstacle_ahead {
            Some(Alarm::ObstacleAhead)
        } else {
            None
        };
        let mut change = None;
        match (self.alarm, now_alarm) {
            (_, Some(a)) => {
                if self.alarm != Some(a) {
                    change = Some(GuardChange::Raised(a));
                }
                self.alarm = Some(a);
                self.fresh_since = None;
                self.released = false;
            }
            (Some(old), None) if old.latches() => {
                let since = *self.fresh_since.get_or_insert(input.now);
                let clear = match self.resume {
                    Resume::AfterFresh => input.now - since >= l.resume_after,
                    Resume::OnPress => self.released,
                };
                if clear {
                    self.alarm = None;
                    self.fresh_since = None;
                    self.released = false;
                    change = Some(GuardChange::Cleared(old));
                }
            }
            (Some(old), None) => {
                self.alarm = None;
                change = Some(GuardChange::Cleared(old));
            }
            (None, None) => {}
        }
        let remaining = depth.map_or(l.target_depth, |d| l.target_depth - d);
        let at_target = remaining <= l.target_tolerance;
        let speed = if waiting || self.alarm.is_some() || at_target || !input.requested.is_finite()
        {
            0.0
        } else {
            // Capped so that one command period cannot carry the needle past the target.
            let approach = (remaining / l.command_period.max(1e-3)).max(0.0);
            input.requested.clamp(0.0, l.max_speed).min(approach)
        };
        let out = GuardOutput {
            speed,
            alarm: self.alarm,
            may_decide: tracker_fresh && self.alarm.is_none(),
            at_target,
            waiting,
            depth,
        };
        (out, change)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> GuardLimits {
        GuardLimits {
            pre_insertion: 5.0,
            blind_margin: 1.0,
            target_depth: 30.0,
            target_tolerance: 0.05,
            max_overshoot: 1.0,
            max_speed: 10.0,
            stale_after: 0.25,
            command_period: 0.05,
            resume_after: 0.25,
        }
    }

    fn healthy(now: f64, depth: f64) -> GuardInput {
        GuardInput {
            now,
            requested: 2.0,
            robot_connected: true,
            robot_age: Some(0.01),
            robot_depth: Some(depth),
            tracker_age: Some(0.02),
            tracker_depth: Some(depth),
            obstacle_ahead: false,
        }
    }

    #[test]
    fn healthy_data_passes_the_requested_speed() {
        let mut g = SpeedGuard::new(limits(), Resume::AfterFresh);
        let (out, change) = g.evaluate(&healthy(1.0, 10.0));
        assert_eq!(out.speed, 2.0);
        assert!(out.may_decide && out.alarm.is_none() && change.is_none());
    }

    #[test]
    fn speed_is_clamped_to_zero_and_the_hard_limit() {
        let mut g = SpeedGuard::new(limits(), Resume::AfterFresh);
        for (req, want) in [
            (-3.0, 0.0),
            (25.0, 10.0),
            (f64::NAN, 0.0),
            (f64::INFINITY, 0.0),
        ] {
            let out = g.evaluate(&GuardInput {
                requested: req,
                ..healthy(1.0, 10.0)
            });
            assert_eq!(out.0.speed, want, "requested {req}");
        }
    }

    #[test]
    fn an_obstacle_ahead_stops_the_needle_until_the_way_is_clear() {
        let mut g = SpeedGuard::new(limits(), Resume::OnPress);
        let ahead = GuardInput {
            obstacle_ahead: true,
            ..healthy(1.0, 12.0)
        };
        let (out, change) = g.evaluate(&ahead);
        assert_eq!(out.speed, 0.0);
        assert_eq!(out.alarm, Some(Alarm::ObstacleAhead));
        assert_eq!(change, Some(GuardChange::Raised(Alarm::ObstacleAhead)));
        // No automatic flip while it stands (the needle does not advance); the clinician's may.
        assert!(!out.may_decide);
        // Not a latching alarm: once the controller side's hold ends the needle goes on, no
        // press needed.
        let (out, change) = g.evaluate(&healthy(1.1, 12.0));
        assert_eq!(out.speed, 2.0);
        assert_eq!(change, Some(GuardChange::Cleared(Alarm::ObstacleAhead)));
        // Stale data outranks it: the alarm says what to fix first.
        let both = GuardInput {
            tracker_age: Some(1.0),
            ..ahead
        };
        assert_eq!(g.evaluate(&both).0.alarm, Some(Alarm::TrackerStale));
    }

    #[test]
    fn blind_insertion_stops_past_the_pre_insertion_without_tracker() {
        let mut g = SpeedGuard::new(limits(), Resume::AfterFresh);
        let blind = |d: f64| GuardInput {
            tracker_age: None,
            tracker_depth: None,
            ..healthy(1.0, d)
        };
        assert_eq!(g.evaluate(&blind(3.0)).0.speed, 2.0);
        let (out, change) = g.evaluate(&blind(6.0));
        assert_eq!(out.speed, 0.0);
        assert_eq!(out.alarm, Some(Alarm::NoTrackerPastPreInsertion));
        assert_eq!(
            change,
            Some(GuardChange::Raised(Alarm::NoTrackerPastPreInsertion))
        );
        assert!(!out.may_decide);
        // The first sample clears it at once: it is not a stale-data alarm.
        let (out, change) = g.evaluate(&healthy(1.1, 6.0));
        assert_eq!(out.speed, 2.0);
        assert_eq!(
            change,
            Some(GuardChange::Cleared(Alarm::NoTrackerPastPreInsertion))
        );
    }

    #[test]
    fn stale_tracker_stops_and_resumes_after_fresh_data_headless() {
        let mut g = SpeedGuard::new(limits(), Resume::AfterFresh);
        let stale = GuardInput {
            tracker_age: Some(0.3),
            ..healthy(2.0, 12.0)
        };
        let (out, change) = g.evaluate(&stale);
        assert_eq!((out.speed, out.may_decide), (0.0, false));
        assert_eq!(change, Some(GuardChange::Raised(Alarm::TrackerStale)));
        // Fresh again: held for resume_after, then released with an event.
        assert_eq!(g.evaluate(&healthy(2.1, 12.0)).0.speed, 0.0);
        assert!(!g.evaluate(&healthy(2.2, 12.0)).0.may_decide);
        let (out, change) = g.evaluate(&healthy(2.36, 12.0));
        assert_eq!(out.speed, 2.0);
        assert_eq!(change, Some(GuardChange::Cleared(Alarm::TrackerStale)));
    }

    #[test]
    fn stale_again_restarts_the_resume_wait() {
        let mut g = SpeedGuard::new(limits(), Resume::AfterFresh);
        let stale = |t| GuardInput {
            tracker_age: Some(1.0),
            ..healthy(t, 12.0)
        };
        g.evaluate(&stale(1.0));
        g.evaluate(&healthy(1.1, 12.0));
        g.evaluate(&stale(1.2));
        assert_eq!(g.evaluate(&healthy(1.36, 12.0)).0.speed, 0.0);
        assert_eq!(g.evaluate(&healthy(1.62, 12.0)).0.speed, 2.0);
    }

    #[test]
    fn in_the_app_only_a_new_press_resumes() {
        let mut g = SpeedGuard::new(limits(), Resume::OnPress);
        g.evaluate(&GuardInput {
            tracker_age: Some(0.5),
            ..healthy(1.0, 12.0)
        });
        assert_eq!(g.evaluate(&healthy(5.0, 12.0)).0.speed, 0.0);
        g.release();
        let (out, change) = g.evaluate(&healthy(5.1, 12.0));
        assert_eq!(out.speed, 2.0);
        assert_eq!(change, Some(GuardChange::Cleared(Alarm::TrackerStale)));
        // A press while the data is still stale does not count.
        g.evaluate(&GuardInput {
            tracker_age: Some(0.5),
            ..healthy(6.0, 12.0)
        });
        g.release();
        g.evaluate(&GuardInput {
            tracker_age: Some(0.5),
            ..healthy(6.1, 12.0)
        });
        assert_eq!(g.evaluate(&healthy(6.2, 12.0)).0.speed, 0.0);
    }

    #[test]
    fn robot_lost_or_stale_stops_motion() {
        let mut g = SpeedGuard::new(limits(), Resume::AfterFresh);
        let out = g
            .evaluate(&GuardInput {
                robot_connected: false,
                ..healthy(1.0, 12.0)
            })
            .0;
        assert_eq!(
            (out.speed, out.alarm),
            (0.0, Some(Alarm::RobotDisconnected))
        );
        let out = g
            .evaluate(&GuardInput {
                robot_age: Some(0.4),
                ..healthy(1.1, 12.0)
            })
            .0;
        assert_eq!((out.speed, out.alarm), (0.0, Some(Alarm::RobotStale)));
    }

    #[test]
    fn before_the_first_robot_report_the_needle_waits_without_an_alarm() {
        let mut g = SpeedGuard::new(limits(), Resume::AfterFresh);
        for connected in [false, true] {
            let (out, change) = g.evaluate(&GuardInput {
                robot_connected: connected,
                robot_age: None,
                robot_depth: None,
                ..healthy(0.1, 0.0)
            });
            assert_eq!((out.speed, out.alarm, change), (0.0, None, None));
            assert!(out.waiting);
        }
        assert_eq!(g.evaluate(&healthy(0.2, 0.0)).0.speed, 2.0);
    }

    #[test]
    fn stops_at_the_target_and_never_plans_past_it() {
        let mut g = SpeedGuard::new(limits(), Resume::AfterFresh);
        // 0.05 mm short: at most 1 mm/s so one 0.05 s period ends at the target.
        let out = g.evaluate(&healthy(1.0, 29.95)).0;
        assert!(out.speed <= 0.05 / 0.05 + 1e-12, "{}", out.speed);
        let out = g.evaluate(&healthy(1.0, 29.97)).0;
        assert_eq!((out.speed, out.at_target), (0.0, true));
        let out = g.evaluate(&healthy(1.0, 31.5)).0;
        assert_eq!((out.speed, out.alarm), (0.0, Some(Alarm::PastTarget)));
    }

    #[test]
    fn the_deeper_of_robot_and_tracker_depth_counts() {
        let mut g = SpeedGuard::new(limits(), Resume::AfterFresh);
        let out = g
            .evaluate(&GuardInput {
                robot_depth: Some(20.0),
                tracker_depth: Some(29.99),
                ..healthy(1.0, 0.0)
            })
            .0;
        assert_eq!(out.depth, Some(29.99));
        assert_eq!(out.speed, 0.0);
    }
}
