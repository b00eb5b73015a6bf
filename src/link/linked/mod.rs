//! A linked insertion: the controller side ([`Steering`] and [`SpeedGuard`]) driven by what a
//! tracker and a robot report over OpenIGTLink, on the wall clock. There is no truth here: the
//! path is the tracked tip (one [`Tick`] per tracker sample, with `error: None`), the error is
//! the measured one. Units: mm, s, rad.
//!
//! One file per concern: the tracker's samples and their clock (`tracker.rs`), the robot's
//! reports (`robot.rs`), the ultrasound frames (`images.rs`), the guard and the commands to the
//! robot (`commands.rs`), re-planning off the control thread (`replanning.rs`), the journal and
//! its replay (`journaling.rs`), stopping (`stop.rs`) and the counters (`stats.rs`); here, the
//! run itself: its settings, clocks and the pump that drives it.

use std::time::{Duration, Instant};

use glam::DVec3;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::client::{LinkClient, LinkInput};
use super::command::NeedleCommand;
use super::journal::{JournalSink, LinkRecord};
use crate::events::Observer;
use crate::scenario::Scenario;
use crate::sensing::image::FrameFeed;
use crate::shutdown::{self, StopCause};

mod commands;
mod images;
mod journaling;
mod replanning;
mod robot;
mod stats;
mod stop;
mod tracker;

use crate::steering::{GuardLimits, Resume, SpeedGuard, Steering};
use commands::{Commands, Guarded};
use images::Images;
use robot::RobotTrack;
pub use stats::{LATENCY_WINDOW, LinkedStats};
use tracker::TrackerClock;

/// After the stop is sent, how long each peer has to read it and close its side before the
/// connections are dropped.
const CLOSE_LINGER: Duration = Duration::from_millis(200);

/// How a linked run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinkedFinish {
    /// The measured depth reached the target depth.
    TargetReached,
    /// `insertion.max_time` ran out.
    TimedOut,
    /// Stopped from outside: a signal, the window closed, a panic
    /// ([`LinkedRun::stop_cause`] says which).
    Stopped,
}

/// How the run ended, once it has.
#[derive(Debug, Clone, Copy, Default)]
struct Ending {
    finish: Option<LinkedFinish>,
    /// Why the run was stopped from outside, once it was.
    stop_cause: Option<StopCause>,
    /// The final stop was sent and the connections closed.
    closed: bool,
}

/// The run's fixed settings, from the scenario.
#[derive(Debug, Clone, Copy)]
pub(super) struct Settings {
    /// The tracker's period, s.
    period: f64,
    /// The command heartbeat's period, s.
    command_period: f64,
    /// How long to wait for the connections, s.
    connect_timeout: f64,
    /// The target, mm.
    target: DVec3,
    /// The target's radius, mm.
    target_radius: f64,
    /// `insertion.max_time`, s.
    max_time: f64,
    /// The needle's nominal curvature, 1/mm (the kept-bevel prediction).
    pub(super) curvature: f64,
    /// The design's θ*, rad.
    pub(super) theta_max: f64,
}

/// The run's clocks.
#[derive(Debug, Clone, Copy)]
struct Clocks {
    /// When the run started.
    started: Instant,
    /// The wall clock (s since 1970) at `started`, for latencies against acquisition stamps.
    started_wall: f64,
    /// When the speed profile started ([`LinkedRun::step_profile`]), s.
    profile_start: Option<f64>,
}

/// A replay's state (both empty in a live run).
#[derive(Debug, Clone, Default)]
struct ReplayState {
    /// The instant of the record being replayed (None: the wall clock).
    now: Option<Instant>,
    /// The commands the replay sent for the record being replayed.
    sent: Vec<NeedleCommand>,
    /// The re-plan asked for and not yet answered: in a replay, until its answer's record; live,
    /// only once the planner's thread is gone (then answered at once).
    plan_request: Option<crate::planning::PlanRequest>,
}

/// A linked insertion.
pub struct LinkedRun {
    steer: Steering,
    speed_guard: Guarded,
    /// The connections (None: a replay, which reads a journal instead).
    client: Option<LinkClient>,
    pub(super) cfg: Settings,
    clock: Clocks,
    replay: ReplayState,
    /// What the controller side took in and sent, kept for the owner to drain
    /// ([`keep_records`](Self::keep_records)).
    journal: Option<JournalSink>,
    /// The scenario: its speed schedule, its probe's display, the journal's first record.
    scenario: Box<Scenario>,
    tracker: TrackerClock,
    robot: RobotTrack,
    cmd: Commands,
    stats: LinkedStats,
    images: Images,
    ending: Ending,
    /// The planner's thread, live among obstacles (`replanning.rs`).
    planner: Option<crate::planning::PlanWorker>,
}

impl LinkedRun {
    /// A linked run of `sc` (its `[link]` table says where the tracker and robot are) with a
    /// resume policy after stale data. Connections open in the background.
    pub fn new(sc: &Scenario, resume: Resume) -> Result<Self, String> {
        let client = LinkClient::open(&sc.link, &sc.ultrasound)?;
        let mut run = Self::with_client(sc, resume, Some(client));
        run.start_planner();
        Ok(run)
    }

    fn with_client(sc: &Scenario, resume: Resume, client: Option<LinkClient>) -> Self {
        let l = &sc.link;
        let mut steer = Steering::for_scenario(sc);
        steer.set_latency_compensation(l.tracker_latency);
        let roll_target = if steer.bevel() > 0 {
            0.0
        } else {
            std::f64::consts::PI
        };
        let limits = GuardLimits {
            pre_insertion: sc.needle.pre_insertion,
            blind_margin: 1.0,
            target_depth: sc.insertion.depth,
            target_tolerance: 0.05,
            max_overshoot: 1.0,
            max_speed: l.max_speed,
            stale_after: l.stale_after,
            command_period: l.command_period,
            resume_after: 0.25,
        };
        Self {
            steer,
            speed_guard: Guarded {
                guard: SpeedGuard::new(limits, resume),
                last: None,
            },
            client,
            cfg: Settings {
                period: 1.0 / sc.sensing.rate,
                command_period: l.command_period,
                connect_timeout: l.connect_timeout,
                target: DVec3::new(sc.target.lateral, sc.target.deflection, sc.insertion.depth),
                target_radius: sc.target.radius,
                max_time: sc.max_time(),
                curvature: sc.needle.curvature,
                theta_max: sc.design.theta_max,
            },
            clock: Clocks {
                started: Instant::now(),
                started_wall: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0.0, |d| d.as_secs_f64()),
                profile_start: None,
            },
            replay: ReplayState::default(),
            journal: None,
            scenario: Box::new(sc.clone()),
            tracker: TrackerClock {
                latency_samples: l.clock_synced.then(Vec::new),
                ..TrackerClock::default()
            },
            robot: RobotTrack::default(),
            cmd: Commands {
                roll_target,
                ..Commands::default()
            },
            stats: LinkedStats {
                latency_compensated_s: l.tracker_latency,
                ..LinkedStats::default()
            },
            images: Images {
                feed: l.image_device.as_ref().map(|_| {
                    FrameFeed::new(
                        sc.ultrasound.clone(),
                        Xoshiro256PlusPlus::seed_from_u64(sc.monte_carlo.seed),
                    )
                }),
                ..Images::default()
            },
            ending: Ending::default(),
            planner: None,
        }
    }

    /// Now: the wall clock, or in a replay the instant of the record being replayed.
    fn now(&self) -> Instant {
        self.replay.now.unwrap_or_else(Instant::now)
    }

    /// Nanoseconds since the run started, for the journal.
    fn ns(&self, at: Instant) -> u64 {
        u64::try_from(at.saturating_duration_since(self.clock.started).as_nanos())
            .unwrap_or(u64::MAX)
    }

    /// Seconds since the run started (in a replay: to the record being replayed).
    pub fn time(&self) -> f64 {
        self.secs(self.now())
    }

    fn secs(&self, at: Instant) -> f64 {
        at.saturating_duration_since(self.clock.started)
            .as_secs_f64()
    }

    /// Handle what has arrived and what arrives for up to `budget`, and keep the command
    /// stream going, with the clinician (or the profile) asking for `requested` mm/s. A zero
    /// budget handles only what is waiting (never blocks). Returns early when the run ends.
    pub fn pump<O: Observer>(&mut self, requested: f64, budget: Duration, obs: &mut O) {
        if self.ending.closed {
            return;
        }
        let end = Instant::now() + budget;
        loop {
            if let Some(cause) = shutdown::requested() {
                self.halt(cause, obs);
                return;
            }
            self.command(requested, None, obs);
            // Drained even after the end, so nothing piles up while the robot holds.
            while let Some(input) = self.client.as_ref().and_then(LinkClient::try_recv) {
                self.handle(input, requested, obs);
            }
            self.take_plan_answer(obs);
            if self.ending.finish.is_some() {
                return;
            }
            let now = Instant::now();
            if now >= end {
                return;
            }
            let due = self.cmd.last_sent.map_or(now, |(t, _, _)| {
                t + Duration::from_secs_f64(self.cfg.command_period)
            });
            let mut wait = due.min(end).saturating_duration_since(now);
            if self.steer.replan_pending() {
                wait = wait.min(replanning::ANSWER_POLL);
            }
            let waited = self
                .client
                .as_ref()
                .and_then(|c| c.recv(wait.max(Duration::from_micros(100))));
            if let Some(input) = waited {
                self.handle(input, requested, obs);
            }
        }
    }

    fn handle<O: Observer>(&mut self, input: LinkInput, requested: f64, obs: &mut O) {
        match input {
            LinkInput::Tracker(s) => {
                let arrival = s.arrival;
                let running = self.ending.finish.is_none();
                self.take_tracker(s, obs);
                if running {
                    self.command(requested, Some(arrival), obs);
                }
            }
            LinkInput::Robot(r) => self.take_robot(&r),
            LinkInput::Target(t) => self.take_target(t, obs),
            LinkInput::Image(img) => self.on_image(img, requested, obs),
            LinkInput::BadImage(why) => self.refuse_image(why),
            LinkInput::Ignored => self.stats.ignored_messages += 1,
        }
    }

    /// Where the tracker sees the target, journaled: the controller side steers to it from now
    /// on and, among obstacles, re-plans to it (`Steering::on_target`).
    pub(super) fn take_target<O: Observer>(&mut self, t: crate::link::TargetSample, obs: &mut O) {
        self.record(|run| LinkRecord::Target {
            at_ns: run.ns(t.arrival),
            position: t.position.to_array(),
        });
        self.stats.target_samples += 1;
        if self.ending.finish.is_some() {
            return;
        }
        let time = self.secs(t.arrival);
        let depth = self.depth_now();
        self.steer.on_target(t.position, time, depth, obs);
    }

    /// The tip's depth as last known: the tracker's, else the robot's inserted length, mm.
    pub(super) fn depth_now(&self) -> f64 {
        self.tracker
            .last
            .map(|s| s.position.z)
            .or(self.robot.depth)
            .unwrap_or(0.0)
    }

    /// Where the target is now, mm: where the tracker last saw it, or the scenario's.
    pub fn target(&self) -> DVec3 {
        self.steer.tracked_target().unwrap_or(self.cfg.target)
    }

    /// The clinician flips now (advisory or manual mode): the roll target moves by ±π unless a
    /// rotation is under way, the budget is spent, the data is not trusted or the run is over.
    /// Returns the reaction time to the advice, if there was advice.
    pub fn clinician_flip<O: Observer>(&mut self, obs: &mut O) -> Option<Option<f64>> {
        let now = self.now();
        self.record(|run| LinkRecord::Flip { at_ns: run.ns(now) });
        let trusted = self.speed_guard.last.is_some_and(|g| g.may_decide);
        if self.ending.finish.is_some() || self.rotating() || !trusted {
            return None;
        }
        let t = self.secs(now);
        let depth = self.tracker.last.map_or(0.0, |s| s.position.z);
        let (order, reaction) = self.steer.clinician_flip(t, depth, obs)?;
        self.execute(order, t, depth, obs);
        Some(reaction)
    }

    /// Choose who executes flips (clears pending advice).
    pub fn set_authority(&mut self, a: crate::steering::Authority) {
        self.record(|run| LinkRecord::Authority {
            at_ns: run.ns(run.now()),
            authority: a,
        });
        self.steer.set_authority(a);
    }

    /// Wait until the tracker and the robot connections are up, at most `link.connect_timeout`;
    /// the error names what could not be reached and why.
    pub fn wait_connected(&self) -> Result<(), String> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.cfg.connect_timeout);
        let Some(client) = self.client.as_ref() else {
            return Err("a replay has no connections".into());
        };
        while !(client.robot_connected() && client.tracker_connected()) {
            if let Some(cause) = shutdown::requested() {
                return Err(format!("{} before the link was up", cause.describe()));
            }
            if Instant::now() >= deadline {
                let why: Vec<String> = client
                    .status()
                    .into_iter()
                    .filter(|c| !c.connected)
                    .map(|c| {
                        format!(
                            "{} ({}): {}",
                            c.url,
                            c.roles.join("+"),
                            c.last_error.unwrap_or_else(|| "no answer".into())
                        )
                    })
                    .collect();
                return Err(format!(
                    "not connected after link.connect_timeout = {} s: {}",
                    self.cfg.connect_timeout,
                    why.join("; ")
                ));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(())
    }

    /// One pump of `budget` at the scenario's speed schedule (`[[insertion.schedule]]`), timed
    /// from the first call.
    pub fn step_profile<O: Observer>(&mut self, budget: Duration, obs: &mut O) {
        let start = *self.clock.profile_start.get_or_insert(self.time());
        let v = self.scenario.scheduled_speed(self.time() - start);
        self.pump(v, budget, obs);
    }

    /// The controller side.
    pub fn steering(&self) -> &Steering {
        &self.steer
    }
    /// The link (None in a replay).
    pub fn client(&self) -> Option<&LinkClient> {
        self.client.as_ref()
    }

    /// Per-connection state (empty in a replay).
    pub fn connections(&self) -> Vec<super::client::ConnectionStatus> {
        self.client
            .as_ref()
            .map(LinkClient::status)
            .unwrap_or_default()
    }
    /// Counters and timings.
    pub fn stats(&self) -> &LinkedStats {
        &self.stats
    }

    /// How the run ended, if it has.
    pub fn finish(&self) -> Option<LinkedFinish> {
        self.ending.finish
    }
    /// The target depth, mm.
    pub fn target_depth(&self) -> f64 {
        self.cfg.target.z
    }
}
