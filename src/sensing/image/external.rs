//! Frames from a real transverse probe (received over the link as OpenIGTLink `IMAGE`): the
//! same detector and RANSAC shape fit as the synthetic tracker, on a frame whose pixels are
//! placed in the insertion frame by the image's own matrix. Units: mm.

use std::collections::VecDeque;

use glam::DVec3;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::bmode::{NEEDLE_RADIUS, log_compress};
use super::detect::find_peak;
use super::shape_fit::{CrossSection, ShapeEstimate, fit};
use crate::scenario::UltrasoundSpec;

/// One 2D frame placed in the insertion frame. Row 0 is the row nearest the probe (as B-mode
/// frames are sent), so the needle's echo is its surface on the row-0 side.
#[derive(Debug, Clone, PartialEq)]
pub struct TransverseFrame {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Echo amplitude (linear, any scale), row-major.
    pub values: Vec<f32>,
    /// The centre of pixel (0, 0), mm.
    pub origin: DVec3,
    /// One column to the next, mm.
    pub col_step: DVec3,
    /// One row to the next (away from the probe), mm.
    pub row_step: DVec3,
}

impl TransverseFrame {
    /// The point at fractional pixel (`col`, `row`), mm.
    pub fn point_at(&self, col: f64, row: f64) -> DVec3 {
        self.origin + col * self.col_step + row * self.row_step
    }

    /// The fractional pixel (column, row) nearest `p` (least squares when `p` is off the
    /// plane); `None` for a degenerate frame (zero or parallel steps).
    pub fn pixel_of(&self, p: DVec3) -> Option<[f64; 2]> {
        let (u, v, d) = (self.col_step, self.row_step, p - self.origin);
        let (uu, uv, vv) = (u.dot(u), u.dot(v), v.dot(v));
        let det = uu * vv - uv * uv;
        if det.abs() <= 1e-12 * uu * vv || !det.is_finite() {
            return None;
        }
        let (du, dv) = (d.dot(u), d.dot(v));
        Some([(du * vv - dv * uv) / det, (dv * uu - du * uv) / det])
    }

    /// The frame as the log-compressed 8-bit display of `p` (`[ultrasound]`), row-major.
    pub fn to_gray8(&self, p: &UltrasoundSpec) -> Vec<u8> {
        log_compress(&self.values, p)
    }

    /// The depth (z) of the frame's centre, mm.
    pub fn depth(&self) -> f64 {
        let c = 0.5 * (f64::from(self.width) - 1.0);
        let r = 0.5 * (f64::from(self.height) - 1.0);
        self.point_at(c, r).z
    }
}

/// What the feed did with one frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FeedOutcome {
    /// Depth of the frame, mm.
    pub plane_z: f64,
    /// The cross-section found, with its confidence (peak over median).
    pub detection: Option<(CrossSection, f64)>,
    /// The detected centre in pixels (column, row; fractional).
    pub detection_px: Option<[f64; 2]>,
    /// The window read: first column, first row, columns, rows.
    pub searched: [u32; 4],
    /// The shape fit at the tip, when this frame had a detection.
    pub estimate: Option<ShapeEstimate>,
}

/// Detections from real frames, fitted along the insertion and extrapolated to the tip.
#[derive(Debug, Clone)]
pub struct FrameFeed {
    params: UltrasoundSpec,
    rng: Xoshiro256PlusPlus,
    detections: VecDeque<CrossSection>,
    last_fit: Option<ShapeEstimate>,
    last_inserted: f64,
    frames: u64,
}

impl FrameFeed {
    /// A feed with the detector and fit settings of `params` (`[ultrasound]`), RANSAC draws
    /// from `rng`.
    pub fn new(params: UltrasoundSpec, rng: Xoshiro256PlusPlus) -> Self {
        Self {
            params,
            rng,
            detections: VecDeque::new(),
            last_fit: None,
            last_inserted: 0.0,
            frames: 0,
        }
    }

    /// Frames taken so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Where the last fit puts the needle's echo at depth `z`.
    fn predicted_echo(&self, z: f64, frame: &TransverseFrame) -> Option<DVec3> {
        let f = self.last_fit?;
        let back = self.last_inserted - z;
        let centre = DVec3::new(f.x, f.y - f.slope * back, z);
        Some(centre - NEEDLE_RADIUS * frame.row_step.normalize_or_zero())
    }

    /// Take one frame with the needle inserted `inserted` mm (the actuator's record): read
    /// the window around the prediction (the whole frame while there is none), detect, refit.
    pub fn take(&mut self, frame: &TransverseFrame, inserted: f64) -> FeedOutcome {
        self.frames += 1;
        let p = &self.params;
        let plane_z = frame.depth();
        let full = [0, 0, frame.width, frame.height];
        let searched = self
            .predicted_echo(plane_z, frame)
            .and_then(|e| frame.pixel_of(e))
            .and_then(|[c, r]| {
                let pixel = frame.col_step.length().min(frame.row_step.length());
                window_around(c, r, p.search_radius / pixel, frame.width, frame.height)
            })
            .unwrap_or(full);
        let [c0, r0, w, h] = searched;
        let values: Vec<f32> = if searched == full {
            frame.values.clone()
        } else {
            (r0..r0 + h)
                .flat_map(|r| {
                    let at = (r * frame.width + c0) as usize;
                    frame.values[at..at + w as usize].iter().copied()
                })
                .collect()
        };
        let peak = find_peak(&values, w, h, p.detection_threshold);
        let detection = peak.map(|pk| {
            let (col, row) = (f64::from(c0) + pk.col(), f64::from(r0) + pk.row());
            let echo = frame.point_at(col, row);
            let centre = echo + NEEDLE_RADIUS * frame.row_step.normalize_or_zero();
            (
                CrossSection {
                    z: centre.z,
                    x: centre.x,
                    y: centre.y,
                },
                pk.confidence,
            )
        });
        let detection_px = peak.map(|pk| [f64::from(c0) + pk.col(), f64::from(r0) + pk.row()]);
        if let Some((c, _)) = detection {
            // Detections are kept in depth order: a frame behind the newest replaces what
            // lies deeper (the probe moved back).
            while self.detections.back().is_some_and(|b| b.z >= c.z) {
                self.detections.pop_back();
            }
            self.detections.push_back(c);
        }
        while self
            .detections
            .front()
            .is_some_and(|c| c.z < plane_z - self.params.fit_span)
        {
            self.detections.pop_front();
        }
        self.last_inserted = inserted;
        if detection.is_some() {
            self.last_fit = fit(
                self.detections.make_contiguous(),
                inserted,
                self.params.fit_degree,
                self.params.ransac_iterations,
                self.params.ransac_threshold,
                &mut self.rng,
            );
        }
        FeedOutcome {
            plane_z,
            detection,
            detection_px,
            searched,
            estimate: detection.and(self.last_fit),
        }
    }
}

/// The window of half size `half` pixels around (`c`, `r`), clipped to the frame; `None` when
/// it misses the frame or holds fewer than 3×3 pixels.
fn window_around(c: f64, r: f64, half: f64, width: u32, height: u32) -> Option<[u32; 4]> {
    if !(c.is_finite() && r.is_finite() && half.is_finite()) {
        return None;
    }
    let clip = |a: f64, n: u32| a.clamp(0.0, f64::from(n)) as u32;
    let (c0, c1) = (
        clip((c - half).floor(), width),
        clip((c + half).ceil() + 1.0, width),
    );
    let (r0, r1) = (
        clip((r - half).floor(), height),
        clip((r + half).ceil() + 1.0, height),
    );
    (c1 >= c0 + 3 && r1 >= r0 + 3).then_some([c0, r0, c1 - c0, r1 - r0])
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::sensing::image::bmode::{PlaneContent, Window, echo_y, synthesize};

    /// The synthetic probe's frame at depth `z` as a real probe would send it.
    fn frame(p: &UltrasoundSpec, index: u64, z: f64, needle: Option<[f64; 2]>) -> TransverseFrame {
        let content = PlaneContent {
            needle,
            echogenicity: 1.0,
        };
        let env = synthesize(p, 7, index, &content, Window::full(p));
        TransverseFrame {
            width: p.width,
            height: p.height,
            values: env.values,
            origin: DVec3::new(p.x_of(0.0), p.y_of(0.0), z),
            col_step: DVec3::new(p.pixel, 0.0, 0.0),
            row_step: DVec3::new(0.0, -p.pixel, 0.0),
        }
    }

    #[test]
    fn pixels_and_points_agree() {
        let p = UltrasoundSpec::default();
        let f = frame(&p, 0, 40.0, None);
        let q = f.point_at(12.25, 200.5);
        let [c, r] = f.pixel_of(q).unwrap();
        assert!((c - 12.25).abs() < 1e-9 && (r - 200.5).abs() < 1e-9);
        assert!((f.depth() - 40.0).abs() < 1e-12);
        assert!((q.y - p.y_of(200.5)).abs() < 1e-12);
        let flat = TransverseFrame {
            row_step: f.col_step,
            ..f
        };
        assert!(flat.pixel_of(q).is_none());
    }

    #[test]
    fn a_real_frame_gives_the_cross_section_and_the_fit_reaches_the_tip() {
        let p = UltrasoundSpec::default();
        let mut feed = FrameFeed::new(p.clone(), Xoshiro256PlusPlus::seed_from_u64(3));
        // A straight needle: x = 0.2, y = 0.01·z; the plane 5 mm behind a tip going 20 → 60 mm.
        let shaft = |z: f64| [0.2, 0.01 * z];
        let mut last = None;
        for i in 0..40u64 {
            let tip = 20.0 + i as f64;
            let z = tip - 5.0;
            let out = feed.take(&frame(&p, i, z, Some(shaft(z))), tip);
            let (c, conf) = out.detection.expect("needle found");
            assert!(conf >= p.detection_threshold);
            assert!(
                (c.x - 0.2).abs() < 0.05 && (c.y - 0.01 * z).abs() < 0.05,
                "{c:?}"
            );
            assert!((c.z - z).abs() < 1e-9);
            last = out.estimate;
            if i > 0 {
                assert!(
                    out.searched[2] < p.width,
                    "reads a window once it has a fit"
                );
            }
        }
        let e = last.unwrap();
        assert!((e.y - 0.6).abs() < 0.05, "y at the 59 mm tip: {e:?}");
        assert!((e.slope - 0.01).abs() < 0.005, "{e:?}");
        // The echo pixel is on the probe side of the centre.
        let f = frame(&p, 99, 55.0, Some(shaft(55.0)));
        let out = feed.take(&f, 60.0);
        let [_, row] = out.detection_px.unwrap();
        assert!((row - p.row_of(echo_y(0.55))).abs() < 1.0, "{row}");
    }

    #[test]
    fn no_needle_is_a_dropout() {
        let p = UltrasoundSpec::default();
        let mut feed = FrameFeed::new(p.clone(), Xoshiro256PlusPlus::seed_from_u64(3));
        let out = feed.take(&frame(&p, 0, 30.0, None), 35.0);
        assert!(out.detection.is_none() && out.estimate.is_none());
        assert_eq!(out.searched, [0, 0, p.width, p.height]);
    }
}
