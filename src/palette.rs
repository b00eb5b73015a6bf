//! The one palette: what each colour means, wherever a clinician looks (the wgpu scene, the
//! app's panels and plots, the Rerun viewer). Colours are linear RGBA with straight alpha; the
//! renderer uses them as they are (or [`Color::srgb`] for a non-sRGB target), egui and Rerun take
//! [`Color::srgb8`]. No UI import: each front end converts with one line.

/// A linear RGBA colour, straight (not premultiplied) alpha.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Color(pub [f32; 4]);

impl Color {
    /// An opaque colour from linear RGB.
    pub const fn rgb(r: f32, g: f32, b: f32) -> Self {
        Self([r, g, b, 1.0])
    }

    /// The same colour with alpha `a`.
    pub const fn with_alpha(self, a: f32) -> Self {
        let [r, g, b, _] = self.0;
        Self([r, g, b, a])
    }

    /// Linear RGBA.
    pub const fn linear(self) -> [f32; 4] {
        self.0
    }

    /// Linear RGB.
    pub const fn rgb3(self) -> [f32; 3] {
        let [r, g, b, _] = self.0;
        [r, g, b]
    }

    /// sRGB-encoded RGB with alpha unchanged, as floats (for a non-sRGB render target).
    pub fn srgb(self) -> [f32; 4] {
        let [r, g, b, a] = self.0;
        [encode(r), encode(g), encode(b), a]
    }

    /// sRGB-encoded 8-bit RGBA, straight alpha (egui's `from_rgba_unmultiplied`, Rerun's
    /// `Rgba32::from_unmultiplied_rgba`).
    pub fn srgb8(self) -> [u8; 4] {
        let q = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
        let [r, g, b, a] = self.srgb();
        [q(r), q(g), q(b), q(a)]
    }
}

/// The sRGB transfer function (linear → encoded), clamped to [0, 1].
pub fn encode(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Bevel mode 1 (bevel toward +y, k > 0): the needle, the bevel glyph, the bevel plot.
pub const MODE1: Color = Color::rgb(1.0, 0.30, 0.05);
/// Bevel mode 2 (bevel toward −y, k < 0).
pub const MODE2: Color = Color::rgb(0.05, 0.35, 1.0);
/// The target (sphere, Rerun target point, the target ±r band).
pub const TARGET: Color = Color::rgb(0.05, 0.85, 0.15);
/// The desired path (y = y_d, or the plan around the obstacles): the target's green, paler, so
/// the line does not read as the target.
pub const DESIRED: Color = Color::rgb(0.45, 0.90, 0.50);
/// An obstacle (a lesion, a vessel, bone): drawn translucent, its margin fainter still.
pub const OBSTACLE: Color = Color::rgb(0.85, 0.22, 0.52);
/// The controller's ghost: its path beside the trainee's, its scores beside theirs.
pub const GHOST: Color = Color([0.80, 0.84, 0.92, 0.55]);
/// What the mouse edits in the 3D view: the grabbed object's ring, its label's accent, the hint.
pub const EDIT: Color = Color::rgb(1.0, 0.64, 0.10);
/// The sliding surface s.
pub const SURFACE: Color = Color::rgb(0.95, 0.72, 0.10);
/// The switching threshold ±s_s.
pub const THRESHOLD: Color = Color::rgb(0.50, 0.50, 0.56);
/// The tip angle θ.
pub const TIP_ANGLE: Color = Color::rgb(0.55, 0.35, 0.95);
/// The lateral deflection x.
pub const OUT_OF_PLANE: Color = Color::rgb(0.80, 0.30, 0.55);
/// The roll of the needle's base (the motor); the tip's roll is drawn in [`TRUTH`].
pub const BASE_ROLL: Color = Color::rgb(0.60, 0.45, 0.25);
/// The insertion speed v.
pub const SPEED: Color = Color::rgb(0.58, 0.58, 0.09);
/// The ultrasound plane and what it measures (the measured error, the tracked tip).
pub const ULTRASOUND: Color = Color::rgb(0.25, 0.95, 1.0);
/// The truth: the needle's true path and the true error.
pub const TRUTH: Color = Color::rgb(0.83, 0.83, 0.83);
/// Inside the safe band, holds, linked.
pub const GOOD: Color = Color::rgb(0.10, 0.64, 0.19);
/// The sliding surface drawn past ±s_s, where a flip is due.
pub const SURFACE_PAST_THRESHOLD: Color = AMBER;
/// Marginal, getting close, a flip in progress or advised.
pub const AMBER: Color = Color::rgb(0.87, 0.46, 0.045);
/// Violated, alarm, act now.
pub const BAD: Color = Color::rgb(0.87, 0.08, 0.06);
/// Edges of the tissue block.
pub const EDGE: Color = Color([0.78, 0.82, 0.88, 0.55]);
/// Crosshair at the target.
pub const CROSSHAIR: Color = Color([0.75, 1.0, 0.75, 0.95]);
/// Text drawn into the 3D scene.
pub const LABEL: Color = Color::rgb(0.95, 0.95, 0.95);

/// Axes of the 3D view's triad (x lateral, y the deflection, z the depth).
pub const AXES: [Color; 3] = [
    Color::rgb(1.0, 0.35, 0.8),
    Color::rgb(0.35, 1.0, 0.35),
    Color::rgb(0.45, 0.65, 1.0),
];
/// The 3D scene's background.
pub const SCENE_BACKGROUND: Color = Color::rgb(0.035, 0.04, 0.05);
/// The app's side and top panels.
pub const PANEL: Color = Color::rgb(0.00913, 0.01033, 0.01298);
/// Behind the 3D view.
pub const VIEW_BACKGROUND: Color = Color::rgb(0.00368, 0.00439, 0.00605);
/// Boxes drawn over the 3D view (guidance readouts, the view's tools).
pub const OVERLAY_BOX: Color = Color([0.00304, 0.00368, 0.00518, 0.84]);
/// Behind an alarm banner.
pub const ALARM_BACKGROUND: Color = Color([0.007, 0.0, 0.0, 0.78]);

/// The colour of a bevel side (`bevel` ≥ 0: mode 1).
pub fn bevel(bevel: f64) -> Color {
    if bevel >= 0.0 { MODE1 } else { MODE2 }
}

/// The tint of tissue layer `index` named `name` (alpha = translucency): gelatin reads as
/// gelatin, stiffer gelatin darker, pork and other tissue as flesh.
pub fn layer_tint(name: &str, index: usize) -> Color {
    let n = name.to_ascii_lowercase();
    if n.contains("pork") || n.contains("bio") || n.contains("muscle") || n.contains("tissue") {
        Color([0.80, 0.38, 0.40, 0.30])
    } else if n.contains("20") || n.contains("stiff") {
        Color([0.86, 0.62, 0.26, 0.28])
    } else {
        const GELATINS: [Color; 4] = [
            Color([0.93, 0.80, 0.45, 0.22]),
            Color([0.55, 0.75, 0.90, 0.25]),
            Color([0.60, 0.85, 0.60, 0.25]),
            Color([0.85, 0.60, 0.85, 0.25]),
        ];
        GELATINS[index % GELATINS.len()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_encoding_matches_the_standard() {
        assert_eq!(Color::rgb(0.0, 1.0, 0.5).srgb8(), [0, 255, 188, 255]);
        assert_eq!(Color::rgb(0.002, 0.2158, 0.0).srgb8()[..2], [7, 128]);
        assert_eq!(MODE1.with_alpha(0.5).srgb8()[3], 128);
    }

    #[test]
    fn the_two_modes_and_the_alarm_colours_are_distinct() {
        let all = [
            MODE1, MODE2, TARGET, SURFACE, GOOD, AMBER, BAD, ULTRASOUND, OBSTACLE,
        ];
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert_ne!(a.srgb8(), b.srgb8());
            }
        }
        assert_eq!(bevel(1.0), MODE1);
        assert_eq!(bevel(-1.0), MODE2);
    }

    /// Every colour a view draws comes from here: no colour literal outside this file (greys
    /// for neutral chrome excepted), only the one conversion per front end.
    #[test]
    fn no_view_defines_its_own_colours() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut stack = vec![root];
        let mut found = Vec::new();
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                if path.extension().is_none_or(|e| e != "rs") || path.ends_with("palette.rs") {
                    continue;
                }
                let text = std::fs::read_to_string(&path).unwrap();
                for (i, line) in text.lines().enumerate() {
                    let literal = [
                        "from_rgb(",
                        "from_rgba_unmultiplied(",
                        "from_rgba_premultiplied(",
                        "from_unmultiplied_rgba(",
                    ]
                    .iter()
                    .any(|f| line.contains(f))
                        && !line.contains("(r, g, b, a)");
                    if literal {
                        found.push(format!("{}:{}: {}", path.display(), i + 1, line.trim()));
                    }
                }
            }
        }
        assert!(
            found.is_empty(),
            "colours outside the palette:\n{}",
            found.join("\n")
        );
    }
}
