//! The ultrasound image in the Rerun stream: `world/ultrasound/image` as a JPEG (at most
//! `image_rate` frames per second, so a minute of insertion stays under 10 MB) and, at every
//! tracker frame, the detected cross-section (and the true one, for teaching) as 2D points on
//! it, in pixels.

use rerun::{EncodedImage, Points2D, RecordingStream, RecordingStreamResult};

use super::colors::rgba;
use super::entities as e;
use crate::gray_jpeg;
use crate::palette;
use crate::scene::UltrasoundImage;

/// Images per second in the stream by default (the detections go at the tracker rate).
pub const DEFAULT_IMAGE_RATE: f64 = 2.0;

/// What of the image tracker's frames has been sent.
#[derive(Debug)]
pub struct ImageLog {
    last_frame: Option<u64>,
    last_image_time: Option<f64>,
    min_interval: f64,
}

impl ImageLog {
    /// Send at most `image_rate` images per second of session time (0: none).
    pub fn new(image_rate: f64) -> Self {
        Self {
            last_frame: None,
            last_image_time: None,
            min_interval: if image_rate > 0.0 {
                1.0 / image_rate
            } else {
                f64::INFINITY
            },
        }
    }

    /// Log the snapshot's ultrasound frame at session time `time` if it is new: the image
    /// itself only when due (the image tracker's is synthesised for the stream then; a received
    /// frame's is its display), its detection and, in simulation, the truth.
    pub fn log(
        &mut self,
        rec: &RecordingStream,
        image: &UltrasoundImage<'_>,
        time: f64,
    ) -> RecordingStreamResult<()> {
        self.log_frame(
            rec,
            image.index,
            [image.detection_px, image.truth_px],
            time,
            || {
                image
                    .pixels
                    .gray8()
                    .map(|g| (g.into_owned(), image.width, image.height))
            },
        )
    }

    /// Frame `index`, its detection and truth in pixels, and its image from `gray` when due.
    fn log_frame(
        &mut self,
        rec: &RecordingStream,
        index: u64,
        [detection_px, truth_px]: [Option<[f64; 2]>; 2],
        time: f64,
        gray: impl FnOnce() -> Option<(Vec<u8>, u32, u32)>,
    ) -> RecordingStreamResult<()> {
        if self.last_frame == Some(index) {
            return Ok(());
        }
        self.last_frame = Some(index);
        let due = self.min_interval.is_finite()
            && self
                .last_image_time
                .is_none_or(|t| time - t >= self.min_interval - 1e-9);
        if due
            && let Some(jpeg) =
                gray().and_then(|(g, w, h)| gray_jpeg::encode(&g, w, h, gray_jpeg::QUALITY))
        {
            self.last_image_time = Some(time);
            rec.log(e::ULTRASOUND_IMAGE, &EncodedImage::from_file_contents(jpeg))?;
        }
        let point = |p: Option<[f64; 2]>| {
            p.map(|[c, r]| [(c + 0.5) as f32, (r + 0.5) as f32])
                .into_iter()
                .collect::<Vec<_>>()
        };
        rec.log(
            e::ULTRASOUND_DETECTION,
            &Points2D::new(point(detection_px))
                .with_radii([3.0_f32])
                .with_colors([rgba(palette::ULTRASOUND)]),
        )?;
        rec.log(
            e::ULTRASOUND_TRUTH,
            &Points2D::new(point(truth_px))
                .with_radii([1.5_f32])
                .with_colors([rgba(palette::TRUTH)]),
        )
    }
}
