//! The one palette ([`crate::palette`]) as Rerun's colours.

use rerun::Rgba32;

use crate::palette::Color;

/// A palette colour as Rerun's sRGB colour.
pub(super) fn rgba(c: Color) -> Rgba32 {
    let [r, g, b, a] = c.srgb8();
    Rgba32::from_unmultiplied_rgba(r, g, b, a)
}
