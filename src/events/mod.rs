//! The event vocabulary every insertion speaks, whoever moves the needle (the simulated
//! session, a linked run, a replay): one [`Tick`] per tracker clock slot, [`Event`]s for
//! everything discrete (flips, dropouts, warnings, alarms, the end), and the [`Observer`] that
//! receives them (the sinks: the app, the Rerun stream, the recordings, the bench). The
//! controller side, the simulator and the link emit them; none of them owns them. Units: mm,
//! s, rad.

mod alarm;
pub mod rest_thinning;

pub use alarm::Alarm;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::control::Reason;
use crate::sensing::Estimate;
use crate::shutdown::StopCause;

/// The state at one tracker clock slot (a controller tick once the tracker sees the tip).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tick {
    /// Simulated time, s.
    pub time: f64,
    /// Tip position (x lateral, y deflection, z depth), mm.
    pub position: DVec3,
    /// Tip angle θ in the y–z plane, rad.
    pub theta: f64,
    /// Axial roll of the needle's base, rad (0 = bevel toward +y).
    pub roll: f64,
    /// Axial roll of the tip, rad, in a simulated session (it lags `roll` when the shaft twists,
    /// `needle.torsion`); `None` where it is not known (a linked rig).
    #[serde(default)]
    pub tip_roll: Option<f64>,
    /// The bevel side the needle has or is rotating to: +1 (mode 1, k > 0) or −1.
    pub bevel: i8,
    /// True while an axial rotation is in progress.
    pub rotating: bool,
    /// Commanded insertion speed, mm/s.
    pub speed: f64,
    /// True error e = y − y_d, mm (`None` on a linked rig: there is no truth, only `measured`).
    pub error: Option<f64>,
    /// True once the tracker sees the tip: this tick is a controller tick.
    pub sensed: bool,
    /// The tracker's reading delivered at this tick (None: not sensing yet, dropout or rejected), mm.
    pub measured: Option<f64>,
    /// The estimator's output, if it has enough data.
    pub estimate: Option<Estimate>,
    /// The sliding surface s, mm, when the controller ran.
    pub surface: Option<f64>,
    /// Why the controller decided what it did, when it ran.
    pub reason: Option<Reason>,
    /// Flips started so far.
    pub flips: u32,
    /// Where the target is now, mm, when the tissue moves it (`target.bevel_force`); `None`:
    /// where it was planned.
    #[serde(default)]
    pub target: Option<DVec3>,
    /// The robot's reported inserted length, mm, in a linked run (where `position` is the
    /// tracked tip, which moves by its noise even at rest); `None` in simulation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_depth: Option<f64>,
    /// What a 3D controller saw in the transverse plane at this tick (`None` for a planar
    /// law, or before both axes have an estimate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transverse: Option<Transverse>,
    /// The arrival law's predicted error at the target's depth if the bevel is kept,
    /// (x − x_d, y − y_d), mm (`controller.law = "arrival"`, once it decides).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arrival_kept: Option<[f64; 2]>,
}

/// What a 3D controller sees in the transverse plane, per axis (x out of the steering plane,
/// y the deflection).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transverse {
    /// Estimated e = (x − x_d, y − y_d), mm.
    pub error: [f64; 2],
    /// (dx/dz, dy/dz) of the estimate.
    pub slope: [f64; 2],
    /// The sliding vector s = b·ė + c·e, mm.
    pub surface: [f64; 2],
    /// The roll the controller side ordered so far, rad: the bending direction is
    /// (−sin φ, cos φ).
    pub roll: f64,
}

impl Tick {
    /// Insertion depth, mm.
    pub fn depth(&self) -> f64 {
        self.position.z
    }
}

/// Warnings a clinician must see.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum WarningKind {
    /// The flip budget is spent: no more flips.
    BudgetSpent,
    /// |θ| exceeded θ*.
    AngleLimit,
    /// The run hit insertion.max_time before the target depth.
    TimedOut,
    /// A re-plan found no path (the last plan is kept).
    NoPlan,
}

/// Why the controller side planned again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReplanReason {
    /// The tracked target moved from where the plan ends.
    TargetMoved,
    /// The tip's estimate left the tube around the plan (`planner.tube`).
    LeftTheTube,
    /// The guard's look-ahead found the path ahead entering an obstacle's margin.
    ObstacleAhead,
    /// The world was edited: the target moved or an obstacle placed, moved or taken away
    /// (teaching, `scenario::WorldEdit`).
    WorldEdited,
}

/// A discrete event of a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "event")]
pub enum Event {
    /// The tracker saw the tip for the first time.
    SensingStarted {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
    },
    /// The tip entered a tissue layer.
    LayerEntered {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// Layer name.
        layer: String,
    },
    /// An axial rotation started (a 180° flip or a duty-cycle spin).
    FlipStarted {
        /// 1-based flip number.
        number: u32,
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// Sliding surface at the decision, mm.
        surface: f64,
        /// Bevel side after the flip.
        to_bevel: i8,
        /// Rotation angle, rad (signed: +π, −π, or 2π·turns for spins).
        angle: f64,
        /// Why.
        reason: Reason,
    },
    /// The rotation finished.
    FlipFinished {
        /// Flip number.
        number: u32,
        /// s.
        time: f64,
        /// mm.
        depth: f64,
    },
    /// Advisory mode: the controller asks the clinician to flip.
    FlipAdvised {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// Sliding surface, mm.
        surface: f64,
        /// Why.
        reason: Reason,
    },
    /// The tracker did not find the tip in this frame (or gave a non-finite value).
    Dropout {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// True when a value arrived but was NaN or infinite.
        non_finite: bool,
    },
    /// The outlier gate refused a reading.
    OutlierRejected {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// The refused reading, mm.
        value: f64,
    },
    /// A warning.
    Warning {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// Which.
        kind: WarningKind,
        /// Text for the clinician.
        message: String,
    },
    /// The tip reached the target depth: the run is over.
    TargetReached {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// Signed targeting error y − y_d at the target depth, mm.
        error: f64,
        /// Lateral x at the target depth, mm (`out_of_plane` in files written before).
        #[serde(alias = "out_of_plane")]
        lateral: f64,
    },
    /// A linked rig's safety guard stopped the needle.
    Alarm {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// Which rule.
        alarm: Alarm,
    },
    /// The alarm cleared: motion may resume.
    AlarmCleared {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// Which rule.
        alarm: Alarm,
    },
    /// The controller side planned again around the obstacles, from the tip's estimated
    /// pose: the tracked target moved, or the tip left the tube around the plan.
    Replanned {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// The new plan's arcs (0: no plan reaches it within the bound, but one clear arc the
        /// needle can bend does: it is steered to directly).
        arcs: usize,
        /// The target planned to, mm (x, y, z).
        target: [f64; 3],
        /// Why.
        reason: ReplanReason,
    },
    /// The world was edited (teaching, `scenario::WorldEdit`): the target moved across, or
    /// an obstacle was placed, moved or taken away.
    WorldEdited {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// What changed, in words.
        change: String,
    },
    /// The run was stopped from outside (a signal, the window closed, a panic): speed 0 was
    /// commanded with the roll held, and the connections closed.
    Stopped {
        /// s.
        time: f64,
        /// mm.
        depth: f64,
        /// Why.
        cause: StopCause,
    },
}

impl Event {
    /// Simulated time of the event, s.
    pub fn time(&self) -> f64 {
        match self {
            Event::SensingStarted { time, .. }
            | Event::LayerEntered { time, .. }
            | Event::FlipStarted { time, .. }
            | Event::FlipFinished { time, .. }
            | Event::FlipAdvised { time, .. }
            | Event::Dropout { time, .. }
            | Event::OutlierRejected { time, .. }
            | Event::Warning { time, .. }
            | Event::TargetReached { time, .. }
            | Event::Alarm { time, .. }
            | Event::AlarmCleared { time, .. }
            | Event::Replanned { time, .. }
            | Event::WorldEdited { time, .. }
            | Event::Stopped { time, .. } => *time,
        }
    }

    /// Depth of the tip at the event, mm.
    pub fn depth(&self) -> f64 {
        match self {
            Event::SensingStarted { depth, .. }
            | Event::LayerEntered { depth, .. }
            | Event::FlipStarted { depth, .. }
            | Event::FlipFinished { depth, .. }
            | Event::FlipAdvised { depth, .. }
            | Event::Dropout { depth, .. }
            | Event::OutlierRejected { depth, .. }
            | Event::Warning { depth, .. }
            | Event::TargetReached { depth, .. }
            | Event::Alarm { depth, .. }
            | Event::AlarmCleared { depth, .. }
            | Event::Replanned { depth, .. }
            | Event::WorldEdited { depth, .. }
            | Event::Stopped { depth, .. } => *depth,
        }
    }

    /// One line of text for logs and the UI's event list.
    pub fn describe(&self) -> String {
        match self {
            Event::SensingStarted { time, depth } => {
                format!("{time:7.2} s  {depth:6.1} mm  tracker sees the tip")
            }
            Event::LayerEntered { time, depth, layer } => {
                format!("{time:7.2} s  {depth:6.1} mm  enters layer \"{layer}\"")
            }
            Event::FlipStarted {
                number,
                time,
                depth,
                surface,
                to_bevel,
                angle,
                reason,
            } => format!(
                "{time:7.2} s  {depth:6.1} mm  flip #{number} to mode {} ({:+.0}°), s = {surface:+.3} mm ({reason:?})",
                if *to_bevel > 0 { 1 } else { 2 },
                angle.to_degrees()
            ),
            Event::FlipFinished {
                number,
                time,
                depth,
            } => format!("{time:7.2} s  {depth:6.1} mm  flip #{number} done"),
            Event::FlipAdvised {
                time,
                depth,
                surface,
                reason,
            } => {
                format!(
                    "{time:7.2} s  {depth:6.1} mm  FLIP advised, s = {surface:+.3} mm ({reason:?})"
                )
            }
            Event::Dropout {
                time,
                depth,
                non_finite,
            } => format!(
                "{time:7.2} s  {depth:6.1} mm  tracker {}",
                if *non_finite {
                    "gave a non-finite value"
                } else {
                    "dropout"
                }
            ),
            Event::OutlierRejected { time, depth, value } => {
                format!("{time:7.2} s  {depth:6.1} mm  outlier rejected ({value:+.2} mm)")
            }
            Event::Warning {
                time,
                depth,
                message,
                ..
            } => format!("{time:7.2} s  {depth:6.1} mm  WARNING: {message}"),
            Event::TargetReached {
                time,
                depth,
                error,
                lateral,
            } => format!(
                "{time:7.2} s  {depth:6.1} mm  target depth reached: error {error:+.3} mm, lateral {lateral:+.3} mm"
            ),
            Event::Alarm { time, depth, alarm } => {
                format!("{time:7.2} s  {depth:6.1} mm  ALARM: {}", alarm.message())
            }
            Event::Replanned {
                time,
                depth,
                arcs,
                target,
                reason,
            } => format!(
                "{time:7.2} s  {depth:6.1} mm  re-planned ({}): {} to ({:.2}, {:.2}, {:.1}) mm",
                match reason {
                    ReplanReason::TargetMoved => "the target moved",
                    ReplanReason::LeftTheTube => "the tip left the plan's tube",
                    ReplanReason::ObstacleAhead => "an obstacle's margin ahead",
                    ReplanReason::WorldEdited => "the target or an obstacle was moved",
                },
                if *arcs == 0 {
                    "straight".to_string()
                } else {
                    format!("{arcs} arcs")
                },
                target[0],
                target[1],
                target[2]
            ),
            Event::AlarmCleared { time, depth, alarm } => {
                format!(
                    "{time:7.2} s  {depth:6.1} mm  alarm cleared ({alarm:?}): motion may resume"
                )
            }
            Event::WorldEdited {
                time,
                depth,
                change,
            } => format!("{time:7.2} s  {depth:6.1} mm  edited: {change}"),
            Event::Stopped { time, depth, cause } => format!(
                "{time:7.2} s  {depth:6.1} mm  STOPPED: {}: speed 0 sent, roll held",
                cause.describe()
            ),
        }
    }
}

/// Receives a session's ticks and events. Both default to doing nothing, so Monte Carlo runs
/// with `()` pay nothing for them.
pub trait Observer {
    /// False for observers that ignore ticks, so the session need not build them.
    const WANTS_TICKS: bool = true;
    /// False for observers that ignore events, so the session need not format their messages.
    const WANTS_EVENTS: bool = true;
    /// Called once per tracker clock slot.
    #[inline]
    fn on_tick(&mut self, _tick: &Tick) {}
    /// Called for every event.
    #[inline]
    fn on_event(&mut self, _event: &Event) {}
}

impl Observer for () {
    const WANTS_TICKS: bool = false;
    const WANTS_EVENTS: bool = false;
}

/// Keeps every tick and event in memory (for tests, figures, the app's plots).
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// All ticks in order.
    pub ticks: Vec<Tick>,
    /// All events in order.
    pub events: Vec<Event>,
}

impl Observer for Trace {
    fn on_tick(&mut self, tick: &Tick) {
        self.ticks.push(*tick);
    }
    fn on_event(&mut self, event: &Event) {
        self.events.push(event.clone());
    }
}

impl<A: Observer, B: Observer> Observer for (A, B) {
    const WANTS_TICKS: bool = A::WANTS_TICKS || B::WANTS_TICKS;
    const WANTS_EVENTS: bool = A::WANTS_EVENTS || B::WANTS_EVENTS;
    fn on_tick(&mut self, tick: &Tick) {
        self.0.on_tick(tick);
        self.1.on_tick(tick);
    }
    fn on_event(&mut self, event: &Event) {
        self.0.on_event(event);
        self.1.on_event(event);
    }
}

impl<O: Observer + ?Sized> Observer for &mut O {
    const WANTS_TICKS: bool = O::WANTS_TICKS;
    const WANTS_EVENTS: bool = O::WANTS_EVENTS;
    fn on_tick(&mut self, tick: &Tick) {
        (**self).on_tick(tick);
    }
    fn on_event(&mut self, event: &Event) {
        (**self).on_event(event);
    }
}
