//! The panels around the viewport: top bar, side controls (with the design assistant), bottom
//! plots, the guidance overlay on the viewport and the help overlay.

pub mod guidance;
pub mod help;
pub mod plots;
pub mod rig;
pub mod side;
pub mod top;

use eframe::egui::Color32;

use super::design_check::Status;

/// Green for "inside the safe band / holds".
pub const GOOD: Color32 = Color32::from_rgb(90, 210, 120);
/// Amber for "marginal / getting close".
pub const AMBER: Color32 = Color32::from_rgb(240, 180, 60);
/// Red for "violated / act now".
pub const BAD: Color32 = Color32::from_rgb(240, 80, 70);
/// Colour of bevel mode 1 (k > 0).
pub const MODE1: Color32 = Color32::from_rgb(90, 170, 255);
/// Colour of bevel mode 2 (k < 0).
pub const MODE2: Color32 = Color32::from_rgb(255, 150, 60);

/// The colour of a check status.
pub fn status_color(s: Status) -> Color32 {
    match s {
        Status::Ok => GOOD,
        Status::Marginal => AMBER,
        Status::Violated => BAD,
    }
}
