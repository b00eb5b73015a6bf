//! One run of a scenario as the app shows it: the session, the needle path and the plot
//! history, advanced together. Used for the live session and for replays.

use crate::events::{Event, Observer, Tick};
use crate::plant::TrialDraw;
use crate::scenario::Scenario;
use crate::scene::{PathRecorder, SceneSnapshot, SceneStatic};
use crate::session::Session;

use super::history::History;
use super::linked_rig::Feed;
use super::recording::{ClinicianInput, RecordingWriter};

/// Longest interactive session, s (24 h).
pub const INTERACTIVE_MAX_TIME: f64 = 86_400.0;

/// A session with its views' data.
pub struct AppSession {
    /// The session.
    pub session: Session,
    /// The needle path for the renderer.
    pub path: PathRecorder,
    /// Plot samples and events.
    pub history: History,
    /// Reaction times to advised flips, s.
    pub reaction_times: Vec<f64>,
    /// Ticks and events not yet taken by a stream (collected only while Some).
    pub outbox: Option<Outbox>,
}

/// Ticks and events kept for a consumer that takes them once per frame (the Rerun stream).
#[derive(Debug, Default)]
pub struct Outbox {
    /// Tracker ticks, oldest first.
    pub ticks: Vec<Tick>,
    /// Session events, oldest first.
    pub events: Vec<Event>,
}

/// Fans the session's output out to the path, the history and the recorder.
struct Fanout<'a> {
    path: &'a mut PathRecorder,
    history: &'a mut History,
    recorder: Option<&'a mut RecordingWriter>,
    outbox: Option<&'a mut Outbox>,
}

impl Observer for Fanout<'_> {
    fn on_tick(&mut self, tick: &Tick) {
        self.path.on_tick(tick);
        self.history.on_tick(tick);
        if let Some(r) = self.recorder.as_deref_mut() {
            r.on_tick(tick);
        }
        if let Some(o) = self.outbox.as_deref_mut() {
            o.ticks.push(*tick);
        }
    }
    fn on_event(&mut self, event: &Event) {
        self.path.on_event(event);
        self.history.on_event(event);
        if let Some(r) = self.recorder.as_deref_mut() {
            r.on_event(event);
        }
        if let Some(o) = self.outbox.as_deref_mut() {
            o.events.push(event.clone());
        }
    }
}

impl AppSession {
    /// A fresh run of trial `trial` of `sc` under master seed `seed`. The clinician may pause
    /// for as long as they like: the scenario's `insertion.max_time` (meant for unattended
    /// runs) is raised to [`INTERACTIVE_MAX_TIME`] unless it is already longer.
    pub fn new(sc: &Scenario, seed: u64, trial: u64) -> Self {
        let mut sc = sc.clone();
        sc.insertion.max_time = Some(sc.max_time().max(INTERACTIVE_MAX_TIME));
        let sc = &sc;
        let session = Session::new(sc, &TrialDraw::draw(sc, seed, trial));
        Self {
            session,
            path: PathRecorder::new(),
            history: History::new(sc.target.deflection),
            reaction_times: Vec::new(),
            outbox: None,
        }
    }

    /// Apply one clinician input (recording it first when a recorder is given). Returns the
    /// reaction time for a flip that answered advice.
    pub fn apply(
        &mut self,
        input: ClinicianInput,
        mut recorder: Option<&mut RecordingWriter>,
    ) -> Option<f64> {
        if let Some(r) = recorder.as_deref_mut() {
            match input {
                ClinicianInput::Step { dt, speed } => r.step(self.session.time(), dt, speed),
                _ => r.input(&input),
            }
        }
        let mut obs = Fanout {
            path: &mut self.path,
            history: &mut self.history,
            recorder,
            outbox: self.outbox.as_mut(),
        };
        match input {
            ClinicianInput::Step { dt, speed } => {
                self.session.step(dt, speed, &mut obs);
                self.path.push_point(self.session.path_point());
                None
            }
            ClinicianInput::Flip => {
                let result = self.session.clinician_flip(&mut obs);
                let reaction = result.flatten();
                if result.is_some() {
                    let (t, z) = (self.session.time(), self.session.tip_position().z);
                    if let Some(r) = obs.recorder.as_deref_mut() {
                        r.clinician_flip(t, z, reaction);
                    }
                }
                if let Some(rt) = reaction {
                    self.reaction_times.push(rt);
                }
                reaction
            }
            ClinicianInput::Authority(a) => {
                self.session.set_authority(a);
                if let Some(r) = obs.recorder.as_deref_mut() {
                    r.mode_changed(self.session.time(), a);
                }
                None
            }
        }
    }

    /// Take what a linked rig reported (its ticks and events feed the same path, plots,
    /// recording and stream as a simulated session's). Returns the reaction time of a flip
    /// that answered advice.
    pub fn absorb(&mut self, feed: Feed, recorder: Option<&mut RecordingWriter>) -> Option<f64> {
        let mut obs = Fanout {
            path: &mut self.path,
            history: &mut self.history,
            recorder,
            outbox: self.outbox.as_mut(),
        };
        match feed {
            Feed::Tick(t) => obs.on_tick(&t),
            Feed::Event(e) => obs.on_event(&e),
            Feed::Flipped(reaction) => {
                if let Some(rt) = reaction {
                    self.reaction_times.push(rt);
                }
                return reaction;
            }
        }
        None
    }

    /// The scene snapshot now.
    pub fn snapshot<'a>(&'a self, scene: &'a SceneStatic) -> SceneSnapshot<'a> {
        self.session.snapshot(scene, &self.path.points)
    }
}
