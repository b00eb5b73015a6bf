//! The one interface the app drives a live insertion through, whoever moves the needle: the
//! simulated session in process ([`SimulatedRun`](crate::app::run::simulated_run::SimulatedRun)), a tracker
//! and a robot over the link ([`LiveLinkedRun`](crate::app::run::linked_live::LiveLinkedRun)), and the
//! replays of either. The model hands it the clinician's frame (speed, presses, flips, mode)
//! and reads back the snapshot, the views' data and the summary; it never asks which kind it
//! holds except for what only one kind has (the truth of a simulation, a link's status).

use std::sync::Arc;

use crate::link::ReceivedImage;
use crate::scenario::{Scenario, WorldEdit};
use crate::scene::{SceneSnapshot, SceneStatic};
use crate::session::{Session, TrialMetrics};
use crate::steering::Authority;

use crate::app::record::recording::RecordingWriter;
use crate::app::run::link_worker::LinkStatus;
use crate::app::run::run_views::RunViews;

/// The clinician's input to a run for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunInput {
    /// Wall-clock seconds since the last frame.
    pub wall_dt: f64,
    /// Simulated seconds per wall-clock second (a simulation's; a linked run's clock is the
    /// wall's).
    pub time_scale: f64,
    /// The speed asked for, mm/s (0 while paused, finished or replaying).
    pub speed: f64,
    /// The insert control was pressed anew this frame (clears a latched alarm once fresh).
    pub pressed: bool,
    /// The run is paused (a replay is open or the clinician paused): a simulation's clock
    /// stops; a linked run's cannot, and its needle is held by the zero speed.
    pub paused: bool,
}

/// A run the clinician drives or watches.
pub trait ClinicianRun {
    /// The path, plots and reaction times drawn from the run's ticks and events.
    fn views(&self) -> &RunViews;

    /// The same, to fill or to collect the outbox.
    fn views_mut(&mut self) -> &mut RunViews;

    /// Seconds since the run started (simulated, or the link's wall clock).
    fn time(&self) -> f64;

    /// Whether the run ended (target reached, or timed out).
    fn is_finished(&self) -> bool;

    /// One frame of the clinician's input; ticks and events go to the views and to
    /// `recorder`. Returns the run seconds the frame stood for (a simulation's scaled time, a
    /// linked run's wall time).
    fn advance(&mut self, frame: &RunInput, recorder: Option<&mut RecordingWriter>) -> f64;

    /// The clinician flips now. Returns the reaction time to advice, when known at once (a
    /// linked run's comes back with its next report).
    fn flip(&mut self, recorder: Option<&mut RecordingWriter>) -> Option<f64>;

    /// Change who flips.
    fn set_authority(&mut self, authority: Authority, recorder: Option<&mut RecordingWriter>);

    /// What is to be shown now (a linked run's built from what was measured).
    fn snapshot<'a>(&'a self, scene: &'a SceneStatic) -> SceneSnapshot<'a>;

    /// A teaching edit of the world (the target or an obstacle moved with the mouse): made and
    /// recorded, or refused with why. Only a simulated world can be edited; a linked run's
    /// target and obstacles are the rig's.
    fn edit_world(
        &mut self,
        edit: WorldEdit,
        recorder: Option<&mut RecordingWriter>,
    ) -> Result<(), String> {
        let _ = (edit, recorder);
        Err(
            "a linked run's target and obstacles are the rig's: edit them in a simulated \
             session"
                .into(),
        )
    }

    /// The speeds a simulated run was stepped at, run-length (`(dt s, speed mm/s)`), kept
    /// only once [`keep_speed_profile`](Self::keep_speed_profile) asked; empty for a linked run.
    fn speed_profile(&self) -> &[(f64, f64)] {
        &[]
    }

    /// Keep the speeds this run is stepped at from now on: a teaching attempt's ghost runs at
    /// them. Other runs do not keep them (an analogue pedal changes the speed every frame, and
    /// a day-long session would grow by 16 bytes a frame). A linked run has nothing to keep.
    fn keep_speed_profile(&mut self) {}

    /// The world as the clinician's edits left it, and its static scene, once edited.
    fn edited_world(&self) -> Option<(&Scenario, &SceneStatic)> {
        None
    }

    /// Make sure the needle is stopped before the app goes (a linked run's worker sends speed
    /// 0 with the roll held and closes its connections; a simulation has nothing to do).
    fn stop(&mut self) {}

    /// Whether it finished, and its metrics: from the truth in a simulation, from what was
    /// measured over a link.
    fn summary(&self) -> (bool, TrialMetrics);

    /// The simulated session, with its truth (its tracker's frames), if this is one: `None`
    /// means what is shown was measured (a linked run, live or replayed).
    fn session(&self) -> Option<&Session> {
        None
    }

    /// The link's state, if this is a live linked run (None before its first report too).
    fn link_status(&self) -> Option<&LinkStatus> {
        None
    }

    /// The tracker's and the robot's URLs, if this is a live linked run.
    fn link_urls(&self) -> Option<(&str, &str)> {
        None
    }

    /// The newest ultrasound frame received over the link, if any.
    fn received_image(&self) -> Option<Arc<ReceivedImage>> {
        None
    }
}
