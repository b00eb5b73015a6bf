//! The simulated world, once: the needle (the planar or the spatial tip model), the tissue it
//! cuts, the actuator that inserts and rolls it (with the shaft's torsion), and what a tracker
//! looks at (the shaft behind the tip, the layer at the image plane). The in-process
//! [`Session`](crate::session::Session) steps it on simulated time; `needlesteer rig`
//! (`link::rig`) steps it on the wall clock. Between events the needle moves on exact arcs;
//! a layer boundary inside a move ends the move there ([`Plant::move_within`]).
//!
//! Who owns the clock owns the events: the plant has no time of its own, and callers pass
//! the instant a rotation starts and read back when it ends.

mod draw;
mod needle;

use glam::{DMat3, DVec3};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

pub use draw::{TrialDraw, mix64, stream_seed};
pub use needle::Needle;

use crate::kinematics::{ArcStep, PlanarTip, SpatialTip, arc_displacement};
use crate::mechanics::{Mechanics, Torsion};
use crate::scenario::{RotationSpeed, Scenario};
use crate::sensing::image::echogenicity;
use crate::tissue::TissueProfile;

/// Which needle model a plant runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NeedleModel {
    /// The paper's planar unicycle (eq. 1–3).
    Planar,
    /// Webster's spatial bevel-tip model on SE(3).
    Spatial,
}

impl NeedleModel {
    /// The model a scenario implies: planar for instantaneous flips in the plane, spatial
    /// otherwise.
    pub fn for_scenario(sc: &Scenario) -> Self {
        if sc.is_3d() {
            return NeedleModel::Spatial;
        }
        if Torsion::for_scenario(sc).is_some() {
            // A flip that stops short leaves the bevel out of the plane.
            return NeedleModel::Spatial;
        }
        match sc.needle.rotation_speed {
            RotationSpeed::Instantaneous => NeedleModel::Planar,
            RotationSpeed::Finite(_) => NeedleModel::Spatial,
        }
    }
}

/// An axial rotation in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    /// Flip number.
    pub number: u32,
    /// Start time, s.
    pub start: f64,
    /// End time, s.
    pub end: f64,
    /// Signed roll rate of the base, rad/s.
    pub rate: f64,
    /// When the tip starts to turn, s: the start, unless the shaft's torsion must first wind
    /// up (`needle.torsion`); the tip turns at the base's rate from then to the end.
    pub tip_start: f64,
}

/// How far a [`Plant::move_within`] went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Moved {
    /// The whole interval: the boundary is still ahead.
    Whole,
    /// Only this many seconds: the tip is on the boundary.
    ToBoundary(f64),
}

/// The last arc computed: between events the tip keeps the same curvature and arc length per
/// tracker tick, so the sin/cos of k·s are reused instead of recomputed.
#[derive(Default)]
pub(crate) struct ArcCache {
    key: (f64, f64),
    arc: Option<ArcStep>,
}

impl ArcCache {
    #[inline]
    pub(crate) fn get(&mut self, k: f64, s: f64) -> &ArcStep {
        if self.arc.is_none() || self.key != (k, s) {
            self.key = (k, s);
            self.arc = Some(arc_displacement(k, s));
        }
        self.arc.as_ref().expect("just filled")
    }
}

/// The needle in its tissue with its actuator: the truth every tracker samples. It changes only
/// through its methods: [`step`](Self::step) (up to [`next_change_after`](Self::next_change_after)),
/// the rotations, the speed; the session's fast paths take the tip out with
/// [`needle_mut`](Self::needle_mut) to keep it in registers and put it back (the same arithmetic).
pub struct Plant {
    needle: Needle,
    /// The bevel side the needle has or is rotating to: +1 (mode 1, bending toward +y at
    /// roll 0) or −1.
    bevel: i8,
    /// Cumulative roll of the base (what the motor turned), rad.
    roll: f64,
    /// The tip's roll, rad: the base's `roll` unless the shaft twists (`needle.torsion`).
    tip_roll: f64,
    rotation: Option<Rotation>,
    profile: TissueProfile,
    /// The profile segment at the tip, and the depth where it ends.
    segment: usize,
    segment_end: f64,
    /// Insertion speed now, mm/s.
    speed: f64,
    /// The latest positive insertion speed, mm/s: the speed the shaft at the tip was cut at.
    cut_speed: f64,
    arcs: ArcCache,
    /// The physics beyond the kinematic model that the scenario turns on.
    mech: Mechanics,
    /// What the actuator is: where its roll starts and how fast it turns.
    actuator: Actuator,
    /// What the ultrasound image plane sees of the tissue.
    imaging: Imaging,
    /// The true target.
    target: TrueTarget,
}

/// The actuator's fixed properties.
#[derive(Debug, Clone, Copy)]
struct Actuator {
    /// The base's roll at the start: 0 for bevel side +1, π for −1.
    initial_roll: f64,
    /// The roll speed, rad/s (infinite: flips are instantaneous).
    rotation_rate: f64,
}

/// What the image plane sees: each tissue layer's echogenicity, the plane's place.
#[derive(Debug, Clone)]
struct Imaging {
    /// Echogenicity of each tissue layer (the image plane's brightness).
    layer_echogenicity: Vec<f64>,
    /// How far the image plane sits behind the tip, mm.
    plane_offset: f64,
}

/// The true target: where it was planned and how it moves on its own.
#[derive(Debug, Clone, Copy)]
struct TrueTarget {
    /// The planned target (x_d, y_d, depth), mm.
    planned: DVec3,
    /// How it moves on its own (`[target.motion]`).
    motion: crate::scenario::TargetMotionSpec,
}

/// The spatial tip at trial `draw`'s entry pose: at (x0, 0, 0), its tangent at θ0 in the y–z
/// plane turned by the yaw toward +x (about the world's y axis), and its bevel on side `bevel`
/// rolled by the roll error (right-handed about the tangent).
fn entry_pose(draw: &TrialDraw, bevel: i8) -> SpatialTip {
    let position = DVec3::new(draw.initial_lateral, 0.0, 0.0);
    let mut tip = SpatialTip::new(position, draw.initial_angle, bevel);
    if draw.initial_yaw != 0.0 {
        tip.frame = DMat3::from_rotation_y(draw.initial_yaw) * tip.frame;
    }
    if draw.initial_roll != 0.0 {
        tip.roll_by(draw.initial_roll);
    }
    tip
}

impl Plant {
    /// Trial `draw` of `sc` at the entry point with the needle of `model`, inserting at the
    /// scenario's initial speed.
    pub fn new(sc: &Scenario, draw: &TrialDraw, model: NeedleModel) -> Self {
        let mut tissue_rng = Xoshiro256PlusPlus::seed_from_u64(draw.tissue_seed);
        let profile = TissueProfile::build(
            &sc.tissue,
            sc.needle.curvature,
            draw.curvature_scale,
            sc.insertion.depth,
            &mut tissue_rng,
        );
        let bevel = if sc.needle.initial_bevel >= 0 { 1 } else { -1 };
        let needle = match model {
            NeedleModel::Planar => Needle::Planar(PlanarTip::new(0.0, 0.0, draw.initial_angle)),
            NeedleModel::Spatial => Needle::Spatial(entry_pose(draw, bevel)),
        };
        let initial_roll = if bevel > 0 { 0.0 } else { std::f64::consts::PI };
        // The bevel's true roll: where the controller believes it, plus the drawn error.
        let true_roll = initial_roll + draw.initial_roll;
        let segment = profile.index_at(0.0);
        let speed = sc.scheduled_speed(0.0);
        Self {
            needle,
            bevel,
            roll: true_roll,
            tip_roll: true_roll,
            rotation: None,
            segment,
            segment_end: profile.end_of(segment),
            profile,
            speed,
            cut_speed: speed,
            arcs: ArcCache::default(),
            mech: Mechanics::for_scenario(sc),
            actuator: Actuator {
                initial_roll,
                rotation_rate: sc.needle.rotation_speed.rad_per_s(),
            },
            imaging: Imaging {
                layer_echogenicity: sc
                    .tissue
                    .layers
                    .iter()
                    .map(|l| echogenicity(&l.name))
                    .collect(),
                plane_offset: sc.ultrasound.plane_offset,
            },
            target: TrueTarget {
                planned: DVec3::new(sc.target.lateral, sc.target.deflection, sc.insertion.depth),
                motion: sc.target.motion,
            },
        }
    }

    /// Where the true target is at `time` s: as planned, moved on its own
    /// (`[target.motion]`), and pushed by the bevel's force on the tissue
    /// (`target.bevel_force`), mm. The one place the simulated world moves it: the session and
    /// the rig both ask here.
    pub fn target_at(&self, time: f64) -> DVec3 {
        let moved = if self.target.motion.is_none() {
            self.target.planned
        } else {
            self.target.planned + self.target.motion.offset(time, self.needle.z())
        };
        match &self.mech.push {
            Some(push) => {
                let side = self.needle.frame(self.bevel).y_axis;
                moved + push.target_shift(self.needle.position(), side, moved)
            }
            None => moved,
        }
    }

    /// Move the true target's planned position to `p`, mm (a teaching edit): its own motion
    /// and the bevel's push go on from there.
    pub fn set_target(&mut self, p: DVec3) {
        self.target.planned = p;
    }

    /// Whether the true target moves (on its own or pushed by the bevel).
    pub fn target_moves(&self) -> bool {
        self.mech.push.is_some() || !self.target.motion.is_none()
    }

    /// Set the insertion speed, mm/s (negative or non-finite: 0).
    pub fn set_speed(&mut self, speed: f64) {
        self.speed = if speed.is_finite() {
            speed.max(0.0)
        } else {
            0.0
        };
        if self.speed > 0.0 {
            self.cut_speed = self.speed;
        }
    }

    /// The path curvature at the tip now, 1/mm: the tissue's, times the speed law if it is on.
    #[inline]
    pub fn kappa(&self) -> f64 {
        let kappa = self.profile.segments()[self.segment].curvature;
        self.mech.curvature(kappa, self.speed)
    }

    /// The tip's roll rate at `time`, rad/s: the base's once the tip turns, 0 while the shaft
    /// winds up or with no rotation under way.
    #[inline]
    pub fn tip_roll_rate(&self, time: f64) -> f64 {
        match self.rotation {
            Some(r) if time >= r.tip_start => r.rate,
            _ => 0.0,
        }
    }

    /// The earliest instant after `time` s at which the plant itself changes how it moves: its
    /// rotation's end, or its tip starting to turn behind the base (a twisting shaft). A step
    /// ([`step`](Self::step)) must not run past it.
    #[inline]
    pub fn next_change_after(&self, time: f64) -> Option<f64> {
        let r = self.rotation?;
        Some(if r.tip_start > time {
            r.tip_start.min(r.end)
        } else {
            r.end
        })
    }

    /// Whether time moves anything: the needle inserting, or a rotation under way (which turns
    /// the needle even while it stands).
    #[inline]
    pub fn moves(&self) -> bool {
        self.speed > 0.0 || self.rotation.is_some()
    }

    /// One step of `dt` s from `time`, up to [`next_change_after`](Self::next_change_after):
    /// [`move_within`](Self::move_within) `boundary`, or nothing when nothing moves. The one
    /// step of the plant, for the session on simulated time and the rig on the wall clock.
    #[inline]
    pub fn step(&mut self, dt: f64, time: f64, boundary: f64) -> Moved {
        if dt > 0.0 && self.moves() {
            self.move_within(dt, time, boundary)
        } else {
            Moved::Whole
        }
    }

    /// End the rotation if `time` s is at or past its end: the rotation that ended.
    #[inline]
    pub fn end_rotation_due(&mut self, time: f64) -> Option<Rotation> {
        if self.rotation.is_some_and(|r| time >= r.end) {
            self.rotation.take()
        } else {
            None
        }
    }

    /// Move for `dt` s from `time` at the current speed and rotation, unless the tip would
    /// reach depth `boundary` first: then move exactly to it. The caller ends the segment
    /// ([`enter_next_segment`](Self::enter_next_segment)) or the insertion there.
    #[inline]
    pub fn move_within(&mut self, dt: f64, time: f64, boundary: f64) -> Moved {
        let kappa = self.kappa();
        let base_rate = self.rotation.map_or(0.0, |r| r.rate);
        let roll_rate = self.tip_roll_rate(time);
        let fits = if roll_rate == 0.0 {
            let k = match self.needle {
                Needle::Planar(_) => kappa * self.bevel as f64,
                Needle::Spatial(_) => kappa,
            };
            let arc = *self.arcs.get(k, self.speed * dt);
            let fits = self.needle.z_after(&arc) < boundary;
            if fits {
                self.needle.advance_arc(&arc);
            }
            fits
        } else {
            let mut next = self.needle;
            next.advance(kappa, self.bevel, self.speed, roll_rate, dt);
            let fits = next.z() < boundary;
            if fits {
                self.needle = next;
            }
            fits
        };
        if fits {
            self.roll += base_rate * dt;
            self.tip_roll += roll_rate * dt;
            return Moved::Whole;
        }
        let tb = self
            .needle
            .time_to_depth(kappa, self.bevel, self.speed, roll_rate, dt, boundary)
            .unwrap_or(dt);
        self.needle
            .advance(kappa, self.bevel, self.speed, roll_rate, tb);
        self.roll += base_rate * tb;
        self.tip_roll += roll_rate * tb;
        Moved::ToBoundary(tb)
    }

    /// Step into the next segment of the profile (the tip is on the current one's end);
    /// returns the new segment's layer index if the layer changed.
    pub fn enter_next_segment(&mut self) -> Option<usize> {
        if self.segment + 1 >= self.profile.segments().len() {
            return None;
        }
        let old_layer = self.profile.segments()[self.segment].layer;
        self.segment += 1;
        self.segment_end = self.profile.end_of(self.segment);
        let layer = self.profile.segments()[self.segment].layer;
        (layer != old_layer).then_some(layer)
    }

    /// Start rotation `number` at `time`: turn the base by `angle` rad in `duration` s to
    /// bevel side `to_bevel`. Returns true if it finished at once (a duration of 0 or not
    /// finite: instantaneous rotation speed); no [`Rotation`] is then under way.
    pub fn start_rotation(
        &mut self,
        number: u32,
        angle: f64,
        to_bevel: i8,
        duration: f64,
        time: f64,
    ) -> bool {
        let depth = self.needle.z();
        let flips = to_bevel != self.bevel;
        self.bevel = to_bevel;
        let slack = match &self.mech.torsion {
            Some(t) => Torsion::slack(self.roll, self.tip_roll, t.lag(depth), angle),
            None => 0.0,
        };
        if duration.is_finite() && duration > 0.0 {
            let rate = angle / duration;
            self.rotation = Some(Rotation {
                number,
                start: time,
                end: time + duration,
                rate,
                tip_start: time + (slack / rate.abs()).min(duration),
            });
            return false;
        }
        self.rotation = None;
        if self.mech.torsion.is_some() {
            let turn = (angle.abs() - slack).max(0.0) * angle.signum();
            self.needle.roll_instantly(turn);
            self.roll += angle;
            self.tip_roll += turn;
        } else {
            // A half turn flips exactly (the planar model keeps its side in `bevel`).
            if flips && angle.abs() == std::f64::consts::PI {
                self.needle.flip_instantly();
            } else {
                self.needle.roll_instantly(angle);
            }
            self.roll += angle;
            self.tip_roll += angle;
        }
        true
    }

    /// End the rotation under way (its end time has come); returns it.
    pub fn end_rotation(&mut self) -> Option<Rotation> {
        self.rotation.take()
    }

    /// The bevel side at cumulative base roll `roll`, rad: the initial side while the roll is
    /// within a quarter turn of an even number of half turns from the start.
    pub fn bevel_at(&self, roll: f64) -> i8 {
        let initial = if self.actuator.initial_roll == 0.0 {
            1
        } else {
            -1
        };
        if (roll - self.actuator.initial_roll).cos() >= 0.0 {
            initial
        } else {
            -initial
        }
    }

    /// What the Gaussian tracker looks at: the tip's deflection, or the shaft's
    /// `sensing.behind_tip` mm behind it (on the arc cut at the latest positive speed).
    pub fn sensed_deflection(&self) -> f64 {
        let y = self.needle.y();
        if self.mech.behind_tip.is_none() {
            return y;
        }
        let kappa = self.profile.segments()[self.segment].curvature;
        let k = self.mech.curvature(kappa, self.cut_speed);
        self.mech.reading(
            y,
            self.needle.theta(),
            k * self.tip_roll.cos(),
            self.needle.z(),
        )
    }

    /// The lateral x the Gaussian tracker looks at, mm: the tip's, or the shaft's
    /// `sensing.behind_tip` mm behind it, on the arc the tip is on (its frame's bending
    /// direction, at the curvature it was cut with). The planar model has x = 0.
    pub fn sensed_lateral(&self) -> f64 {
        let Needle::Spatial(tip) = &self.needle else {
            return 0.0;
        };
        let Some(back) = self.mech.behind_tip else {
            return tip.position.x;
        };
        let back = back.min(tip.position.z.max(0.0));
        let kappa = self.profile.segments()[self.segment].curvature;
        let k = self.mech.curvature(kappa, self.cut_speed);
        // The circle tangent to z_b at the tip, bending toward y_b: behind the tip it sits
        // (1 − cos k·s)/k toward y_b and sin(k·s)/k back along z_b.
        let (along, toward) = if k * back < 1e-9 {
            (back, 0.0)
        } else {
            ((k * back).sin() / k, (1.0 - (k * back).cos()) / k)
        };
        tip.position.x - tip.frame.z_axis.x * along + tip.frame.y_axis.x * toward
    }

    /// Echogenicity of the tissue layer at the image plane, `plane_offset` mm behind the tip.
    pub fn echogenicity_at_the_plane(&self) -> f64 {
        let plane = (self.needle.z() - self.imaging.plane_offset).max(0.0);
        let layer = self.profile.segments()[self.profile.index_at(plane)].layer;
        self.imaging
            .layer_echogenicity
            .get(layer)
            .copied()
            .unwrap_or(1.0)
    }

    /// The needle, to move it in a fast path that does [`step`](Self::step)'s arithmetic (the
    /// session's tight loops and lanes keep the tip in locals and put it back).
    #[inline]
    pub(crate) fn needle_mut(&mut self) -> &mut Needle {
        &mut self.needle
    }

    /// Where the tissue segment at the tip ends, mm (the next layer, or a change of the
    /// tissue's curvature).
    #[inline]
    pub fn segment_end(&self) -> f64 {
        self.segment_end
    }

    /// One period's arc of `length` mm at curvature `kappa` (1/mm), from the plant's cache.
    #[inline]
    pub(crate) fn arc(&mut self, kappa: f64, length: f64) -> crate::kinematics::ArcStep {
        *self.arcs.get(kappa, length)
    }

    /// The needle model and its pose.
    #[inline]
    pub fn needle(&self) -> &Needle {
        &self.needle
    }

    /// Tip position (x, y, z), mm.
    #[inline]
    pub fn tip(&self) -> DVec3 {
        self.needle.position()
    }

    /// Tip frame (columns x_b, y_b = bevel side, z_b = tangent).
    #[inline]
    pub fn frame(&self) -> DMat3 {
        self.needle.frame(self.bevel)
    }

    /// The bevel side the needle has or is rotating to.
    #[inline]
    pub fn bevel(&self) -> i8 {
        self.bevel
    }

    /// Cumulative roll of the base, rad.
    #[inline]
    pub fn roll(&self) -> f64 {
        self.roll
    }

    /// Cumulative roll of the tip, rad (lags the base's with `needle.torsion`).
    #[inline]
    pub fn tip_roll(&self) -> f64 {
        self.tip_roll
    }

    /// Whether a rotation is under way (no copy of it, for the tight loops' checks).
    #[inline]
    pub fn is_rotating(&self) -> bool {
        self.rotation.is_some()
    }

    /// The rotation under way.
    #[inline]
    pub fn rotation(&self) -> Option<Rotation> {
        self.rotation
    }

    /// Insertion speed now, mm/s.
    #[inline]
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The actuator's roll speed, rad/s (infinite: instantaneous flips).
    #[inline]
    pub fn rotation_rate(&self) -> f64 {
        self.actuator.rotation_rate
    }

    /// The tissue's curvature profile.
    #[inline]
    pub fn profile(&self) -> &TissueProfile {
        &self.profile
    }

    /// Index of the tissue layer at the tip.
    #[inline]
    pub fn layer(&self) -> usize {
        self.profile.segments()[self.segment].layer
    }

    /// The physics beyond the kinematic model that this plant runs.
    #[inline]
    pub fn mechanics(&self) -> &Mechanics {
        &self.mech
    }
}
