//! The ultrasound frames (with `link.image_device`): the needle found in each, the shape fit
//! as the tracker's sample, and the newest frame as shown.

use std::cell::OnceCell;
use std::sync::Arc;

use glam::DVec3;

use super::LinkedRun;
use crate::events::Observer;
use crate::link::client::{ImageSample, LinkInput, TrackerSample};
use crate::link::journal::LinkRecord;
use crate::link::received_image::{ImageThinner, JournalImage, ReceivedImage};
use crate::sensing::image::{FeedOutcome, FrameFeed};

/// The ultrasound frames (with `link.image_device`).
#[derive(Debug, Clone, Default)]
pub(super) struct Images {
    /// Detection and shape fit of the frames.
    pub(super) feed: Option<FrameFeed>,
    /// The newest frame and what the feed made of it.
    pub(super) last: Option<(Box<ImageSample>, FeedOutcome)>,
    /// In a replay: the newest frame the journal kept, still a JPEG.
    pub(super) journaled: Option<Box<JournalImage>>,
    /// The newest frame as shown, built from `last` (or decoded from `journaled`) when first
    /// asked for, so frames no view shows cost nothing; emptied by every new frame.
    pub(super) shown: OnceCell<Option<Arc<ReceivedImage>>>,
    /// Which frames the journal keeps.
    pub(super) thinner: ImageThinner,
}

impl LinkedRun {
    pub(super) fn refuse_image(&mut self, why: String) {
        self.stats.images += 1;
        self.stats.images_refused += 1;
        self.stats.last_image_problem = Some(why);
    }

    /// An ultrasound frame: the needle's cross-section, the shape fit to the inserted length the
    /// robot reports, and that fit as the tracker's sample. A frame without the needle is a
    /// dropout; frames that stop coming make the tracker stale, and the guard stops the robot.
    pub(super) fn on_image<O: Observer>(
        &mut self,
        img: Box<ImageSample>,
        requested: f64,
        obs: &mut O,
    ) {
        let (Some(feed), Some(inserted)) = (self.images.feed.as_mut(), self.robot.depth) else {
            self.refuse_image("an ultrasound frame before the robot's first report".into());
            return;
        };
        self.stats.images += 1;
        let out = feed.take(&img.frame, inserted);
        let sample = out.estimate.map(|e| TrackerSample {
            arrival: img.arrival,
            acquired: img.acquired,
            position: DVec3::new(e.x, e.y, inserted),
            direction: Some(DVec3::new(0.0, e.slope, 1.0).normalize()),
        });
        if out.detection.is_some() {
            self.stats.image_detections += 1;
        }
        let (t, at_ns) = (self.secs(img.arrival), self.ns(img.arrival));
        self.images.last = Some((img, out));
        self.images.shown = OnceCell::new();
        let speed = self.speed_guard.last.map_or(0.0, |g| g.speed);
        if self.journal.is_some() && self.images.thinner.keep(t, inserted, speed) {
            let image = self
                .received_image()
                .map(|i| Box::new(JournalImage::encode(i)));
            if let Some(image) = image {
                self.record(|_| LinkRecord::Image { at_ns, image });
            }
        }
        if let Some(s) = sample {
            self.handle(LinkInput::Tracker(s), requested, obs);
        }
    }

    /// The newest ultrasound frame and what the feed found in it (with `link.image_device`).
    pub fn last_image(&self) -> Option<(&ImageSample, &FeedOutcome)> {
        self.images.last.as_ref().map(|(i, o)| (&**i, o))
    }

    /// The newest ultrasound frame as shown: live, the newest received; in a replay, the
    /// newest the journal kept (at its image rate). Shared: a front end clones the handle.
    pub fn received_image(&self) -> Option<&Arc<ReceivedImage>> {
        self.images
            .shown
            .get_or_init(|| {
                if let Some(j) = &self.images.journaled {
                    return j.decode().ok().map(Arc::new);
                }
                let (sample, outcome) = self.images.last.as_ref()?;
                Some(Arc::new(ReceivedImage::of_sample(
                    self.image_index(),
                    sample,
                    *outcome,
                    &self.scenario.ultrasound,
                )))
            })
            .as_ref()
    }
}
