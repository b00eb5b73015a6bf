//! `obstacles-field.png` for `bench --obstacles --out DIR`: one field seen from the side (depth
//! z across, deflection y up, mm), the obstacles and their margins, the plan the controller
//! follows, and the true tip paths of a few trials, coloured by whether they succeeded.

use std::path::{Path, PathBuf};

use anyhow::Result;
use glam::DVec3;
use plotters::prelude::*;

use super::{FAMILY, ensure_font, plot_err};
use crate::events::{Event, Observer, Tick};
use crate::planning::Shape;
use crate::plant::TrialDraw;
use crate::scenario::Scenario;
use crate::session::{Session, TrialMetrics};

/// The tip's true path of one trial, and how it ended.
struct Path2 {
    points: Vec<(f64, f64)>,
    metrics: TrialMetrics,
}

/// Keeps the true tip at every tick.
#[derive(Default)]
struct PathOf(Vec<(f64, f64)>);

impl Observer for PathOf {
    const WANTS_EVENTS: bool = false;
    fn on_tick(&mut self, t: &Tick) {
        self.0.push((t.position.z, t.position.y));
    }
    fn on_event(&mut self, _: &Event) {}
}

/// The outline of `shape` grown by `grow` in the y–z plane (a sphere's or a capsule's
/// projection; a half-space's line through x = 0), as (z, y) points.
fn outline(shape: &Shape, grow: f64, depth: f64) -> Vec<(f64, f64)> {
    let circle = |c: DVec3, r: f64, from: f64, to: f64| -> Vec<(f64, f64)> {
        (0..=24)
            .map(|k| {
                let a = from + (to - from) * k as f64 / 24.0;
                (c.z + r * a.cos(), c.y + r * a.sin())
            })
            .collect()
    };
    let pi = std::f64::consts::PI;
    match *shape {
        Shape::Sphere { center, radius } => circle(center, radius + grow, 0.0, 2.0 * pi),
        Shape::Capsule { from, to, radius } => {
            let r = radius + grow;
            let (a, b) = (DVec3::new(0.0, from.y, from.z), DVec3::new(0.0, to.y, to.z));
            let phi = (b.y - a.y).atan2(b.z - a.z);
            let mut pts = circle(b, r, phi - pi / 2.0, phi + pi / 2.0);
            pts.extend(circle(a, r, phi + pi / 2.0, phi + 3.0 * pi / 2.0));
            pts.push(pts[0]);
            pts
        }
        Shape::Halfspace { point, normal } => {
            // n_y (y − p_y) + n_z (z − p_z) = n·grow − n_x p_x … the line at x = 0.
            let n = normal.normalize_or_zero();
            let p = point - n * grow;
            if n.y.abs() < 1e-9 {
                let z = p.z + n.x * p.x / n.z.max(1e-9);
                return vec![(z, -20.0), (z, 20.0)];
            }
            let y_at = |z: f64| p.y + (n.x * p.x - n.z * (z - p.z)) / n.y;
            vec![(0.0, y_at(0.0)), (depth, y_at(depth))]
        }
    }
}

/// Draw `sc` (a field with a plan) and `trials` of its trials (seed `seed`) into
/// `dir/obstacles-field.png`.
pub fn field_figure(dir: &Path, sc: &Scenario, seed: u64, trials: u64) -> Result<PathBuf> {
    ensure_font()?;
    std::fs::create_dir_all(dir)?;
    let path = dir.join("obstacles-field.png");
    let first = crate::steering::first_plan(sc);
    let plan = match &first {
        Some(Ok(p)) => p.clone(),
        _ => anyhow::bail!("the field has no plan to draw"),
    };
    let paths: Vec<Path2> = (0..trials)
        .map(|i| {
            let mut rec = PathOf::default();
            let mut s = Session::with_first_plan(sc, &TrialDraw::draw(sc, seed, i), first.clone());
            let metrics = s.run_to_end(&mut rec);
            Path2 {
                points: rec.0,
                metrics,
            }
        })
        .collect();
    let obstacles = crate::planning::obstacles_of(&sc.obstacles);
    let depth = sc.insertion.depth;
    let plan_pts: Vec<(f64, f64)> = plan.polyline(1.0).iter().map(|p| (p.z, p.y)).collect();
    let outlines: Vec<Vec<(f64, f64)>> = obstacles
        .iter()
        .map(|o| outline(&o.shape, o.margin, depth))
        .collect();
    let ys = plan_pts
        .iter()
        .map(|p| p.1)
        .chain(paths.iter().flat_map(|p| p.points.iter().map(|q| q.1)))
        .chain(outlines.iter().flatten().map(|q| q.1.clamp(-8.0, 8.0)));
    let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let (lo, hi) = (lo - 0.5, hi + 0.5);
    {
        let root = BitMapBackend::new(&path, (1400, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let reached = paths.iter().filter(|p| p.metrics.reached).count();
        let entered = paths.iter().filter(|p| p.metrics.margin_entered).count();
        let title = format!(
            "a field of {} obstacles (margins outlined), the plan (green) and {} trials: {} \
             reached the target, {} entered a margin (red)",
            obstacles.len(),
            paths.len(),
            reached,
            entered
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 17))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d(-2.0..depth + 4.0, lo..hi)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("depth z [mm]")
            .y_desc("deflection y [mm] (exaggerated)")
            .label_style((FAMILY, 14))
            .draw()
            .map_err(plot_err)?;
        let [r, g, b, _] = crate::palette::OBSTACLE.srgb8();
        let obstacle = RGBColor(r, g, b);
        for (o, margin) in obstacles.iter().zip(outlines) {
            let shell = outline(&o.shape, 0.0, depth);
            chart
                .draw_series(std::iter::once(Polygon::new(
                    shell,
                    obstacle.mix(0.45).filled(),
                )))
                .map_err(plot_err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    margin,
                    obstacle.stroke_width(1),
                )))
                .map_err(plot_err)?;
        }
        for p in &paths {
            let good = !p.metrics.margin_entered;
            let colour = if good {
                RGBColor(90, 90, 90)
            } else {
                RGBColor(220, 30, 20)
            };
            chart
                .draw_series(std::iter::once(PathElement::new(
                    p.points.clone(),
                    colour.mix(0.6).stroke_width(1),
                )))
                .map_err(plot_err)?;
        }
        let [r, g, b, _] = crate::palette::DESIRED.srgb8();
        chart
            .draw_series(std::iter::once(PathElement::new(
                plan_pts,
                RGBColor(r / 2, g / 2 + 40, b / 2).stroke_width(3),
            )))
            .map_err(plot_err)?;
        let t = crate::scenario::target_point(sc);
        chart
            .draw_series(std::iter::once(Circle::new((t.z, t.y), 6, GREEN.filled())))
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(path)
}
