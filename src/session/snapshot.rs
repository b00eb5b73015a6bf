//! The scene snapshot of a simulated session: what every view (the wgpu renderer, the Rerun
//! sink, the app's overlay) shows of it, truth included. The linked run builds the same
//! snapshot from what was measured (`crate::link`).

use glam::DVec3;

use super::Session;
use crate::scene::{
    ControllerView, PathPoint, SceneSnapshot, SceneStatic, TipView, TransverseView,
    UltrasoundImage, kept_bevel_deflection,
};
use crate::steering::Authority;

impl Session {
    /// The scene snapshot now: what every view shows of this session (the truth included).
    pub fn snapshot<'a>(
        &'a self,
        scene: &'a SceneStatic,
        path: &'a [PathPoint],
    ) -> SceneSnapshot<'a> {
        let session = self;
        let tip = session.tip_position();
        let rotation_progress = session
            .rotation()
            .map(|r| ((session.time() - r.start) / (r.end - r.start)).clamp(0.0, 1.0));
        let estimate = session.last_estimate();
        let k = session.current_curvature() * session.bevel() as f64;
        // The arrival law predicts it itself, on exact arcs from its filter.
        let predicted_final_error = match session.steering().arrival_prediction() {
            Some(a) => Some(a.kept.y),
            None => estimate.and_then(|e| {
                kept_bevel_deflection(tip.z, e.y, e.dy_dz, k, session.target_depth())
                    .map(|y| y - session.target_deflection())
            }),
        };
        let advice = session.advice();
        let image = session.tracker().image();
        SceneSnapshot {
            scene,
            time: session.time(),
            depth: tip.z,
            path,
            tip: TipView {
                position: tip,
                frame: session.tip_frame(),
                bevel: session.bevel(),
                roll: session.tip_roll(),
                base_roll: session.roll(),
                rotation_progress,
            },
            ultrasound_center: DVec3::new(
                0.0,
                0.0,
                image
                    .and_then(|t| t.last_outcome())
                    .map_or(tip.z, |o| o.plane_z),
            ),
            ultrasound: image,
            image: image.and_then(UltrasoundImage::of_tracker),
            target: session.target_position(),
            plan: session.steering().plan(),
            plan_revision: session.steering().replans(),
            ghost: &[],
            controller: ControllerView {
                surface: session.last_decision().map(|d| d.s),
                switching_threshold: session.switching_threshold(),
                error_true: Some(tip.y - session.target_deflection()),
                error_measured: session
                    .last_measured()
                    .map(|m| m - session.target_deflection()),
                error_rate: estimate.map(|e| e.dy_dt),
                theta: session.needle().theta(),
                theta_max: session.theta_max(),
                flips: session.flips(),
                budget: session.max_rotations(),
                speed: session.speed(),
                authority: session.authority(),
                flip_advised: advice.is_some() && session.authority() == Authority::Advisory,
                advice_pending: advice.is_some(),
                advised_roll: advice.and_then(|a| match a.decision.action {
                    crate::control::Action::Roll { angle } => Some(angle),
                    _ => None,
                }),
                predicted_final_error,
                arrival: session.steering().arrival_prediction(),
                sensing: session.sensing_since().is_some(),
                finished: session.is_finished(),
                transverse: session.steering().transverse_plane().map(|p| {
                    TransverseView::of(
                        &p,
                        tip.z,
                        session.current_curvature(),
                        session.target_depth(),
                    )
                }),
                clearance: crate::scene::ClearanceView::of(
                    session.steering(),
                    crate::planning::nearest(&self.measured.obstacles, tip),
                ),
            },
        }
    }

    /// The tip now as a point of the drawn path (for [`PathRecorder::push_point`](crate::scene::PathRecorder::push_point) between
    /// ticks).
    pub fn path_point(&self) -> PathPoint {
        PathPoint {
            position: self.tip_position(),
            time: self.time(),
            bevel: self.tip_roll().cos() as f32,
            surface: self.last_decision().map_or(f32::NAN, |d| d.s as f32),
        }
    }
}
