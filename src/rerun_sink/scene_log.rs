//! Logs a session to a Rerun recording from the renderer-agnostic [`SceneSnapshot`]: the static
//! scene once, then per tracker tick the controller's time series, the tip pose and the
//! ultrasound plane when they moved, the path in segments (3D, and the 2D side and top views of
//! `side_log`), and every event as a text-log line (flips also as markers in the side view).
//! Lengths in mm, time in s, angles in rad.

use rerun::components::{FillMode, InterpolationMode, MediaType, TextLogLevel};
use rerun::{
    AnyValues, Arrows2D, Arrows3D, Boxes3D, LineStrips2D, LineStrips3D, Points2D, Points3D,
    RecordingStream, RecordingStreamResult, Rgba32, Scalars, SeriesLines, SeriesPoints,
    TextDocument, TextLog, Transform3D, ViewCoordinates,
};

use super::colors::rgba;
use super::entities as e;
use super::ghost_log::GhostLog;
use super::image_log::{DEFAULT_IMAGE_RATE, ImageLog};
use super::obstacle_log::ObstacleLog;
use super::side_log::SideLog;
use crate::events::rest_thinning::RestThinner;
use crate::events::{Event, Tick};
use crate::palette;
use crate::scene::{SceneSnapshot, SceneStatic};
use crate::session::TrialMetrics;

/// Length of the bevel arrow drawn at the tip, mm.
const BEVEL_ARROW_MM: f32 = 4.0;
/// Length of the tangent arrow drawn at the tip, mm.
const TANGENT_ARROW_MM: f32 = 6.0;
/// How far the tip moves before the 3D view's tip pose is logged again, mm.
const TIP_STEP_MM: f64 = 0.25;
/// How much the tip frame turns (largest element change) before its pose is logged again.
const FRAME_STEP: f64 = 0.01;
/// How far the ultrasound plane moves before it is logged again, mm.
const PLANE_STEP_MM: f64 = 0.5;
/// Half thickness of the ultrasound plane box, mm.
const ULTRASOUND_HALF_THICKNESS_MM: f32 = 0.05;

fn v3(p: glam::DVec3) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

/// Depth on the `depth` timeline: integer micrometres.
pub fn depth_um(depth_mm: f64) -> i64 {
    (depth_mm * 1000.0).round() as i64
}

/// Depth of an event, mm.
pub fn event_depth(event: &Event) -> f64 {
    event.depth()
}

/// Simulated time the resting ticks kept for a viewer are gathered over before they are
/// logged together, s. Each log flush makes one chunk per entity; a chunk costs about a
/// kilobyte in the file whatever it holds, and a few hundred bytes of the file sink's memory
/// until the end (the footer's index), so one a second would make an idle hour 40 MB in real
/// time. Nothing changes at rest but the noise, so a viewer loses nothing by waiting.
pub const REST_BURST_S: f64 = 300.0;

/// Writes one session into a recording stream. Only reads the snapshot.
pub struct SceneLogger {
    rec: RecordingStream,
    /// y_d, mm (from the static scene), for the measured error of a tick.
    target_deflection: f64,
    /// The image tracker's frames sent so far.
    image: ImageLog,
    /// Thins the ticks of a needle at rest (`events::rest_thinning`), so an idle hour costs little.
    rest: RestThinner,
    /// Resting ticks kept but not yet logged: they go out together (one chunk per entity
    /// instead of one per tick) when the needle moves, every [`REST_BURST_S`], and at the end.
    rest_burst: Vec<Tick>,
    /// The latest tick was a resting one (held back or gathered).
    at_rest: bool,
    /// s_s of the latest tick, for the held tick logged at the end.
    last_threshold: Option<f64>,
    /// The shaft twists: base and tip roll are logged.
    torsion: bool,
    /// The 2D side and top views.
    side: SideLog,
    /// The obstacles, the plan at every re-plan and the clearances.
    obstacles: ObstacleLog,
    /// A teaching attempt's ghost, once scored.
    ghost: GhostLog,
    /// The tip pose last logged (position, frame).
    logged_tip: Option<(glam::DVec3, glam::DMat3)>,
    /// The ultrasound plane's centre last logged.
    logged_plane: Option<glam::DVec3>,
    /// The transverse view's s_s circle went out.
    transverse_band: bool,
    /// The arrival law's prediction was styled (with its first value: only its runs have it).
    arrival_styled: bool,
}

/// A plot's line style: its name and colour.
fn line(name: &str, color: Rgba32) -> SeriesLines {
    SeriesLines::new()
        .with_names([name])
        .with_colors([color])
        .with_widths([1.5_f32])
}

/// The time-series values of one tracker tick.
struct Series {
    surface: Option<f64>,
    threshold: Option<f64>,
    error_true: Option<f64>,
    error_measured: Option<f64>,
    theta: f64,
    speed: f64,
    bevel: i8,
    lateral: f64,
    /// (base, tip) roll, rad, when the shaft twists.
    roll: Option<(f64, f64)>,
    /// Where the target is now, when the tissue moves it.
    target: Option<glam::DVec3>,
    /// The tracker's reading at this tick: (depth, measured deflection y), mm.
    measured_point: Option<(f64, f64)>,
    /// A 3D controller's (e_x, e_y), (s_x, s_y) and the roll it ordered.
    transverse: Option<([f64; 2], [f64; 2], f64)>,
    /// The arrival law's predicted error at the target with the bevel kept, (x, y), mm.
    arrival_kept: Option<[f64; 2]>,
}

impl SceneLogger {
    /// A logger writing into `rec`.
    pub fn new(rec: RecordingStream) -> Self {
        Self {
            rec,
            target_deflection: 0.0,
            torsion: false,
            image: ImageLog::new(DEFAULT_IMAGE_RATE),
            rest: RestThinner::new(),
            rest_burst: Vec::new(),
            at_rest: false,
            last_threshold: None,
            side: SideLog::new(),
            obstacles: ObstacleLog::default(),
            ghost: GhostLog::default(),
            logged_tip: None,
            logged_plane: None,
            transverse_band: false,
            arrival_styled: false,
        }
    }

    /// True while the needle rests (its latest tick was held back or gathered for a burst): a
    /// snapshot now would repeat the last one.
    pub fn resting(&self) -> bool {
        self.at_rest
    }

    /// Log the resting ticks still held back (call at the end of the stream).
    pub fn log_held_tick(&mut self) -> RecordingStreamResult<()> {
        self.rest_burst.extend(self.rest.finish());
        self.log_rest_burst()?;
        self.side.flush_all(&self.rec)
    }

    fn log_rest_burst(&mut self) -> RecordingStreamResult<()> {
        let burst = std::mem::take(&mut self.rest_burst);
        for t in &burst {
            self.log_series_of(t, self.last_threshold)?;
        }
        Ok(())
    }

    /// Send at most `per_second` ultrasound images per second of session time (0: none).
    pub fn set_image_rate(&mut self, per_second: f64) {
        self.image = ImageLog::new(per_second);
    }

    /// The recording stream.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    fn at(&self, time: f64, depth: f64) {
        self.rec.set_duration_secs(e::TIMELINE_TIME, time);
        self.rec
            .set_time_sequence(e::TIMELINE_DEPTH, depth_um(depth));
    }

    /// Log everything that does not change during the run: view coordinates, tissue, target,
    /// desired path, the tip's arrows and the ultrasound plane (moved by a transform per tick),
    /// series styles, and the scenario text.
    pub fn log_static(
        &mut self,
        scene: &SceneStatic,
        scenario_toml: &str,
    ) -> RecordingStreamResult<()> {
        self.target_deflection = scene.target.y;
        self.torsion = scene.torsion;
        let rec = &self.rec;
        // x lateral (into the screen), y deflection up, z depth to the right: right-handed.
        rec.log_static(e::WORLD, &ViewCoordinates::FUR())?;
        let h = scene.half_extent as f32;
        for (i, layer) in scene.layers.iter().enumerate() {
            let half_len = ((layer.end - layer.start) / 2.0) as f32;
            let mid = ((layer.end + layer.start) / 2.0) as f32;
            rec.log_static(
                e::layer_entity(&layer.name, i),
                &Boxes3D::from_centers_and_half_sizes([(0.0, 0.0, mid)], [(h, h, half_len)])
                    .with_colors([rgba(palette::layer_tint(&layer.name, i))])
                    .with_fill_mode(FillMode::Solid),
            )?;
        }
        let t = scene.target;
        rec.log_static(
            e::TARGET,
            &Points3D::new([v3(t)])
                .with_radii([scene.target_radius as f32])
                .with_colors([rgba(palette::TARGET)])
                .with_labels(["target"]),
        )?;
        rec.log_static(
            e::DESIRED_PATH,
            &LineStrips3D::new([vec![v3(scene.desired_path[0]), v3(scene.desired_path[1])]])
                .with_colors([rgba(super::side_log::straight_line_colour(scene))])
                .with_radii([0.15_f32]),
        )?;
        // In the tip's own frame (columns x_b, y_b = bevel side, z_b = tangent), moved per tick.
        rec.log_static(
            e::NEEDLE_TIP,
            &Arrows3D::from_vectors([[0.0, BEVEL_ARROW_MM, 0.0], [0.0, 0.0, TANGENT_ARROW_MM]])
                .with_colors([rgba(palette::MODE1), rgba(palette::TRUTH)])
                .with_radii([0.25_f32, 0.15]),
        )?;
        let u = scene.ultrasound_half_size as f32;
        rec.log_static(
            e::ULTRASOUND,
            &Boxes3D::from_half_sizes([(u, u, ULTRASOUND_HALF_THICKNESS_MM)])
                .with_colors([rgba(palette::ULTRASOUND.with_alpha(0.27))])
                .with_fill_mode(FillMode::Solid),
        )?;

        rec.log_static(e::PLOT_SURFACE, &line("s (mm)", rgba(palette::SURFACE)))?;
        rec.log_static(
            e::PLOT_THRESHOLD_UPPER,
            &line("+s_s (mm)", rgba(palette::THRESHOLD)),
        )?;
        rec.log_static(
            e::PLOT_THRESHOLD_LOWER,
            &line("−s_s (mm)", rgba(palette::THRESHOLD)),
        )?;
        rec.log_static(
            e::PLOT_ERROR_TRUE,
            &line("e true (mm)", rgba(palette::TRUTH)),
        )?;
        rec.log_static(
            e::PLOT_ERROR_MEASURED,
            &SeriesPoints::new()
                .with_names(["e measured (mm)"])
                .with_colors([rgba(palette::ULTRASOUND)])
                .with_marker_sizes([1.5_f32]),
        )?;
        rec.log_static(
            e::PLOT_TIP_ANGLE,
            &line("θ (rad)", rgba(palette::TIP_ANGLE)),
        )?;
        rec.log_static(e::PLOT_SPEED, &line("v (mm/s)", rgba(palette::SPEED)))?;
        rec.log_static(
            e::PLOT_BEVEL,
            &line("bevel (±1)", rgba(palette::MODE1))
                .with_interpolation_mode(InterpolationMode::StepAfter),
        )?;
        rec.log_static(
            e::PLOT_LATERAL,
            &line("x (mm)", rgba(palette::OUT_OF_PLANE)),
        )?;
        if scene.torsion {
            rec.log_static(
                e::PLOT_ROLL_BASE,
                &line("base roll (rad)", rgba(palette::BASE_ROLL)),
            )?;
            rec.log_static(
                e::PLOT_ROLL_TIP,
                &line("tip roll (rad)", rgba(palette::TRUTH)),
            )?;
        }

        rec.log_static(
            e::PLOT_ERROR_BAND_UPPER,
            &line("+r target (mm)", rgba(palette::TARGET)).with_widths([1.0_f32]),
        )?;
        rec.log_static(
            e::PLOT_ERROR_BAND_LOWER,
            &line("−r target (mm)", rgba(palette::TARGET)).with_widths([1.0_f32]),
        )?;
        self.side.log_static(rec, scene)?;
        self.obstacles.log_static(rec, scene)?;

        rec.log_static(
            e::SCENARIO,
            &TextDocument::new(format!(
                "# {}\n\n```toml\n{}\n```\n",
                scene.title,
                scenario_toml.trim_end()
            ))
            .with_media_type(MediaType::markdown()),
        )?;
        Ok(())
    }

    /// Log the snapshot at its instant. `ticked`: a tracker tick happened at this instant, so
    /// the time series get a sample (s only where the controller ran). The path goes out in
    /// segments of 2 mm (3D, side and top views alike); the tip pose and the ultrasound plane
    /// when they moved by what the 3D view shows.
    pub fn log_snapshot(
        &mut self,
        snap: &SceneSnapshot<'_>,
        ticked: bool,
    ) -> RecordingStreamResult<()> {
        self.at(snap.time, snap.depth);
        let rec = &self.rec;
        let tip = &snap.tip;
        // The 3D view is for orientation: its tip pose and plane go out when they moved by
        // what its scale shows (a tenth of a millimetre per tick would be a row per tick).
        let tip_moved = self.logged_tip.is_none_or(|(p, f)| {
            p.distance(tip.position) >= TIP_STEP_MM || !f.abs_diff_eq(tip.frame, FRAME_STEP)
        });
        if tip_moved {
            rec.log(
                e::NEEDLE_TIP,
                &Transform3D::from_translation_mat3x3(v3(tip.position), tip.frame.as_mat3()),
            )?;
            self.logged_tip = Some((tip.position, tip.frame));
        }
        if self
            .logged_plane
            .is_none_or(|p| p.distance(snap.ultrasound_center) >= PLANE_STEP_MM)
        {
            rec.log(
                e::ULTRASOUND,
                &Transform3D::from_translation(v3(snap.ultrasound_center)),
            )?;
            self.logged_plane = Some(snap.ultrasound_center);
        }
        if let Some(image) = &snap.image {
            self.image.log(rec, image, snap.time)?;
        }
        // The path, in 3D and in the side and top views, in segments of 2 mm.
        self.side.add_path(rec, snap.path)?;
        self.obstacles.log_snapshot(rec, snap)?;
        self.ghost.log_snapshot(rec, snap)?;
        if !ticked {
            return Ok(());
        }
        let c = &snap.controller;
        self.log_series(&Series {
            surface: c.surface,
            threshold: c.switching_threshold,
            error_true: c.error_true,
            error_measured: c.error_measured,
            theta: c.theta,
            speed: c.speed,
            bevel: tip.bevel,
            lateral: tip.position.x,
            roll: snap.scene.torsion.then_some((tip.base_roll, tip.roll)),
            target: snap.scene.target_moves.then_some(snap.target),
            measured_point: c
                .error_measured
                .map(|m| (snap.depth, m + self.target_deflection)),
            transverse: c.transverse.map(|t| (t.error, t.surface, t.roll)),
            arrival_kept: c.arrival.map(|a| a.kept.to_array()),
        })
    }

    /// Log the time series of a tick that a step passed over (the session's record of that
    /// instant), with the controller's threshold `switching_threshold` (s_s, mm). While the
    /// needle rests, ticks are thinned (`events::rest_thinning`); returns whether this tick was logged.
    pub fn log_tick(
        &mut self,
        tick: &Tick,
        switching_threshold: Option<f64>,
    ) -> RecordingStreamResult<bool> {
        self.last_threshold = switching_threshold;
        let kept = self.rest.admit(tick);
        self.at_rest = kept.resting || kept.tick.is_none();
        let Some(now) = kept.tick else {
            // Held back: the needle rests and its once-a-second tick is not due.
            return Ok(false);
        };
        if kept.resting {
            self.rest_burst.push(now);
            if self
                .rest_burst
                .first()
                .is_some_and(|first| tick.time - first.time >= REST_BURST_S)
            {
                self.log_rest_burst()?;
            }
            return Ok(false);
        }
        self.rest_burst.extend(kept.held);
        self.log_rest_burst()?;
        self.log_series_of(&now, switching_threshold)?;
        Ok(true)
    }

    fn log_series_of(
        &mut self,
        tick: &Tick,
        switching_threshold: Option<f64>,
    ) -> RecordingStreamResult<()> {
        self.at(tick.time, tick.depth());
        self.log_series(&Series {
            surface: tick.surface,
            threshold: switching_threshold,
            error_true: tick.error,
            error_measured: tick.measured.map(|m| m - self.target_deflection),
            theta: tick.theta,
            speed: tick.speed,
            bevel: tick.bevel,
            lateral: tick.position.x,
            roll: self
                .torsion
                .then(|| (tick.roll, tick.tip_roll.unwrap_or(tick.roll))),
            target: tick.target,
            measured_point: tick.measured.map(|m| (tick.depth(), m)),
            transverse: tick.transverse.map(|t| (t.error, t.surface, t.roll)),
            arrival_kept: tick.arrival_kept,
        })
    }

    fn log_series(&mut self, v: &Series) -> RecordingStreamResult<()> {
        if let Some((depth, y)) = v.measured_point {
            self.side.add_measured(depth, y);
        }
        if v.arrival_kept.is_some() && !self.arrival_styled {
            self.arrival_styled = true;
            self.rec.log_static(
                e::PLOT_ARRIVAL_KEPT,
                &line(
                    "e at the target if kept (arrival law, mm)",
                    rgba(palette::AMBER),
                ),
            )?;
        }
        let rec = &self.rec;
        if let Some(s) = v.surface {
            rec.log(e::PLOT_SURFACE, &Scalars::single(s))?;
            if let Some(ss) = v.threshold {
                rec.log(e::PLOT_THRESHOLD_UPPER, &Scalars::single(ss))?;
                rec.log(e::PLOT_THRESHOLD_LOWER, &Scalars::single(-ss))?;
            }
        }
        if let Some(e) = v.error_true {
            rec.log(e::PLOT_ERROR_TRUE, &Scalars::single(e))?;
        }
        if let Some(m) = v.error_measured {
            rec.log(e::PLOT_ERROR_MEASURED, &Scalars::single(m))?;
        }
        if let Some([_, y]) = v.arrival_kept {
            rec.log(e::PLOT_ARRIVAL_KEPT, &Scalars::single(y))?;
        }
        rec.log(e::PLOT_TIP_ANGLE, &Scalars::single(v.theta))?;
        rec.log(e::PLOT_SPEED, &Scalars::single(v.speed))?;
        rec.log(e::PLOT_BEVEL, &Scalars::single(f64::from(v.bevel)))?;
        if let Some((base, tip)) = v.roll {
            rec.log(e::PLOT_ROLL_BASE, &Scalars::single(base))?;
            rec.log(e::PLOT_ROLL_TIP, &Scalars::single(tip))?;
        }
        if let Some(t) = v.target {
            rec.log(
                e::TARGET_NOW,
                &Points3D::new([v3(t)])
                    .with_radii([0.4_f32])
                    .with_colors([rgba(palette::TARGET)])
                    .with_labels(["target now (moved by the tissue)"]),
            )?;
        }
        rec.log(e::PLOT_LATERAL, &Scalars::single(v.lateral))?;
        if let Some((error, surface, roll)) = v.transverse {
            self.log_transverse(error, surface, roll, v.threshold)?;
        }
        let rec = &self.rec;
        if let Some(([ex, ey], [sx, sy], roll)) = v.transverse {
            rec.log(e::PLOT_TRANSVERSE_ERROR_X, &Scalars::single(ex))?;
            rec.log(e::PLOT_TRANSVERSE_ERROR_Y, &Scalars::single(ey))?;
            rec.log(e::PLOT_TRANSVERSE_SURFACE_X, &Scalars::single(sx))?;
            rec.log(e::PLOT_TRANSVERSE_SURFACE_Y, &Scalars::single(sy))?;
            rec.log(
                e::PLOT_BEVEL_ANGLE,
                &Scalars::single(roll.rem_euclid(std::f64::consts::TAU)),
            )?;
        }
        Ok(())
    }

    /// The 2D transverse view at this tick: the tip at e, s from the centre, the bending
    /// direction from the tip (view y = −y), and once the target with the s_s circle.
    fn log_transverse(
        &mut self,
        [ex, ey]: [f64; 2],
        [sx, sy]: [f64; 2],
        roll: f64,
        threshold: Option<f64>,
    ) -> RecordingStreamResult<()> {
        let rec = &self.rec;
        if !self.transverse_band
            && let Some(s_s) = threshold
        {
            self.transverse_band = true;
            let circle: Vec<[f32; 2]> = (0..=64)
                .map(|i| {
                    let a = f64::from(i) * std::f64::consts::TAU / 64.0;
                    [(s_s * a.cos()) as f32, (s_s * a.sin()) as f32]
                })
                .collect();
            rec.log_static(
                e::TRANSVERSE_BAND,
                &LineStrips2D::new([circle])
                    .with_colors([rgba(palette::THRESHOLD)])
                    .with_labels(["±s_s"]),
            )?;
            rec.log_static(
                format!("{}/target", e::TRANSVERSE),
                &Points2D::new([[0.0f32, 0.0]])
                    .with_radii([0.15f32])
                    .with_colors([rgba(palette::TARGET)])
                    .with_labels(["target"]),
            )?;
        }
        let tip = [ex as f32, -ey as f32];
        rec.log(
            e::TRANSVERSE_TIP,
            &Points2D::new([tip])
                .with_radii([0.12f32])
                .with_colors([rgba(palette::MODE1)]),
        )?;
        rec.log(
            e::TRANSVERSE_SURFACE,
            &Arrows2D::from_vectors([[sx as f32, -sy as f32]])
                .with_colors([rgba(palette::SURFACE)])
                .with_labels(["s"]),
        )?;
        let (bx, by) = (-roll.sin(), roll.cos());
        rec.log(
            e::TRANSVERSE_BENDING,
            &Arrows2D::from_vectors([[bx as f32, -by as f32]])
                .with_origins([tip])
                .with_colors([rgba(palette::MODE1)]),
        )?;
        Ok(())
    }

    /// Log one session event as a line of the `events` text log, at the event's own instant.
    pub fn log_event(&mut self, event: &Event) -> RecordingStreamResult<()> {
        let level = match event {
            Event::Alarm { .. } | Event::Stopped { .. } => TextLogLevel::ERROR,
            Event::Warning { .. } => TextLogLevel::WARN,
            Event::Dropout { .. } | Event::OutlierRejected { .. } => TextLogLevel::DEBUG,
            _ => TextLogLevel::INFO,
        };
        if let Event::FlipStarted { number, depth, .. } = event {
            self.at(event.time(), *depth);
            self.side.log_flip(&self.rec, *number, *depth)?;
        }
        self.note(event.time(), event_depth(event), level, event.describe())
    }

    /// Log a line of text of the given level (`TextLogLevel::…`) into `events` at (time s, depth mm).
    pub fn note(
        &mut self,
        time: f64,
        depth: f64,
        level: &str,
        text: String,
    ) -> RecordingStreamResult<()> {
        self.at(time, depth);
        self.rec
            .log(e::EVENTS, &TextLog::new(text).with_level(level))
    }

    /// Log the final metrics: a line in `events`, the static `summary` document and a
    /// `metrics` recording property.
    pub fn log_summary(
        &mut self,
        m: &TrialMetrics,
        time: f64,
        depth: f64,
    ) -> RecordingStreamResult<()> {
        self.at(time, depth);
        self.side.log_final(&self.rec, m.target_error_mm)?;
        let flips: Vec<String> = m.flip_depths_mm.iter().map(|d| format!("{d:.1}")).collect();
        self.note(
            time,
            depth,
            TextLogLevel::INFO,
            format!(
                "{time:7.2} s  {depth:6.1} mm  final: error {:+.3} mm, {} rotations, mean |e| {:.3} mm, RMSE {:.3} mm, max |e| {:.3} mm",
                m.target_error_mm, m.rotations, m.path_mean_abs_error_mm, m.path_rmse_mm, m.path_max_abs_error_mm
            ),
        )?;
        let rows = [
            (
                "reached the target depth",
                if m.reached {
                    "yes".to_string()
                } else {
                    "no (timed out)".to_string()
                },
            ),
            (
                "targeting error y − y_d",
                format!("{:+.3} mm", m.target_error_mm),
            ),
            (
                if m.three_d {
                    "x − x_d at the target"
                } else {
                    "lateral at the target"
                },
                format!("{:+.3} mm", m.target_lateral_mm),
            ),
            (
                "3D error at the target",
                if m.three_d {
                    format!("{:.3} mm", m.target_error_mm.hypot(m.target_lateral_mm))
                } else {
                    "— (steered in the plane)".to_string()
                },
            ),
            ("time with |s| > s_s", format!("{:.2} s", m.outside_band_s)),
            ("rotations (180°)", m.rotations.to_string()),
            (
                "flip depths",
                if flips.is_empty() {
                    "—".to_string()
                } else {
                    format!("{} mm", flips.join(", "))
                },
            ),
            ("mean |e|", format!("{:.3} mm", m.path_mean_abs_error_mm)),
            ("RMSE", format!("{:.3} mm", m.path_rmse_mm)),
            ("max |e|", format!("{:.3} mm", m.path_max_abs_error_mm)),
            ("max |θ|", format!("{:.4} rad", m.max_abs_angle_rad)),
            ("max |x| (lateral)", format!("{:.4} mm", m.max_lateral_mm)),
            ("total rotation", format!("{:.2} rad", m.total_rotation_rad)),
            ("duration", format!("{:.2} s", m.duration_s)),
            ("controller ticks", m.samples.to_string()),
            (
                "dropouts / outliers rejected",
                format!("{} / {}", m.dropouts, m.outliers_rejected),
            ),
        ];
        let mut md = String::from("# Summary\n\n| metric | value |\n|---|---|\n");
        for (k, v) in rows {
            md.push_str(&format!("| {k} | {v} |\n"));
        }
        self.rec.log_static(
            e::SUMMARY,
            &TextDocument::new(md).with_media_type(MediaType::markdown()),
        )?;
        let scalar = |v: f64| [rerun::components::Scalar::from(v)];
        self.rec.send_property(
            "metrics",
            &AnyValues::default()
                .with_component::<rerun::components::Scalar>(
                    "target_error_mm",
                    scalar(m.target_error_mm),
                )
                .with_component::<rerun::components::Scalar>(
                    "rotations",
                    scalar(f64::from(m.rotations)),
                )
                .with_component::<rerun::components::Scalar>(
                    "path_mean_abs_error_mm",
                    scalar(m.path_mean_abs_error_mm),
                )
                .with_component::<rerun::components::Scalar>("path_rmse_mm", scalar(m.path_rmse_mm))
                .with_component::<rerun::components::Scalar>(
                    "path_max_abs_error_mm",
                    scalar(m.path_max_abs_error_mm),
                )
                .with_component::<rerun::components::Scalar>("duration_s", scalar(m.duration_s)),
        )
    }
}
