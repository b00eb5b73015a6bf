//! Batches of screen-space line segments (width in px, analytic anti-aliasing in the shader).

use glam::Vec3;

use super::gpu::LineInstance;

/// Line segments to draw this frame: `depth` ones are hidden behind the meshes, `overlay`
/// ones are always on top (crosshair, axis triad, labels).
#[derive(Debug, Default)]
pub struct LineBatch {
    /// Depth-tested segments.
    pub depth: Vec<LineInstance>,
    /// Segments drawn on top of everything.
    pub overlay: Vec<LineInstance>,
}

impl LineBatch {
    /// Empty both lists, keeping their storage.
    pub fn clear(&mut self) {
        self.depth.clear();
        self.overlay.clear();
    }
}

/// A display-space segment.
pub fn world(a: Vec3, b: Vec3, width: f32, color: [f32; 4]) -> LineInstance {
    LineInstance {
        a: a.to_array(),
        width,
        b: b.to_array(),
        screen: 0.0,
        color,
    }
}

/// A dashed display-space segment: dashes of `dash` units with gaps of `gap` units.
pub fn dashed(
    out: &mut Vec<LineInstance>,
    a: Vec3,
    b: Vec3,
    dash: f32,
    gap: f32,
    width: f32,
    color: [f32; 4],
) {
    let len = (b - a).length();
    if len <= 0.0 || dash <= 0.0 {
        return;
    }
    let dir = (b - a) / len;
    let mut s = 0.0;
    while s < len {
        let e = (s + dash).min(len);
        out.push(world(a + dir * s, a + dir * e, width, color));
        s = e + gap.max(0.0);
    }
}

/// The 12 edges of the box `lo`–`hi`.
pub fn box_edges(out: &mut Vec<LineInstance>, lo: Vec3, hi: Vec3, width: f32, color: [f32; 4]) {
    let c = |i: u32| {
        Vec3::new(
            if i & 1 != 0 { hi.x } else { lo.x },
            if i & 2 != 0 { hi.y } else { lo.y },
            if i & 4 != 0 { hi.z } else { lo.z },
        )
    };
    for i in 0..8u32 {
        for bit in [1u32, 2, 4] {
            if i & bit == 0 {
                out.push(world(c(i), c(i | bit), width, color));
            }
        }
    }
}

/// A rectangle in the plane z = const through the four corners.
pub fn rect(out: &mut Vec<LineInstance>, q: [Vec3; 4], width: f32, color: [f32; 4]) {
    for i in 0..4 {
        out.push(world(q[i], q[(i + 1) % 4], width, color));
    }
}
