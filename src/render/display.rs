//! The display space: world mm with the x and y axes multiplied by the exaggeration.

use glam::{DVec3, Vec3};

use crate::scene::SceneStatic;

/// Maps world mm to display units (x·e, y·e, z) and knows the drawn block's extent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplaySpace {
    /// Exaggeration e of x and y (1 = true scale).
    pub exaggeration: f32,
    /// Drawn half-size of the block in x and y, display units. At true scale this is the
    /// block's half extent; when exaggerated it is cut to 0.3 × the block depth so the block
    /// stays a readable window around the axis (a 20 mm half-height ×10 would be 200 units).
    pub half: f32,
    /// Depth of the block's far face, mm.
    pub depth: f32,
}

impl DisplaySpace {
    /// The display space of a scene at exaggeration `e`.
    pub fn new(scene: &SceneStatic, e: f32) -> Self {
        let depth = (scene.block_depth as f32).max(1.0);
        let true_half = (scene.half_extent as f32) * e;
        let half = if e > 1.0 {
            true_half.min(0.3 * depth)
        } else {
            true_half
        };
        Self {
            exaggeration: e,
            half: half.max(0.5),
            depth,
        }
    }

    /// World point (mm) to display coordinates.
    pub fn point(&self, p: DVec3) -> Vec3 {
        let e = self.exaggeration as f64;
        Vec3::new((p.x * e) as f32, (p.y * e) as f32, p.z as f32)
    }

    /// World direction to a display direction (not normalised).
    pub fn dir(&self, v: DVec3) -> Vec3 {
        self.point(v)
    }

    /// Display point back to world mm.
    pub fn to_world(&self, p: Vec3) -> DVec3 {
        let e = self.exaggeration as f64;
        DVec3::new(p.x as f64 / e, p.y as f64 / e, p.z as f64)
    }

    /// Minimum corner of the drawn block, display units.
    pub fn block_min(&self) -> Vec3 {
        Vec3::new(-self.half, -self.half, 0.0)
    }

    /// Maximum corner of the drawn block, display units.
    pub fn block_max(&self) -> Vec3 {
        Vec3::new(self.half, self.half, self.depth)
    }
}
