//! The app's link worker: a [`LinkedRun`] on its own thread, so the command heartbeat and the
//! safety guard keep their period whatever the frame rate (a minimised window, a slow frame),
//! and the UI never waits on the network. The UI hands it the clinician's speed, presses,
//! flips and mode changes, and takes back ticks, events and the latest measured view.

use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::events::Alarm;
use crate::events::{Event, Observer, Tick};
use crate::insertion::{Insertion, Step};
use crate::link::{ConnectionStatus, LinkedFinish, LinkedRun, MeasuredView, ReceivedImage};
use crate::scenario::Scenario;
use crate::scene::{PathPoint, SceneSnapshot, SceneStatic};
use crate::steering::Authority;

/// How long one pump of the worker lasts, s (its loop then reads the clinician's controls
/// again).
const PUMP_STEP_S: f64 = 0.005;
use crate::steering::Resume;

/// What the worker reports to the UI.
#[derive(Debug, Clone)]
pub enum Feed {
    /// A tracker sample's tick.
    Tick(Box<Tick>),
    /// An event.
    Event(Event),
    /// A clinician flip happened; the reaction time to the advice, if there was advice, s.
    Flipped(Option<f64>),
}

/// The link's state for the overlay and the Rig panel.
#[derive(Debug, Clone)]
pub struct LinkStatus {
    /// The measured view.
    pub view: MeasuredView,
    /// Per connection.
    pub connections: Vec<ConnectionStatus>,
    /// The guard's alarm in force.
    pub alarm: Option<Alarm>,
    /// Waiting for the robot's first state report.
    pub waiting: bool,
    /// Age of the newest tracker sample, s.
    pub sample_age: Option<f64>,
    /// Tracker samples per second over the last second.
    pub sample_rate: f64,
    /// Tracker samples lost (clock slots with no sample) or refused as late.
    pub dropped: u64,
    /// Speed sent to the robot, mm/s.
    pub speed_sent: f64,
    /// The robot's reported depth, mm.
    pub robot_depth: Option<f64>,
    /// How the run ended.
    pub finish: Option<LinkedFinish>,
    /// The newest ultrasound frame (with `link.image_device`), shared: the status is cloned
    /// every UI frame, the image only when a new one arrives.
    pub image: Option<Arc<ReceivedImage>>,
    /// The plan the controller side follows around the obstacles, shared like the image, and
    /// its revision (the re-plans so far).
    pub plan: (u32, Option<Arc<crate::planning::Plan>>),
}

impl LinkStatus {
    /// The scene snapshot of what was measured, with the newest received frame drawn on its
    /// own plane.
    pub fn snapshot<'a>(
        &'a self,
        scene: &'a SceneStatic,
        path: &'a [PathPoint],
    ) -> SceneSnapshot<'a> {
        let snap = self.view.snapshot_with_image(
            scene,
            path,
            self.image.as_deref().map(ReceivedImage::view),
        );
        SceneSnapshot {
            plan: self.plan.1.as_deref(),
            plan_revision: self.plan.0,
            ..snap
        }
    }
}

struct Controls {
    requested: f64,
    press: bool,
    flip: bool,
    authority: Option<Authority>,
    stop: bool,
    status: LinkStatus,
}

struct FeedObserver<'a>(&'a Sender<Feed>);

impl Observer for FeedObserver<'_> {
    fn on_tick(&mut self, tick: &Tick) {
        let _ = self.0.send(Feed::Tick(Box::new(*tick)));
    }
    fn on_event(&mut self, event: &Event) {
        let _ = self.0.send(Feed::Event(event.clone()));
    }
}

/// A linked run owned by a worker thread.
pub struct LinkWorker {
    controls: Arc<Mutex<Controls>>,
    feed: Receiver<Feed>,
    thread: Option<JoinHandle<()>>,
    /// The tracker's URL.
    pub tracker: String,
    /// The robot's URL.
    pub robot: String,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl LinkWorker {
    /// Connect `sc` (its `[link]` table names the tracker and robot) in the background. Motion
    /// resumes after a stale-data alarm only on a new press ([`press`](Self::press)). With
    /// `journal`, what the controller side takes in is written there for replay (`link.jsonl.gz`).
    pub fn start(
        sc: &Scenario,
        authority: Authority,
        journal: Option<&std::path::Path>,
    ) -> Result<Self, String> {
        let mut run = LinkedRun::new(sc, Resume::OnPress)?;
        // Before anything the journal must hold (the authority is its first action).
        if let Some(path) = journal
            && let Err(e) = run.journal_to(path)
        {
            eprintln!("warning: {e}: this linked run cannot be replayed");
        }
        run.set_authority(authority);
        let controls = Arc::new(Mutex::new(Controls {
            requested: 0.0,
            press: false,
            flip: false,
            authority: None,
            stop: false,
            status: status_of(
                &run,
                0.0,
                (
                    run.steering().replans(),
                    run.steering().plan().cloned().map(Arc::new),
                ),
            ),
        }));
        let (tx, feed) = channel();
        let controls_for_worker = Arc::clone(&controls);
        let thread = std::thread::Builder::new()
            .name("linked rig".into())
            .spawn(move || worker(run, &controls_for_worker, &tx))
            .map_err(|e| format!("cannot start the link thread: {e}"))?;
        Ok(Self {
            controls,
            feed,
            thread: Some(thread),
            tracker: sc.link.tracker.clone().unwrap_or_default(),
            robot: sc.link.robot.clone().unwrap_or_default(),
        })
    }

    /// The speed the clinician asks for now, mm/s.
    pub fn request(&self, speed: f64) {
        lock(&self.controls).requested = speed;
    }

    /// The clinician pressed the insert control again (clears a latched alarm once fresh).
    pub fn press(&self) {
        lock(&self.controls).press = true;
    }

    /// The clinician flips (advisory/manual modes).
    pub fn flip(&self) {
        lock(&self.controls).flip = true;
    }

    /// Change who flips.
    pub fn set_authority(&self, a: Authority) {
        lock(&self.controls).authority = Some(a);
    }

    /// Everything reported since the last call.
    pub fn drain(&self) -> Vec<Feed> {
        self.feed.try_iter().collect()
    }

    /// The latest status (the run's state when it started, until the worker's first pass).
    pub fn status(&self) -> LinkStatus {
        lock(&self.controls).status.clone()
    }
}

impl LinkWorker {
    /// Stop: the worker sends speed 0 with the roll held, closes the connections and ends
    /// (waited for here). Dropping the rig does the same.
    pub fn stop(&mut self) {
        lock(&self.controls).stop = true;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for LinkWorker {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Not a call of `insertion::drive` (each step is one `Insertion::take_step`): between pumps the clinician's presses, flips and changes of
/// authority reach the run (a pace only says the next step), and the worker goes on after the
/// run ends, keeping the zero-speed heartbeat until the clinician disconnects.
fn worker(mut run: LinkedRun, controls: &Mutex<Controls>, tx: &Sender<Feed>) {
    let mut window: (Instant, u64) = (Instant::now(), 0);
    let mut rate = 0.0;
    loop {
        let (requested, press, flip, authority, stop) = {
            let mut c = lock(controls);
            (
                c.requested,
                std::mem::take(&mut c.press),
                std::mem::take(&mut c.flip),
                c.authority.take(),
                c.stop,
            )
        };
        if stop {
            run.stop_motion();
            return;
        }
        let mut obs = FeedObserver(tx);
        if press {
            run.release();
        }
        if let Some(a) = authority {
            run.set_authority(a);
        }
        if flip && let Some(reaction) = run.clinician_flip(&mut obs) {
            let _ = tx.send(Feed::Flipped(reaction));
        }
        // One step through the run interface: 5 ms of the pump at the clinician's speed.
        let step = Step::Commanded {
            dt: PUMP_STEP_S,
            speed: requested,
        };
        // A linked run's steps cannot fail (the pump returns after its budget).
        let _ = run.take_step(step, &mut obs);
        let samples = run.stats().tracker_samples;
        let elapsed = window.0.elapsed().as_secs_f64();
        if elapsed >= 1.0 {
            rate = (samples - window.1) as f64 / elapsed;
            window = (Instant::now(), samples);
        }
        let plan = {
            let held = &lock(controls).status.plan;
            let now = (run.steering().replans(), run.steering().plan().is_some());
            if (held.0, held.1.is_some()) == now {
                held.clone()
            } else {
                (now.0, run.steering().plan().cloned().map(Arc::new))
            }
        };
        let status = status_of(&run, rate, plan);
        lock(controls).status = status;
        if run.finish().is_some() {
            // Hold: keep the zero-speed heartbeat going until the clinician disconnects.
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

/// What the UI is shown of `run`, with `rate` tracker samples per second.
fn status_of(
    run: &LinkedRun,
    rate: f64,
    plan: (u32, Option<Arc<crate::planning::Plan>>),
) -> LinkStatus {
    let guard = run.guard_output();
    LinkStatus {
        view: run.measured_view(),
        connections: run.connections(),
        alarm: run.alarm(),
        waiting: guard.is_none_or(|g| g.waiting),
        sample_age: run.sample_age(),
        sample_rate: rate,
        dropped: run.stats().tracker_gaps + run.stats().tracker_late,
        speed_sent: guard.map_or(0.0, |g| g.speed),
        robot_depth: run.robot_state().0,
        finish: run.finish(),
        image: run.received_image().cloned(),
        plan,
    }
}
