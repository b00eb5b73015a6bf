//! The 2D side and top views of a recording: the needle path against the desired path and the
//! target, the deflection (side) and the lateral motion (top) exaggerated like the app's
//! scene ([`e::EXAGGERATION`], labelled "y ×10" / "x ×10"), the tracker's measured points and
//! the flips. The 2D view's y axis points down, so a view point is (z, −e·y) (side) or
//! (z, −e·x) (top); depth is true scale.
//!
//! The path goes out in segments of at least [`SEGMENT_MM`] of depth (or at a bevel change), to
//! the 3D view's `world/needle/path` as well, and the measured points and the error plot's
//! target band every 10 mm, so the views cost a few percent of the recording rather than a row
//! per tick each.

use glam::DVec3;
use rerun::components::{Radius, Scalar};
use rerun::{
    AnyValues, LineStrips2D, LineStrips3D, Points2D, RecordingStream, RecordingStreamResult,
    Rgba32, Scalars,
};

use super::colors::rgba;
use super::entities as e;
use crate::palette::{self, Color};
use crate::scene::{PathPoint, SceneStatic};

/// Depth the path advances between two side/top segments, mm.
pub const SEGMENT_MM: f64 = 2.0;
/// Depth between two samples of the error plot's target band, mm.
const BAND_MM: f64 = 10.0;
/// Margin around the block in the views' default bounds, mm of depth.
const MARGIN_MM: f64 = 8.0;
/// Spacing of the depth ruler's ticks, mm.
const RULER_MM: f64 = 20.0;

fn ui(r: f32) -> Radius {
    Radius::new_ui_points(r)
}

/// A polyline through world points `pts` (mm) in the side view (as `side`) and the top view
/// (as `top`), exaggerated like the path: depth across, y (side) or x (top) up; `width` in UI
/// points.
pub(super) fn log_in_side_and_top(
    rec: &RecordingStream,
    [side, top]: [&str; 2],
    pts: &[DVec3],
    color: Rgba32,
    width: f32,
) -> RecordingStreamResult<()> {
    let ex = f64::from(e::EXAGGERATION);
    for (entity, lateral) in [(side, 1usize), (top, 0usize)] {
        let strip: Vec<[f32; 2]> = pts
            .iter()
            .map(|p| [p.z as f32, (-ex * p[lateral]) as f32])
            .collect();
        rec.log(
            entity,
            &LineStrips2D::new([strip])
                .with_colors([color])
                .with_radii([ui(width)]),
        )?;
    }
    Ok(())
}

/// The scale label of a view whose lateral `axis` ("y" or "x") is exaggerated by `ex`, as the
/// app writes it ("true scale" at 1).
pub fn scale_label(axis: &str, ex: f32) -> String {
    if (ex - 1.0).abs() < 1e-3 {
        "true scale".to_string()
    } else {
        format!("{axis} ×{ex:.0}")
    }
}

/// Lateral half range (mm) and centre (mm) the views show by default around the target.
fn lateral_window(scene: &SceneStatic, lateral_target: f64) -> (f64, f64) {
    let r = scene.target_radius.max(0.1);
    let centre = lateral_target / 2.0;
    (centre, lateral_target.abs() / 2.0 + r + 1.5)
}

/// The straight desired path's colour: faint among obstacles, where the plan is the desired
/// path.
pub fn straight_line_colour(scene: &SceneStatic) -> Color {
    if scene.obstacles.is_empty() {
        palette::DESIRED
    } else {
        palette::DESIRED.with_alpha(0.3)
    }
}

/// Default visual bounds of the side (`side = true`) or top view: ([x0, x1], [y0, y1]) in view
/// units.
pub fn view_bounds(scene: &SceneStatic, side: bool) -> ([f64; 2], [f64; 2]) {
    let ex = f64::from(e::EXAGGERATION);
    let lateral = if side { scene.target.y } else { scene.target.x };
    let (c, h) = lateral_window(scene, lateral);
    let (mut lo, mut hi) = (c - h, c + h);
    // The obstacles near the way in, margins included (a far wall of bone would shrink the
    // path to a line: a window of at most 8 mm either side).
    let axis = usize::from(side);
    for o in &scene.obstacles {
        let (a, b, r) = match o.shape {
            crate::planning::Shape::Sphere { center, radius } => (center, center, radius),
            crate::planning::Shape::Capsule { from, to, radius } => (from, to, radius),
            crate::planning::Shape::Halfspace { .. } => continue,
        };
        let r = r + o.margin + 0.5;
        lo = lo.min((a[axis].min(b[axis]) - r).max(-8.0));
        hi = hi.max((a[axis].max(b[axis]) + r).min(8.0));
    }
    (
        [-MARGIN_MM, scene.block_depth + MARGIN_MM],
        [-ex * hi, -ex * lo],
    )
}

/// The side and top views' pending path segment and measured points.
pub struct SideLog {
    ex: f64,
    /// Path points already taken from the snapshot's path.
    taken: usize,
    /// The pending segment (first point: the last one logged), side view units.
    side: Vec<[f32; 2]>,
    /// The same in the top view.
    top: Vec<[f32; 2]>,
    /// The same in the 3D view, mm.
    world: Vec<[f32; 3]>,
    /// Needle radius, mm (the 3D path's).
    needle_radius: f32,
    /// Bevel mode of the pending segment (+1 / −1).
    bevel: f64,
    /// Depth of the pending segment's first point, mm.
    start_depth: f64,
    /// Measured points not yet logged, side view units.
    measured: Vec<[f32; 2]>,
    /// The latest path point, mm.
    last: Option<DVec3>,
    /// Target radius, mm (the error plot's band).
    radius: f64,
    /// The target's deflection y_d, mm.
    target_y: f64,
    /// The band's depth when the measured points last went out.
    measured_depth: Option<f64>,
    /// Depth of the band's last sample, mm (`None`: none yet).
    band_depth: Option<f64>,
}

impl SideLog {
    pub fn new() -> Self {
        Self {
            ex: f64::from(e::EXAGGERATION),
            taken: 0,
            side: Vec::new(),
            top: Vec::new(),
            world: Vec::new(),
            needle_radius: 0.5,
            bevel: 1.0,
            start_depth: 0.0,
            measured: Vec::new(),
            last: None,
            radius: 0.0,
            band_depth: None,
            measured_depth: None,
            target_y: 0.0,
        }
    }

    fn side_pt(&self, p: DVec3) -> [f32; 2] {
        [p.z as f32, (-self.ex * p.y) as f32]
    }

    fn top_pt(&self, p: DVec3) -> [f32; 2] {
        [p.z as f32, (-self.ex * p.x) as f32]
    }

    /// Log the static parts of both views.
    pub fn log_static(
        &mut self,
        rec: &RecordingStream,
        scene: &SceneStatic,
    ) -> RecordingStreamResult<()> {
        self.radius = scene.target_radius;
        self.target_y = scene.target.y;
        self.needle_radius = scene.needle_radius as f32;
        let ex = e::EXAGGERATION;
        rec.log_static(
            e::SIDE,
            &AnyValues::default()
                .with_component::<Scalar>("exaggeration", [Scalar::from(f64::from(ex))])
                .with_component::<rerun::components::Text>(
                    "scale",
                    [scale_label("y", ex).as_str()],
                ),
        )?;
        let ([x0, _], [y0, y1]) = view_bounds(scene, true);
        let pt = |x: f64, y: f64| [x as f32, y as f32];
        // Every text of the side view is one labelled point of `side/labels`, every guide line
        // one strip of `side/guides` (a chunk each: a chunk costs about a kilobyte whatever it
        // holds).
        let mut labels: Vec<([f32; 2], String, Color)> = Vec::new();
        let mut guides: Vec<Vec<[f32; 2]>> = Vec::new();
        // The scale label, top left, and a 1 mm bar at the bottom left.
        labels.push((
            pt(x0 + 30.0, y0 + 1.5),
            format!("{}, depth true scale", scale_label("y", ex)),
            palette::AMBER,
        ));
        let bar_x = x0 + 2.0;
        guides.push(vec![pt(bar_x, y1 - 4.0), pt(bar_x, y1 - 4.0 - self.ex)]);
        labels.push((
            pt(bar_x + 3.5, y1 - 4.0 - self.ex / 2.0),
            "1 mm".to_string(),
            palette::LABEL,
        ));
        // Depth ruler along the bottom.
        let mut z = 0.0;
        while z <= scene.block_depth + 1e-9 {
            guides.push(vec![pt(z, y1), pt(z, y1 - 1.5)]);
            labels.push((pt(z, y1 - 1.5), format!("{z:.0} mm"), palette::EDGE));
            z += RULER_MM;
        }
        // Tissue layers: a boundary line at each layer's start and the block's end, the name
        // at the layer's middle (top).
        for layer in &scene.layers {
            if layer.start > 0.0 {
                guides.push(vec![pt(layer.start, y0), pt(layer.start, y1)]);
            }
            labels.push((
                pt((layer.start + layer.end) / 2.0, y0 + 1.5),
                format!("{} (k × {:.2})", layer.name, layer.curvature_scale),
                palette::EDGE,
            ));
        }
        guides.push(vec![pt(scene.block_depth, y0), pt(scene.block_depth, y1)]);
        let t = scene.target;
        let r = scene.target_radius;
        let above = self.side_pt(t + DVec3::new(0.0, r, 0.0));
        labels.push((
            [above[0] - 8.0, above[1] - 3.0],
            format!("target y_d = {:+.1} ± {:.1} mm", t.y, r),
            palette::TARGET,
        ));
        rec.log_static(
            e::SIDE_GUIDES,
            &LineStrips2D::new(guides)
                .with_colors([rgba(palette::EDGE)])
                .with_radii([ui(0.75)]),
        )?;
        rec.log_static(
            e::SIDE_LABELS,
            &Points2D::new(labels.iter().map(|(p, _, _)| *p))
                .with_radii([ui(0.5)])
                .with_colors(labels.iter().map(|(_, _, c)| rgba(*c)))
                .with_labels(labels.iter().map(|(_, l, _)| l.clone()))
                .with_show_labels(true),
        )?;
        // Desired path and target (an ellipse: the radius is exaggerated across only). Among
        // obstacles the straight line is faint: the plan (`side/plan`) is the desired path.
        let [a, b] = scene.desired_path;
        let desired = rgba(straight_line_colour(scene));
        rec.log_static(
            e::SIDE_DESIRED_PATH,
            &LineStrips2D::new([vec![self.side_pt(a), self.side_pt(b)]])
                .with_colors([desired])
                .with_radii([ui(1.0)]),
        )?;
        rec.log_static(
            e::TOP_DESIRED_PATH,
            &LineStrips2D::new([vec![self.top_pt(a), self.top_pt(b)]])
                .with_colors([desired])
                .with_radii([ui(1.0)]),
        )?;
        let ellipse = |pt: &dyn Fn(DVec3) -> [f32; 2], across: DVec3| -> Vec<[f32; 2]> {
            (0..=48)
                .map(|i| {
                    let a = f64::from(i) / 48.0 * std::f64::consts::TAU;
                    pt(t + DVec3::new(0.0, 0.0, r * a.cos()) + across * (r * a.sin()))
                })
                .collect()
        };
        rec.log_static(
            e::SIDE_TARGET,
            &LineStrips2D::new([ellipse(&|p| self.side_pt(p), DVec3::Y)])
                .with_colors([rgba(palette::TARGET)])
                .with_radii([ui(1.25)]),
        )?;
        rec.log_static(
            e::TOP_TARGET,
            &LineStrips2D::new([ellipse(&|p| self.top_pt(p), DVec3::X)])
                .with_colors([rgba(palette::TARGET)])
                .with_radii([ui(1.25)]),
        )?;
        Ok(())
    }

    /// Take the path points added since the last call; log a segment once it spans
    /// [`SEGMENT_MM`] of depth or the bevel changes.
    pub fn add_path(
        &mut self,
        rec: &RecordingStream,
        path: &[PathPoint],
    ) -> RecordingStreamResult<()> {
        if path.len() < self.taken {
            self.taken = 0;
        }
        if self.band_depth.is_none()
            && let Some(p) = path.first()
        {
            // The band starts with the path, at its first instant, as the error plot's lines do.
            self.log_band(rec, p.position.z)?;
        }
        for p in &path[self.taken..] {
            let bevel = if p.bevel >= 0.0 { 1.0 } else { -1.0 };
            let (s, t) = (self.side_pt(p.position), self.top_pt(p.position));
            let w = p.position.as_vec3().to_array();
            if self.side.is_empty() {
                self.bevel = bevel;
                self.start_depth = p.position.z;
            } else if bevel != self.bevel {
                // Close the segment at this point in its own colour; the next starts here.
                self.side.push(s);
                self.top.push(t);
                self.world.push(w);
                self.flush(rec)?;
                self.bevel = bevel;
            }
            if self.side.is_empty() {
                self.start_depth = p.position.z;
            }
            self.side.push(s);
            self.top.push(t);
            self.world.push(w);
            self.last = Some(p.position);
            if p.position.z - self.start_depth >= SEGMENT_MM {
                self.flush(rec)?;
            }
        }
        self.taken = path.len();
        Ok(())
    }

    /// A measured tip point (depth mm, measured deflection y mm).
    pub fn add_measured(&mut self, depth: f64, y: f64) {
        self.measured.push([depth as f32, (-self.ex * y) as f32]);
    }

    /// Log the pending segment and measured points, whatever their length (at the end).
    pub fn flush_all(&mut self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        self.flush(rec)?;
        self.log_measured(rec)
    }

    fn log_measured(&mut self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        self.measured_depth = self.band_depth;
        if self.measured.is_empty() {
            return Ok(());
        }
        rec.log(
            e::SIDE_MEASURED,
            &Points2D::new(std::mem::take(&mut self.measured))
                .with_colors([rgba(palette::ULTRASOUND)])
                .with_radii([ui(1.25)]),
        )
    }

    /// Log the pending segment (its last point starts the next), and the measured points
    /// every [`BAND_MM`].
    fn flush(&mut self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        if self.side.len() >= 2 {
            let color = rgba(palette::bevel(self.bevel));
            rec.log(
                e::SIDE_PATH,
                &LineStrips2D::new([self.side.clone()])
                    .with_colors([color])
                    .with_radii([ui(1.75)]),
            )?;
            rec.log(
                e::TOP_PATH,
                &LineStrips2D::new([self.top.clone()])
                    .with_colors([color])
                    .with_radii([ui(1.75)]),
            )?;
            rec.log(
                e::NEEDLE_PATH,
                &LineStrips3D::new([self.world.clone()])
                    .with_colors([color])
                    .with_radii([self.needle_radius]),
            )?;
            let depth = self.last.map_or(0.0, |p| p.z);
            if self.band_depth.is_none_or(|d| depth - d >= BAND_MM) {
                self.log_band(rec, depth)?;
            }
            fn keep<T: Copy>(v: &mut Vec<T>) {
                let last = *v.last().expect("two points");
                v.clear();
                v.push(last);
            }
            keep(&mut self.side);
            keep(&mut self.top);
            keep(&mut self.world);
            if let Some(p) = self.last {
                self.start_depth = p.z;
            }
        }
        // The measured points go out with the band, every BAND_MM (and at the end).
        if self.band_depth != self.measured_depth {
            self.log_measured(rec)?;
        }
        Ok(())
    }

    fn log_band(&mut self, rec: &RecordingStream, depth: f64) -> RecordingStreamResult<()> {
        rec.log(e::PLOT_ERROR_BAND_UPPER, &Scalars::single(self.radius))?;
        rec.log(e::PLOT_ERROR_BAND_LOWER, &Scalars::single(-self.radius))?;
        self.band_depth = Some(depth);
        Ok(())
    }

    /// Mark flip `number` at `depth` mm (at the path's latest deflection).
    pub fn log_flip(
        &mut self,
        rec: &RecordingStream,
        number: u32,
        depth: f64,
    ) -> RecordingStreamResult<()> {
        let y = self.last.map_or(0.0, |p| p.y);
        let p = self.side_pt(DVec3::new(0.0, y, depth));
        rec.log(
            e::SIDE_FLIPS,
            &Points2D::new([p])
                .with_colors([rgba(palette::AMBER)])
                .with_radii([ui(4.0)])
                .with_labels([format!("flip {number}")])
                .with_show_labels(true),
        )
    }

    /// Mark the final tip with its targeting error `error_mm`.
    pub fn log_final(&mut self, rec: &RecordingStream, error_mm: f64) -> RecordingStreamResult<()> {
        self.flush_all(rec)?;
        let Some(tip) = self.last else {
            return Ok(());
        };
        self.log_band(rec, tip.z)?;
        // Below the tip and the target's ellipse, so the label covers neither.
        let r = self.radius.max(0.0);
        let below = self.side_pt(DVec3::new(
            0.0,
            tip.y.min(self.target_y - r) - 0.8 * r,
            tip.z,
        ));
        let p = [below[0] - 6.0, below[1] + 3.0];
        let text = if error_mm.is_finite() {
            format!("final error {error_mm:+.2} mm")
        } else {
            "final error unknown".to_string()
        };
        rec.log(
            e::SIDE_FINAL,
            &Points2D::new([p])
                .with_colors([rgba(palette::LABEL)])
                .with_radii([ui(0.5)])
                .with_labels([text])
                .with_show_labels(true),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario;

    #[test]
    fn the_scale_label_is_the_apps() {
        assert_eq!(scale_label("y", 10.0), "y ×10");
        assert_eq!(scale_label("x", 10.0), "x ×10");
        assert_eq!(scale_label("y", 1.0), "true scale");
    }

    #[test]
    fn the_side_view_bounds_hold_the_block_and_the_exaggerated_target() {
        let sc = scenario::load("paper-set1").expect("bundled").scenario;
        let scene = SceneStatic::from_scenario(&sc);
        let ([x0, x1], [y0, y1]) = view_bounds(&scene, true);
        assert!(x0 < 0.0 && x1 > scene.block_depth);
        let ex = f64::from(e::EXAGGERATION);
        let (top, bottom) = (
            -ex * (scene.target.y + scene.target_radius),
            -ex * (scene.target.y - scene.target_radius),
        );
        assert!(y0 < top && bottom < y1, "{y0}..{y1} holds {top}..{bottom}");
    }
}
