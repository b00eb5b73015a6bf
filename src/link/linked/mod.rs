//! A linked insertion: the controller side ([`Steering`] and [`SpeedGuard`]) driven by what a
//! tracker and a robot report over OpenIGTLink, on the wall clock. There is no truth here: the
//! path is the tracked tip (one [`Tick`] per tracker sample, with `error: None`), the error is
//! the measured one. Units: mm, s, rad.

use std::cell::OnceCell;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::DVec3;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::client::{ImageSample, LinkClient, LinkInput, RobotReport, TrackerSample};
use super::command::NeedleCommand;
use super::journal::{JournalSink, LinkRecord};
use super::received_image::{ImageThinner, JournalImage, ReceivedImage};
use crate::events::{Event, Observer, Tick};
use crate::scenario::Scenario;
use crate::sensing::CaptureTruth;
use crate::sensing::image::{FeedOutcome, FrameFeed};
use crate::shutdown::{self, StopCause};

mod journaling;
mod latency;
mod stop;
use crate::events::Alarm;
use crate::steering::{
    GuardChange, GuardInput, GuardLimits, GuardOutput, Resume, RollOrder, SpeedGuard, Steering,
};

/// How many sample-to-command latencies are kept for the quantiles (about 2.8 h at 20 Hz).
pub const LATENCY_WINDOW: usize = 200_000;

/// Samples whose arrival − acquisition times give the measured latency (link.clock_synced).
const LATENCY_SAMPLES: usize = 20;

/// A measured latency outside [0, this] s means the clocks are not synchronised after all.
const LATENCY_PLAUSIBLE: f64 = 2.0;

/// Roll within this of the target counts as arrived, rad.
const ROLL_ARRIVED: f64 = 0.05;

/// After the stop is sent, how long each peer has to read it and close its side before the
/// connections are dropped.
const CLOSE_LINGER: Duration = Duration::from_millis(200);

/// Counters and timings of a linked run.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct LinkedStats {
    /// Tracker samples used.
    pub tracker_samples: u64,
    /// Tracker samples refused as late or out of order (same or older clock slot).
    pub tracker_late: u64,
    /// Clock slots with no sample between two samples (dropouts).
    pub tracker_gaps: u64,
    /// Times the tracker's timestamps jumped by more than 1 s and its clock was re-anchored.
    pub tracker_resyncs: u64,
    /// Tracked target positions received (`link.target_device`).
    pub target_samples: u64,
    /// Robot state reports.
    pub robot_reports: u64,
    /// Commands sent.
    pub commands_sent: u64,
    /// Commands that could not be sent.
    pub commands_failed: u64,
    /// Alarms raised.
    pub alarms: u64,
    /// Messages of a device or type the link does not use (e.g. other tools of a PlusServer).
    pub ignored_messages: u64,
    /// Ultrasound frames received (with `link.image_device`).
    pub images: u64,
    /// Ultrasound frames in which the needle was found.
    pub image_detections: u64,
    /// Ultrasound frames that could not be used (not a 2D frame, degenerate matrix), or that
    /// came before the robot reported the inserted length.
    pub images_refused: u64,
    /// Why the last refused frame was refused.
    pub last_image_problem: Option<String>,
    /// The tracker latency compensated, s (`link.tracker_latency`, or measured).
    pub latency_compensated_s: f64,
    /// With `link.clock_synced`: the latency measured from the first samples' timestamps, s.
    pub latency_measured_s: Option<f64>,
    /// With `link.clock_synced`: why the measured latency was not used.
    pub latency_problem: Option<String>,
    /// Seconds from a tracker sample's arrival to the command that answers it, one per sample
    /// (the newest [`LATENCY_WINDOW`] at most, so a long session stays bounded).
    #[serde(skip)]
    pub latencies: Vec<f64>,
}

impl LinkedStats {
    /// The `q` quantile (0–1, nearest rank) of the sample-to-command latency, s.
    pub fn latency_quantile(&self, q: f64) -> Option<f64> {
        (!self.latencies.is_empty()).then(|| crate::stats::percentile(&self.latencies, q))
    }
}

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

/// The tracker's clock: samples are placed on slots of the scenario's tracker period by their
/// acquisition timestamps (differences only), so the fit sees the real spacing.
#[derive(Debug, Clone, Default)]
struct TrackerClock {
    origin: Option<f64>,
    last_slot: Option<u64>,
    last_arrival: Option<Instant>,
    last: Option<TrackerSample>,
    first_at: Option<f64>,
}

/// The robot's last state, with the roll unwrapped to a cumulative angle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct RobotTrack {
    last_arrival: Option<Instant>,
    depth: Option<f64>,
    roll: Option<f64>,
}

impl RobotTrack {
    /// Take a report; the roll is unwrapped next to the previous one (the first next to
    /// `reference`, the roll target, since a rotation matrix only holds the roll modulo 2π).
    fn update(&mut self, r: &RobotReport, reference: f64) {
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
}

/// What goes to the robot.
#[derive(Debug, Clone, Copy, Default)]
struct Commands {
    /// The cumulative roll the robot is asked for, rad.
    roll_target: f64,
    /// The last command's sequence number.
    seq: u64,
    /// The last command: when, its speed and its roll.
    last_sent: Option<(Instant, f64, f64)>,
    /// The plan last published: its revision and when.
    plan_sent: Option<(u32, Instant)>,
}

/// The ultrasound frames (with `link.image_device`).
#[derive(Debug, Clone, Default)]
struct Images {
    /// Detection and shape fit of the frames.
    feed: Option<FrameFeed>,
    /// The newest frame and what the feed made of it.
    last: Option<(Box<ImageSample>, FeedOutcome)>,
    /// In a replay: the newest frame the journal kept, still a JPEG.
    journaled: Option<Box<JournalImage>>,
    /// The newest frame as shown, built from `last` (or decoded from `journaled`) when first
    /// asked for, so frames no view shows cost nothing; emptied by every new frame.
    shown: OnceCell<Option<Arc<ReceivedImage>>>,
    /// Which frames the journal keeps.
    thinner: ImageThinner,
}

/// A linked insertion.
pub struct LinkedRun {
    steer: Steering,
    guard: SpeedGuard,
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
    last_guard: Option<GuardOutput>,
    stats: LinkedStats,
    finish: Option<LinkedFinish>,
    images: Images,
    /// Why the run was stopped from outside, once it was.
    stop_cause: Option<StopCause>,
    /// The final stop was sent and the connections closed.
    closed: bool,
    /// With `link.clock_synced`, arrival − acquisition of the first samples until measured.
    latency_samples: Option<Vec<f64>>,
}

impl LinkedRun {
    /// A linked run of `sc` (its `[link]` table says where the tracker and robot are) with a
    /// resume policy after stale data. Connections open in the background.
    pub fn new(sc: &Scenario, resume: Resume) -> Result<Self, String> {
        let client = LinkClient::open(&sc.link, &sc.ultrasound)?;
        Ok(Self::with_client(sc, resume, Some(client)))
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
            guard: SpeedGuard::new(limits, resume),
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
            tracker: TrackerClock::default(),
            robot: RobotTrack::default(),
            cmd: Commands {
                roll_target,
                ..Commands::default()
            },
            last_guard: None,
            stats: LinkedStats {
                latency_compensated_s: l.tracker_latency,
                ..LinkedStats::default()
            },
            finish: None,
            images: Images {
                feed: l.image_device.as_ref().map(|_| {
                    FrameFeed::new(
                        sc.ultrasound.clone(),
                        Xoshiro256PlusPlus::seed_from_u64(sc.monte_carlo.seed),
                    )
                }),
                ..Images::default()
            },
            stop_cause: None,
            closed: false,
            latency_samples: l.clock_synced.then(Vec::new),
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
        if self.closed {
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
            if self.finish.is_some() {
                return;
            }
            let now = Instant::now();
            if now >= end {
                return;
            }
            let due = self.cmd.last_sent.map_or(now, |(t, _, _)| {
                t + Duration::from_secs_f64(self.cfg.command_period)
            });
            let wait = due.min(end).saturating_duration_since(now);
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
                let running = self.finish.is_none();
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

    /// A tracker sample, journaled (after the run ended it only keeps the newest for the view).
    fn take_tracker<O: Observer>(&mut self, s: TrackerSample, obs: &mut O) {
        self.record(|run| LinkRecord::Tracker {
            at_ns: run.ns(s.arrival),
            acquired: s.acquired,
            position: s.position.to_array(),
            direction: s.direction.map(|d| d.to_array()),
        });
        if self.finish.is_some() {
            self.tracker.last_arrival = Some(s.arrival);
            self.tracker.last = Some(s);
        } else {
            self.on_tracker(s, obs);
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
        if self.finish.is_some() {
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

    /// A robot report, journaled.
    fn take_robot(&mut self, r: &RobotReport) {
        self.record(|run| LinkRecord::Robot {
            at_ns: run.ns(r.arrival),
            depth: r.depth,
            roll_wrapped: r.roll_wrapped,
        });
        self.robot.update(r, self.cmd.roll_target);
        self.stats.robot_reports += 1;
    }

    fn refuse_image(&mut self, why: String) {
        self.stats.images += 1;
        self.stats.images_refused += 1;
        self.stats.last_image_problem = Some(why);
    }

    /// An ultrasound frame: the needle's cross-section, the shape fit to the inserted length the
    /// robot reports, and that fit as the tracker's sample. A frame without the needle is a
    /// dropout; frames that stop coming make the tracker stale, and the guard stops the robot.
    fn on_image<O: Observer>(&mut self, img: Box<ImageSample>, requested: f64, obs: &mut O) {
        let (Some(feed), Some(inserted)) = (self.images.feed.as_mut(), self.robot.depth) else {
            self.refuse_image("an ultrasound frame before the robot's first report".into());
            return;
        };
        self.stats.images += 1;
        let out = feed.take(&img.frame, inserted);
        let sample = out.estimate.map(|e| TrackerSample {
            arrival: img.arrival,
            acquired: img.acquired,
            position: DVec3::new(e.x, e.y, inserted),
            direction: Some(DVec3::new(0.0, e.slope, 1.0).normalize()),
        });
        if out.detection.is_some() {
            self.stats.image_detections += 1;
        }
        let (t, at_ns) = (self.secs(img.arrival), self.ns(img.arrival));
        self.images.last = Some((img, out));
        self.images.shown = OnceCell::new();
        let speed = self.last_guard.map_or(0.0, |g| g.speed);
        if self.journal.is_some() && self.images.thinner.keep(t, inserted, speed) {
            let image = self
                .received_image()
                .map(|i| Box::new(JournalImage::encode(i)));
            if let Some(image) = image {
                self.record(|_| LinkRecord::Image { at_ns, image });
            }
        }
        if let Some(s) = sample {
            self.handle(LinkInput::Tracker(s), requested, obs);
        }
    }

    /// The clinician flips now (advisory or manual mode): the roll target moves by ±π unless a
    /// rotation is under way, the budget is spent, the data is not trusted or the run is over.
    /// Returns the reaction time to the advice, if there was advice.
    pub fn clinician_flip<O: Observer>(&mut self, obs: &mut O) -> Option<Option<f64>> {
        let now = self.now();
        self.record(|run| LinkRecord::Flip { at_ns: run.ns(now) });
        let trusted = self.last_guard.is_some_and(|g| g.may_decide);
        if self.finish.is_some() || self.rotating() || !trusted {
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

    /// The tracker clock slot of a sample: by its acquisition time, re-anchored on its arrival
    /// when the timestamps jump by more than 1 s against the arrival times (a tracker restart,
    /// a clock step), so one bad timestamp cannot stall the run.
    fn slot_of(&mut self, s: &TrackerSample, t: f64) -> u64 {
        let acquired = s.acquired.unwrap_or(t);
        let origin = *self.tracker.origin.get_or_insert(acquired);
        let slot = ((acquired - origin) / self.cfg.period).round();
        if let (Some(last), Some(last_arrival)) =
            (self.tracker.last_slot, self.tracker.last_arrival)
        {
            let expected = last as f64
                + (s.arrival
                    .saturating_duration_since(last_arrival)
                    .as_secs_f64()
                    / self.cfg.period)
                    .round()
                    .max(1.0);
            if !slot.is_finite() || (slot - expected).abs() * self.cfg.period > 1.0 {
                self.stats.tracker_resyncs += 1;
                self.tracker.origin = Some(acquired - expected * self.cfg.period);
                return expected as u64;
            }
        }
        slot.max(0.0) as u64
    }

    fn on_tracker<O: Observer>(&mut self, s: TrackerSample, obs: &mut O) {
        let t = self.secs(s.arrival);
        self.measure_latency(&s, t);
        let slot = self.slot_of(&s, t);
        if self.tracker.last_slot.is_some_and(|l| slot <= l) {
            self.stats.tracker_late += 1;
            return;
        }
        let first = self.tracker.first_at.is_none();
        if first {
            self.tracker.first_at = Some(t);
            obs.on_event(&Event::SensingStarted {
                time: t,
                depth: s.position.z,
            });
        }
        let since = t - self.tracker.first_at.unwrap_or(t);
        let speed = self.cmd.last_sent.map_or(0.0, |(_, v, _)| v);
        // Slots skipped between two samples are dropouts for the fit; a gap longer than the fit's
        // window clears it.
        let gaps = self.tracker.last_slot.map_or(0, |l| slot - l - 1);
        self.stats.tracker_gaps += gaps;
        let rotating = self.rotating();
        let gaps = if gaps >= self.steer.estimate_window_slots() {
            self.steer.reset_estimate();
            0
        } else {
            gaps
        };
        for _ in 0..gaps {
            let capture = CaptureTruth {
                z: s.position.z,
                y: f64::NAN,
                tan_theta: 0.0,
                speed,
            };
            self.steer.on_lateral_reading(None, &capture);
            self.steer
                .on_reading(t, since, s.position.z, None, &capture, true, obs);
        }
        self.tracker.last_slot = Some(slot);
        self.tracker.last_arrival = Some(s.arrival);
        self.tracker.last = Some(s);
        self.stats.tracker_samples += 1;
        // The tracked tangent's slope along depth, of y or of x (0 without a usable tangent).
        let slope = |of: fn(DVec3) -> f64| {
            s.direction
                .filter(|d| d.z > 1e-6)
                .map_or(0.0, |d| of(d) / d.z)
        };
        let tan_theta = slope(|d| d.y);
        let capture = CaptureTruth {
            z: s.position.z,
            y: s.position.y,
            tan_theta,
            speed,
        };
        // The pose's x is the cross-section's other coordinate: a 3D controller's x channel.
        if self.steer.wants_lateral() {
            let capture_x = CaptureTruth {
                y: s.position.x,
                tan_theta: slope(|d| d.x),
                ..capture
            };
            self.steer
                .on_lateral_reading(Some(s.position.x), &capture_x);
        }
        // No rotation starts on data the guard does not trust, nor while one is under way.
        let trusted = self.last_guard.is_some_and(|g| g.alarm.is_none()) || first;
        let hold = rotating || !trusted;
        let verdict = self.steer.on_reading(
            t,
            since,
            s.position.z,
            Some(s.position.y),
            &capture,
            hold,
            obs,
        );
        if let Some(order) = verdict.order {
            self.execute(order, t, s.position.z, obs);
        }
        if O::WANTS_TICKS {
            let theta = verdict.estimate.map_or(tan_theta, |e| e.dy_dz).atan();
            // The reconstructed path: the fitted deflection where the fit has one.
            let mut position = s.position;
            if let Some(e) = verdict.estimate {
                position.y = e.y;
            }
            obs.on_tick(&Tick {
                time: t,
                position,
                theta,
                roll: self.robot.roll.unwrap_or(self.cmd.roll_target),
                tip_roll: None,
                bevel: self.steer.bevel(),
                rotating: self.rotating(),
                speed,
                error: None,
                sensed: true,
                measured: verdict.measured,
                estimate: verdict.estimate,
                surface: verdict.decision.map(|d| d.s),
                reason: verdict.decision.map(|d| d.reason),
                flips: self.steer.flips(),
                target: self.steer.tracked_target(),
                robot_depth: self.robot.depth,
                transverse: self.steer.transverse_plane(),
                arrival_kept: self.steer.arrival_prediction().map(|a| a.kept.to_array()),
            });
        }
        if let Some(est) = verdict.estimate {
            let tip = DVec3::new(s.position.x, est.y, s.position.z);
            let dir = DVec3::new(0.0, est.dy_dz, 1.0).normalize();
            if let Some(c) = &self.client {
                c.publish(tip, dir, self.target(), self.cfg.target_radius);
            }
        }
        self.publish_plan(s.arrival);
    }

    /// Send the plan to the publish connection when it changed, and every 2 s (a viewer that
    /// connects late gets it too).
    fn publish_plan(&mut self, now: Instant) {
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

    fn execute<O: Observer>(&mut self, order: RollOrder, t: f64, depth: f64, obs: &mut O) {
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

    /// True while the robot's roll has not reached the roll target.
    pub fn rotating(&self) -> bool {
        self.robot
            .roll
            .is_some_and(|r| (r - self.cmd.roll_target).abs() > ROLL_ARRIVED)
    }

    /// Evaluate the guard and send the command when it changed or is due (or answers a sample).
    fn command<O: Observer>(&mut self, requested: f64, answers: Option<Instant>, obs: &mut O) {
        let connected = self
            .client
            .as_ref()
            .is_some_and(LinkClient::robot_connected);
        self.evaluate(requested, connected, answers, obs);
    }

    /// The guard's evaluation now, with the robot connection's state, journaled.
    fn evaluate<O: Observer>(
        &mut self,
        requested: f64,
        robot_connected: bool,
        answers: Option<Instant>,
        obs: &mut O,
    ) {
        let now = self.now();
        let before = (self.guard.state(), self.last_guard, self.finish);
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
        let (out, change) = self.guard.evaluate(&input);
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
        self.last_guard = Some(out);
        if self.finish.is_none() {
            if out.at_target && out.alarm.is_none() {
                self.finish = Some(LinkedFinish::TargetReached);
                let e = self
                    .tracker
                    .last
                    .map_or(f64::NAN, |s| s.position.y - self.cfg.target.y);
                obs.on_event(&Event::TargetReached {
                    time: t,
                    depth,
                    error: e,
                    out_of_plane: self.tracker.last.map_or(f64::NAN, |s| s.position.x),
                });
            } else if t >= self.cfg.max_time {
                self.finish = Some(LinkedFinish::TimedOut);
            }
        }
        let speed = if self.finish.is_some() {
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
        if sends || before != (self.guard.state(), self.last_guard, self.finish) {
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
    fn send(&mut self, speed: f64, now: Instant) {
        if self.closed {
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
        self.guard.release();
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
    /// The alarm in force.
    pub fn alarm(&self) -> Option<Alarm> {
        self.guard.alarm()
    }
    /// The last guard answer.
    pub fn guard_output(&self) -> Option<GuardOutput> {
        self.last_guard
    }
    /// The newest ultrasound frame and what the feed found in it (with `link.image_device`).
    pub fn last_image(&self) -> Option<(&ImageSample, &FeedOutcome)> {
        self.images.last.as_ref().map(|(i, o)| (&**i, o))
    }

    /// The newest ultrasound frame as shown: live, the newest received; in a replay, the
    /// newest the journal kept (at its image rate). Shared: a front end clones the handle.
    pub fn received_image(&self) -> Option<&Arc<ReceivedImage>> {
        self.images
            .shown
            .get_or_init(|| {
                if let Some(j) = &self.images.journaled {
                    return j.decode().ok().map(Arc::new);
                }
                let (sample, outcome) = self.images.last.as_ref()?;
                Some(Arc::new(ReceivedImage::of_sample(
                    self.image_index(),
                    sample,
                    *outcome,
                    &self.scenario.ultrasound,
                )))
            })
            .as_ref()
    }
    /// The newest tracker sample.
    pub fn last_sample(&self) -> Option<TrackerSample> {
        self.tracker.last
    }
    /// Age of the newest tracker sample, s.
    pub fn sample_age(&self) -> Option<f64> {
        self.tracker
            .last_arrival
            .map(|a| self.now().saturating_duration_since(a).as_secs_f64())
    }
    /// The robot's reported depth (mm) and cumulative roll (rad).
    pub fn robot_state(&self) -> (Option<f64>, Option<f64>) {
        (self.robot.depth, self.robot.roll)
    }
    /// The cumulative roll target sent to the robot, rad.
    pub fn roll_target(&self) -> f64 {
        self.cmd.roll_target
    }
    /// How the run ended, if it has.
    pub fn finish(&self) -> Option<LinkedFinish> {
        self.finish
    }
    /// The target depth, mm.
    pub fn target_depth(&self) -> f64 {
        self.cfg.target.z
    }

    /// Send speed 0 now (a few times over 30 ms, so one lost frame does not matter), e.g.
    /// before the front end disconnects.
    pub fn stop_motion(&mut self) {
        if self.closed {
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
