//! The needle as a tube mesh along the path, appended incrementally: one ring of vertices per
//! path point, coloured by bevel mode; only new rings (and the last, provisional one) are
//! generated and uploaded each frame.

use glam::Vec3;

use super::display::DisplaySpace;
use super::gpu::MeshVertex;
use crate::scene::PathPoint;

/// Vertices per ring.
pub const SIDES: usize = 12;

/// The colour of the needle for a bevel value (cos roll: +1 mode 1, −1 mode 2).
pub fn bevel_color(bevel: f32) -> [f32; 4] {
    let t = ((bevel.clamp(-1.0, 1.0) + 1.0) * 0.5).clamp(0.0, 1.0);
    let (a, b) = (super::MODE2_COLOR, super::MODE1_COLOR);
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
        1.0,
    ]
}

/// CPU side of the tube: rings generated so far and what the GPU already has.
#[derive(Debug, Default)]
pub struct TubeMesh {
    /// Vertices, SIDES per path point.
    pub vertices: Vec<MeshVertex>,
    /// Triangle indices.
    pub indices: Vec<u32>,
    /// The path points the rings were built from (to detect a rewound or replaced path).
    points: Vec<PathPoint>,
    /// A unit normal of each ring's frame (parallel transport).
    frames: Vec<Vec3>,
    /// Display space and radius the rings were built for.
    key: Option<(DisplaySpace, f32)>,
    /// First vertex / index not yet uploaded.
    pub dirty_vertex: usize,
    /// First index not yet uploaded.
    pub dirty_index: usize,
}

impl TubeMesh {
    /// Bring the mesh up to date with `path`; returns true if it was rebuilt from scratch.
    pub fn update(&mut self, path: &[PathPoint], ds: DisplaySpace, radius: f32) -> bool {
        let key = Some((ds, radius));
        let keep = self.key == key && self.points.len() <= path.len() && {
            // Everything but the last (provisional) point must be unchanged.
            let n = self.points.len().saturating_sub(1);
            // Compared without `surface`: it is NaN before sensing starts and NaN != NaN.
            self.points[..n]
                .iter()
                .zip(&path[..n])
                .all(|(a, b)| a.position == b.position && a.bevel == b.bevel && a.time == b.time)
        };
        let rebuilt = !keep;
        if rebuilt {
            self.vertices.clear();
            self.indices.clear();
            self.points.clear();
            self.frames.clear();
            self.key = key;
            self.dirty_vertex = 0;
            self.dirty_index = 0;
        }
        // Regenerate from the provisional last ring on.
        let from = self.points.len().saturating_sub(1);
        self.truncate(from);
        for i in from..path.len() {
            self.push_ring(path, i, ds, radius);
        }
        rebuilt
    }

    fn truncate(&mut self, rings: usize) {
        self.points.truncate(rings);
        self.frames.truncate(rings);
        self.vertices.truncate(rings * SIDES);
        self.indices.truncate(rings.saturating_sub(1) * SIDES * 6);
        self.dirty_vertex = self.dirty_vertex.min(self.vertices.len());
        self.dirty_index = self.dirty_index.min(self.indices.len());
    }

    fn push_ring(&mut self, path: &[PathPoint], i: usize, ds: DisplaySpace, radius: f32) {
        let p = ds.point(path[i].position);
        // Tangent of the segment ending here (or starting here for the first point).
        let tangent = if i > 0 {
            p - ds.point(path[i - 1].position)
        } else if path.len() > 1 {
            ds.point(path[1].position) - p
        } else {
            Vec3::Z
        };
        let tangent = tangent.try_normalize().unwrap_or(Vec3::Z);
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
        let ring = self.points.len() as u32;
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
        self.points.push(path[i]);
        self.frames.push(normal);
    }

    /// Number of rings.
    pub fn rings(&self) -> usize {
        self.points.len()
    }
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
        let path: Vec<_> = (0..10)
            .map(|i| pt(i as f64, 0.01 * i as f64, 1.0))
            .collect();
        assert!(t.update(&path[..5], ds(), 0.635));
        assert_eq!(t.rings(), 5);
        assert_eq!(t.indices.len(), 4 * SIDES * 6);
        t.dirty_vertex = t.vertices.len();
        assert!(!t.update(&path, ds(), 0.635));
        assert_eq!(t.rings(), 10);
        // Only the provisional last ring and the new ones are dirty.
        assert_eq!(t.dirty_vertex, 4 * SIDES);
        assert!(
            t.update(&path[..3], ds(), 0.635),
            "a shorter path must rebuild"
        );
        assert_eq!(t.rings(), 3);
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
                close(&v.color[..3], &crate::render::MODE1_COLOR),
                "{:?}",
                v.color
            );
        }
        assert!(close(
            &t.vertices[SIDES].color[..3],
            &crate::render::MODE2_COLOR
        ));
    }
}
