//! The panels around the viewport: top bar, side controls (with the design assistant), bottom
//! plots, the guidance overlay on the viewport and the help overlay.

pub mod guidance;
pub mod help;
pub mod plots;
pub mod rig;
pub mod side;
pub mod top;

use eframe::egui::Color32;

use crate::palette;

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
