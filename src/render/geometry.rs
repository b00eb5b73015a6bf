//! Small meshes rebuilt per frame: the target sphere, the bevel tip glyph, and the flat
//! translucent geometry (ultrasound plane, sliding-surface ribbon and its ±s_s band).

use glam::{DMat3, Vec3};

use super::display::DisplaySpace;
use super::gpu::{FlatVertex, MeshVertex};
use crate::palette;
use crate::scene::PathPoint;

/// A UV sphere of `radius` at `center` (display units), as triangles appended to `out`.
pub fn sphere(out: &mut Vec<MeshVertex>, center: Vec3, radius: f32, color: [f32; 4]) {
    const STACKS: usize = 12;
    const SLICES: usize = 20;
    let at = |i: usize, j: usize| {
        let th = i as f32 / STACKS as f32 * std::f32::consts::PI;
        let ph = j as f32 / SLICES as f32 * std::f32::consts::TAU;
        Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin())
    };
    for i in 0..STACKS {
        for j in 0..SLICES {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            for n in [a, b, c, a, c, d] {
                out.push(MeshVertex {
                    position: (center + n * radius).to_array(),
                    normal: n.to_array(),
                    color,
                });
            }
        }
    }
}

fn tri(out: &mut Vec<MeshVertex>, a: Vec3, b: Vec3, c: Vec3, color: [f32; 4]) {
    let n = (b - a).cross(c - a).try_normalize().unwrap_or(Vec3::Y);
    for p in [a, b, c] {
        out.push(MeshVertex {
            position: p.to_array(),
            normal: n.to_array(),
            color,
        });
    }
}

/// The bevel tip glyph at the tip (display space): a slanted cone whose sharp edge lies on
/// the bevel side y_b, and a fin pointing toward y_b, so the tip's roll reads at a glance.
/// `frame` columns are x_b, y_b, z_b in world axes; `radius` is the drawn tube radius.
pub fn bevel_glyph(
    out: &mut Vec<MeshVertex>,
    ds: &DisplaySpace,
    tip: Vec3,
    frame: DMat3,
    radius: f32,
    color: [f32; 4],
) {
    let t = ds.dir(frame.z_axis).try_normalize().unwrap_or(Vec3::Z);
    let yb = ds.dir(frame.y_axis);
    let yb = (yb - t * yb.dot(t))
        .try_normalize()
        .unwrap_or_else(|| t.any_orthonormal_vector());
    let xb = t.cross(yb);
    let len = radius * 5.0;
    // The bevel cut: the apex sits on the bevel side, so the slanted face looks away from it.
    let apex = tip + t * len + yb * radius;
    const N: usize = 12;
    for k in 0..N {
        let a0 = k as f32 / N as f32 * std::f32::consts::TAU;
        let a1 = (k + 1) as f32 / N as f32 * std::f32::consts::TAU;
        let p0 = tip + (yb * a0.cos() + xb * a0.sin()) * radius;
        let p1 = tip + (yb * a1.cos() + xb * a1.sin()) * radius;
        tri(out, p0, p1, apex, color);
    }
    // Fin toward the bevel side.
    let white = palette::LABEL.linear();
    let base0 = tip - t * (len * 0.4);
    let base1 = tip + t * (len * 0.6);
    let fin_tip = tip - t * (len * 0.1) + yb * (radius * 4.0);
    tri(out, base0, base1, fin_tip, white);
    tri(out, base1, base0, fin_tip, white);
}

/// A translucent quad (two triangles) with corners `a, b, c, d` in order.
pub fn quad(out: &mut Vec<FlatVertex>, q: [Vec3; 4], color: [f32; 4]) {
    for i in [0, 1, 2, 0, 2, 3] {
        out.push(FlatVertex {
            position: q[i].to_array(),
            color,
        });
    }
}

/// The transverse ultrasound plane at depth `z` (display units), cut to the drawn block.
pub fn ultrasound_plane(ds: &DisplaySpace, z: f32, half_size_mm: f32) -> [Vec3; 4] {
    let h = (half_size_mm * ds.exaggeration).min(ds.half);
    [
        Vec3::new(-h, -h, z),
        Vec3::new(h, -h, z),
        Vec3::new(h, h, z),
        Vec3::new(-h, h, z),
    ]
}

/// Colour of the ribbon where |s| is inside the band, and outside it.
pub const RIBBON_IN: [f32; 4] = palette::SURFACE.with_alpha(0.45).linear();
/// Colour of the ribbon where |s| ≥ s_s (a flip is due).
pub const RIBBON_OUT: [f32; 4] = palette::SURFACE_PAST_THRESHOLD.with_alpha(0.65).linear();

/// The sliding-surface ribbon in the y–z plane at x = 0: a strip from the desired deflection
/// `y_d` to `y_d + s` at every path point where the controller ran (s in mm, drawn with the
/// y exaggeration), plus the ±s_s band along the whole path when `s_s` is known.
pub fn surface_ribbon(
    out: &mut Vec<FlatVertex>,
    ds: &DisplaySpace,
    path: &[PathPoint],
    y_d: f64,
    s_s: Option<f64>,
) {
    let e = ds.exaggeration;
    let y0 = (y_d as f32) * e;
    let clamp = |y: f32| y.clamp(-ds.half * 1.5, ds.half * 1.5);
    for w in path.windows(2) {
        let (p, q) = (&w[0], &w[1]);
        if !(p.surface.is_finite() && q.surface.is_finite()) {
            continue;
        }
        let (z0, z1) = (p.position.z as f32, q.position.z as f32);
        let (s0, s1) = (clamp(y0 + p.surface * e), clamp(y0 + q.surface * e));
        let over =
            s_s.is_some_and(|t| (p.surface.abs() as f64) >= t || (q.surface.abs() as f64) >= t);
        let color = if over { RIBBON_OUT } else { RIBBON_IN };
        quad(
            out,
            [
                Vec3::new(0.0, y0, z0),
                Vec3::new(0.0, y0, z1),
                Vec3::new(0.0, s1, z1),
                Vec3::new(0.0, s0, z0),
            ],
            color,
        );
    }
    if let (Some(t), Some(first), Some(last)) = (s_s, path.first(), path.last()) {
        let (z0, z1) = (
            first.position.z as f32,
            last.position.z.max(first.position.z + 1.0) as f32,
        );
        let h = (t as f32) * e;
        quad(
            out,
            [
                Vec3::new(0.0, y0 - h, z0),
                Vec3::new(0.0, y0 - h, z1),
                Vec3::new(0.0, y0 + h, z1),
                Vec3::new(0.0, y0 + h, z0),
            ],
            palette::THRESHOLD.with_alpha(0.2).linear(),
        );
    }
}
