//! The safety alarms: why the speed guard ([`crate::steering::SpeedGuard`]) holds the
//! needle, what the clinician reads, and which latch.

/// Why the guard holds the needle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Alarm {
    /// No connection to the robot.
    RobotDisconnected,
    /// The robot's state is older than `stale_after`.
    RobotStale,
    /// The tracker's newest sample is older than `stale_after`.
    TrackerStale,
    /// Past the blind pre-insertion with no tracker sample yet.
    NoTrackerPastPreInsertion,
    /// The needle went more than the allowed overshoot past the target depth.
    PastTarget,
    /// The tip's path ahead with the bevel kept enters an obstacle's margin and no re-plan
    /// avoids it (`planner.look_ahead`).
    ObstacleAhead,
}

impl Alarm {
    /// What the clinician reads.
    pub fn message(&self) -> &'static str {
        match self {
            Alarm::RobotDisconnected => "robot not connected: motion stopped",
            Alarm::RobotStale => "robot state stale: motion stopped",
            Alarm::TrackerStale => "tracker data stale: motion stopped, no flip decisions",
            Alarm::NoTrackerPastPreInsertion => {
                "the tracker has not seen the tip past the pre-insertion: motion stopped"
            }
            Alarm::PastTarget => "needle past the target depth: motion stopped",
            Alarm::ObstacleAhead => {
                "the path ahead enters an obstacle's margin and no re-plan avoids it: motion stopped"
            }
        }
    }

    /// True for alarms during which the guidance derived from the tracked data (the
    /// prediction at the target, the flip cue) is withheld: all but the hold before an obstacle,
    /// where the data is fresh and a flip may be what clears the way.
    pub fn withholds_guidance(&self) -> bool {
        !matches!(self, Alarm::ObstacleAhead)
    }

    /// True for alarms that latch: motion resumes only per the guard's resume policy.
    pub fn latches(&self) -> bool {
        matches!(
            self,
            Alarm::TrackerStale | Alarm::RobotStale | Alarm::RobotDisconnected
        )
    }
}
