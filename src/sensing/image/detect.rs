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

/// The needle in `image`, or `None` ("nothing found", a valid answer: the estimator sees a
/// dropout) when no echo reaches `detection_threshold` times the median.
pub fn detect(p: &UltrasoundSpec, image: &Envelope) -> Option<Detection> {
    let w = image.window;
    if w.width < 3 || w.height < 3 {
        return None;
    }
    let v = &image.values;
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
    if confidence < p.detection_threshold {
        return None;
    }
    let (r, c) = ((at as u32) / w.width, (at as u32) % w.width);
    let get = |rr: u32, cc: u32| f64::from(v[(rr * w.width + cc) as usize]).max(1e-9).ln();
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
        (c + 1 < w.width).then(|| get(r, c + 1)),
    );
    let dr = offset(
        (r > 0).then(|| get(r - 1, c)),
        (r + 1 < w.height).then(|| get(r + 1, c)),
    );
    let col = f64::from(w.col0 + c) + dc;
    let row = f64::from(w.row0 + r) + dr;
    Some(Detection {
        x: p.x_of(col),
        y: p.y_of(row) - NEEDLE_RADIUS,
        confidence,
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
