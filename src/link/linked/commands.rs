//! What goes to the robot: the speed guard's answer on every evaluation, the command stream
//! (the heartbeat and the answer to each sample), the rotations ordered and the plan published.

use std::time::{Duration, Instant};

use super::{LATENCY_WINDOW, LinkedFinish, LinkedRun};
use crate::events::{Alarm, Event, Observer};
use crate::link::client::LinkClient;
use crate::link::command::NeedleCommand;
use crate::link::journal::LinkRecord;
use crate::steering::{GuardChange, GuardInput, GuardOutput, RollOrder, SpeedGuard};

/// What goes to the robot.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Commands {
    /// The cumulative roll the robot is asked for, rad.
    pub(super) roll_target: f64,
    /// The last command's sequence number.
    pub(super) seq: u64,
    /// The last command: when, its speed and its roll.
    pub(super) last_sent: Option<(Instant, f64, f64)>,
    /// The plan last published: its revision and when.
    pub(super) plan_sent: Option<(u32, Instant)>,
}

/// The speed guard and its last answer.
pub(super) struct Guarded {
    pub(super) guard: SpeedGuard,
    pub(super) last: Option<GuardOutput>,
}

impl LinkedRun {
    /// Send the plan to the publish connection when it changed, and every 2 s (a viewer that
    /// connects late gets it too).
    pub(super) fn publish_plan(&mut self, now: Instant) {
        let (Some(c), Some(plan)) = (&self.client, self.steer.plan()) else {
            return;
        };
        let revision = self.steer.replans();
        let due = self.cmd.plan_sent.is_none_or(|(r, at)| {
            r != revision || now.saturating_duration_since(at) >= Duration::from_secs(2)
        });
        if due {
            c.publish_plan(&plan.polyline(2.0));
            self.cmd.plan_sent = Some((revision, now));
        }
    }

    pub(super) fn execute<O: Observer>(
        &mut self,
        order: RollOrder,
        t: f64,
        depth: f64,
        obs: &mut O,
    ) {
        self.cmd.roll_target += order.angle;
        obs.on_event(&Event::FlipStarted {
            number: order.number,
            time: t,
            depth,
            surface: order.decision.s,
            to_bevel: order.to_bevel,
            angle: order.angle,
            reason: order.decision.reason,
        });
    }

    /// Evaluate the guard and send the command when it changed or is due (or answers a sample).
    pub(super) fn command<O: Observer>(
        &mut self,
        requested: f64,
        answers: Option<Instant>,
        obs: &mut O,
    ) {
        let connected = self
            .client
            .as_ref()
            .is_some_and(LinkClient::robot_connected);
        self.evaluate(requested, connected, answers, obs);
    }

    /// The guard's evaluation now, with the robot connection's state, journaled.
    pub(super) fn evaluate<O: Observer>(
        &mut self,
        requested: f64,
        robot_connected: bool,
        answers: Option<Instant>,
        obs: &mut O,
    ) {
        let now = self.now();
        let before = (
            self.speed_guard.guard.state(),
            self.speed_guard.last,
            self.ending.finish,
        );
        let t = self.secs(now);
        let age = |a: Option<Instant>| a.map(|a| now.saturating_duration_since(a).as_secs_f64());
        let input = GuardInput {
            now: t,
            requested,
            robot_connected,
            robot_age: age(self.robot.last_arrival),
            robot_depth: self.robot.depth,
            tracker_age: age(self.tracker.last_arrival),
            tracker_depth: self.tracker.last.map(|s| s.position.z),
            obstacle_ahead: self.steer.obstacle_hold().is_some(),
        };
        let (out, change) = self.speed_guard.guard.evaluate(&input);
        let depth = out.depth.unwrap_or(0.0);
        match change {
            Some(GuardChange::Raised(alarm)) => {
                self.stats.alarms += 1;
                obs.on_event(&Event::Alarm {
                    time: t,
                    depth,
                    alarm,
                });
            }
            Some(GuardChange::Cleared(alarm)) => obs.on_event(&Event::AlarmCleared {
                time: t,
                depth,
                alarm,
            }),
            None => {}
        }
        self.speed_guard.last = Some(out);
        if self.ending.finish.is_none() {
            if out.at_target && out.alarm.is_none() {
                self.ending.finish = Some(LinkedFinish::TargetReached);
                let e = self
                    .tracker
                    .last
                    .map_or(f64::NAN, |s| s.position.y - self.cfg.target.y);
                obs.on_event(&Event::TargetReached {
                    time: t,
                    depth,
                    error: e,
                    lateral: self.tracker.last.map_or(f64::NAN, |s| s.position.x),
                });
            } else if t >= self.cfg.max_time {
                self.ending.finish = Some(LinkedFinish::TimedOut);
            }
        }
        let speed = if self.ending.finish.is_some() {
            0.0
        } else {
            out.speed
        };
        let due = self.cmd.last_sent.is_none_or(|(at, v, r)| {
            now.saturating_duration_since(at).as_secs_f64() >= self.cfg.command_period
                || v != speed
                || r != self.cmd.roll_target
        });
        // An evaluation that changed nothing and sent nothing has no effect: the journal leaves
        // it out (the app's link thread evaluates every few milliseconds).
        let sends = due || answers.is_some();
        if sends
            || before
                != (
                    self.speed_guard.guard.state(),
                    self.speed_guard.last,
                    self.ending.finish,
                )
        {
            self.record(|run| LinkRecord::Guard {
                at_ns: run.ns(now),
                requested,
                robot_connected,
                answers: answers.is_some(),
            });
        }
        if sends {
            self.send(speed, now);
            if let Some(a) = answers.filter(|_| self.replay.now.is_none()) {
                let l = &mut self.stats.latencies;
                if l.len() >= LATENCY_WINDOW {
                    l.drain(..LATENCY_WINDOW / 2);
                }
                l.push(Instant::now().saturating_duration_since(a).as_secs_f64());
            }
        }
    }

    /// Send `speed` with the roll target, stamped `now`: the instant of the evaluation or the
    /// stop that sent it, which the journal holds, so a replay's command period runs from the
    /// same instants as the live run's (not from the moment the bytes went out, which a busy
    /// machine delays by milliseconds).
    pub(super) fn send(&mut self, speed: f64, now: Instant) {
        if self.ending.closed {
            return;
        }
        self.cmd.seq += 1;
        let cmd = NeedleCommand {
            seq: self.cmd.seq,
            speed,
            roll: self.cmd.roll_target,
        };
        self.record(|run| LinkRecord::Sent {
            at_ns: run.ns(now),
            command: cmd,
        });
        let sent = match &self.client {
            Some(c) => c.send_command(&cmd),
            None => {
                self.replay.sent.push(cmd);
                true
            }
        };
        if sent {
            self.stats.commands_sent += 1;
        } else {
            self.stats.commands_failed += 1;
        }
        self.cmd.last_sent = Some((now, speed, self.cmd.roll_target));
    }

    /// The clinician pressed again: clears a latched alarm once the data is fresh.
    pub fn release(&mut self) {
        self.record(|run| LinkRecord::Release {
            at_ns: run.ns(run.now()),
        });
        self.speed_guard.guard.release();
    }

    /// Send speed 0 now (a few times over 30 ms, so one lost frame does not matter), e.g.
    /// before the front end disconnects.
    pub fn stop_motion(&mut self) {
        if self.ending.closed {
            return;
        }
        let now = self.now();
        self.record(|run| LinkRecord::StopMotion { at_ns: run.ns(now) });
        for _ in 0..3 {
            self.send(0.0, now);
            if self.replay.now.is_none() {
                std::thread::sleep(Duration::from_millis(10));
            }
        }
    }

    /// The cumulative roll target sent to the robot, rad.
    pub fn roll_target(&self) -> f64 {
        self.cmd.roll_target
    }

    /// The last guard answer.
    pub fn guard_output(&self) -> Option<GuardOutput> {
        self.speed_guard.last
    }

    /// The alarm in force.
    pub fn alarm(&self) -> Option<Alarm> {
        self.speed_guard.guard.alarm()
    }
}
