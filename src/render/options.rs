//! What to draw and how: the user-facing switches of the renderer.

/// Render options (units: mm, px; colours linear RGBA).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Visual scale of the y (deflection) and x (lateral) axes; z (depth) is never scaled.
    /// Default 10.0; 1.0 is true scale. Values are clamped to 0.1–1000.
    pub exaggeration: f32,
    /// Draw the sliding-surface ribbon (height s along the path) and the ±s_s band.
    pub show_surface_ribbon: bool,
    /// Needle tube radius as a multiple of the true radius (1.0 = true 0.635 mm for 18 G).
    pub needle_radius_scale: f32,
    /// Draw the mm grid on the block's back walls.
    pub show_grid: bool,
    /// Draw the transverse ultrasound plane at the tip.
    pub show_ultrasound: bool,
    /// Clear colour, linear RGBA.
    pub background: [f32; 4],
    /// Draw text labels (exaggeration, depth ruler, axis names) into the image; an app that
    /// draws its own overlay may turn them off.
    pub show_labels: bool,
    /// Draw the axis triad at the entry corner of the block.
    pub show_axes: bool,
    /// Draw the caption at the top left (exaggeration, depth, grid spacing) when labels are
    /// drawn; an app that shows these itself may turn it off.
    pub show_caption: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            exaggeration: 10.0,
            show_surface_ribbon: false,
            needle_radius_scale: 1.0,
            show_grid: true,
            show_ultrasound: true,
            background: crate::palette::SCENE_BACKGROUND.linear(),
            show_labels: true,
            show_axes: true,
            show_caption: true,
        }
    }
}

impl RenderOptions {
    /// The exaggeration actually used (finite, 0.1–1000).
    pub fn effective_exaggeration(&self) -> f32 {
        if self.exaggeration.is_finite() {
            self.exaggeration.clamp(0.1, 1000.0)
        } else {
            10.0
        }
    }

    /// The needle radius scale actually used (finite, 0.1–50).
    pub fn effective_radius_scale(&self) -> f32 {
        if self.needle_radius_scale.is_finite() {
            self.needle_radius_scale.clamp(0.1, 50.0)
        } else {
            1.0
        }
    }
}
