//! The renderer-agnostic scene snapshot: what is to be shown of a session (tissue, needle path,
//! tip and bevel, target, desired path, ultrasound plane, controller values). Built once per
//! frame from the session and read by every view: the wgpu renderer, the Rerun sink, the app's
//! guidance overlay. World axes: x lateral, y deflection, z insertion depth; all mm.

use std::borrow::Cow;

use crate::sensing::image::{ImageTracker, TransverseFrame, UltrasoundSpec, bmode::log_compress};
use glam::{DMat3, DVec3};

use crate::events::{Event, Observer, Tick};
use crate::scenario::Scenario;
use crate::steering::Authority;

/// One tissue layer as drawn: a box from `start` to `end` in depth.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerView {
    /// Layer name.
    pub name: String,
    /// Start depth, mm.
    pub start: f64,
    /// End depth, mm (the block's end for the last layer).
    pub end: f64,
    /// Curvature scale of the layer (for labels).
    pub curvature_scale: f64,
}

/// Everything of a scene that does not change during a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneStatic {
    /// Tissue layers in depth order.
    pub layers: Vec<LayerView>,
    /// Half-width (x) and half-height (y) of the tissue block, mm.
    pub half_extent: f64,
    /// Depth of the block's far face, mm.
    pub block_depth: f64,
    /// Target position (0, y_d, depth), mm.
    pub target: DVec3,
    /// Target radius, mm.
    pub target_radius: f64,
    /// The desired straight path: from the entry point to the target, mm.
    pub desired_path: [DVec3; 2],
    /// Needle radius, mm.
    pub needle_radius: f64,
    /// Half size of the ultrasound image plane, mm.
    pub ultrasound_half_size: f64,
    /// θ* of the design, rad.
    pub theta_max: f64,
    /// The scenario's title.
    pub title: String,
    /// The shaft twists (`needle.torsion`): the tip's roll lags the base's, worth showing.
    pub torsion: bool,
    /// The tissue moves the target (`target.bevel_force`): the snapshot's target moves.
    pub target_moves: bool,
    /// There are ultrasound images to show: the image tracker's (`sensing.kind = "image"`) or
    /// a probe's over the link (`link.image_device`).
    pub imaging: bool,
    /// The 3D sliding law steers (`controller.kind = "sliding3d"`): its transverse plane (e,
    /// s, s_s, the bending direction) is worth showing.
    pub steers_3d: bool,
    /// The obstacles to keep clear of, with their own margins (`[[obstacles]]`).
    pub obstacles: Vec<crate::planning::Obstacle>,
}

impl SceneStatic {
    /// The static scene of a scenario.
    pub fn from_scenario(sc: &Scenario) -> Self {
        let mech = crate::mechanics::Mechanics::for_scenario(sc);
        let depth = sc.insertion.depth;
        let block_depth = depth + 10.0;
        let layers = sc
            .tissue
            .layers
            .iter()
            .enumerate()
            .map(|(i, l)| LayerView {
                name: l.name.clone(),
                start: l.start,
                end: sc
                    .tissue
                    .layers
                    .get(i + 1)
                    .map_or(block_depth, |n| n.start)
                    .min(block_depth),
                curvature_scale: l.curvature_scale,
            })
            .filter(|l| l.start < block_depth)
            .collect();
        let target = DVec3::new(sc.target.lateral, sc.target.deflection, depth);
        Self {
            imaging: sc.sensing.kind == crate::scenario::SensingKind::Image
                || sc.link.image_device.is_some(),
            layers,
            half_extent: sc.tissue.half_extent,
            block_depth,
            target,
            target_radius: sc.target.radius,
            desired_path: [DVec3::ZERO, target],
            needle_radius: sc.needle.radius,
            ultrasound_half_size: 15.0_f64.min(sc.tissue.half_extent),
            theta_max: sc.design.theta_max,
            title: sc.name.clone(),
            torsion: mech.torsion.is_some(),
            steers_3d: sc.controller.kind == crate::scenario::ControllerKind::Sliding3d,
            target_moves: mech.push.is_some() || !sc.target.motion.is_none(),
            obstacles: crate::planning::obstacles_of(&sc.obstacles),
        }
    }
}

/// One point of the needle path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Tip position, mm.
    pub position: DVec3,
    /// Simulated time, s.
    pub time: f64,
    /// cos of the roll: +1 bevel toward +y (mode 1), −1 toward −y (mode 2), between during a flip.
    pub bevel: f32,
    /// Sliding surface s at this point, mm (NaN where the controller did not run).
    pub surface: f32,
}

/// Least distance between two kept path points, mm. Ticks closer than this to the last kept
/// point only move the provisional newest point, so a needle at rest (for hours) adds nothing.
pub const PATH_SPACING_MM: f64 = 0.05;

/// Collects the needle path from a session's ticks (about one point per tracker tick while the
/// needle moves, at least [`PATH_SPACING_MM`] apart, every one where the bevel turns) plus the
/// exact end point. The newest point always is the tip's latest position.
#[derive(Debug, Clone, Default)]
pub struct PathRecorder {
    /// The path so far.
    pub points: Vec<PathPoint>,
    /// The robot's depth at the last linked tick, mm (None in simulation).
    robot_depth: Option<f64>,
}

impl PathRecorder {
    /// An empty path starting at the entry point.
    pub fn new() -> Self {
        Self {
            points: vec![PathPoint {
                position: DVec3::ZERO,
                time: 0.0,
                bevel: 1.0,
                surface: f32::NAN,
            }],
            robot_depth: None,
        }
    }

    /// Append a later point of the tip (e.g. the session's, once per frame between ticks:
    /// [`Session::path_point`](crate::session::Session::path_point)); one no later than the
    /// newest is left out.
    pub fn push_point(&mut self, p: PathPoint) {
        if self.points.last().is_none_or(|l| l.time < p.time) {
            self.add(p);
        }
    }

    /// Add a later point: it replaces the newest one while that one is still provisional (closer
    /// than the spacing to the point before it, with the same bevel), else it is appended.
    fn add(&mut self, p: PathPoint) {
        if let [.., before, last] = self.points.as_mut_slice()
            && last.position.distance(before.position) < PATH_SPACING_MM
            && last.bevel == before.bevel
            && p.bevel == before.bevel
        {
            *last = p;
            return;
        }
        self.points.push(p);
    }
}

impl Observer for PathRecorder {
    fn on_tick(&mut self, tick: &Tick) {
        let p = PathPoint {
            position: tick.position,
            time: tick.time,
            bevel: tick.tip_roll.unwrap_or(tick.roll).cos() as f32,
            surface: tick.surface.map_or(f32::NAN, |s| s as f32),
        };
        // A linked needle at rest (the robot neither inserting nor turning) does not lengthen
        // its path: the tracked tip moves by the tracker's noise, so the newest point is
        // replaced instead, and an idle hour keeps the path's length.
        let resting = tick.robot_depth.is_some()
            && tick.robot_depth == self.robot_depth
            && tick.speed == 0.0
            && !tick.rotating
            && self.points.len() > 1;
        self.robot_depth = tick.robot_depth;
        if resting || self.points.last().is_some_and(|l| l.time >= p.time) {
            if let Some(last) = self.points.last_mut() {
                *last = p;
            }
        } else {
            self.add(p);
        }
    }

    fn on_event(&mut self, _event: &Event) {}
}

/// The tip as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipView {
    /// Position, mm.
    pub position: DVec3,
    /// Orientation: columns x_b, y_b (bevel side), z_b (tangent).
    pub frame: DMat3,
    /// Bevel side the needle has or is rotating to.
    pub bevel: i8,
    /// Roll of the tip, rad (where the bevel points).
    pub roll: f64,
    /// Roll of the base (what the motor turned), rad: the tip's unless the shaft twists.
    pub base_roll: f64,
    /// Fraction of the current flip done (None when not rotating).
    pub rotation_progress: Option<f64>,
}

/// The controller's values, for plots and guidance.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerView {
    /// Sliding surface s, mm.
    pub surface: Option<f64>,
    /// Table I threshold s_s, mm.
    pub switching_threshold: Option<f64>,
    /// True error e = y − y_d, mm (`None` on a linked rig: no truth there).
    pub error_true: Option<f64>,
    /// Measured error (last accepted reading − y_d), mm.
    pub error_measured: Option<f64>,
    /// Estimated ė, mm/s.
    pub error_rate: Option<f64>,
    /// Tip angle θ, rad.
    pub theta: f64,
    /// θ*, rad.
    pub theta_max: f64,
    /// Flips so far.
    pub flips: u32,
    /// Flip budget.
    pub budget: u32,
    /// Commanded speed, mm/s.
    pub speed: f64,
    /// Who flips.
    pub authority: Authority,
    /// A flip waits for the clinician.
    pub flip_advised: bool,
    /// The controller advises (advisory) or recommends (manual) a flip now.
    pub advice_pending: bool,
    /// The roll the advice asks for, rad, when a 3D controller advises a roll of any angle
    /// (`None`: a 180° flip, or no advice).
    pub advised_roll: Option<f64>,
    /// Predicted error at the target depth if the bevel is kept (extrapolating the current arc
    /// from the estimated state), mm.
    pub predicted_final_error: Option<f64>,
    /// The arrival law's prediction (`controller.law = "arrival"`): where the tip lands kept
    /// and after a rotation now, from its tip filter on exact arcs; `None` with the paper's
    /// law or before its first decision.
    pub arrival: Option<crate::steering::ArrivalPrediction>,
    /// The tracker sees the tip.
    pub sensing: bool,
    /// The run is over.
    pub finished: bool,
    /// The transverse plane of a 3D controller: the error, the sliding vector and the bending
    /// direction in (x, y) (`None` for the planar laws).
    pub transverse: Option<TransverseView>,
    /// How near the obstacles are (`None` without obstacles).
    pub clearance: Option<ClearanceView>,
}

/// How near the tip and its path ahead are to the obstacles' margins, mm (negative: inside).
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceView {
    /// The true tip's clearance to the nearest margin (`None` on a linked rig: no truth).
    pub tip: Option<f64>,
    /// The least clearance of the path ahead with the bevel kept (`planner.look_ahead` mm),
    /// from the controller side's estimate, once it has one.
    pub ahead: Option<f64>,
    /// The obstacle nearest: the tip's (else the path ahead's), an index into
    /// [`SceneStatic::obstacles`].
    pub obstacle: Option<usize>,
    /// The guard holds the needle: the path ahead enters a margin and no re-plan avoids it.
    pub held: bool,
    /// The planner's last answer was a refusal: what it found, and what to change.
    pub refusal: Option<RefusalView>,
}

/// The planner found no plan: from the start (the controller steers straight at the target)
/// or at the last re-plan (the plan followed is an older one, which may no longer end at the
/// target).
#[derive(Debug, Clone, PartialEq)]
pub struct RefusalView {
    /// The reason in two words (`NoPlan::kind`, e.g. `blocked`).
    pub kind: &'static str,
    /// An older plan is kept (else there is none).
    pub kept: bool,
    /// What to change in the scenario, naming the key and by how much.
    pub remedy: String,
}

impl ClearanceView {
    /// What `steer` knows of the obstacles, with the true tip's clearance and the obstacle it is
    /// to when the caller knows the truth (a simulation); `None` without obstacles.
    pub fn of(steer: &crate::steering::Steering, tip: Option<(f64, usize)>) -> Option<Self> {
        if !steer.guards_obstacles() {
            return None;
        }
        let ahead = steer.ahead();
        Some(Self {
            tip: tip.map(|t| t.0),
            ahead: ahead.map(|a| a.clearance),
            obstacle: tip.map(|t| t.1).or(ahead.map(|a| a.index)),
            held: steer.obstacle_hold().is_some(),
            refusal: steer.no_plan().map(|why| RefusalView {
                kind: why.kind(),
                kept: steer.plan().is_some(),
                remedy: steer.no_plan_remedy().unwrap_or_default(),
            }),
        })
    }

    /// The clearance to show first: the tip's, else the path ahead's.
    pub fn headline(&self) -> Option<f64> {
        self.tip.or(self.ahead)
    }
}

impl TransverseView {
    /// The view of `plane` with the tip at depth `z` (mm) bending with curvature `kappa`
    /// (1/mm) toward a target at depth `z_target`.
    pub fn of(plane: &crate::events::Transverse, z: f64, kappa: f64, z_target: f64) -> Self {
        let (s, c) = plane.roll.sin_cos();
        let (bx, by) = (-s, c);
        let landing =
            kept_bevel_deflection(z, plane.error[0], plane.slope[0], kappa * bx, z_target)
                .zip(kept_bevel_deflection(
                    z,
                    plane.error[1],
                    plane.slope[1],
                    kappa * by,
                    z_target,
                ))
                .map(|(x, y)| [x, y]);
        Self {
            error: plane.error,
            surface: plane.surface,
            roll: plane.roll,
            predicted_landing: landing,
        }
    }
}

/// What a 3D controller sees in the transverse plane at the tip's depth, mm (x out of the
/// steering plane, y the deflection).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransverseView {
    /// Estimated e = (x − x_d, y − y_d), mm.
    pub error: [f64; 2],
    /// The sliding vector s = b·ė + c·e, mm.
    pub surface: [f64; 2],
    /// The roll the controller side ordered (where it believes the bevel is), rad: the
    /// bending direction is (−sin φ, cos φ).
    pub roll: f64,
    /// Where the tip lands at the target depth if the bevel is kept, as an error (x − x_d,
    /// y − y_d), mm (`None` where the arc does not reach that depth).
    pub predicted_landing: Option<[f64; 2]>,
}

/// What is to be shown at one instant. `path` borrows the recorder's points so views can append
/// only what is new.
#[derive(Debug, Clone)]
pub struct SceneSnapshot<'a> {
    /// Static parts.
    pub scene: &'a SceneStatic,
    /// Simulated time, s.
    pub time: f64,
    /// Tip depth, mm.
    pub depth: f64,
    /// Needle path so far.
    pub path: &'a [PathPoint],
    /// The tip.
    pub tip: TipView,
    /// Centre of the transverse ultrasound plane (on the tissue axis: at the image tracker's
    /// plane, else at the tip depth), mm.
    pub ultrasound_center: DVec3,
    /// The image tracker (its last frame's record, and the image on demand), if the session
    /// has one.
    pub ultrasound: Option<&'a ImageTracker>,
    /// The ultrasound image to show where it was taken: the image tracker's last frame, or
    /// the frame received over the link (`link.image_device`), placed by its own pixel axes.
    pub image: Option<UltrasoundImage<'a>>,
    /// Controller values.
    pub controller: ControllerView,
    /// Where the target is now, mm: the planned `scene.target`, unless the tissue moves it
    /// (`target.bevel_force`).
    pub target: DVec3,
    /// The path the controller follows around the obstacles, if it has one.
    pub plan: Option<&'a crate::planning::Plan>,
    /// Which plan it is: 0 the first, one more at every re-plan (a view keeps the last few to
    /// show them fading).
    pub plan_revision: u32,
    /// The controller's ghost on the same draws (a teaching attempt's), drawn faint; empty
    /// when there is none.
    pub ghost: &'a [PathPoint],
}

/// Where an ultrasound image lies: the centre of pixel (0, 0) and the steps from one column and
/// one row to the next, mm, in the insertion frame (the world of the scene). Row 0 is the row
/// nearest the probe.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ImagePlacement {
    /// Centre of pixel (0, 0), mm.
    pub origin: DVec3,
    /// One column to the next, mm.
    pub col_step: DVec3,
    /// One row to the next (away from the probe), mm.
    pub row_step: DVec3,
}

impl ImagePlacement {
    /// The placement of a received frame: its IJK-to-world matrix as mapped into the insertion
    /// frame (through `link.reference_to_insertion`), not re-centred on the tissue axis.
    pub fn of_frame(frame: &TransverseFrame) -> Self {
        Self {
            origin: frame.origin,
            col_step: frame.col_step,
            row_step: frame.row_step,
        }
    }

    /// The synthetic probe's placement (`[ultrasound]`): columns along +x, rows along −y from
    /// the probe face at y = `standoff`, in the transverse plane at depth `plane_z`.
    pub fn of_probe(p: &UltrasoundSpec, plane_z: f64) -> Self {
        Self {
            origin: DVec3::new(p.x_of(0.0), p.y_of(0.0), plane_z),
            col_step: DVec3::new(p.pixel, 0.0, 0.0),
            row_step: DVec3::new(0.0, -p.pixel, 0.0),
        }
    }

    /// The point at fractional pixel (`col`, `row`) (pixel centres at whole numbers), mm.
    pub fn point_at(&self, col: f64, row: f64) -> DVec3 {
        self.origin + col * self.col_step + row * self.row_step
    }

    /// The outer corners of a `width` × `height` image (pixel edges, not centres), mm: the
    /// corner of pixel (0, 0), then along the first row, then the far row back.
    pub fn corners(&self, width: u32, height: u32) -> [DVec3; 4] {
        let (c1, r1) = (f64::from(width) - 0.5, f64::from(height) - 0.5);
        [
            self.point_at(-0.5, -0.5),
            self.point_at(c1, -0.5),
            self.point_at(c1, r1),
            self.point_at(-0.5, r1),
        ]
    }
}

/// The pixels of an [`UltrasoundImage`], borrowed or made on demand (a view asks for them only
/// when the frame index is new).
#[derive(Clone, Copy)]
pub enum ImagePixels<'a> {
    /// The 8-bit log-compressed display, row-major (a received frame as shown in the app).
    Gray8(&'a [u8]),
    /// Linear echo amplitudes, row-major, log-compressed with `spec` on demand (a received
    /// frame as the link holds it).
    Amplitudes {
        /// The amplitudes.
        values: &'a [f32],
        /// The display's dynamic range and reference echo.
        spec: &'a UltrasoundSpec,
    },
    /// The image tracker's last frame, synthesised on demand.
    Tracker(&'a ImageTracker),
}

impl std::fmt::Debug for ImagePixels<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The sizes, not the pixels (a snapshot is printed in test failures).
        match self {
            Self::Gray8(g) => write!(f, "Gray8({} bytes)", g.len()),
            Self::Amplitudes { values, .. } => write!(f, "Amplitudes({} values)", values.len()),
            Self::Tracker(t) => write!(f, "Tracker(frame {:?})", t.last_record().map(|r| r.index)),
        }
    }
}

impl<'a> ImagePixels<'a> {
    /// The 8-bit gray pixels, row-major (`None`: the tracker has no frame yet).
    pub fn gray8(&self) -> Option<Cow<'a, [u8]>> {
        match *self {
            Self::Gray8(g) => Some(Cow::Borrowed(g)),
            Self::Amplitudes { values, spec } => Some(Cow::Owned(log_compress(values, spec))),
            Self::Tracker(t) => t.render_last_frame().map(|f| Cow::Owned(f.gray)),
        }
    }

    /// Identifies the pixels' source, with the frame index the key of an upload: views of
    /// different sources never share a key.
    pub fn source_key(&self) -> (u8, usize) {
        match *self {
            Self::Gray8(g) => (0, g.as_ptr() as usize),
            Self::Amplitudes { values, .. } => (1, values.as_ptr() as usize),
            Self::Tracker(t) => (2, std::ptr::from_ref(t) as usize),
        }
    }
}

/// The ultrasound image to show in the 3D scene, for any view: its pixels, size, a frame index
/// (a new number for a new frame, so a view uploads only new frames) and where it lies.
#[derive(Debug, Clone, Copy)]
pub struct UltrasoundImage<'a> {
    /// Frame index (new frame, new number).
    pub index: u64,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The pixels.
    pub pixels: ImagePixels<'a>,
    /// Where the image lies in the insertion frame.
    pub placement: ImagePlacement,
    /// The cross-section the detector found, in pixels (column, row; fractional).
    pub detection_px: Option<[f64; 2]>,
    /// The true cross-section, in pixels (simulation only: a linked run has no truth).
    pub truth_px: Option<[f64; 2]>,
}

impl<'a> UltrasoundImage<'a> {
    /// The image tracker's last frame at its probe plane (`None` before the first frame).
    pub fn of_tracker(tracker: &'a ImageTracker) -> Option<Self> {
        let record = tracker.last_record()?;
        let p = tracker.params();
        Some(Self {
            index: record.index,
            width: p.width,
            height: p.height,
            pixels: ImagePixels::Tracker(tracker),
            placement: ImagePlacement::of_probe(p, record.plane_z),
            detection_px: record.detection_px,
            truth_px: record.truth_px,
        })
    }

    /// A received frame (`frame`, already in the insertion frame) shown with `pixels` (its
    /// 8-bit display, or its amplitudes), placed by its own pixel axes, with no detection.
    pub fn of_frame(index: u64, frame: &TransverseFrame, pixels: ImagePixels<'a>) -> Self {
        Self {
            index,
            width: frame.width,
            height: frame.height,
            pixels,
            placement: ImagePlacement::of_frame(frame),
            detection_px: None,
            truth_px: None,
        }
    }
}

/// y at depth `z_target` (mm) if the tip at (z, y) with slope tan θ keeps curvature `k` (1/mm,
/// signed): the closed-form arc of eq. 13–14. `None` if the arc turns back first.
pub fn kept_bevel_deflection(z: f64, y: f64, tan_theta: f64, k: f64, z_target: f64) -> Option<f64> {
    let theta = tan_theta.atan();
    let dz = z_target - z;
    if k.abs() < 1e-12 {
        return Some(y + tan_theta * dz);
    }
    let sin1 = theta.sin() + k * dz;
    if !(-1.0..=1.0).contains(&sin1) {
        return None;
    }
    let theta1 = sin1.asin();
    Some(y - (theta1.cos() - theta.cos()) / k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linked_needle_at_rest_keeps_its_path_length() {
        let mut path = PathRecorder::new();
        let tick = |time: f64, y: f64, z: f64, speed: f64, robot: f64| Tick {
            time,
            position: DVec3::new(0.0, y, z),
            theta: 0.0,
            roll: 0.0,
            tip_roll: None,
            bevel: 1,
            rotating: false,
            speed,
            error: None,
            sensed: true,
            measured: Some(y),
            estimate: None,
            surface: None,
            reason: None,
            flips: 0,
            target: None,
            robot_depth: Some(robot),
            transverse: None,
            arrival_kept: None,
        };
        for i in 0..100 {
            let z = 5.0 + 0.1 * f64::from(i);
            path.on_tick(&tick(f64::from(i) * 0.05, 0.0, z, 2.0, z));
        }
        let moving = path.points.len();
        // An hour at rest at 20 Hz, the tracked tip jittering by 0.1 mm.
        for i in 0..72_000 {
            let jitter = 0.1 * f64::from(i % 7) / 7.0;
            path.on_tick(&tick(
                5.0 + f64::from(i) * 0.05,
                jitter,
                14.9 + jitter,
                0.0,
                14.9,
            ));
        }
        assert_eq!(
            path.points.len(),
            moving,
            "the rest replaced the newest point"
        );
        assert!(path.points.last().is_some_and(|p| p.time > 3000.0));
    }

    #[test]
    fn kept_bevel_prediction_matches_closed_form() {
        let (k, z_t) = (0.002, 120.0);
        let y = kept_bevel_deflection(0.0, 0.0, 0.0, k, z_t).unwrap();
        let theta1 = (k * z_t).asin();
        assert!((y - (1.0 - theta1.cos()) / k).abs() < 1e-12);
        assert_eq!(kept_bevel_deflection(0.0, 1.0, 0.1, 0.0, 10.0), Some(2.0));
    }

    #[test]
    fn the_probe_placement_puts_pixels_where_the_synthetic_probe_images_them() {
        let p = UltrasoundSpec::default();
        let at = ImagePlacement::of_probe(&p, 33.0);
        for (c, r) in [(0.0, 0.0), (10.0, 200.5), (255.0, 255.0)] {
            assert!((at.point_at(c, r) - DVec3::new(p.x_of(c), p.y_of(r), 33.0)).length() < 1e-12);
        }
        let [a, _, c, _] = at.corners(p.width, p.height);
        let half = 0.5 * f64::from(p.width) * p.pixel;
        assert!((a - DVec3::new(-half, p.standoff, 33.0)).length() < 1e-12);
        let bottom = p.standoff - f64::from(p.height) * p.pixel;
        assert!((c - DVec3::new(half, bottom, 33.0)).length() < 1e-12);
    }

    fn point(z: f64, time: f64, bevel: f32) -> PathPoint {
        PathPoint {
            position: DVec3::new(0.0, 0.0, z),
            time,
            bevel,
            surface: f32::NAN,
        }
    }

    #[test]
    fn a_needle_at_rest_adds_no_path_points() {
        let mut p = PathRecorder::new();
        for i in 1..=100_000 {
            p.add(point(3.0, f64::from(i) * 0.05, 1.0));
        }
        assert_eq!(
            p.points.len(),
            3,
            "the entry, the tip's arrival, the tip now"
        );
        assert_eq!(p.points[2].time, 5000.0, "the newest point is the latest");
    }

    #[test]
    fn a_moving_needle_keeps_points_the_spacing_apart_and_every_bevel_change() {
        let mut p = PathRecorder::new();
        // 0.01 mm per tick for 10 mm: one point in five or six is kept.
        for i in 1..=1000 {
            p.add(point(f64::from(i) * 0.01, f64::from(i), 1.0));
        }
        let n = p.points.len();
        assert!((160..=205).contains(&n), "{n} points");
        // All but the newest (provisional) point are the spacing apart.
        assert!(
            p.points[..n - 1]
                .windows(2)
                .all(|w| w[1].position.z - w[0].position.z >= PATH_SPACING_MM - 1e-9)
        );
        assert_eq!(p.points[n - 1].position.z, 10.0);
        // A flip at rest: every turning tick is kept.
        for (i, b) in [0.5f32, 0.0, -0.5, -1.0].into_iter().enumerate() {
            p.add(point(10.0, 1001.0 + i as f64, b));
        }
        assert_eq!(p.points.len(), n + 4);
        assert_eq!(p.points.last().map(|q| q.bevel), Some(-1.0));
    }
}
