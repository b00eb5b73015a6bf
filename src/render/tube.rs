//! The needle as a tube mesh along the path, appended incrementally: one ring of vertices per
//! path point, coloured by bevel mode; only new rings (and the last, provisional one) are
//! generated and uploaded each frame.

use glam::Vec3;

use super::display::DisplaySpace;
use super::gpu::MeshVertex;
use crate::palette;
use crate::scene::PathPoint;

/// Vertices per ring.
pub const SIDES: usize = 12;

/// The colour of the needle for a bevel value (cos roll: +1 mode 1, −1 mode 2).
pub fn bevel_color(bevel: f32) -> [f32; 4] {
    let t = ((bevel.clamp(-1.0, 1.0) + 1.0) * 0.5).clamp(0.0, 1.0);
    let (a, b) = (palette::MODE2.rgb3(), palette::MODE1.rgb3());
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
        1.0,
    ]
}

/// Largest distance between two rings, display units (mm along z; exaggerated mm across).
/// Path points come every ~0.1 mm; a ring per point would be 10× more triangles than the
/// picture needs (the sagitta of a 1 mm chord at the displayed curvature is far below a pixel).
pub const RING_SPACING: f32 = 1.0;

/// Largest turn between two rings, rad (keeps strongly exaggerated curves round).
const RING_TURN: f32 = 0.05;

/// CPU side of the tube: rings generated so far and what the GPU already has. Rings are kept
/// at a subset of the path points (every [`RING_SPACING`], at every bevel change, and the last
/// point as a provisional ring that moves with the tip).
#[derive(Debug, Default)]
pub struct TubeMesh {
    /// Vertices, SIDES per ring.
    pub vertices: Vec<MeshVertex>,
    /// Triangle indices.
    pub indices: Vec<u32>,
    /// The path index and point of each committed ring (to detect a rewound or replaced path).
    kept: Vec<(usize, PathPoint)>,
    /// A unit normal of each ring's frame (parallel transport), one per ring.
    frames: Vec<Vec3>,
    /// Whether the last ring is provisional (at the newest path point, not committed).
    provisional: bool,
    /// First path index not yet examined.
    next: usize,
    /// Display space and radius the rings were built for.
    key: Option<(DisplaySpace, f32)>,
    /// First vertex / index not yet uploaded.
    pub dirty_vertex: usize,
    /// First index not yet uploaded.
    pub dirty_index: usize,
}

fn same(a: &PathPoint, b: &PathPoint) -> bool {
    // Compared without `surface`: it is NaN before sensing starts and NaN != NaN.
    a.position == b.position && a.bevel == b.bevel && a.time == b.time
}

impl TubeMesh {
    /// Bring the mesh up to date with `path`; returns true if it was rebuilt from scratch.
    pub fn update(&mut self, path: &[PathPoint], ds: DisplaySpace, radius: f32) -> bool {
        let key = Some((ds, radius));
        let keep = self.key == key
            && self.next <= path.len()
            && self.kept.iter().all(|(i, p)| same(&path[*i], p));
        let rebuilt = !keep;
        if rebuilt {
            self.vertices.clear();
            self.indices.clear();
            self.kept.clear();
            self.frames.clear();
            self.provisional = false;
            self.next = 0;
            self.key = key;
            self.dirty_vertex = 0;
            self.dirty_index = 0;
        }
        if self.provisional {
            self.truncate(self.kept.len());
            self.provisional = false;
        }
        // The newest path point may still be replaced (it is provisional in the path too), so
        // only the points before it are committed.
        let settled = path.len().saturating_sub(1);
        for i in self.next..settled {
            if self.should_commit(path, i, ds) {
                if let Some(&(last, _)) = self.kept.last()
                    && path[i].bevel != path[last].bevel
                    && i > last + 1
                {
                    // End the old colour right before the change, so the flip stays sharp.
                    self.push_ring(path, i - 1, ds, radius);
                    self.kept.push((i - 1, path[i - 1]));
                }
                self.push_ring(path, i, ds, radius);
                self.kept.push((i, path[i]));
            }
        }
        self.next = self.next.max(settled);
        if let Some(last) = path.len().checked_sub(1)
            && self.kept.last().is_none_or(|&(i, _)| i != last)
        {
            self.push_ring(path, last, ds, radius);
            self.provisional = true;
        }
        rebuilt
    }

    fn should_commit(&self, path: &[PathPoint], i: usize, ds: DisplaySpace) -> bool {
        let Some(&(last, ref lp)) = self.kept.last() else {
            return true;
        };
        if path[i].bevel != lp.bevel {
            return true;
        }
        let a = ds.point(lp.position);
        let b = ds.point(path[i].position);
        if a.distance(b) >= RING_SPACING {
            return true;
        }
        // Turn between the tangent at the last ring and the chord since.
        let t0 = tangent(path, last, ds);
        let chord = (b - a).try_normalize();
        chord.is_some_and(|c| t0.dot(c) < (RING_TURN * 0.5).cos())
    }

    fn truncate(&mut self, rings: usize) {
        self.frames.truncate(rings);
        self.vertices.truncate(rings * SIDES);
        self.indices.truncate(rings.saturating_sub(1) * SIDES * 6);
        self.dirty_vertex = self.dirty_vertex.min(self.vertices.len());
        self.dirty_index = self.dirty_index.min(self.indices.len());
    }

    fn push_ring(&mut self, path: &[PathPoint], i: usize, ds: DisplaySpace, radius: f32) {
        let p = ds.point(path[i].position);
        let tangent = tangent(path, i, ds);
        let normal = match self.frames.last() {
            Some(prev) => {
                let n = *prev - tangent * prev.dot(tangent);
                n.try_normalize()
                    .unwrap_or_else(|| tangent.any_orthonormal_vector())
            }
            None => {
                let n = Vec3::Y - tangent * tangent.y;
                n.try_normalize()
                    .unwrap_or_else(|| tangent.any_orthonormal_vector())
            }
        };
        let binormal = tangent.cross(normal);
        let color = bevel_color(path[i].bevel);
        let ring = self.frames.len() as u32;
        for k in 0..SIDES {
            let a = k as f32 / SIDES as f32 * std::f32::consts::TAU;
            let n = normal * a.cos() + binormal * a.sin();
            self.vertices.push(MeshVertex {
                position: (p + n * radius).to_array(),
                normal: n.to_array(),
                color,
            });
        }
        if ring > 0 {
            let (r0, r1) = ((ring - 1) * SIDES as u32, ring * SIDES as u32);
            for k in 0..SIDES as u32 {
                let k1 = (k + 1) % SIDES as u32;
                self.indices.extend_from_slice(&[
                    r0 + k,
                    r0 + k1,
                    r1 + k,
                    r1 + k,
                    r0 + k1,
                    r1 + k1,
                ]);
            }
        }
        self.frames.push(normal);
    }

    /// Number of rings.
    pub fn rings(&self) -> usize {
        self.frames.len()
    }
}

/// Unit tangent at path point `i`: the segment ending there (starting there for the first).
fn tangent(path: &[PathPoint], i: usize, ds: DisplaySpace) -> Vec3 {
    let p = ds.point(path[i].position);
    let t = if i > 0 {
        p - ds.point(path[i - 1].position)
    } else if path.len() > 1 {
        ds.point(path[1].position) - p
    } else {
        Vec3::Z
    };
    t.try_normalize().unwrap_or(Vec3::Z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn pt(z: f64, y: f64, bevel: f32) -> PathPoint {
        PathPoint {
            position: DVec3::new(0.0, y, z),
            time: z,
            bevel,
            surface: f32::NAN,
        }
    }

    fn ds() -> DisplaySpace {
        DisplaySpace {
            exaggeration: 10.0,
            half: 30.0,
            depth: 130.0,
        }
    }

    #[test]
    fn appends_incrementally_and_rebuilds_on_rewind() {
        let mut t = TubeMesh::default();
        // Points 1 mm apart: one ring each.
        let path: Vec<_> = (0..10)
            .map(|i| pt(i as f64, 0.01 * i as f64, 1.0))
            .collect();
        assert!(t.update(&path[..5], ds(), 0.635));
        assert_eq!(t.rings(), 5);
        assert_eq!(t.indices.len(), 4 * SIDES * 6);
        t.dirty_vertex = t.vertices.len();
        assert!(!t.update(&path, ds(), 0.635));
        assert_eq!(t.rings(), 10);
        // Only the old provisional ring and the new ones are dirty.
        assert_eq!(t.dirty_vertex, 4 * SIDES);
        assert!(
            t.update(&path[..3], ds(), 0.635),
            "a shorter path must rebuild"
        );
        assert_eq!(t.rings(), 3);
    }

    #[test]
    fn a_replaced_newest_point_moves_the_tip_ring_without_a_rebuild() {
        let mut t = TubeMesh::default();
        let mut path: Vec<_> = (0..10).map(|i| pt(i as f64, 0.0, 1.0)).collect();
        assert!(t.update(&path, ds(), 0.635));
        path[9] = pt(9.5, 0.0, 1.0);
        assert!(!t.update(&path, ds(), 0.635), "no rebuild");
        assert_eq!(t.rings(), 10);
        let last = &t.vertices[t.vertices.len() - SIDES];
        assert!((last.position[2] - 9.5).abs() < 1e-5);
    }

    #[test]
    fn dense_points_are_thinned_but_flips_and_the_tip_are_kept() {
        let mut t = TubeMesh::default();
        // 0.1 mm apart, bevel flips at point 250, 50 mm in all.
        let path: Vec<_> = (0..=500)
            .map(|i| pt(i as f64 * 0.1, 0.0, if i < 250 { 1.0 } else { -1.0 }))
            .collect();
        for n in [1, 7, 120, 251, 333, 501] {
            t.update(&path[..n], ds(), 0.635);
            let last = &t.vertices[t.vertices.len() - SIDES];
            assert!(
                (last.position[2] - path[n - 1].position.z as f32).abs() < 1e-5,
                "the last ring is at the tip"
            );
        }
        assert!(t.rings() <= 55, "{} rings", t.rings());
        // The colour changes between two rings 0.1 mm apart.
        let zs: Vec<(f32, f32)> = t
            .vertices
            .chunks(SIDES)
            .map(|r| (r[0].position[2], r[0].color[0]))
            .collect();
        let change = zs
            .windows(2)
            .find(|w| w[0].1 != w[1].1)
            .expect("a colour change");
        assert!((change[1].0 - change[0].0).abs() < 0.11, "{change:?}");
        // Grown point by point, the mesh equals the one built in one go.
        let mut whole = TubeMesh::default();
        whole.update(&path, ds(), 0.635);
        assert_eq!(whole.vertices, t.vertices);
        assert_eq!(whole.indices, t.indices);
    }

    #[test]
    fn rings_have_the_radius_and_the_bevel_colour() {
        let mut t = TubeMesh::default();
        let path = vec![pt(0.0, 0.0, 1.0), pt(10.0, 0.0, -1.0)];
        t.update(&path, ds(), 2.0);
        let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5);
        for v in &t.vertices[..SIDES] {
            let r = (v.position[0].powi(2) + v.position[1].powi(2)).sqrt();
            assert!((r - 2.0).abs() < 1e-4);
            assert!(
                close(&v.color[..3], &palette::MODE1.rgb3()),
                "{:?}",
                v.color
            );
        }
        assert!(close(&t.vertices[SIDES].color[..3], &palette::MODE2.rgb3()));
    }
}
