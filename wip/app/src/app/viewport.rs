//! The 3D viewport. TEMPORARY: until the GPU renderer (`needlesteer::render`) lands on this
//! branch, the centre shows a flat side-view sketch (y exaggerated ×10) painted with egui, and
//! says so on screen.

use eframe::egui::{self, Color32, Pos2, Rect, Stroke};

use super::model::AppModel;

/// The viewport's state.
pub struct Viewport {
    exaggeration: f32,
    gpu: Option<String>,
}

impl Viewport {
    /// A viewport on eframe's wgpu state (None: no GPU state, nothing 3D can be drawn).
    pub fn new(rs: Option<&eframe::egui_wgpu::RenderState>) -> Self {
        Self {
            exaggeration: 10.0,
            gpu: rs.map(|r| r.adapter.get_info().name),
        }
    }

    /// Draw into the central panel.
    pub fn show(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame, model: &AppModel) {
        let rect = ui.available_rect_before_wrap();
        if rect.width() < 2.0 || rect.height() < 2.0 {
            return;
        }
        let resp = ui.allocate_rect(rect, egui::Sense::drag());
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            self.exaggeration = (self.exaggeration * (1.0 + scroll * 0.002)).clamp(1.0, 50.0);
        }
        let p = ui.painter_at(rect);
        let snap = model.snapshot();
        let scene = snap.scene;
        let margin = 60.0;
        let z0 = 0.0_f32;
        let z1 = scene.block_depth as f32;
        let half = scene.half_extent as f32;
        let sx = (rect.width() - 2.0 * margin) / (z1 - z0).max(1.0);
        let sy = sx * self.exaggeration;
        let cy = rect.center().y;
        let to = |z: f64, y: f64| {
            Pos2::new(
                rect.left() + margin + (z as f32 - z0) * sx,
                cy - y as f32 * sy,
            )
        };
        // Tissue layers.
        for l in &scene.layers {
            let [r, g, b, _] = l.tint;
            let top = (cy - half * sx).max(rect.top() + 30.0);
            let bot = (cy + half * sx).min(rect.bottom() - 10.0);
            let lr = Rect::from_min_max(
                Pos2::new(to(l.start, 0.0).x, top),
                Pos2::new(to(l.end, 0.0).x, bot),
            );
            let c = Color32::from_rgba_unmultiplied(
                (r * 255.0) as u8,
                (g * 255.0) as u8,
                (b * 255.0) as u8,
                40,
            );
            p.rect_filled(lr, 0.0, c);
            p.text(
                lr.left_bottom() + egui::vec2(4.0, -4.0),
                egui::Align2::LEFT_BOTTOM,
                &l.name,
                egui::FontId::proportional(12.0),
                Color32::from_gray(170),
            );
        }
        // Desired path and target.
        let [a, b] = scene.desired_path;
        p.line_segment(
            [to(a.z, a.y), to(b.z, b.y)],
            Stroke::new(1.0, Color32::from_gray(120)),
        );
        let t = to(scene.target.z, scene.target.y);
        p.circle_stroke(
            t,
            (scene.target_radius as f32 * sy).max(6.0),
            Stroke::new(2.0, Color32::from_rgb(80, 220, 120)),
        );
        // Needle path coloured by bevel.
        for w in snap.path.windows(2) {
            let c = if w[1].bevel >= 0.0 {
                Color32::from_rgb(90, 170, 255)
            } else {
                Color32::from_rgb(255, 150, 60)
            };
            p.line_segment(
                [
                    to(w[0].position.z, w[0].position.y),
                    to(w[1].position.z, w[1].position.y),
                ],
                Stroke::new(3.0, c),
            );
        }
        let tip = to(snap.tip.position.z, snap.tip.position.y);
        p.circle_filled(tip, 5.0, Color32::WHITE);
        // The ultrasound plane at the tip.
        p.line_segment(
            [
                Pos2::new(tip.x, rect.top() + 40.0),
                Pos2::new(tip.x, rect.bottom() - 20.0),
            ],
            Stroke::new(1.0, Color32::from_rgba_unmultiplied(120, 200, 255, 90)),
        );
        let label = match &self.gpu {
            Some(name) => format!(
                "TEMPORARY 2D side view (y ×{:.0}) — the GPU renderer is not merged yet · adapter: {name}",
                self.exaggeration
            ),
            None => format!(
                "TEMPORARY 2D side view (y ×{:.0}) — no GPU adapter state",
                self.exaggeration
            ),
        };
        p.text(
            rect.center_bottom() + egui::vec2(0.0, -6.0),
            egui::Align2::CENTER_BOTTOM,
            label,
            egui::FontId::proportional(12.0),
            Color32::from_rgb(230, 200, 90),
        );
    }
}
