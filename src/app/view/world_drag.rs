//! Teaching edits with the mouse in the 3D view, with Ctrl (⌘ on a Mac) held: drag the target
//! or an obstacle to move it, click empty tissue to place a sphere, right-click an obstacle to
//! take it away. A drag moves the object in the plane through it parallel to the screen (the
//! target across only, at its depth); the edit goes to the session at most `planner.rate`
//! times a second while dragging and once more on release, and the plan follows each.

use eframe::egui::{self, Pos2, Rect, Stroke};
use glam::{DVec3, Vec2};

use crate::app::panels::ui_color;
use crate::palette;
use crate::render::{Camera, RenderOptions};
use crate::scenario::{PLACED_RADIUS, Scenario, WorldEdit, anchor};

/// How near the cursor must be to a small handle, logical px.
const PICK_PX: f32 = 14.0;

/// Margin of a placed sphere, mm.
const PLACED_MARGIN: f64 = 0.5;

/// Edits a second while dragging when the scenario does not re-plan (`planner.rate = 0`).
const DEFAULT_RATE: f64 = 10.0;

/// What can be grabbed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handle {
    /// The target.
    Target,
    /// Obstacle `i` of `[[obstacles]]`.
    Obstacle(usize),
}

/// A drag under way.
#[derive(Debug, Clone, Copy)]
struct Grab {
    handle: Handle,
    /// Where the handle was when grabbed, mm.
    from: DVec3,
    /// Where it is dragged to now, mm.
    now: DVec3,
    /// Where the last edit sent put it, and when (egui's clock, s).
    sent: Option<(DVec3, f64)>,
}

/// The view's picture of the world for one frame: the camera, the view's rectangle and what
/// can be grabbed.
pub struct ViewGeometry<'a> {
    /// The view's camera.
    pub camera: &'a Camera,
    /// Its exaggeration.
    pub options: &'a RenderOptions,
    /// The view's rectangle on screen, logical px.
    pub rect: Rect,
    /// The world as edited so far.
    pub world: &'a Scenario,
    /// Where the target is now, mm.
    pub target: DVec3,
}

impl ViewGeometry<'_> {
    fn size(&self) -> [u32; 2] {
        [
            self.rect.width().round().max(1.0) as u32,
            self.rect.height().round().max(1.0) as u32,
        ]
    }

    /// Screen position (logical px) of a world point.
    fn screen(&self, p: DVec3) -> Option<Pos2> {
        let q = self.camera.project(p, self.size(), self.options)?;
        Some(self.rect.min + egui::vec2(q.x, q.y))
    }

    /// The world point under `cursor` in the plane through `through` parallel to the screen.
    fn under(&self, cursor: Pos2, through: DVec3) -> Option<DVec3> {
        let at = self.screen(through)?;
        let d = cursor - at;
        Some(
            through
                + self.camera.drag_to_world(
                    through,
                    Vec2::new(d.x, d.y),
                    self.rect.height(),
                    self.options,
                ),
        )
    }

    /// The handle under `cursor` and where it is, mm: the nearest within its drawn size (at
    /// least [`PICK_PX`]).
    pub fn pick(&self, cursor: Pos2) -> Option<(Handle, DVec3)> {
        let mut best: Option<(f32, Handle, DVec3)> = None;
        let mut consider =
            |handle: Handle, at: DVec3, reach_mm: f64, segment: Option<(DVec3, DVec3)>| {
                let Some(c) = self.screen(at) else { return };
                let reach_px = [DVec3::Y, DVec3::Z]
                    .iter()
                    .filter_map(|axis| self.screen(at + *axis * reach_mm))
                    .map(|q| (q - c).length())
                    .fold(PICK_PX, f32::max);
                let d = match segment.and_then(|(a, b)| Some((self.screen(a)?, self.screen(b)?))) {
                    Some((a, b)) => distance_to_segment(cursor, a, b),
                    None => (cursor - c).length(),
                };
                if d <= reach_px && best.is_none_or(|(b, _, _)| d < b) {
                    best = Some((d, handle, at));
                }
            };
        consider(Handle::Target, self.target, self.world.target.radius, None);
        for (i, o) in self.world.obstacles.iter().enumerate() {
            let Some(at) = anchor(o) else { continue };
            let at = DVec3::from_array(at);
            let segment = o
                .from
                .zip(o.to)
                .map(|(a, b)| (DVec3::from_array(a), DVec3::from_array(b)));
            consider(Handle::Obstacle(i), at, o.radius.unwrap_or(0.0), segment);
        }
        best.map(|(_, h, at)| (h, at))
    }
}

fn distance_to_segment(p: Pos2, a: Pos2, b: Pos2) -> f32 {
    let ab = b - a;
    let t = if ab.length_sq() > 0.0 {
        ((p - a).dot(ab) / ab.length_sq()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).length()
}

/// The view's mouse editing: the drag under way and the edits for the model to make.
#[derive(Debug, Default)]
pub struct WorldDrag {
    grab: Option<Grab>,
    hover: Option<Handle>,
    edits: Vec<WorldEdit>,
}

impl WorldDrag {
    /// Take the pointer when Ctrl is held over the view (or a drag is under way); returns
    /// whether it did (the camera then leaves the pointer alone).
    pub fn interact(&mut self, ui: &egui::Ui, resp: &egui::Response, view: &ViewGeometry) -> bool {
        let (command, now) = ui.input(|i| (i.modifiers.command, i.time));
        let cursor = resp.hover_pos().or(resp.interact_pointer_pos());
        self.hover = if command {
            cursor.and_then(|c| view.pick(c)).map(|(h, _)| h)
        } else {
            None
        };
        if let Some(mut grab) = self.grab {
            if resp.dragged_by(egui::PointerButton::Primary)
                && let Some(c) = resp.interact_pointer_pos()
                && let Some(p) = view.under(c, grab.from)
            {
                grab.now = constrained(grab.handle, p, grab.from);
                let rate = match view.world.planner.rate {
                    r if r > 0.0 => r,
                    _ => DEFAULT_RATE,
                };
                if grab.sent.is_none_or(|(_, t)| now - t >= 1.0 / rate) {
                    self.send(&mut grab, now);
                }
                self.grab = Some(grab);
                return true;
            }
            // Released (or the drag was lost): the last position goes out.
            self.send(&mut grab, now);
            self.grab = None;
            return true;
        }
        if !command {
            return false;
        }
        if resp.drag_started_by(egui::PointerButton::Primary)
            && let Some(c) = resp.interact_pointer_pos()
            && let Some((handle, at)) = view.pick(c)
        {
            self.grab = Some(Grab {
                handle,
                from: at,
                now: at,
                sent: None,
            });
            return true;
        }
        if resp.clicked_by(egui::PointerButton::Primary)
            && let Some(c) = resp.interact_pointer_pos()
            && view.pick(c).is_none()
            && let Some(mut p) = view.under(c, view.camera.target)
        {
            if !view.world.controller.kind_is_3d() {
                p.x = 0.0;
            }
            self.edits.push(WorldEdit::AddSphere {
                center: p.to_array(),
                radius: PLACED_RADIUS,
                margin: PLACED_MARGIN,
            });
            return true;
        }
        if resp.clicked_by(egui::PointerButton::Secondary)
            && let Some(c) = resp.interact_pointer_pos()
            && let Some((Handle::Obstacle(index), _)) = view.pick(c)
        {
            self.edits.push(WorldEdit::RemoveObstacle { index });
            return true;
        }
        // Ctrl held: the camera does not orbit under an edit's click.
        resp.dragged() || resp.clicked() || resp.secondary_clicked()
    }

    fn send(&mut self, grab: &mut Grab, now: f64) {
        let last = grab.sent.map_or(grab.from, |(p, _)| p);
        if (grab.now - last).length() < 1e-9 {
            return;
        }
        self.edits.push(match grab.handle {
            Handle::Target => WorldEdit::MoveTarget {
                x: grab.now.x,
                y: grab.now.y,
            },
            Handle::Obstacle(index) => WorldEdit::MoveObstacle {
                index,
                to: grab.now.to_array(),
            },
        });
        grab.sent = Some((grab.now, now));
    }

    /// The edits made since the last call, in order.
    pub fn take_edits(&mut self) -> Vec<WorldEdit> {
        std::mem::take(&mut self.edits)
    }

    /// Draw the handle under the cursor, the dragged object's place, and with Ctrl held the
    /// hint of what the mouse does.
    pub fn paint(&self, ui: &egui::Ui, view: &ViewGeometry) {
        let painter = ui.painter_at(view.rect);
        let accent = ui_color(palette::EDIT);
        let ring = Stroke::new(2.0, accent);
        if let Some(grab) = self.grab
            && let Some(c) = view.screen(grab.now)
        {
            painter.circle_stroke(c, PICK_PX, ring);
            let text = match grab.handle {
                Handle::Target => format!("target  y {:+.2} mm", grab.now.y),
                Handle::Obstacle(i) => format!(
                    "{}  ({:+.2}, {:+.2}, {:.1}) mm",
                    view.world
                        .obstacles
                        .get(i)
                        .map_or(String::new(), |o| o.label(i)),
                    grab.now.x,
                    grab.now.y,
                    grab.now.z
                ),
            };
            painter.text(
                c + egui::vec2(PICK_PX + 4.0, -PICK_PX),
                egui::Align2::LEFT_BOTTOM,
                text,
                egui::FontId::proportional(13.0),
                ui_color(palette::LABEL),
            );
        } else if let Some(h) = self.hover
            && let Some((_, at)) = view.pick_handle(h)
            && let Some(c) = view.screen(at)
        {
            painter.circle_stroke(c, PICK_PX, ring);
        }
        if ui.input(|i| i.modifiers.command) || self.grab.is_some() {
            // Bottom right, above the depth ruler, on a box of its own: clear of the guidance
            // box (top left) and of the warnings (top right).
            let galley = painter.layout_no_wrap(
                "Ctrl: drag the target or an obstacle to move it · click to place a sphere · \
                 right-click an obstacle to take it away"
                    .into(),
                egui::FontId::proportional(13.0),
                accent,
            );
            let at = view.rect.right_bottom() + egui::vec2(-16.0, -36.0) - galley.size();
            let boxed = Rect::from_min_size(at, galley.size()).expand(4.0);
            painter.rect_filled(boxed, 4.0, ui_color(palette::OVERLAY_BOX));
            painter.galley(at, galley, accent);
        }
    }
}

impl ViewGeometry<'_> {
    /// Where handle `h` is, mm.
    fn pick_handle(&self, h: Handle) -> Option<(Handle, DVec3)> {
        match h {
            Handle::Target => Some((h, self.target)),
            Handle::Obstacle(i) => self
                .world
                .obstacles
                .get(i)
                .and_then(anchor)
                .map(|a| (h, DVec3::from_array(a))),
        }
    }
}

/// Where a dragged handle may go: the target across only (its depth is the insertion's).
fn constrained(handle: Handle, p: DVec3, from: DVec3) -> DVec3 {
    match handle {
        Handle::Target => DVec3::new(p.x, p.y, from.z),
        Handle::Obstacle(_) => p,
    }
}
