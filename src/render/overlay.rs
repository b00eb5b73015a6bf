//! The line and label overlay of a frame: block and layer outlines, desired path, ultrasound
//! outline, crosshair, axis triad, ruler and exaggeration labels.

use glam::{DVec3, Vec3};

use super::camera::Camera;
use super::display::DisplaySpace;
use super::font;
use super::geometry;
use super::lines::{self, LineBatch};
use super::options::RenderOptions;
use crate::palette;
use crate::scene::SceneSnapshot;

const EDGE: [f32; 4] = palette::EDGE.linear();
const DESIRED: [f32; 4] = palette::DESIRED.with_alpha(0.85).linear();
const US: [f32; 4] = palette::ULTRASOUND.with_alpha(0.9).linear();
const CROSS: [f32; 4] = palette::CROSSHAIR.linear();
const LABEL: [f32; 4] = palette::LABEL.linear();

/// Grid spacing in y/x for an exaggeration, true mm (minor lines; majors every 5).
pub fn grid_step_mm(e: f32) -> f32 {
    if e >= 5.0 {
        1.0
    } else if e >= 2.0 {
        2.0
    } else {
        5.0
    }
}

/// Grid spacing along z, mm (minor lines; majors every 5).
pub const GRID_STEP_Z_MM: f32 = 2.0;

/// Fill `out` with the lines of this frame.
pub fn build(
    out: &mut LineBatch,
    snap: &SceneSnapshot,
    ds: &DisplaySpace,
    camera: &Camera,
    size: [u32; 2],
    options: &RenderOptions,
) {
    out.clear();
    let scene = snap.scene;
    let has_block = !scene.layers.is_empty();
    let (lo, hi) = (ds.block_min(), ds.block_max());
    if has_block {
        lines::box_edges(&mut out.depth, lo, hi, 1.5, EDGE);
        for (i, layer) in scene.layers.iter().enumerate().skip(1) {
            let z = layer.start as f32;
            let t = palette::layer_tint(&layer.name, i).linear();
            let c = [t[0].max(0.6), t[1].max(0.6), t[2].max(0.6), 0.9];
            let q = [
                Vec3::new(lo.x, lo.y, z),
                Vec3::new(hi.x, lo.y, z),
                Vec3::new(hi.x, hi.y, z),
                Vec3::new(lo.x, hi.y, z),
            ];
            lines::rect(&mut out.depth, q, 2.0, c);
        }
    }
    let has_target = scene.target_radius > 0.0;
    // With a plan, the plan is the desired path (drawn by the renderer's plan trail).
    if has_target && snap.plan.is_none() {
        let [a, b] = scene.desired_path;
        lines::dashed(
            &mut out.depth,
            ds.point(a),
            ds.point(b),
            3.0,
            2.0,
            2.0,
            DESIRED,
        );
    }
    if has_target {
        crosshair(out, ds, ds.point(scene.target), scene.target_radius as f32);
    }
    if options.show_ultrasound && !snap.path.is_empty() {
        let q = geometry::ultrasound_plane(
            ds,
            snap.ultrasound_center.z as f32,
            scene.ultrasound_half_size as f32,
        );
        lines::rect(&mut out.depth, q, 2.0, US);
    }
    if has_block && options.show_axes {
        triad(out, ds, camera, size, options);
    }
    if has_block && options.show_labels {
        labels(out, snap, ds, camera, size, options);
    }
}

fn crosshair(out: &mut LineBatch, ds: &DisplaySpace, t: Vec3, radius_mm: f32) {
    // Arms start outside the sphere so the target itself stays visible.
    let gap = radius_mm * 1.6;
    let ry = radius_mm * ds.exaggeration + 6.0;
    let rz = radius_mm + 6.0;
    let w = 2.0;
    let arms = [
        (Vec3::Y, gap, ry.max(gap + 3.0)),
        (Vec3::X, gap, ry.max(gap + 3.0)),
        (Vec3::Z, gap, rz.max(gap + 3.0)),
    ];
    for (axis, g0, g1) in arms {
        for s in [-1.0f32, 1.0] {
            out.overlay
                .push(lines::world(t + axis * s * g0, t + axis * s * g1, w, CROSS));
        }
    }
}

fn triad(
    out: &mut LineBatch,
    ds: &DisplaySpace,
    camera: &Camera,
    size: [u32; 2],
    options: &RenderOptions,
) {
    let o = Vec3::new(ds.block_min().x, ds.block_min().y, 0.0);
    let len = ds.depth * 0.12;
    let axes = [
        (Vec3::X, palette::AXES[0].linear(), "X"),
        (Vec3::Y, palette::AXES[1].linear(), "Y"),
        (Vec3::Z, palette::AXES[2].linear(), "Z"),
    ];
    for (axis, color, name) in axes {
        let end = o + axis * len;
        out.overlay.push(lines::world(o, end, 3.0, color));
        let p0 = camera.project(ds.to_world(o), size, options);
        let p1 = camera.project(ds.to_world(end + axis * len * 0.12), size, options);
        if let (Some(p0), Some(p1)) = (p0, p1)
            && p0.distance(p1) > 12.0
            && options.show_labels
        {
            font::text(&mut out.overlay, name, [p1.x - 5.0, p1.y - 7.0], 2.0, color);
        }
    }
}

fn labels(
    out: &mut LineBatch,
    snap: &SceneSnapshot,
    ds: &DisplaySpace,
    camera: &Camera,
    size: [u32; 2],
    options: &RenderOptions,
) {
    let e = ds.exaggeration;
    let scale = if size[1] >= 600 { 2.0 } else { 1.0 };
    let headline = if (e - 1.0).abs() < 1e-3 {
        "TRUE SCALE".to_string()
    } else {
        format!("Y,X EXAGGERATED ×{}", trim(e))
    };
    let info = format!(
        "DEPTH {:.1} MM   GRID {} MM",
        snap.depth.max(0.0),
        trim(grid_step_mm(e))
    );
    // Axis names go below the caption, never on it.
    let mut caption_bottom = 0.0;
    if options.show_caption {
        font::text(&mut out.overlay, &headline, [12.0, 12.0], scale, LABEL);
        font::text(
            &mut out.overlay,
            &info,
            [12.0, 12.0 + 10.0 * scale],
            scale,
            LABEL,
        );
        caption_bottom = 12.0 + 20.0 * scale + 4.0;
    }

    // Depth ruler under the block edge that is lowest on screen.
    let w = ds.to_world(ds.block_max());
    let candidates = [(-w.x, -w.y), (w.x, -w.y), (-w.x, w.y), (w.x, w.y)];
    let mid_z = ds.depth as f64 * 0.5;
    let lowest = candidates
        .iter()
        .filter_map(|&(x, y)| {
            camera
                .project(DVec3::new(x, y, mid_z), size, options)
                .map(|p| (x, y, p.y))
        })
        .max_by(|a, b| a.2.total_cmp(&b.2));
    if let Some((x, y, _)) = lowest {
        let mut z = 0.0;
        while z <= ds.depth as f64 + 1e-6 {
            if let Some(p) = camera.project(DVec3::new(x, y, z), size, options) {
                let t = format!("{}", z as i64);
                let tw = font::text_width(&t, scale);
                font::text(
                    &mut out.overlay,
                    &t,
                    [p.x - tw * 0.5, p.y + 6.0],
                    scale,
                    LABEL,
                );
            }
            z += 20.0;
        }
        if let Some(p) = camera.project(DVec3::new(x, y, ds.depth as f64), size, options) {
            font::text(
                &mut out.overlay,
                "Z MM",
                [p.x + 10.0 * scale, p.y + 6.0],
                scale,
                LABEL,
            );
        }
    }

    // Deflection / lateral ruler along the entry face, for whichever axis is on screen.
    let step = grid_step_mm(e) as f64;
    for (axis, name) in [(DVec3::Y, "Y MM"), (DVec3::X, "X MM")] {
        let other = if axis == DVec3::Y { DVec3::X } else { DVec3::Y };
        let base = -other * (ds.half / e) as f64;
        let reach = (ds.half / e) as f64;
        let (Some(a), Some(b)) = (
            camera.project(base - axis * reach, size, options),
            camera.project(base + axis * reach, size, options),
        ) else {
            continue;
        };
        if (a.y - b.y).abs() < 60.0 || (a.x - b.x).abs() > (a.y - b.y).abs() {
            continue;
        }
        let n = (reach / step).floor() as i64;
        let every = if n > 6 { 2 } else { 1 };
        for i in -n..=n {
            if i % every != 0 {
                continue;
            }
            let v = i as f64 * step;
            if let Some(p) = camera.project(base + axis * v, size, options) {
                let t = if i > 0 {
                    format!("+{}", trim(v as f32))
                } else {
                    trim(v as f32)
                };
                let tw = font::text_width(&t, scale);
                font::text(
                    &mut out.overlay,
                    &t,
                    [p.x - tw - 8.0, p.y - 3.5 * scale],
                    scale,
                    LABEL,
                );
            }
        }
        let top = if a.y < b.y { a } else { b };
        let tw = font::text_width(name, scale);
        let y = (top.y - 14.0 * scale).max(caption_bottom);
        font::text(&mut out.overlay, name, [top.x - tw - 8.0, y], scale, LABEL);
    }
}

fn trim(v: f32) -> String {
    if (v - v.round()).abs() < 1e-3 {
        format!("{}", v.round() as i64)
    } else {
        format!("{v:.1}")
    }
}
