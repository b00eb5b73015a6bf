//! The robot's reports: its inserted length and its roll, unwrapped to a cumulative angle.

use std::time::Instant;

use super::LinkedRun;
use crate::link::client::RobotReport;
use crate::link::journal::LinkRecord;

/// Roll within this of the target counts as arrived, rad.
pub(super) const ROLL_ARRIVED: f64 = 0.05;

/// The robot's last state, with the roll unwrapped to a cumulative angle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct RobotTrack {
    pub(super) last_arrival: Option<Instant>,
    pub(super) depth: Option<f64>,
    pub(super) roll: Option<f64>,
}

impl RobotTrack {
    /// Take a report; the roll is unwrapped next to the previous one (the first next to
    /// `reference`, the roll target, since a rotation matrix only holds the roll modulo 2π).
    pub(super) fn update(&mut self, r: &RobotReport, reference: f64) {
        let prev = self.roll.unwrap_or(reference);
        let d = (r.roll_wrapped - prev).rem_euclid(std::f64::consts::TAU);
        let d = if d > std::f64::consts::PI {
            d - std::f64::consts::TAU
        } else {
            d
        };
        let roll = prev + d;
        self.roll = Some(roll);
        self.depth = Some(r.depth);
        self.last_arrival = Some(r.arrival);
    }
}

impl LinkedRun {
    /// A robot report, journaled.
    pub(super) fn take_robot(&mut self, r: &RobotReport) {
        self.record(|run| LinkRecord::Robot {
            at_ns: run.ns(r.arrival),
            depth: r.depth,
            roll_wrapped: r.roll_wrapped,
        });
        self.robot.update(r, self.cmd.roll_target);
        self.stats.robot_reports += 1;
    }

    /// True while the robot's roll has not reached the roll target.
    pub fn rotating(&self) -> bool {
        self.robot
            .roll
            .is_some_and(|r| (r - self.cmd.roll_target).abs() > ROLL_ARRIVED)
    }

    /// The robot's reported depth (mm) and cumulative roll (rad).
    pub fn robot_state(&self) -> (Option<f64>, Option<f64>) {
        (self.robot.depth, self.robot.roll)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(roll_wrapped: f64) -> RobotReport {
        RobotReport {
            arrival: Instant::now(),
            depth: 1.0,
            roll_wrapped,
        }
    }

    #[test]
    fn the_robot_roll_is_unwrapped_next_to_the_target_then_the_previous_report() {
        let pi = std::f64::consts::PI;
        let mut r = RobotTrack::default();
        // A needle that starts in mode 2 (target π) reported as −π is at π, not 2π away.
        r.update(&report(-pi), pi);
        assert!((r.roll.unwrap() - pi).abs() < 1e-12);
        // Turning on past π: 3.3 rad is reported as 3.3 − 2π.
        r.update(&report(3.3 - 2.0 * pi), pi);
        assert!((r.roll.unwrap() - 3.3).abs() < 1e-12);
        // Two full turns in small steps accumulate.
        let mut a = 3.3;
        while a < 3.3 + 4.0 * pi {
            a += 0.3;
            r.update(&report((a + pi).rem_euclid(2.0 * pi) - pi), pi);
        }
        assert!((r.roll.unwrap() - a).abs() < 1e-9, "{:?} vs {a}", r.roll);
    }
}
