//! `needlesteer rig`: a simulated tracker and needle robot behind one OpenIGTLink server, speaking
//! exactly the protocol of `docs/link.md`. The plant steps every millisecond of wall-clock time;
//! the tracker sends `NeedleTipToReference` at the scenario's rate once the tip is visible (like
//! PlusServer's `SendValidTransformsOnly`), after the scenario's latency; the robot sends
//! `NeedleBaseToRobot` at 50 Hz and obeys `NeedleCommand`, with a dead-man: no command for 0.5 s
//! → stop and hold. With `link.image_device` it also sends the synthetic transverse probe's
//! frames as IMAGE. Binds 127.0.0.1 unless told otherwise.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{IpAddr, Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::plant::RigPlant;
use crate::link::command::NeedleCommand;
use crate::link::frames::Frames;
use crate::link::igtl::{self, Content, Decoded, Decoder, Message, Timestamp, Transform};
use crate::link::image_frame::image_of_gray;
use crate::plant::TrialDraw;
use crate::scenario::{IDENTITY_4X4, Scenario};

/// Clients served at once; more are refused (each has a reader thread).
pub const MAX_CLIENTS: usize = 8;

/// Options of `needlesteer rig`.
#[derive(Debug, Clone, PartialEq)]
pub struct RigOptions {
    /// Address to listen on.
    pub bind: IpAddr,
    /// Port (0: any free port, printed).
    pub port: u16,
    /// Master seed and trial of the plant's draws.
    pub seed: u64,
    /// Trial index.
    pub trial: u64,
    /// Extra tracker dropout probability on top of the scenario's (0–1).
    pub dropout: f64,
    /// No command for this long stops the robot, s.
    pub deadman: f64,
    /// Robot state rate, Hz.
    pub robot_rate: f64,
    /// Stop after this many seconds (None: run until stopped).
    pub exit_after: Option<f64>,
    /// Stop when the first client that sent a command disconnects.
    pub once: bool,
    /// The tracker stops sending after this many seconds of motion (fault injection).
    pub tracker_stops_after: Option<f64>,
    /// ... for this many seconds of wall-clock time (None: for good).
    pub tracker_silent_for: Option<f64>,
}

impl Default for RigOptions {
    fn default() -> Self {
        Self {
            bind: IpAddr::from([127, 0, 0, 1]),
            port: 18944,
            seed: 1,
            trial: 0,
            dropout: 0.0,
            deadman: 0.5,
            robot_rate: 50.0,
            exit_after: None,
            once: false,
            tracker_stops_after: None,
            tracker_silent_for: None,
        }
    }
}

/// What the rig did, with the truth at the end.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RigSummary {
    /// Clients served.
    pub clients: u64,
    /// Connections refused because [`MAX_CLIENTS`] were already served.
    pub refused_clients: u64,
    /// Commands applied.
    pub commands: u64,
    /// Commands refused (malformed text).
    pub malformed_commands: u64,
    /// Messages dropped by the decoder (CRC, malformed, non-finite, unknown type).
    pub dropped_messages: u64,
    /// Dead-man stops.
    pub deadman_stops: u64,
    /// Ultrasound IMAGE frames sent (with `link.image_device`).
    pub image_frames: u64,
    /// Tracker frames sent.
    pub tracker_frames: u64,
    /// Tracker frames lost to dropout.
    pub tracker_dropouts: u64,
    /// Robot state frames sent.
    pub robot_frames: u64,
    /// Roll target changes (flips ordered).
    pub roll_changes: u64,
    /// Seconds served.
    pub duration_s: f64,
    /// True tip at the end, mm.
    pub tip_mm: [f64; 3],
    /// True deflection error at the end, mm: y − y of the target where it is then (it moves
    /// with `[target.motion]`).
    pub target_error_mm: f64,
    /// Where the true target was at the end, mm.
    pub target_mm: [f64; 3],
    /// Target positions the tracker sent (`link.target_device`; only with `[target.motion]`).
    pub target_frames: u64,
    /// Inserted length at the end, mm.
    pub inserted_mm: f64,
    /// Cumulative roll at the end, rad.
    pub roll_rad: f64,
    /// Highest speed applied, mm/s.
    pub max_speed_applied: f64,
    /// Speed applied when the rig stopped, mm/s (0 after a clean stop or the dead-man).
    pub speed_at_end: f64,
    /// The last valid command received, as received.
    pub last_command: Option<NeedleCommand>,
    /// When the last valid command arrived, s since the rig started.
    pub last_command_at_s: Option<f64>,
}

struct Client {
    id: u64,
    writer: TcpStream,
}

#[derive(Default)]
struct Shared {
    clients: Mutex<Vec<Client>>,
    command: Mutex<Option<(Instant, NeedleCommand)>>,
    commanders_gone: AtomicU64,
    commanders: AtomicU64,
    commands: AtomicU64,
    malformed: AtomicU64,
    dropped: AtomicU64,
    stop: AtomicBool,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A running rig: bound and serving in the background.
pub struct Rig {
    shared: Arc<Shared>,
    addr: SocketAddr,
    thread: Option<std::thread::JoinHandle<RigSummary>>,
}

impl Rig {
    /// Bind and start serving trial `opts.trial` of `sc`.
    pub fn start(sc: &Scenario, opts: &RigOptions) -> Result<Self, String> {
        let listener = TcpListener::bind((opts.bind, opts.port))
            .map_err(|e| format!("cannot listen on {}:{}: {e}", opts.bind, opts.port))?;
        let addr = listener
            .local_addr()
            .map_err(|e| format!("cannot read the bound address: {e}"))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| format!("cannot set up the listener: {e}"))?;
        let shared = Arc::new(Shared::default());
        let (sc, opts) = (sc.clone(), opts.clone());
        let worker = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("rig".into())
            .spawn(move || serve(&sc, &opts, &listener, &worker))
            .map_err(|e| format!("cannot start the rig: {e}"))?;
        Ok(Self {
            shared,
            addr,
            thread: Some(thread),
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The newest valid command received so far.
    pub fn last_command(&self) -> Option<NeedleCommand> {
        lock(&self.shared.command).map(|(_, c)| c)
    }

    /// True once it has stopped by itself (`exit_after`, `once`).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Stop and return the summary.
    pub fn stop(mut self) -> RigSummary {
        self.shared.stop.store(true, Ordering::Release);
        self.join()
    }

    /// Wait until it stops by itself and return the summary.
    pub fn join(&mut self) -> RigSummary {
        self.thread
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default()
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Instants `origin + k·period`, counted in whole periods so they do not drift.
struct Clock {
    origin: f64,
    period: f64,
    k: u64,
}

impl Clock {
    fn new(period: f64) -> Self {
        Self {
            origin: 0.0,
            period,
            k: 0,
        }
    }
    fn next(&self) -> f64 {
        self.origin + self.k as f64 * self.period
    }
    fn tick(&mut self) {
        self.k += 1;
    }
    fn restart(&mut self, origin: f64) {
        self.origin = origin;
        self.k = 0;
    }
}

fn broadcast(shared: &Shared, frame: &[u8]) {
    let mut clients = lock(&shared.clients);
    clients.retain_mut(|c| c.writer.write_all(frame).is_ok());
}

fn transform_frame(device: &str, t: Transform, acquired: Timestamp) -> Option<Vec<u8>> {
    igtl::encode(&Message {
        device_name: device.into(),
        timestamp: acquired,
        content: Content::Transform(t),
    })
    .ok()
}

/// The probe's next frame as an IMAGE message (the rig's reference frame is the insertion
/// frame), or `None` without a probe.
fn image_message(
    plant: &mut RigPlant,
    dt: f64,
    p: &crate::scenario::UltrasoundSpec,
    frames: &Frames,
    device: &str,
    acquired: Timestamp,
) -> Option<Vec<u8>> {
    let f = plant.image(dt)?;
    let image = image_of_gray(f.gray, f.record.plane_z, p, frames)?;
    igtl::encode(&Message {
        device_name: device.to_owned(),
        timestamp: acquired,
        content: Content::Image(image),
    })
    .ok()
}

fn serve(
    sc: &Scenario,
    opts: &RigOptions,
    listener: &TcpListener,
    shared: &Arc<Shared>,
) -> RigSummary {
    let mut rig = RigLoop::new(sc, opts);
    let started = Instant::now();
    loop {
        if shared.stop.load(Ordering::Acquire) {
            break;
        }
        let elapsed = started.elapsed().as_secs_f64();
        if opts.exit_after.is_some_and(|s| elapsed >= s) {
            break;
        }
        if opts.once
            && shared.commanders.load(Ordering::Acquire) > 0
            && shared.commanders_gone.load(Ordering::Acquire)
                >= shared.commanders.load(Ordering::Acquire)
        {
            break;
        }
        rig.accept_clients(listener, shared);
        // The plant catches up with the wall clock in 1 ms steps; inside a step it moves exactly
        // to each tracker and robot instant.
        while rig.sim_t + STEP <= elapsed {
            rig.step(opts, shared);
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    for c in lock(&shared.clients).drain(..) {
        let _ = c.writer.shutdown(Shutdown::Both);
        let _ = c.id;
    }
    rig.finish(shared, started)
}

/// The rig's simulated plant stepped in wall-clock steps of this length, s.
const STEP: f64 = 0.001;

/// What the rig keeps fixed from its start: from the scenario, and its clock's epoch.
struct RigSettings {
    /// Whether the target moves on its own (then it is tracked too).
    tracks_target: bool,
    /// The image plane's frame (identity), when images are sent.
    identity: Option<Frames>,
    max_speed: f64,
    tracker_period: f64,
    latency: f64,
    /// Unix seconds at the rig's start: its clock's stamps are this plus the simulated time.
    epoch: f64,
}

/// The rig's state between steps: the plant, its clocks, the frames on their way and the
/// summary so far.
struct RigLoop {
    sc: Scenario,
    plant: RigPlant,
    fixed: RigSettings,
    sim_t: f64,
    tracker: Clock,
    robot: Clock,
    /// Whether the needle has moved yet (the tracker's clock starts with the motion).
    moved: bool,
    /// Seconds spent moving.
    moving_time: f64,
    /// Frames sent at their due time (the tracker's latency).
    in_flight: VecDeque<(f64, Vec<u8>)>,
    /// The speed and roll applied.
    applied: (f64, f64),
    deadman_tripped: bool,
    /// Since when the tracker is silent (`--tracker-stops-after`).
    silent_since: Option<f64>,
    next_id: u64,
    summary: RigSummary,
}

impl RigLoop {
    fn new(sc: &Scenario, opts: &RigOptions) -> Self {
        let mut sc = sc.clone();
        sc.sensing.dropout = (sc.sensing.dropout + opts.dropout).clamp(0.0, 1.0);
        let plant = RigPlant::new(&sc, &TrialDraw::draw(&sc, opts.seed, opts.trial));
        let roll = plant.roll();
        let tracker_period = 1.0 / sc.sensing.rate;
        Self {
            fixed: RigSettings {
                tracks_target: !sc.target.motion.is_none(),
                identity: Frames::from_row_major(&IDENTITY_4X4).ok(),
                max_speed: sc.link.max_speed,
                tracker_period,
                latency: sc.sensing.latency,
                epoch: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0.0, |d| d.as_secs_f64()),
            },
            sim_t: 0.0,
            tracker: Clock::new(tracker_period),
            robot: Clock::new(1.0 / opts.robot_rate.max(1.0)),
            moved: false,
            moving_time: 0.0,
            in_flight: VecDeque::new(),
            applied: (0.0, roll),
            deadman_tripped: false,
            silent_since: None,
            next_id: 0,
            summary: RigSummary::default(),
            plant,
            sc,
        }
    }

    /// Take every client waiting on `listener` (up to [`MAX_CLIENTS`]), each read on a thread
    /// of its own.
    fn accept_clients(&mut self, listener: &TcpListener, shared: &Arc<Shared>) {
        loop {
            match listener.accept() {
                Ok((stream, _)) if lock(&shared.clients).len() >= MAX_CLIENTS => {
                    self.summary.refused_clients += 1;
                    let _ = stream.shutdown(Shutdown::Both);
                }
                Ok((stream, _)) => {
                    self.next_id += 1;
                    self.summary.clients += 1;
                    let _ = stream.set_nodelay(true);
                    let _ = stream.set_write_timeout(Some(Duration::from_millis(200)));
                    if let Ok(writer) = stream.try_clone() {
                        let id = self.next_id;
                        lock(&shared.clients).push(Client { id, writer });
                        let s = Arc::clone(shared);
                        let dev = self.sc.link.command_device.clone();
                        let _ = std::thread::Builder::new()
                            .name(format!("rig client {id}"))
                            .spawn(move || read_commands(&s, stream, &dev, id));
                    }
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(_) => break,
            }
        }
    }

    /// The speed and roll to apply now: the last command while it is fresh, else a stop with
    /// the roll held (the dead-man).
    fn command_now(&mut self, opts: &RigOptions, shared: &Shared) -> (f64, f64) {
        let now = Instant::now();
        let command = *lock(&shared.command);
        match command {
            Some((at, c)) if now.duration_since(at).as_secs_f64() <= opts.deadman => {
                self.deadman_tripped = false;
                (c.speed.clamp(0.0, self.fixed.max_speed), c.roll)
            }
            Some(_) => {
                if !self.deadman_tripped {
                    self.deadman_tripped = true;
                    self.summary.deadman_stops += 1;
                }
                (0.0, self.applied.1)
            }
            None => (0.0, self.applied.1),
        }
    }

    /// One step of [`STEP`] s: the command applied, the plant moved exactly to each tracker and
    /// robot instant inside it, and what is due sent.
    fn step(&mut self, opts: &RigOptions, shared: &Shared) {
        let (speed, roll) = self.command_now(opts, shared);
        if roll != self.applied.1 {
            self.summary.roll_changes += 1;
        }
        self.applied = (speed, roll);
        self.summary.max_speed_applied = self.summary.max_speed_applied.max(speed);
        if speed > 0.0 && !self.moved {
            // The tracker's clock starts with the motion, as a simulated session's does.
            self.moved = true;
            self.tracker.restart(self.sim_t);
        }
        let step_end = self.sim_t + STEP;
        loop {
            let t_next = self.tracker.next().min(self.robot.next()).min(step_end);
            self.plant.advance(t_next - self.sim_t, speed, roll);
            if speed > 0.0 {
                self.moving_time += t_next - self.sim_t;
            }
            self.sim_t = t_next;
            if self.sim_t >= self.tracker.next() {
                self.tracker.tick();
                self.tracker_instant(opts);
            }
            while self
                .in_flight
                .front()
                .is_some_and(|(due, _)| *due <= self.sim_t)
            {
                if let Some((_, frame)) = self.in_flight.pop_front() {
                    broadcast(shared, &frame);
                    self.summary.tracker_frames += 1;
                }
            }
            if self.sim_t >= self.robot.next() {
                self.robot.tick();
                self.robot_instant(shared);
            }
            if self.sim_t >= step_end {
                break;
            }
        }
    }

    /// A tracker instant: unless the tracker is silent or drops the reading, the tip's pose
    /// (and a moving target's, and an image) queued to go out after the latency.
    fn tracker_instant(&mut self, opts: &RigOptions) {
        let sim_t = self.sim_t;
        if self.silent_since.is_none()
            && opts
                .tracker_stops_after
                .is_some_and(|s| self.moving_time >= s)
        {
            self.silent_since = Some(sim_t);
        }
        let stopped = self.silent_since.is_some_and(|since| {
            opts.tracker_silent_for
                .is_none_or(|len| sim_t - since < len)
        });
        self.plant.follow_tip();
        if !self.plant.visible() || stopped {
            return;
        }
        // Dropouts (the scenario's plus --dropout) come from the tracker model.
        let Some(y) = self.plant.measure() else {
            self.summary.tracker_dropouts += 1;
            return;
        };
        let mut p = self.plant.tip();
        p.y = y;
        p.x = self.plant.measure_lateral();
        let f = self.plant.frame();
        let rot = [
            f.x_axis.x, f.x_axis.y, f.x_axis.z, f.y_axis.x, f.y_axis.y, f.y_axis.z, f.z_axis.x,
            f.z_axis.y, f.z_axis.z,
        ]
        .map(|v| v as f32);
        let t = Transform::from_rotation_translation(rot, [p.x as f32, p.y as f32, p.z as f32]);
        // Stamped with the capture instant on the rig's clock.
        let stamp = Timestamp::from_secs_f64(self.fixed.epoch + sim_t);
        let due = sim_t + self.fixed.latency;
        // A target that moves on its own is tracked too (a marker at the lesion), sent before
        // the tip's pose: the session hands it to the controller side before each reading.
        if self.fixed.tracks_target {
            let q = self.plant.target();
            let pose = Transform::from_rotation_translation(
                [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                [q.x as f32, q.y as f32, q.z as f32],
            );
            if let Some(frame) = transform_frame(&self.sc.link.target_device, pose, stamp) {
                self.summary.target_frames += 1;
                self.in_flight.push_back((due, frame));
            }
        }
        if let Some(frame) = transform_frame(&self.sc.link.tip_device, t, stamp) {
            self.in_flight.push_back((due, frame));
        }
        if let (Some(dev), Some(frames)) = (&self.sc.link.image_device, &self.fixed.identity)
            && let Some(frame) = image_message(
                &mut self.plant,
                self.fixed.tracker_period,
                &self.sc.ultrasound,
                frames,
                dev,
                stamp,
            )
        {
            self.summary.image_frames += 1;
            self.in_flight.push_back((due, frame));
        }
    }

    /// A robot instant: its pose (insertion depth and roll) sent at once.
    fn robot_instant(&mut self, shared: &Shared) {
        let r = self.plant.roll();
        let (c, s) = (r.cos() as f32, r.sin() as f32);
        let t = Transform::from_rotation_translation(
            [c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, self.plant.inserted() as f32],
        );
        let stamp = Timestamp::from_secs_f64(self.fixed.epoch + self.sim_t);
        if let Some(frame) = transform_frame(&self.sc.link.base_device, t, stamp) {
            broadcast(shared, &frame);
            self.summary.robot_frames += 1;
        }
    }

    /// The summary at the end, with the last command and the plant's final state.
    fn finish(mut self, shared: &Shared, started: Instant) -> RigSummary {
        let summary = &mut self.summary;
        let tip = self.plant.tip();
        if let Some((at, c)) = *lock(&shared.command) {
            summary.last_command = Some(c);
            summary.last_command_at_s = Some(at.saturating_duration_since(started).as_secs_f64());
        }
        summary.speed_at_end = self.applied.0;
        summary.commands = shared.commands.load(Ordering::Acquire);
        summary.malformed_commands = shared.malformed.load(Ordering::Acquire);
        summary.dropped_messages = shared.dropped.load(Ordering::Acquire);
        summary.duration_s = started.elapsed().as_secs_f64();
        summary.tip_mm = tip.to_array();
        let target = self.plant.target();
        summary.target_mm = target.to_array();
        summary.target_error_mm = tip.y - target.y;
        summary.inserted_mm = self.plant.inserted();
        summary.roll_rad = self.plant.roll();
        self.summary
    }
}

fn read_commands(shared: &Shared, mut stream: TcpStream, device: &str, id: u64) {
    let _ = stream.set_read_timeout(Some(Duration::from_millis(100)));
    let mut decoder = Decoder::new();
    let mut buf = vec![0u8; 16 * 1024];
    let mut commanded = false;
    'read: while !shared.stop.load(Ordering::Acquire) {
        let n = match stream.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => continue,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(_) => break,
        };
        decoder.push(&buf[..n]);
        loop {
            match decoder.next() {
                Ok(None) => break,
                Ok(Some(Decoded::Message(m))) => {
                    let Content::String(s) = &m.content else {
                        continue;
                    };
                    if m.device_name != device {
                        continue;
                    }
                    match NeedleCommand::parse(&s.text) {
                        Ok(c) => {
                            if !commanded {
                                commanded = true;
                                shared.commanders.fetch_add(1, Ordering::AcqRel);
                            }
                            shared.commands.fetch_add(1, Ordering::AcqRel);
                            *lock(&shared.command) = Some((Instant::now(), c));
                        }
                        Err(_) => {
                            shared.malformed.fetch_add(1, Ordering::AcqRel);
                        }
                    }
                }
                Ok(Some(Decoded::Dropped(_))) => {
                    shared.dropped.fetch_add(1, Ordering::AcqRel);
                }
                Err(_) => break 'read,
            }
        }
    }
    lock(&shared.clients).retain(|c| c.id != id);
    if commanded {
        shared.commanders_gone.fetch_add(1, Ordering::AcqRel);
    }
    let _ = stream.shutdown(Shutdown::Both);
}
