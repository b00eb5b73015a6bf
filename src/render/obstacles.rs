//! The obstacles as drawn: translucent shells of each shape and, fainter, of its margin, mapped
//! through the display space (an exaggerated sphere is an ellipsoid, as the path is); and the
//! plan the controller follows, with the last few re-plans fading behind it.

use std::collections::VecDeque;

use glam::{DVec3, Vec3};

use super::display::DisplaySpace;
use super::gpu::{LineInstance, MeshVertex, ShellInstance};
use super::lines;
use crate::palette;
use crate::planning::Shape;
use crate::scene::SceneSnapshot;

/// Re-plans kept behind the current plan, fading.
const PAST_PLANS: usize = 3;

/// What the shells of a frame depend on: the obstacles (a hash of what they are), the display
/// space and the obstacle drawn in the alarm colour. Equal keys: the last frame's shells stand
/// (the obstacles move only when the clinician edits them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShellKey {
    obstacles: u64,
    space: (u32, u32, u32),
    alert: Option<usize>,
    nearest: Option<usize>,
}

/// The key of `snap`'s shells in `ds`.
pub fn shell_key(snap: &SceneSnapshot, ds: &DisplaySpace) -> ShellKey {
    ShellKey {
        obstacles: crate::planning::fingerprint(&snap.scene.obstacles),
        space: (
            ds.exaggeration.to_bits(),
            ds.half.to_bits(),
            ds.depth.to_bits(),
        ),
        alert: alert(snap),
        nearest: nearest(snap),
    }
}

/// The obstacle nearest the tip (or its path ahead), whose margin is drawn.
fn nearest(snap: &SceneSnapshot) -> Option<usize> {
    snap.controller.clearance.as_ref().and_then(|c| c.obstacle)
}

/// The obstacle the guard holds the needle for, or whose margin the tip or the path ahead
/// enters.
fn alert(snap: &SceneSnapshot) -> Option<usize> {
    snap.controller.clearance.as_ref().and_then(|c| {
        let entering = c.held || c.ahead.is_some_and(|a| a < 0.0) || c.tip.is_some_and(|t| t < 0.0);
        c.obstacle.filter(|_| entering)
    })
}

/// The translucent shells of every obstacle of `snap`, and the margin of the one nearest the
/// tip (every margin before the run starts; a software rasteriser pays for each translucent
/// pixel, and the nearest is the one that matters): the one the guard holds the needle for, or
/// whose margin the path ahead enters, in the alarm colour. Spheres and capsules go to
/// `shells`, ray-cast exactly by `shell.wgsl`; a half-space's plane, cut to the block, to
/// `planes` as triangles.
pub fn obstacle_shells(
    shells: &mut Vec<ShellInstance>,
    planes: &mut Vec<MeshVertex>,
    snap: &SceneSnapshot,
    ds: &DisplaySpace,
) {
    let alert = alert(snap);
    let nearest = nearest(snap);
    for (i, o) in snap.scene.obstacles.iter().enumerate() {
        let base = if alert == Some(i) {
            palette::BAD
        } else {
            palette::OBSTACLE
        };
        shell(
            shells,
            planes,
            ds,
            &o.shape,
            0.0,
            base.with_alpha(0.75).linear(),
        );
        if o.margin > 0.0 && nearest.is_none_or(|n| n == i) {
            shell(
                shells,
                planes,
                ds,
                &o.shape,
                o.margin,
                base.with_alpha(0.18).linear(),
            );
        }
    }
}

/// The surface `grow` mm outside `shape`.
fn shell(
    shells: &mut Vec<ShellInstance>,
    planes: &mut Vec<MeshVertex>,
    ds: &DisplaySpace,
    shape: &Shape,
    grow: f64,
    color: [f32; 4],
) {
    let capsule = |from: DVec3, to: DVec3, radius: f64| ShellInstance {
        from: from.as_vec3().to_array(),
        radius: (radius + grow) as f32,
        to: to.as_vec3().to_array(),
        pad: 0.0,
        color,
    };
    match *shape {
        Shape::Sphere { center, radius } => shells.push(capsule(center, center, radius)),
        Shape::Capsule { from, to, radius } => shells.push(capsule(from, to, radius)),
        Shape::Halfspace { point, normal } => {
            let n = normal.normalize_or_zero();
            plane(planes, ds, point - n * grow, n, color);
        }
    }
}

/// A world-space surface point with its world normal, in display space (normals by the
/// inverse transpose of the exaggeration).
fn vertex(ds: &DisplaySpace, p: DVec3, n: DVec3, color: [f32; 4]) -> MeshVertex {
    let e = f64::from(ds.exaggeration);
    let dn = DVec3::new(n.x / e, n.y / e, n.z).normalize_or_zero();
    MeshVertex {
        position: ds.point(p).to_array(),
        normal: dn.as_vec3().to_array(),
        color,
    }
}

/// The plane through `point` with unit normal `n`, cut to the drawn block: the convex polygon
/// where it crosses the block's edges, as a triangle fan.
fn plane(out: &mut Vec<MeshVertex>, ds: &DisplaySpace, point: DVec3, n: DVec3, color: [f32; 4]) {
    if n == DVec3::ZERO {
        return;
    }
    let (lo, hi) = (ds.to_world(ds.block_min()), ds.to_world(ds.block_max()));
    let hits = crate::planning::plane_in_box(point, n, lo, hi);
    if hits.is_empty() {
        return;
    }
    let mid = hits.iter().copied().sum::<DVec3>() / hits.len() as f64;
    for k in 0..hits.len() {
        let (a, b) = (hits[k], hits[(k + 1) % hits.len()]);
        for p in [mid, a, b] {
            out.push(vertex(ds, p, -n, color));
        }
    }
}

/// The plan and the last few re-plans before it, as world polylines: a long-lived view state
/// fed one snapshot per frame.
#[derive(Debug, Default)]
pub struct PlanTrail {
    /// The shown plan's revision, arc count and length bits (None: no plan shown).
    key: Option<(u32, usize, u64)>,
    current: Vec<DVec3>,
    past: VecDeque<Vec<DVec3>>,
}

impl PlanTrail {
    /// Take the snapshot's plan: a new one pushes the shown one into the fading past; a
    /// revision lower than the shown one's is a new run, which forgets the past.
    pub fn update(&mut self, snap: &SceneSnapshot) {
        let key = snap
            .plan
            .map(|p| (snap.plan_revision, p.arcs.len(), p.length().to_bits()));
        if key == self.key {
            return;
        }
        if let (Some(new), Some(old)) = (key, self.key)
            && new.0 < old.0
        {
            self.past.clear();
            self.current.clear();
        }
        if !self.current.is_empty() {
            self.past.push_front(std::mem::take(&mut self.current));
            self.past.truncate(PAST_PLANS);
        }
        self.current = snap.plan.map(|p| p.polyline(1.0)).unwrap_or_default();
        self.key = key;
    }

    /// The plans shown now (the current first, then the past, newest first).
    pub fn shown(&self) -> usize {
        usize::from(!self.current.is_empty()) + self.past.len()
    }

    /// Append the depth-tested lines: the current plan bright, each older one fainter.
    pub fn lines(&self, out: &mut Vec<LineInstance>, ds: &DisplaySpace) {
        let strip = |out: &mut Vec<LineInstance>, pts: &[DVec3], width: f32, alpha: f32| {
            let color = palette::DESIRED.with_alpha(alpha).linear();
            for w in pts.windows(2) {
                let (a, b): (Vec3, Vec3) = (ds.point(w[0]), ds.point(w[1]));
                out.push(lines::world(a, b, width, color));
            }
        };
        for (i, past) in self.past.iter().enumerate() {
            strip(out, past, 1.5, 0.45 / (i as f32 + 1.0));
        }
        strip(out, &self.current, 2.5, 0.95);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneStatic;

    fn ds() -> DisplaySpace {
        let sc = crate::scenario::load("avoid-obstacles").unwrap().scenario;
        DisplaySpace::new(&SceneStatic::from_scenario(&sc), 10.0)
    }

    #[test]
    fn a_sphere_and_its_margin_are_shells_of_the_grown_radius() {
        let ds = ds();
        let (mut shells, mut planes) = (Vec::new(), Vec::new());
        let c = DVec3::new(0.0, 1.4, 55.0);
        let sphere = Shape::Sphere {
            center: c,
            radius: 0.8,
        };
        shell(&mut shells, &mut planes, &ds, &sphere, 0.5, [1.0; 4]);
        assert!(planes.is_empty());
        assert_eq!(shells.len(), 1);
        assert_eq!(shells[0].from, shells[0].to);
        assert_eq!(shells[0].from, c.as_vec3().to_array());
        assert!((shells[0].radius - 1.3).abs() < 1e-6);
    }

    #[test]
    fn a_halfspace_is_cut_to_the_block() {
        let ds = ds();
        let (mut shells, mut out) = (Vec::new(), Vec::new());
        let point = DVec3::new(0.0, -3.0, 0.0);
        shell(
            &mut shells,
            &mut out,
            &ds,
            &Shape::Halfspace {
                point,
                normal: -DVec3::Y,
            },
            0.0,
            [1.0; 4],
        );
        // The plane y = −3 crosses the block's four edges along x and z... in a rectangle.
        assert_eq!(out.len(), 4 * 3);
        let (lo, hi) = (ds.to_world(ds.block_min()), ds.to_world(ds.block_max()));
        for v in &out {
            let p = ds.to_world(Vec3::from_array(v.position));
            assert!((p.y + 3.0).abs() < 1e-4);
            assert!(
                p.x >= lo.x - 1e-4
                    && p.x <= hi.x + 1e-4
                    && p.z >= lo.z - 1e-4
                    && p.z <= hi.z + 1e-4
            );
        }
    }
}
