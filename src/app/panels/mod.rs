//! The panels around the viewport: top bar, side controls (with the design assistant), bottom
//! plots, the guidance overlay on the viewport and the help overlay.

pub mod guidance;
pub mod help;
pub mod plots;
pub mod rerun_controls;
pub mod rig;
pub mod side;
pub mod top;
pub mod trainee;
pub mod transverse;
pub mod ultrasound;

use eframe::egui::{self, Color32};

use crate::app::model::AppModel;
use crate::palette;

/// What the app's shell knows about the frame, for the panels that show it.
#[derive(Debug, Clone, Copy)]
pub struct FrameInfo<'a> {
    /// The previous frame's work time, ms.
    pub work_ms: f64,
    /// The gamepad's status line.
    pub gamepad: &'a str,
}

/// A panel: it owns its state and draws itself each frame, acting on the model (egui's demo
/// app has the same small `View` trait). The shell only places panels; no panel reads another's
/// state.
pub trait View {
    /// Build the panel in `ui` for this frame.
    fn ui(&mut self, ui: &mut egui::Ui, model: &mut AppModel, frame: &FrameInfo<'_>);
}

use super::design_check::Status;

/// A palette colour as egui's colour (the app draws in the palette's colours only).
pub fn ui_color(c: palette::Color) -> Color32 {
    let [r, g, b, a] = c.srgb8();
    Color32::from_rgba_unmultiplied(r, g, b, a)
}

/// "Inside the safe band / holds / linked" ([`palette::GOOD`]).
pub fn good() -> Color32 {
    ui_color(palette::GOOD)
}

/// "Marginal / getting close / flip" ([`palette::AMBER`]).
pub fn amber() -> Color32 {
    ui_color(palette::AMBER)
}

/// "Violated / act now" ([`palette::BAD`]).
pub fn bad() -> Color32 {
    ui_color(palette::BAD)
}

/// Bevel mode 1, k > 0 ([`palette::MODE1`]).
pub fn mode1() -> Color32 {
    ui_color(palette::MODE1)
}

/// Bevel mode 2, k < 0 ([`palette::MODE2`]).
pub fn mode2() -> Color32 {
    ui_color(palette::MODE2)
}

/// The colour of a check status.
pub fn status_color(s: Status) -> Color32 {
    match s {
        Status::Ok => good(),
        Status::Marginal => amber(),
        Status::Violated => bad(),
    }
}
