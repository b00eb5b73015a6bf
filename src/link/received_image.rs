//! An ultrasound frame received over the link as the clinician sees it: the 8-bit
//! log-compressed display, what the detector and the shape fit made of it, and where its
//! IJK-to-world matrix puts it. The live run builds one when a view asks for the newest frame;
//! the journal keeps frames at the recording's image rate (more often while the needle moves
//! than at rest) as [`JournalImage`]s, JPEGs decoded only when a replay shows one, so a replay
//! shows the frames the clinician saw.

use base64::Engine as _;
use serde::{Deserialize, Serialize};

use super::client::ImageSample;
use crate::gray_jpeg;
use crate::scenario::UltrasoundSpec;
use crate::scene::{ImagePixels, ImagePlacement, UltrasoundImage};
use crate::sensing::image::FeedOutcome;

/// Frames per second the journal keeps while the needle moves (the Rerun stream's default).
pub const JOURNAL_IMAGE_RATE: f64 = 2.0;

/// Seconds between journaled frames while the needle rests (the picture changes by its
/// speckle only; this keeps an idle hour's frames to 12, about 0.25 MB).
pub const JOURNAL_REST_IMAGE_INTERVAL: f64 = 300.0;

/// One received frame, as shown.
#[derive(Debug, Clone, PartialEq)]
pub struct ReceivedImage {
    /// Frames taken when this one came (a new number: a new frame).
    pub index: u64,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The log-compressed 8-bit display, row-major.
    pub gray: Vec<u8>,
    /// What the detector and the shape fit made of it.
    pub outcome: FeedOutcome,
    /// Where the frame lies in the insertion frame (its IJK-to-world matrix through
    /// `link.reference_to_insertion`).
    pub placement: ImagePlacement,
}

impl ReceivedImage {
    /// Frame `index` as `spec`'s display shows it.
    pub fn of_sample(
        index: u64,
        sample: &ImageSample,
        outcome: FeedOutcome,
        spec: &UltrasoundSpec,
    ) -> Self {
        Self {
            index,
            width: sample.frame.width,
            height: sample.frame.height,
            gray: sample.frame.to_gray8(spec),
            outcome,
            placement: ImagePlacement::of_frame(&sample.frame),
        }
    }

    /// Whether the pixels fill the frame (a journal edited by hand may not).
    pub fn is_whole(&self) -> bool {
        self.gray.len() as u64 == u64::from(self.width) * u64::from(self.height)
    }

    /// The frame as the 3D scene's image, on its own plane.
    pub fn view(&self) -> UltrasoundImage<'_> {
        UltrasoundImage {
            index: self.index,
            width: self.width,
            height: self.height,
            pixels: ImagePixels::Gray8(&self.gray),
            placement: self.placement,
            detection_px: self.outcome.detection_px,
            truth_px: None,
        }
    }
}

/// When the journal takes the next frame: at [`JOURNAL_IMAGE_RATE`] while the needle moves
/// (the robot's depth changed or a speed is sent), every [`JOURNAL_REST_IMAGE_INTERVAL`] at
/// rest, and the first frame of a rest at once.
#[derive(Debug, Clone, Default)]
pub(crate) struct ImageThinner {
    /// When the last kept frame came, s since the start.
    last_kept: Option<f64>,
    /// The needle was moving at the last kept frame.
    kept_moving: bool,
    /// The robot's depth at the previous frame, kept or not, mm.
    previous_depth: Option<f64>,
}

impl ImageThinner {
    /// Whether to keep a frame that came at `t` s with the robot at `depth` mm and `speed`
    /// mm/s sent.
    pub(crate) fn keep(&mut self, t: f64, depth: f64, speed: f64) -> bool {
        let moving = speed != 0.0
            || self
                .previous_depth
                .is_some_and(|d| (depth - d).abs() > 1e-3);
        self.previous_depth = Some(depth);
        let due = match self.last_kept {
            None => true,
            Some(t0) if moving => t - t0 >= 1.0 / JOURNAL_IMAGE_RATE - 1e-9,
            // The first frame of a rest shows where the needle stopped.
            Some(_) if self.kept_moving => true,
            Some(t0) => t - t0 >= JOURNAL_REST_IMAGE_INTERVAL - 1e-9,
        };
        if due {
            self.last_kept = Some(t);
            self.kept_moving = moving;
        }
        due
    }
}

/// A [`ReceivedImage`] as the journal stores it: its pixels a gray JPEG at
/// [`gray_jpeg::QUALITY`] in base64, like the Rerun stream's frames. Kept encoded in memory
/// too, so an opened journal costs a fraction of its frames' pixels; [`decode`](Self::decode)
/// when one is shown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JournalImage {
    index: u64,
    width: u32,
    height: u32,
    /// The pixels as a gray JPEG, base64 (empty: a frame too large to encode).
    jpeg: String,
    outcome: FeedOutcome,
    placement: ImagePlacement,
}

impl JournalImage {
    /// `image`, its pixels JPEG-compressed.
    pub fn encode(image: &ReceivedImage) -> Self {
        let jpeg = gray_jpeg::encode(&image.gray, image.width, image.height, gray_jpeg::QUALITY)
            .map(|j| base64::engine::general_purpose::STANDARD.encode(j))
            .unwrap_or_default();
        Self {
            index: image.index,
            width: image.width,
            height: image.height,
            jpeg,
            outcome: image.outcome,
            placement: image.placement,
        }
    }

    /// The frame's number (see [`ReceivedImage::index`]).
    pub fn index(&self) -> u64 {
        self.index
    }

    /// The frame with its pixels back (lossy: the JPEG's); the error names the frame and what
    /// is wrong (a journal edited by hand).
    pub fn decode(&self) -> Result<ReceivedImage, String> {
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(self.jpeg.as_bytes())
            .map_err(|e| format!("image {}: the pixels are not base64: {e}", self.index))?;
        let (gray, w, h) =
            gray_jpeg::decode(&bytes).map_err(|e| format!("image {}: {e}", self.index))?;
        if (w, h) != (self.width, self.height) {
            return Err(format!(
                "image {}: a {w} × {h} JPEG for a {} × {} frame",
                self.index, self.width, self.height
            ));
        }
        Ok(ReceivedImage {
            index: self.index,
            width: self.width,
            height: self.height,
            gray,
            outcome: self.outcome,
            placement: self.placement,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensing::image::TransverseFrame;
    use glam::DVec3;

    #[test]
    fn the_received_frame_is_the_scene_image_where_its_matrix_puts_it() {
        // A frame turned and shifted off the tissue axis (a probe calibration off by 2 mm):
        // the scene's image keeps its own placement, not the axis.
        let frame = TransverseFrame {
            width: 3,
            height: 2,
            values: vec![1.0; 6],
            origin: DVec3::new(2.0, 1.0, 40.0),
            col_step: DVec3::new(0.0, 0.1, 0.0),
            row_step: DVec3::new(0.1, 0.0, 0.01),
        };
        let img = ReceivedImage {
            index: 7,
            width: frame.width,
            height: frame.height,
            gray: vec![9, 8, 7, 6, 5, 4],
            outcome: FeedOutcome {
                plane_z: frame.depth(),
                detection: None,
                detection_px: None,
                searched: [0, 0, 3, 2],
                estimate: None,
            },
            placement: ImagePlacement::of_frame(&frame),
        };
        let view = img.view();
        assert_eq!((view.index, view.width, view.height), (7, 3, 2));
        assert_eq!(view.placement.point_at(2.0, 1.0), frame.point_at(2.0, 1.0));
        assert_eq!(view.pixels.gray8().as_deref(), Some(&img.gray[..]));
    }

    #[test]
    fn frames_are_kept_at_the_image_rate_while_moving_and_every_five_minutes_at_rest() {
        let mut t = ImageThinner::default();
        // Moving at 1 mm/s, frames at 20 Hz: every tenth kept (2 Hz).
        let kept: Vec<usize> = (0..40)
            .filter(|&i| t.keep(i as f64 * 0.05, i as f64 * 0.05, 1.0))
            .collect();
        assert_eq!(kept, vec![0, 10, 20, 30]);
        // Stopped at 2 mm (reached while moving, so due at the rate): the first frame of the
        // rest at once, then one every five minutes.
        assert!(t.keep(2.0, 2.0, 0.0));
        let rest: Vec<usize> = (1..12500)
            .filter(|&i| t.keep(2.0 + i as f64 * 0.05, 2.0, 0.0))
            .collect();
        assert_eq!(rest, vec![1, 6001, 12001]);
        // Moving again: kept at once (the depth changed), then at the rate.
        assert!(t.keep(700.0, 2.5, 1.0));
        assert!(!t.keep(700.2, 2.7, 1.0));
        assert!(t.keep(700.5, 3.0, 1.0));
    }

    #[test]
    fn a_received_image_is_journaled_as_a_jpeg_and_comes_back_close() {
        let (w, h) = (32_u32, 24_u32);
        let img = ReceivedImage {
            index: 7,
            width: w,
            height: h,
            gray: (0..w * h).map(|i| (i * 7 % 256) as u8 / 2 + 60).collect(),
            outcome: FeedOutcome {
                plane_z: 40.0,
                detection: None,
                detection_px: Some([1.25, 0.5]),
                searched: [0, 0, w, h],
                estimate: None,
            },
            placement: ImagePlacement {
                origin: DVec3::new(-1.0, 2.0, 40.0),
                col_step: DVec3::new(0.1, 0.0, 0.0),
                row_step: DVec3::new(0.0, -0.1, 0.0),
            },
        };
        let stored = JournalImage::encode(&img);
        let text = serde_json::to_string(&stored).unwrap();
        assert!(text.contains("\"jpeg\":\"/9j/"), "a base64 JPEG: {text}");
        let read: JournalImage = serde_json::from_str(&text).unwrap();
        assert_eq!(read, stored, "exact through JSON");
        let back = read.decode().unwrap();
        assert_eq!(
            (
                back.index,
                back.width,
                back.height,
                back.outcome,
                back.placement
            ),
            (img.index, img.width, img.height, img.outcome, img.placement)
        );
        assert!(back.is_whole());
        let worst = img
            .gray
            .iter()
            .zip(&back.gray)
            .map(|(a, b)| a.abs_diff(*b))
            .max();
        assert!(worst.is_some_and(|d| d < 40), "{worst:?}");
        // A journal edited by hand: the error says what is wrong.
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        let with = |key: &str, v: serde_json::Value| {
            let mut v2 = value.clone();
            v2[key] = v;
            serde_json::from_value::<JournalImage>(v2)
                .unwrap()
                .decode()
                .unwrap_err()
        };
        let err = with("jpeg", "not base64!".into());
        assert!(err.contains("not base64"), "{err}");
        let err = with("jpeg", "AAAA".into());
        assert!(err.contains("not a JPEG"), "{err}");
        let err = with("width", 33.into());
        assert!(err.contains("a 32 × 24 JPEG for a 33 × 24 frame"), "{err}");
    }
}
