//! The scene snapshot of a linked run: the same [`SceneSnapshot`] the simulated session gives,
//! built from what was measured. Truth-only values are `None` (`error_true`), so every view
//! marks them unavailable instead of drawing zeros.

use glam::{DMat3, DVec3};

use super::linked::{LinkedFinish, LinkedRun};
use crate::scene::{
    ControllerView, PathPoint, SceneSnapshot, SceneStatic, TipView, TransverseView,
    UltrasoundImage, kept_bevel_deflection,
};
use crate::trial_metrics::TrialMetrics;

/// The owned part of a linked run's snapshot (everything but the static scene and the path), for
/// a front end that builds its snapshot on another thread.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredView {
    /// Seconds since the run started.
    pub time: f64,
    /// Measured tip depth, mm.
    pub depth: f64,
    /// The tip as measured.
    pub tip: TipView,
    /// Depth of the probe's image plane, mm, when ultrasound frames come over the link (the
    /// plane is drawn at the tip depth otherwise).
    pub plane_z: Option<f64>,
    /// Controller values (`error_true` is `None`).
    pub controller: ControllerView,
    /// Where the target is: where the tracker last saw it (`link.target_device`), or the
    /// scenario's, mm.
    pub target: DVec3,
}

impl MeasuredView {
    /// A run's metrics from what was measured (there is no truth over a link): reached when it
    /// ended `finish` = at the target, the flips, the measured error and the time.
    pub fn metrics(&self, finish: Option<LinkedFinish>) -> TrialMetrics {
        TrialMetrics {
            reached: finish == Some(LinkedFinish::TargetReached),
            rotations: self.controller.flips,
            target_error_mm: self.controller.error_measured.unwrap_or(f64::NAN),
            duration_s: self.time,
            ..TrialMetrics::default()
        }
    }

    /// The full snapshot with the static scene and the path (no ultrasound image: see
    /// [`snapshot_with_image`](Self::snapshot_with_image)).
    pub fn snapshot<'a>(&self, scene: &'a SceneStatic, path: &'a [PathPoint]) -> SceneSnapshot<'a> {
        self.snapshot_with_image(scene, path, None)
    }

    /// The full snapshot with the static scene, the path and the received ultrasound frame to
    /// draw on its own plane (e.g. [`LinkedRun::received_image`], or the app's copy of it).
    pub fn snapshot_with_image<'a>(
        &self,
        scene: &'a SceneStatic,
        path: &'a [PathPoint],
        image: Option<UltrasoundImage<'a>>,
    ) -> SceneSnapshot<'a> {
        SceneSnapshot {
            scene,
            time: self.time,
            depth: self.depth,
            path,
            tip: self.tip,
            ultrasound_center: DVec3::new(0.0, 0.0, self.plane_z.unwrap_or(self.depth)),
            ultrasound: None,
            image,
            controller: self.controller.clone(),
            target: self.target,
            plan: None,
            plan_revision: 0,
            ghost: &[],
        }
    }
}

impl LinkedRun {
    /// What is to be shown now (without the received ultrasound frame; with it:
    /// [`snapshot_with_image`](Self::snapshot_with_image)).
    pub fn snapshot<'a>(
        &'a self,
        scene: &'a SceneStatic,
        path: &'a [PathPoint],
    ) -> SceneSnapshot<'a> {
        self.with_plan(self.measured_view().snapshot(scene, path))
    }

    /// `snap` with the plan the controller side follows.
    fn with_plan<'a>(&'a self, snap: SceneSnapshot<'a>) -> SceneSnapshot<'a> {
        SceneSnapshot {
            plan: self.steering().plan(),
            plan_revision: self.steering().replans(),
            ..snap
        }
    }

    /// What is to be shown now, with the newest received ultrasound frame (`link.image_device`;
    /// in a replay, the newest the journal kept) drawn on its own plane, placed by its
    /// IJK-to-world matrix through `link.reference_to_insertion`: where the probe calibration
    /// says it is, so a wrong calibration shows as a frame off the needle.
    pub fn snapshot_with_image<'a>(
        &'a self,
        scene: &'a SceneStatic,
        path: &'a [PathPoint],
    ) -> SceneSnapshot<'a> {
        let image = self.received_image().map(|i| i.view());
        self.with_plan(self.measured_view().snapshot_with_image(scene, path, image))
    }

    /// Frames received and used so far (`stats.images` less the refused): a new number for a
    /// new frame.
    pub fn image_index(&self) -> u64 {
        self.stats().images - self.stats().images_refused
    }

    /// The measured state now. Before the tracker sees the tip, the tip is drawn on the
    /// insertion axis at the robot's reported depth.
    pub fn measured_view(&self) -> MeasuredView {
        let steer = self.steering();
        let sample = self.last_sample();
        let (robot_depth, robot_roll) = self.robot_state();
        let position = sample.map_or(DVec3::new(0.0, 0.0, robot_depth.unwrap_or(0.0)), |s| {
            s.position
        });
        let estimate = steer.last_estimate();
        let slope = estimate.map(|e| e.dy_dz).or_else(|| {
            sample
                .and_then(|s| s.direction)
                .filter(|d| d.z > 1e-6)
                .map(|d| d.y / d.z)
        });
        let theta = slope.unwrap_or(0.0).atan();
        let bevel = steer.bevel();
        let roll = robot_roll.unwrap_or(self.roll_target());
        let tangent = DVec3::new(0.0, theta.sin(), theta.cos());
        let bevel_side = DVec3::new(
            -roll.sin(),
            roll.cos() * theta.cos(),
            -roll.cos() * theta.sin(),
        );
        let frame = DMat3::from_cols(bevel_side.cross(tangent), bevel_side, tangent);
        // The errors are to where the tracker sees the target, when it does.
        let yd = steer
            .tracked_target()
            .map_or(steer.target_deflection(), |t| t.y);
        let predicted_final_error = match steer.arrival_prediction() {
            Some(a) => Some(a.kept.y),
            None => estimate.and_then(|e| {
                kept_bevel_deflection(
                    position.z,
                    e.y,
                    e.dy_dz,
                    self.cfg.curvature * f64::from(bevel),
                    self.target_depth(),
                )
                .map(|y| y - yd)
            }),
        };
        let guard = self.guard_output();
        let rotation_progress = self.rotating().then(|| {
            let left = (self.roll_target() - roll).abs();
            (1.0 - left / std::f64::consts::PI).clamp(0.0, 1.0)
        });
        MeasuredView {
            target: self.target(),
            time: self.time(),
            depth: position.z,
            plane_z: self.last_image().map(|(_, o)| o.plane_z),
            tip: TipView {
                position,
                frame,
                bevel,
                roll,
                base_roll: roll,
                rotation_progress,
            },
            controller: ControllerView {
                surface: steer.last_decision().map(|d| d.s),
                switching_threshold: steer.switching_threshold(),
                error_true: None,
                error_measured: steer.last_measured().map(|m| m - yd),
                error_rate: estimate.map(|e| e.dy_dt),
                theta,
                theta_max: self.cfg.theta_max,
                flips: steer.flips(),
                budget: steer.max_rotations(),
                speed: guard.map_or(0.0, |g| g.speed),
                authority: steer.authority(),
                flip_advised: steer.advice().is_some()
                    && steer.authority() == crate::steering::Authority::Advisory,
                advice_pending: steer.advice().is_some(),
                advised_roll: steer.advice().and_then(|a| match a.decision.action {
                    crate::control::Action::Roll { angle } => Some(angle),
                    _ => None,
                }),
                predicted_final_error,
                arrival: steer.arrival_prediction(),
                sensing: sample.is_some(),
                finished: self.finish().is_some(),
                transverse: steer.transverse_plane().map(|p| {
                    TransverseView::of(&p, position.z, self.cfg.curvature, self.target_depth())
                }),
                clearance: crate::scene::ClearanceView::of(steer, None),
            },
        }
    }
}
