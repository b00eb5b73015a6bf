//! The live ultrasound panel: the image tracker's B-mode frame as the clinician's probe would
//! show it, the detected cross-section on it, and (teaching) the true one.

use eframe::egui::{self, RichText, Stroke, TextureHandle, TextureOptions, Vec2};

use crate::app::model::AppModel;
use crate::palette;

use super::ui_color;

/// The panel's state: the texture of the frame shown, and the teaching switch.
#[derive(Default)]
pub struct UltrasoundPanel {
    texture: Option<TextureHandle>,
    shown_frame: Option<u64>,
    /// Mark the true cross-section too (teaching).
    pub show_truth: bool,
}

impl UltrasoundPanel {
    /// The collapsible section in the side panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, model: &AppModel) {
        let imaging = model
            .shown()
            .session()
            .is_some_and(|s| s.tracker().image().is_some())
            || model.received_image().is_some();
        // A new id when frames appear, so the section opens then (default_open counts only
        // the first time a header is shown).
        egui::CollapsingHeader::new(RichText::new("Ultrasound image").heading())
            .id_salt(("ultrasound image", imaging))
            .default_open(imaging)
            .show(ui, |ui| self.contents(ui, model));
    }

    fn contents(&mut self, ui: &mut egui::Ui, model: &AppModel) {
        // A linked run has no simulated tracker: what it shows came over the link.
        let Some(session) = model.shown().session() else {
            return self.linked_contents(ui, model);
        };
        let Some(tracker) = session.tracker().image() else {
            ui.small(
                "the tracker is the Gaussian model (sensing.kind = \"noise\"); set \
                 sensing.kind = \"image\" in the scenario for B-mode images",
            );
            return;
        };
        let Some(frame) = tracker.last_record() else {
            ui.small("no frame yet: the probe starts imaging when the tip enters");
            return;
        };
        let p = tracker.params();
        let size = [p.width as usize, p.height as usize];
        if self.shown_frame != Some(frame.index) || self.texture.is_none() {
            // One synthesis per displayed frame, however many tracker frames it advanced.
            let Some(whole) = tracker.render_last_frame() else {
                return;
            };
            self.show_texture(ui, frame.index, size, &whole.gray);
        }
        let Some(texture) = &self.texture else { return };
        let side = ui.available_width().min(280.0);
        let scale = side / size[0].max(1) as f32;
        let display = Vec2::new(side, size[1] as f32 * scale);
        let response = ui.add(egui::Image::new((texture.id(), display)));
        let rect = response.rect;
        let at = |[c, r]: [f64; 2]| {
            rect.min + Vec2::new((c as f32 + 0.5) * scale, (r as f32 + 0.5) * scale)
        };
        let painter = ui.painter_at(rect);
        if let Some(p) = frame.detection_px {
            painter.circle_stroke(
                at(p),
                (crate::sensing::image::NEEDLE_RADIUS / tracker.params().pixel) as f32 * scale,
                Stroke::new(2.0, ui_color(palette::ULTRASOUND)),
            );
        }
        if self.show_truth
            && let Some(p) = frame.truth_px
        {
            painter.circle_filled(at(p), 2.5, ui_color(palette::TRUTH));
        }
        ui.checkbox(
            &mut self.show_truth,
            "show the true cross-section (teaching)",
        );
        let found = match frame.detection {
            Some(d) => format!(
                "found x {:+.2} y {:+.2} mm (peak {:.0}× speckle)",
                d.x, d.y, d.confidence
            ),
            None => "needle not found in this frame".to_string(),
        };
        ui.small(format!(
            "plane at {:.1} mm ({:.1} mm behind the tip) · {found}",
            frame.plane_z,
            session.tip_position().z - frame.plane_z
        ));
    }

    /// Upload `gray` (`size` pixels) as the shown frame `index` unless it already is.
    fn show_texture(&mut self, ui: &egui::Ui, index: u64, size: [usize; 2], gray: &[u8]) {
        if self.shown_frame == Some(index) && self.texture.is_some() {
            return;
        }
        let image = egui::ColorImage::from_gray(size, gray);
        match &mut self.texture {
            Some(t) => t.set(image, TextureOptions::LINEAR),
            None => {
                self.texture = Some(ui.ctx().load_texture(
                    "ultrasound",
                    image,
                    TextureOptions::LINEAR,
                ));
            }
        }
        self.shown_frame = Some(index);
    }

    /// A linked run's frames from the probe (`link.image_device`): the frame and the detected
    /// cross-section. There is no truth to show.
    fn linked_contents(&mut self, ui: &mut egui::Ui, model: &AppModel) {
        let Some(img) = model.received_image() else {
            ui.small(
                "no ultrasound frames over the link: set link.image_device (e.g. \
                 Image_Reference) to track the tip in the probe's IMAGE frames",
            );
            return;
        };
        let size = [img.width as usize, img.height as usize];
        if img.gray.len() != size[0] * size[1] {
            return;
        }
        // Linked frames count from 1; the synthetic tracker's from 0 (a switch re-uploads).
        self.show_texture(ui, u64::MAX - img.index, size, &img.gray);
        let Some(texture) = &self.texture else { return };
        let side = ui.available_width().min(280.0);
        let scale = side / size[0].max(1) as f32;
        let response = ui.add(egui::Image::new((
            texture.id(),
            Vec2::new(side, size[1] as f32 * scale),
        )));
        let rect = response.rect;
        let out = &img.outcome;
        if let Some([c, r]) = out.detection_px {
            let at = rect.min + Vec2::new((c as f32 + 0.5) * scale, (r as f32 + 0.5) * scale);
            ui.painter_at(rect).circle_stroke(
                at,
                6.0,
                Stroke::new(2.0, ui_color(palette::ULTRASOUND)),
            );
        }
        let found = match out.detection {
            Some((c, confidence)) => format!(
                "found x {:+.2} y {:+.2} mm (peak {confidence:.0}× the median)",
                c.x, c.y
            ),
            None => "needle not found in this frame".to_string(),
        };
        ui.small(format!(
            "received frame {} · plane at {:.1} mm · {found}",
            img.index, out.plane_z
        ));
    }
}
