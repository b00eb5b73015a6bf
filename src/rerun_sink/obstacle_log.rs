//! The obstacles in a recording (`docs/planning.md`): each obstacle once, static, in the 3D
//! view (translucent, its margin as a wireframe) and as outlines in the 2D side and top views
//! (projected, exaggerated like the path); the plan at every re-plan, in all three views, on
//! the time and depth timelines (without one, the straight line from the tip to the target);
//! and the clearance of the tip and of the path ahead per tick.

use glam::DVec3;
use rerun::components::FillMode;
use rerun::{
    Capsules3D, Ellipsoids3D, LineStrips2D, LineStrips3D, RecordingStream, RecordingStreamResult,
    Scalars, SeriesLines,
};

use super::colors::rgba;
use super::entities as e;
use super::side_log::log_in_side_and_top;
use crate::palette;
use crate::planning::Shape;
use crate::scene::{SceneSnapshot, SceneStatic};

/// Points per half circle of a 2D outline.
const HALF_CIRCLE: usize = 16;

fn v3(p: DVec3) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

/// The plan's revision last logged, so a plan goes out once per re-plan; the obstacles
/// logged, so that an edit logs them again.
#[derive(Debug, Default)]
pub struct ObstacleLog {
    logged: Option<(u32, bool)>,
    /// The fingerprint of the obstacles logged and their entities.
    shown: Option<(u64, Vec<String>)>,
}

/// The entities obstacle `i` of `name` is logged to.
fn entities_of(name: &str, i: usize) -> [String; 4] {
    let part = e::layer_part(name, i);
    let path = format!("{}/{part}", e::WORLD_OBSTACLES);
    [
        format!("{path}/margin"),
        path,
        format!("{}/obstacles/{part}", e::SIDE),
        format!("{}/obstacles/{part}", e::TOP),
    ]
}

impl ObstacleLog {
    /// Log every obstacle of `scene` (nothing without obstacles), static: the world as it is
    /// now. Logged again after an edit, when the entities of obstacles taken away are cleared.
    pub fn log_static(
        &mut self,
        rec: &RecordingStream,
        scene: &SceneStatic,
    ) -> RecordingStreamResult<()> {
        let now: Vec<String> = scene
            .obstacles
            .iter()
            .enumerate()
            .flat_map(|(i, o)| entities_of(&o.name, i))
            .collect();
        if let Some((_, before)) = self.shown.take() {
            for gone in before.iter().filter(|p| !now.contains(p)) {
                rec.log_static(gone.as_str(), &rerun::Clear::flat())?;
            }
        }
        self.shown = Some((crate::planning::fingerprint(&scene.obstacles), now));
        if scene.obstacles.is_empty() {
            return Ok(());
        }
        let solid = rgba(palette::OBSTACLE.with_alpha(0.55));
        let faint = rgba(palette::OBSTACLE.with_alpha(0.35));
        for (i, o) in scene.obstacles.iter().enumerate() {
            let part = e::layer_part(&o.name, i);
            let path = format!("{}/{part}", e::WORLD_OBSTACLES);
            for (grow, entity, color, fill) in [
                (0.0, path.clone(), solid, FillMode::Solid),
                (
                    o.margin,
                    format!("{path}/margin"),
                    faint,
                    FillMode::MajorWireframe,
                ),
            ] {
                if entity.ends_with("/margin") && o.margin <= 0.0 {
                    continue;
                }
                match o.shape {
                    Shape::Sphere { center, radius } => rec.log_static(
                        entity.as_str(),
                        &Ellipsoids3D::from_centers_and_radii(
                            [v3(center)],
                            [(radius + grow) as f32],
                        )
                        .with_colors([color])
                        .with_fill_mode(fill)
                        .with_labels([o.name.as_str()]),
                    )?,
                    Shape::Capsule { from, to, radius } => rec.log_static(
                        entity.as_str(),
                        &Capsules3D::from_endpoints_and_radii(
                            [v3(from)],
                            [v3(to)],
                            [(radius + grow) as f32],
                        )
                        .with_colors([color])
                        .with_fill_mode(fill)
                        .with_labels([o.name.as_str()]),
                    )?,
                    Shape::Halfspace { point, normal } => {
                        let n = normal.normalize_or_zero();
                        let mut q: Vec<[f32; 3]> = plane_in_block(scene, point - n * grow, n)
                            .into_iter()
                            .map(v3)
                            .collect();
                        if let Some(first) = q.first().copied() {
                            q.push(first);
                        }
                        rec.log_static(
                            entity.as_str(),
                            &LineStrips3D::new([q])
                                .with_colors([color])
                                .with_radii([0.2_f32])
                                .with_labels([o.name.as_str()]),
                        )?
                    }
                }
            }
            for (root, lateral) in [(e::SIDE, 1usize), (e::TOP, 0usize)] {
                let strips: Vec<Vec<[f32; 2]>> = [0.0, o.margin]
                    .iter()
                    .filter(|g| **g == 0.0 || o.margin > 0.0)
                    .map(|g| outline(scene, &o.shape, *g, lateral))
                    .collect();
                rec.log_static(
                    format!("{root}/obstacles/{part}"),
                    &LineStrips2D::new(strips)
                        .with_colors([solid, faint])
                        .with_radii([rerun::components::Radius::new_ui_points(1.5)])
                        .with_labels([o.name.as_str()]),
                )?;
            }
        }
        let line = |name: &str, c: palette::Color| {
            SeriesLines::new()
                .with_names([name])
                .with_colors([rgba(c)])
                .with_widths([1.5_f32])
        };
        rec.log_static(
            e::PLOT_CLEARANCE_TIP,
            &line("clearance of the tip (mm)", palette::OBSTACLE),
        )?;
        rec.log_static(
            e::PLOT_CLEARANCE_AHEAD,
            &line("clearance ahead, bevel kept (mm)", palette::AMBER),
        )?;
        Ok(())
    }

    /// At the snapshot's instant (the caller has set the timelines): the plan when it changed,
    /// and the clearances (a sample per logged snapshot: the streams log one per step).
    pub fn log_snapshot(
        &mut self,
        rec: &RecordingStream,
        snap: &SceneSnapshot<'_>,
    ) -> RecordingStreamResult<()> {
        let edited = self.shown.as_ref().is_some_and(|(fingerprint, _)| {
            *fingerprint != crate::planning::fingerprint(&snap.scene.obstacles)
        });
        if edited {
            self.log_static(rec, snap.scene)?;
        }
        if snap.scene.obstacles.is_empty() {
            return Ok(());
        }
        let key = (snap.plan_revision, snap.plan.is_some());
        if self.logged != Some(key) {
            self.logged = Some(key);
            // Without a plan the controller steers straight at the target from where it is.
            let pts = snap
                .plan
                .map_or_else(|| vec![snap.tip.position, snap.target], |p| p.polyline(1.0));
            let color = rgba(palette::DESIRED);
            rec.log(
                e::WORLD_PLAN,
                &LineStrips3D::new([pts.iter().map(|p| v3(*p)).collect::<Vec<_>>()])
                    .with_colors([color])
                    .with_radii([0.15_f32]),
            )?;
            log_in_side_and_top(rec, [e::SIDE_PLAN, e::TOP_PLAN], &pts, color, 2.0)?;
        }
        if let Some(c) = &snap.controller.clearance {
            if let Some(t) = c.tip {
                rec.log(e::PLOT_CLEARANCE_TIP, &Scalars::single(t))?;
            }
            if let Some(a) = c.ahead {
                rec.log(e::PLOT_CLEARANCE_AHEAD, &Scalars::single(a))?;
            }
        }
        Ok(())
    }
}

/// The plane through `point` with unit normal `n`, cut to the scene's tissue block.
fn plane_in_block(scene: &SceneStatic, point: DVec3, n: DVec3) -> Vec<DVec3> {
    let h = scene.half_extent;
    crate::planning::plane_in_box(
        point,
        n,
        DVec3::new(-h, -h, 0.0),
        DVec3::new(h, h, scene.block_depth),
    )
}

/// The outline, `grow` mm outside `shape`, in the side (`lateral` = 1: y) or top (0: x) view's
/// units (z, −e·lateral): a sphere's or capsule's projection; a halfspace's section through
/// the steering plane, cut to the block.
fn outline(scene: &SceneStatic, shape: &Shape, grow: f64, lateral: usize) -> Vec<[f32; 2]> {
    let ex = f64::from(e::EXAGGERATION);
    let view = |z: f64, l: f64| [z as f32, (-ex * l) as f32];
    let flat = |p: DVec3| (p.z, p[lateral]);
    match *shape {
        Shape::Sphere { center, radius } => stadium(flat(center), flat(center), radius + grow)
            .into_iter()
            .map(|(z, l)| view(z, l))
            .collect(),
        Shape::Capsule { from, to, radius } => stadium(flat(from), flat(to), radius + grow)
            .into_iter()
            .map(|(z, l)| view(z, l))
            .collect(),
        Shape::Halfspace { point, normal } => {
            let n = normal.normalize_or_zero();
            // The section with the view's plane: the plane cut to a sliver of the block there.
            let h = scene.half_extent;
            let mut lo = DVec3::new(-h, -h, 0.0);
            let mut hi = DVec3::new(h, h, scene.block_depth);
            let across = 1 - lateral;
            lo[across] = -1e-3;
            hi[across] = 1e-3;
            crate::planning::plane_in_box(point - n * grow, n, lo, hi)
                .into_iter()
                .map(|p| view(p.z, p[lateral]))
                .collect()
        }
    }
}

/// The closed outline of the points within `r` of the segment `a`–`b` in a plane.
fn stadium(a: (f64, f64), b: (f64, f64), r: f64) -> Vec<(f64, f64)> {
    let (dz, dl) = (b.0 - a.0, b.1 - a.1);
    let phi = dl.atan2(dz);
    let pi = std::f64::consts::PI;
    let mut out = Vec::with_capacity(2 * HALF_CIRCLE + 3);
    for (c, from) in [(b, phi + pi / 2.0), (a, phi - pi / 2.0)] {
        for k in 0..=HALF_CIRCLE {
            let t = from - pi * k as f64 / HALF_CIRCLE as f64;
            out.push((c.0 + r * t.cos(), c.1 + r * t.sin()));
        }
    }
    out.push(out[0]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capsules_outline_keeps_its_radius_from_the_axis() {
        let (a, b, r) = ((50.0, -3.0), (60.0, -1.0), 1.1);
        let pts = stadium(a, b, r);
        let d = |p: (f64, f64)| {
            let (dz, dl) = (b.0 - a.0, b.1 - a.1);
            let t = (((p.0 - a.0) * dz + (p.1 - a.1) * dl) / (dz * dz + dl * dl)).clamp(0.0, 1.0);
            (p.0 - a.0 - t * dz).hypot(p.1 - a.1 - t * dl)
        };
        assert!(pts.iter().all(|p| (d(*p) - r).abs() < 1e-9));
        assert_eq!(pts.first(), pts.last());
        // Both ends are round: the far point of each cap is on the axis line.
        assert!(
            pts.iter()
                .any(|p| (p.0 - (b.0 + r * (b.1 - a.1).atan2(b.0 - a.0).cos())).abs() < 1e-9)
        );
    }
}
