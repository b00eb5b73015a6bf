//! Finding the needle's cross-section in one frame: the brightest echo of the window read,
//! accepted when it stands out of the tissue's speckle (peak over the window's median), located
//! to a fraction of a pixel by a Gaussian (log-parabola) fit of the peak and its neighbours,
//! and moved from the echo (the needle's top surface) to the cross-section's centre.

use super::bmode::{Envelope, NEEDLE_RADIUS};
use crate::scenario::UltrasoundSpec;

/// A detected cross-section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Lateral position of the centre, mm.
    pub x: f64,
    /// Deflection of the centre, mm.
    pub y: f64,
    /// Peak over the window's median echo.
    pub confidence: f64,
}

/// The brightest echo of a `width` × `height` grid (row-major), in fractional pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// The brightest pixel (column, row) from the grid's first.
    pub pixel: [u32; 2],
    /// The sub-pixel offset of the echo's centre from that pixel (column, row), in [−0.5, 0.5].
    pub offset: [f64; 2],
    /// Peak over the grid's median echo.
    pub confidence: f64,
}

impl Peak {
    /// The fractional column.
    pub fn col(&self) -> f64 {
        f64::from(self.pixel[0]) + self.offset[0]
    }

    /// The fractional row.
    pub fn row(&self) -> f64 {
        f64::from(self.pixel[1]) + self.offset[1]
    }
}

/// The brightest echo of `values` (`width` per row) when it reaches `threshold` times the
/// median, located to a fraction of a pixel; `None` when nothing stands out.
pub fn find_peak(values: &[f32], width: u32, height: u32, threshold: f64) -> Option<Peak> {
    if width < 3 || height < 3 || values.len() != (width as usize) * (height as usize) {
        return None;
    }
    let v = values;
    let (mut best, mut at) = (f32::MIN, 0usize);
    for (i, &e) in v.iter().enumerate() {
        if e > best {
            best = e;
            at = i;
        }
    }
    let median = median(v);
    if median <= 0.0 {
        return None;
    }
    let confidence = f64::from(best / median);
    if confidence < threshold {
        return None;
    }
    let (r, c) = ((at as u32) / width, (at as u32) % width);
    let get = |rr: u32, cc: u32| f64::from(v[(rr * width + cc) as usize]).max(1e-9).ln();
    let centre = get(r, c);
    let offset = |lo: Option<f64>, hi: Option<f64>| match (lo, hi) {
        (Some(a), Some(b)) => {
            let curvature = a - 2.0 * centre + b;
            if curvature < 0.0 {
                (0.5 * (a - b) / curvature).clamp(-0.5, 0.5)
            } else {
                0.0
            }
        }
        _ => 0.0,
    };
    let dc = offset(
        (c > 0).then(|| get(r, c - 1)),
        (c + 1 < width).then(|| get(r, c + 1)),
    );
    let dr = offset(
        (r > 0).then(|| get(r - 1, c)),
        (r + 1 < height).then(|| get(r + 1, c)),
    );
    Some(Peak {
        pixel: [c, r],
        offset: [dc, dr],
        confidence,
    })
}

/// The needle in `image`, or `None` ("nothing found", a valid answer: the estimator sees a
/// dropout) when no echo reaches `detection_threshold` times the median.
pub fn detect(p: &UltrasoundSpec, image: &Envelope) -> Option<Detection> {
    let w = image.window;
    let peak = find_peak(&image.values, w.width, w.height, p.detection_threshold)?;
    let [c, r] = peak.pixel;
    let [dc, dr] = peak.offset;
    Some(Detection {
        x: p.x_of(f64::from(w.col0 + c) + dc),
        y: p.y_of(f64::from(w.row0 + r) + dr) - NEEDLE_RADIUS,
        confidence: peak.confidence,
    })
}

/// The median of `v` (0 for none), by selection.
fn median(v: &[f32]) -> f32 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    let m = s.len() / 2;
    *s.select_nth_unstable_by(m, f32::total_cmp).1
}
