//! What the app draws of a run, whoever moves the needle: the needle path, the live plots
//! and the reaction times, filled from the run's ticks and events, and the outbox a stream
//! takes them from once per frame.

use crate::events::{Event, Observer, Tick};
use crate::scene::PathRecorder;
use crate::teaching::ScoreKeeper;

use crate::app::record::recording::RecordingWriter;
use crate::app::run::link_worker::Feed;
use crate::app::run::live_plots::LivePlots;

/// The views' data of one run.
pub struct RunViews {
    /// The needle path for the renderer.
    pub path: PathRecorder,
    /// Plot samples and events.
    pub plots: LivePlots,
    /// Reaction times to advised flips, s.
    pub reaction_times: Vec<f64>,
    /// Ticks and events not yet taken by a stream (collected only while Some).
    pub outbox: Option<Outbox>,
    /// What a teaching attempt's score needs from the ticks (path, swept area, stops).
    pub score: ScoreKeeper,
}

/// Ticks and events kept for a consumer that takes them once per frame (the Rerun stream).
#[derive(Debug, Default)]
pub struct Outbox {
    /// Tracker ticks, oldest first.
    pub ticks: Vec<Tick>,
    /// Session events, oldest first.
    pub events: Vec<Event>,
}

/// Fans a run's output out to the path, the live plots, the recording and the outbox.
pub struct Fanout<'a> {
    path: &'a mut PathRecorder,
    score: &'a mut ScoreKeeper,
    plots: &'a mut LivePlots,
    /// The recording the ticks and events also go to.
    pub recorder: Option<&'a mut RecordingWriter>,
    outbox: Option<&'a mut Outbox>,
}

impl Observer for Fanout<'_> {
    fn on_tick(&mut self, tick: &Tick) {
        self.path.on_tick(tick);
        self.score.on_tick(tick);
        self.plots.on_tick(tick);
        if let Some(r) = self.recorder.as_deref_mut() {
            r.on_tick(tick);
        }
        if let Some(o) = self.outbox.as_deref_mut() {
            o.ticks.push(*tick);
        }
    }
    fn on_event(&mut self, event: &Event) {
        self.path.on_event(event);
        self.plots.on_event(event);
        if let Some(r) = self.recorder.as_deref_mut() {
            r.on_event(event);
        }
        if let Some(o) = self.outbox.as_deref_mut() {
            o.events.push(event.clone());
        }
    }
}

impl RunViews {
    /// Empty views of a run toward deflection `target_deflection`, mm.
    pub fn new(target_deflection: f64) -> Self {
        Self {
            path: PathRecorder::new(),
            plots: LivePlots::new(target_deflection),
            reaction_times: Vec::new(),
            outbox: None,
            score: ScoreKeeper::default(),
        }
    }

    /// The observer that fills these views (and `recorder`, if given).
    pub fn fanout<'a>(&'a mut self, recorder: Option<&'a mut RecordingWriter>) -> Fanout<'a> {
        Fanout {
            path: &mut self.path,
            score: &mut self.score,
            plots: &mut self.plots,
            recorder,
            outbox: self.outbox.as_mut(),
        }
    }

    /// Take what a linked run reported (its ticks and events feed the same path, plots,
    /// recording and stream as a simulated session's). Returns the reaction time of a flip
    /// that answered advice.
    pub fn absorb(&mut self, feed: Feed, recorder: Option<&mut RecordingWriter>) -> Option<f64> {
        match feed {
            Feed::Tick(t) => self.fanout(recorder).on_tick(&t),
            Feed::Event(e) => self.fanout(recorder).on_event(&e),
            Feed::Flipped(reaction) => {
                if let Some(rt) = reaction {
                    self.reaction_times.push(rt);
                }
                return reaction;
            }
        }
        None
    }
}
