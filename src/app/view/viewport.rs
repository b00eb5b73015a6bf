//! The 3D viewport: the GPU scene renderer ([`SceneRenderer`], the same code as the offscreen
//! `render` command) draws the model's scene snapshot into an app-owned wgpu texture that egui
//! shows as an image. Drag to orbit, right- or shift-drag to pan, wheel to zoom; presets and the
//! exaggeration sit in a small toolbar at the viewport's bottom right.

use eframe::egui::{self, Color32, Rect, RichText, Vec2};
use eframe::egui_wgpu;
use eframe::wgpu;

use crate::render::{
    Camera, OFFSCREEN_FORMAT, RenderOptions, SceneRenderer, ViewPreset, target_texture,
};

use crate::app::model::AppModel;
use crate::app::view::world_drag::{ViewGeometry, WorldDrag};
use crate::scenario::WorldEdit;

/// Width of the view toolbar (presets, exaggeration, ribbon), logical px.
pub const TOOLBAR_WIDTH: f32 = 440.0;

/// The texture the scene is drawn into, registered with egui.
struct Target {
    texture: wgpu::Texture,
    id: egui::TextureId,
}

/// The GPU half of the viewport (absent without a wgpu render state).
struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    egui_renderer: std::sync::Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>,
    scene: SceneRenderer,
    target: Option<Target>,
    adapter: String,
}

/// The viewport's state: camera, view options, and the GPU resources.
pub struct Viewport {
    gpu: Option<Gpu>,
    camera: Option<Camera>,
    preset: ViewPreset,
    /// Render switches (exaggeration, ribbon, ...).
    pub options: RenderOptions,
    /// Whether the last frame drew the scene (false: minimised, 0×0, or no GPU).
    pub drew: bool,
    /// The last frame's time drawing the scene and waiting for it, ms (0 when it did not draw).
    pub scene_ms: f64,
    scene_name: String,
    orbit: bool,
    /// Moving the target and the obstacles with the mouse (Ctrl held).
    drag: WorldDrag,
}

impl Viewport {
    /// A viewport on eframe's wgpu state (None: no GPU state; the viewport says so).
    pub fn new(rs: Option<&egui_wgpu::RenderState>) -> Self {
        let gpu = rs.map(|rs| {
            let info = rs.adapter.get_info();
            let samples = SceneRenderer::preferred_sample_count(&info);
            Gpu {
                device: rs.device.clone(),
                queue: rs.queue.clone(),
                egui_renderer: rs.renderer.clone(),
                scene: SceneRenderer::new(&rs.device, OFFSCREEN_FORMAT, samples),
                target: None,
                adapter: format!("{} ({:?})", info.name, info.device_type),
            }
        });
        let options = RenderOptions {
            // The app shows the exaggeration in its own toolbar; the top-left caption would sit
            // under the guidance panel.
            show_caption: false,
            ..RenderOptions::default()
        };
        Self {
            gpu,
            camera: None,
            preset: ViewPreset::Side,
            options,
            drew: false,
            scene_ms: 0.0,
            scene_name: String::new(),
            orbit: false,
            drag: WorldDrag::default(),
        }
    }

    /// Turn the camera a little every frame (`--orbit-camera`), as a user orbiting the view.
    pub fn orbiting(mut self, orbit: bool) -> Self {
        self.orbit = orbit;
        self
    }

    fn reset_camera(&mut self, model: &AppModel) {
        self.camera = Some(Camera::preset_with(
            self.preset,
            model.scene(),
            &self.options,
        ));
    }

    /// Draw the scene into `rect` and the view toolbar at the right of `strip`.
    pub fn show(&mut self, ui: &mut egui::Ui, rect: Rect, strip: Rect, model: &AppModel) {
        self.drew = false;
        self.scene_ms = 0.0;
        if model.loaded().scenario.name != self.scene_name {
            self.scene_name = model.loaded().scenario.name.clone();
            self.camera = None;
        }
        if self.camera.is_none() {
            self.reset_camera(model);
        }
        let resp = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let editing = self.edit_world(ui, &resp, rect, model);
        if !editing {
            self.interact(ui, &resp, rect);
        }
        if self.orbit
            && let Some(cam) = self.camera.as_mut()
        {
            cam.orbit(0.01, 0.0);
            ui.ctx().request_repaint();
        }
        let ppp = ui.ctx().pixels_per_point();
        let px = [
            (rect.width() * ppp).round() as u32,
            (rect.height() * ppp).round() as u32,
        ];
        let Some(gpu) = self.gpu.as_mut() else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no GPU render state: the 3D view needs eframe's wgpu renderer\n\
                 (software Vulkan: apt-get install mesa-vulkan-drivers libvulkan1)",
                egui::FontId::proportional(16.0),
                crate::app::panels::amber(),
            );
            return;
        };
        let max = gpu.device.limits().max_texture_dimension_2d;
        if px[0] == 0 || px[1] == 0 || px[0] > max || px[1] > max {
            return;
        }
        let Some(camera) = self.camera else { return };
        gpu.ensure_target(px);
        let Some(target) = &gpu.target else { return };
        let started = std::time::Instant::now();
        let snapshot = model.snapshot();
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("needlesteer viewport"),
            });
        gpu.scene.render(
            &gpu.device,
            &gpu.queue,
            &mut encoder,
            &target.texture,
            &snapshot,
            &camera,
            &self.options,
        );
        if gpu.scene.needs_refine() {
            // The tissue was drawn coarse while the camera moved: one more frame draws it sharp.
            ui.ctx().request_repaint();
        }
        let index = gpu.queue.submit([encoder.finish()]);
        // Part of the frame's measured work: the scene texture is finished before egui paints.
        let _ = gpu.device.poll(wgpu::PollType::Wait {
            submission_index: Some(index),
            timeout: Some(std::time::Duration::from_secs(2)),
        });
        self.scene_ms = started.elapsed().as_secs_f64() * 1e3;
        ui.painter().image(
            target.id,
            rect,
            Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
            Color32::WHITE,
        );
        self.drew = true;
        if let Some(view) = geometry(self.camera.as_ref(), &self.options, rect, model) {
            self.drag.paint(ui, &view);
        }
        self.toolbar(ui, strip, model);
    }

    /// The mouse's edits of a live simulated world (Ctrl held); returns whether it took the
    /// pointer this frame.
    fn edit_world(
        &mut self,
        ui: &egui::Ui,
        resp: &egui::Response,
        rect: Rect,
        model: &AppModel,
    ) -> bool {
        match geometry(self.camera.as_ref(), &self.options, rect, model) {
            Some(view) => self.drag.interact(ui, resp, &view),
            None => false,
        }
    }

    /// The mouse's edits of the world since the last call, for the model to make.
    pub fn take_edits(&mut self) -> Vec<WorldEdit> {
        self.drag.take_edits()
    }

    fn interact(&mut self, ui: &egui::Ui, resp: &egui::Response, rect: Rect) {
        let Some(cam) = self.camera.as_mut() else {
            return;
        };
        let d = resp.drag_delta();
        let pan = resp.dragged_by(egui::PointerButton::Secondary)
            || resp.dragged_by(egui::PointerButton::Middle)
            || (resp.dragged_by(egui::PointerButton::Primary) && ui.input(|i| i.modifiers.shift));
        if d != Vec2::ZERO {
            if pan {
                cam.pan(d.x / rect.height(), -d.y / rect.height());
            } else if resp.dragged_by(egui::PointerButton::Primary) {
                cam.orbit(-d.x * 0.006, d.y * 0.006);
            }
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                cam.zoom((scroll * 0.003).exp());
            }
        }
        if resp.double_clicked() {
            self.camera = None;
        }
    }

    fn toolbar(&mut self, ui: &mut egui::Ui, strip: Rect, model: &AppModel) {
        let bar = Rect::from_min_size(
            egui::pos2(strip.right() - TOOLBAR_WIDTH - 10.0, strip.top() + 8.0),
            Vec2::new(TOOLBAR_WIDTH, 30.0),
        );
        self.toolbar_at(ui, bar, model);
    }

    fn toolbar_at(&mut self, ui: &mut egui::Ui, bar: Rect, model: &AppModel) {
        let mut child = ui.new_child(egui::UiBuilder::new().max_rect(bar));
        let mut reset = false;
        let adapter = self.gpu.as_ref().map_or("none", |g| g.adapter.as_str());
        let hover = format!(
            "3D view: drag to orbit, right- or shift-drag to pan, wheel to zoom, double-click \
             to reset the view · drawn by the GPU scene renderer on {adapter}"
        );
        egui::Frame::new()
            .fill(crate::app::panels::ui_color(crate::palette::OVERLAY_BOX))
            .corner_radius(5.0)
            .inner_margin(4.0)
            .show(&mut child, |ui| {
                ui.horizontal(|ui| {
                    for (p, name) in [
                        (ViewPreset::Side, "side"),
                        (ViewPreset::Top, "top"),
                        (ViewPreset::AlongNeedle, "needle"),
                    ] {
                        if ui.selectable_label(self.preset == p, name).clicked() {
                            self.preset = p;
                            reset = true;
                        }
                    }
                    ui.separator();
                    let mut e = self.options.exaggeration;
                    let label = if (e - 1.0).abs() < 1e-3 {
                        RichText::new("true scale").color(Color32::WHITE)
                    } else {
                        RichText::new(format!("y,x ×{e:.0}")).color(crate::app::panels::amber())
                    };
                    ui.label(label).on_hover_text(
                        "The deflection (y) and lateral (x) axes are drawn exaggerated; \
                         depth (z) is true scale",
                    );
                    if ui
                        .add(egui::Slider::new(&mut e, 1.0..=50.0).show_value(false))
                        .changed()
                    {
                        self.options.exaggeration = e.round().max(1.0);
                        reset = true;
                    }
                    ui.checkbox(&mut self.options.show_surface_ribbon, "s ribbon")
                        .on_hover_text(
                            "The sliding surface s as a ribbon along the path, with ±s_s",
                        );
                });
            })
            .response
            .on_hover_text(hover);
        if reset {
            self.reset_camera(model);
        }
    }
}

/// What the mouse may edit in the view: the live simulated world (not a replay, not a
/// linked run's) once there is a camera.
fn geometry<'a>(
    camera: Option<&'a Camera>,
    options: &'a RenderOptions,
    rect: Rect,
    model: &'a AppModel,
) -> Option<ViewGeometry<'a>> {
    if model.replay().is_some() || model.is_linked() {
        return None;
    }
    let target = model.live().session()?.target_position();
    Some(ViewGeometry {
        camera: camera?,
        options,
        rect,
        world: model.world(),
        target,
    })
}

impl Gpu {
    /// A texture of `px` registered with egui (re-created and re-registered on a resize).
    fn ensure_target(&mut self, px: [u32; 2]) {
        if self
            .target
            .as_ref()
            .is_some_and(|t| t.texture.width() == px[0] && t.texture.height() == px[1])
        {
            return;
        }
        let texture = target_texture(
            &self.device,
            "needlesteer viewport",
            px,
            wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let view = texture.create_view(&Default::default());
        let mut r = self.egui_renderer.write();
        let id = match self.target.take() {
            Some(old) => {
                r.update_egui_texture_from_wgpu_texture(
                    &self.device,
                    &view,
                    wgpu::FilterMode::Linear,
                    old.id,
                );
                old.id
            }
            None => r.register_native_texture(&self.device, &view, wgpu::FilterMode::Linear),
        };
        self.target = Some(Target { texture, id });
    }
}
