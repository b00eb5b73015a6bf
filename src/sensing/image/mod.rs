//! The image-guided tracker: a synthetic transverse B-mode probe on a stage that follows the
//! tip, a detector that finds the needle's cross-section in each frame, and a RANSAC shape fit
//! of the detections along the insertion extrapolated to the tip (Waine et al., ICRA 2015; the
//! paper's ref. [22]). It sees what a clinician's probe sees: the plane sits behind the tip, the
//! needle is only where it crossed the plane, speckle and reverberation are in the image.

pub mod bmode;
pub mod detect;
pub mod external;

pub mod shape_fit;

use std::collections::VecDeque;

use glam::DVec3;
use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;

pub use crate::scenario::UltrasoundSpec;
pub use bmode::{Envelope, NEEDLE_RADIUS, PlaneContent, Window, echogenicity, synthesize};
pub use detect::{Detection, Peak, detect, find_peak};
pub use external::{FeedOutcome, FrameFeed, TransverseFrame};
pub use shape_fit::{CrossSection, ShapeEstimate, fit};

/// What the tracker did with its last frame (cheap: kept for every frame, for the views).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedFrame {
    /// Frame index (the tracker's count of frames).
    pub index: u64,
    /// Depth of the image plane, mm.
    pub plane_z: f64,
    /// What was in the plane.
    pub content: PlaneContent,
    /// The window the detector read.
    pub searched: Window,
    /// What the detector found.
    pub detection: Option<Detection>,
    /// The true cross-section centre (for teaching), `None` where the plane is past the tip.
    pub truth: Option<[f64; 2]>,
    /// The detected centre in pixels (column, row; fractional).
    pub detection_px: Option<[f64; 2]>,
    /// The true centre in pixels.
    pub truth_px: Option<[f64; 2]>,
}

/// A frame's whole image, made on demand for a view ([`ImageTracker::render_last_frame`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ImageFrame {
    /// What the tracker did with it.
    pub record: TrackedFrame,
    /// The whole image (envelope).
    pub image: Envelope,
    /// The image as shown (log-compressed, 8-bit), row-major, `image.window.width` per row.
    pub gray: Vec<u8>,
}

/// The tracker's own account of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOutcome {
    /// Depth of the image plane, mm.
    pub plane_z: f64,
    /// The cross-section found in this frame.
    pub detection: Option<Detection>,
    /// The shape fit at the tip, once there are detections.
    pub estimate: Option<ShapeEstimate>,
}

/// The image-guided tracker of one trial.
#[derive(Debug, Clone)]
pub struct ImageTracker {
    params: UltrasoundSpec,
    speckle_seed: u64,
    rng: Xoshiro256PlusPlus,
    frames: u64,
    plane_z: Option<f64>,
    /// The true tip positions so far (the shaft follows the tip's path), depth-ordered.
    path: Vec<DVec3>,
    inserted: f64,
    detections: VecDeque<CrossSection>,
    last_fit: Option<ShapeEstimate>,
    last_record: Option<TrackedFrame>,
    last: Option<FrameOutcome>,
}

impl ImageTracker {
    /// A tracker with `params`, its speckle and RANSAC draws from `rng`.
    pub fn new(params: UltrasoundSpec, mut rng: Xoshiro256PlusPlus) -> Self {
        let speckle_seed = rng.random();
        Self {
            params,
            speckle_seed,
            rng,
            frames: 0,
            plane_z: None,
            path: Vec::new(),
            inserted: 0.0,
            detections: VecDeque::new(),
            last_fit: None,
            last_record: None,
            last: None,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &UltrasoundSpec {
        &self.params
    }

    /// What the tracker did with its last frame.
    pub fn last_record(&self) -> Option<&TrackedFrame> {
        self.last_record.as_ref()
    }

    /// The last frame's whole image, synthesised now (bit-identical to what the detector
    /// read): for the views, which need at most one per displayed frame.
    pub fn render_last_frame(&self) -> Option<ImageFrame> {
        let record = self.last_record?;
        let p = &self.params;
        let image = synthesize(
            p,
            self.speckle_seed,
            record.index,
            &record.content,
            Window::full(p),
        );
        Some(ImageFrame {
            record,
            gray: image.to_gray8(p),
            image,
        })
    }

    /// The last frame's outcome.
    pub fn last_outcome(&self) -> Option<FrameOutcome> {
        self.last
    }

    /// The actuator's record of the tip: call at every instant the tip moved (the path between
    /// calls is taken as straight; at tracker rate that is within micrometres of the arc).
    pub fn observe_tip(&mut self, tip: DVec3) {
        match self.path.last() {
            Some(last) if tip.z <= last.z + 1e-4 => {}
            Some(last) => {
                self.inserted += (tip - *last).length();
                self.path.push(tip);
            }
            None => {
                self.inserted = tip.z.max(0.0);
                self.path.push(tip);
            }
        }
    }

    /// The true cross-section centre (x, y) at depth `z`, `None` past the tip or before the
    /// first recorded point.
    fn shaft_at(&self, z: f64) -> Option<[f64; 2]> {
        let i = self.path.partition_point(|p| p.z < z);
        if i == 0 || i >= self.path.len() {
            return (i < self.path.len() && (self.path[i].z - z).abs() < 1e-9)
                .then(|| [self.path[i].x, self.path[i].y]);
        }
        let (a, b) = (self.path[i - 1], self.path[i]);
        let t = (z - a.z) / (b.z - a.z);
        Some([a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)])
    }

    /// Take one frame `dt` s after the last in tissue of `echogenicity`: move the stage toward
    /// `plane_offset` behind the inserted length, image the window around the prediction,
    /// detect, refit. The outcome's `estimate` (the fit at the tip) is `None` when nothing was
    /// found in this frame: the estimator sees a dropout.
    pub fn measure(&mut self, dt: f64, echogenicity: f64) -> FrameOutcome {
        let p = &self.params;
        let target = (self.inserted - p.plane_offset).max(0.0);
        let plane_z = match self.plane_z {
            None => target,
            Some(z) => {
                let step = p.stage_speed * dt.max(0.0);
                z + (target - z).clamp(-step, step)
            }
        };
        self.plane_z = Some(plane_z);
        let truth = self.shaft_at(plane_z);
        let content = PlaneContent {
            needle: truth,
            echogenicity,
        };
        let predicted = self.predict(plane_z);
        let searched = predicted
            .and_then(|[x, y]| Window::around(p, x, bmode::echo_y(y), p.search_radius))
            .unwrap_or_else(|| Window::full(p));
        let frame = self.frames;
        self.frames += 1;
        let image = synthesize(p, self.speckle_seed, frame, &content, searched);
        let detection = detect(p, &image);
        let px = |[x, y]: [f64; 2]| [p.col_of(x), p.row_of(y)];
        self.last_record = Some(TrackedFrame {
            index: frame,
            plane_z,
            content,
            searched,
            detection,
            truth,
            detection_px: detection.map(|d| px([d.x, d.y])),
            truth_px: truth.map(px),
        });
        if let Some(d) = detection {
            self.detections.push_back(CrossSection {
                z: plane_z,
                x: d.x,
                y: d.y,
            });
        }
        while self
            .detections
            .front()
            .is_some_and(|c| c.z < plane_z - self.params.fit_span)
        {
            self.detections.pop_front();
        }
        if detection.is_some() {
            self.last_fit = fit(
                self.detections.make_contiguous(),
                self.inserted,
                self.params.fit_degree,
                self.params.ransac_iterations,
                self.params.ransac_threshold,
                &mut self.rng,
            );
        }
        let outcome = FrameOutcome {
            plane_z,
            detection,
            estimate: detection.and(self.last_fit),
        };
        self.last = Some(outcome);
        outcome
    }

    /// Where the last fit puts the cross-section at depth `z` (the window to read).
    fn predict(&self, z: f64) -> Option<[f64; 2]> {
        let f = self.last_fit?;
        let back = self.inserted - z;
        Some([f.x, f.y - f.slope * back])
    }
}

#[cfg(test)]
mod tests;
