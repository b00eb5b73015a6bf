//! Entity paths and timeline names of a needlesteer recording: one place, so the logger, the
//! blueprint, the docs and the tests agree.

/// Timeline of simulated time (a duration timeline, s).
pub const TIMELINE_TIME: &str = "time";
/// Timeline of insertion depth (a sequence timeline in integer micrometres).
pub const TIMELINE_DEPTH: &str = "depth";

/// Root of the 3D scene; carries the view coordinates (x forward/lateral, y up, z right).
pub const WORLD: &str = "world";
/// Prefix of the tissue layer boxes: `world/tissue/<layer>`.
pub const TISSUE: &str = "world/tissue";
/// The target point (with a label).
pub const TARGET: &str = "world/target";
/// Where the target is now, when the tissue moves it (`target.bevel_force`; logged per tick).
pub const TARGET_NOW: &str = "world/target/now";
/// The desired straight path from the entry point to the target.
pub const DESIRED_PATH: &str = "world/desired_path";
/// Prefix of the obstacles (static): `world/obstacles/<name>`, its margin at
/// `world/obstacles/<name>/margin`; the same names under `side/obstacles` and `top/obstacles`.
pub const WORLD_OBSTACLES: &str = "world/obstacles";
/// The plan around the obstacles, logged at every re-plan.
pub const WORLD_PLAN: &str = "world/plan";
/// A teaching attempt's ghost (the controller on the same draws at the trainee's speeds), faint,
/// logged when the attempt is scored.
pub const WORLD_GHOST: &str = "world/ghost";
/// The needle path: a segment per 2 mm of depth or bevel change (with the side view's).
pub const NEEDLE_PATH: &str = "world/needle/path";
/// The needle tip: its pose (translation + frame) and arrows for the bevel side and tangent.
pub const NEEDLE_TIP: &str = "world/needle/tip";
/// The transverse ultrasound imaging plane at the tip depth.
pub const ULTRASOUND: &str = "world/ultrasound";
/// The image tracker's B-mode frame (JPEG), pixels: column right, row away from the probe.
pub const ULTRASOUND_IMAGE: &str = "world/ultrasound/image";
/// The detected needle cross-section on the image, pixels.
pub const ULTRASOUND_DETECTION: &str = "world/ultrasound/image/detection";
/// The true cross-section on the image (teaching), pixels.
pub const ULTRASOUND_TRUTH: &str = "world/ultrasound/image/truth";

/// Exaggeration of the 2D side and top views' lateral axis (y in the side view, x in the top
/// view): the app's and the renderer's default (`RenderOptions::default().exaggeration`).
pub const EXAGGERATION: f32 = 10.0;

/// Root of the 2D side view: depth z across (view x = z mm), deflection y up, exaggerated (view
/// y = −[`EXAGGERATION`]·y mm, the 2D view's y axis points down). Carries the exaggeration as
/// static values: `exaggeration` (10.0) and `scale` (the app's label, "y ×10").
pub const SIDE: &str = "side";
/// The side view's guide lines (static): tissue layer boundaries, the depth ruler's ticks every
/// 20 mm, a 1 mm scale bar.
pub const SIDE_GUIDES: &str = "side/guides";
/// The side view's texts (static): the scale label ("y ×10", as the app's), the ruler's depths,
/// the layer names, the target's y_d and radius.
pub const SIDE_LABELS: &str = "side/labels";
/// The desired path in the side view (static).
pub const SIDE_DESIRED_PATH: &str = "side/desired_path";
/// The plan in the side view, logged at every re-plan.
pub const SIDE_PLAN: &str = "side/plan";
/// A teaching attempt's ghost in the side view.
pub const SIDE_GHOST: &str = "side/ghost";
/// The target and its radius (an ellipse: the radius exaggerated in y only) in the side view.
pub const SIDE_TARGET: &str = "side/target";
/// The needle path in the side view, coloured by bevel mode: a segment per 2 mm of depth or
/// per bevel change.
pub const SIDE_PATH: &str = "side/needle/path";
/// The tracker's measured tip points (depth, measured y) in the side view, with the path.
pub const SIDE_MEASURED: &str = "side/needle/measured";
/// The flips in the side view: one marker per flip, labelled with its number.
pub const SIDE_FLIPS: &str = "side/flips";
/// The final tip with the targeting error as its label (at the end).
pub const SIDE_FINAL: &str = "side/final";

/// Root of the 2D top view: depth z across, lateral x up (view y = −[`EXAGGERATION`]·x).
pub const TOP: &str = "top";
/// The straight line x = 0 (the plane of the desired path) in the top view (static).
pub const TOP_DESIRED_PATH: &str = "top/desired_path";
/// The target in the top view (static).
pub const TOP_TARGET: &str = "top/target";
/// The plan in the top view, logged at every re-plan.
pub const TOP_PLAN: &str = "top/plan";
/// A teaching attempt's ghost in the top view.
pub const TOP_GHOST: &str = "top/ghost";
/// The needle path in the top view, coloured by bevel mode.
pub const TOP_PATH: &str = "top/needle/path";

/// The target band around e = 0: +r (mm) on the error plot, logged every 10 mm of depth and
/// at the end.
pub const PLOT_ERROR_BAND_UPPER: &str = "plots/deflection_error/band/upper";
/// −r of the target band, mm.
pub const PLOT_ERROR_BAND_LOWER: &str = "plots/deflection_error/band/lower";

/// The entities of the side view every run with flips has.
pub const SIDE_ENTITIES: [&str; 9] = [
    SIDE,
    SIDE_GUIDES,
    SIDE_LABELS,
    SIDE_DESIRED_PATH,
    SIDE_TARGET,
    SIDE_PATH,
    SIDE_MEASURED,
    SIDE_FLIPS,
    SIDE_FINAL,
];

/// The true tip's clearance to the nearest obstacle margin, mm (with obstacles; a simulation).
pub const PLOT_CLEARANCE_TIP: &str = "plots/clearance/tip";
/// The least clearance of the path ahead with the bevel kept (`planner.look_ahead`), mm.
pub const PLOT_CLEARANCE_AHEAD: &str = "plots/clearance/ahead";
/// Sliding surface s, mm.
pub const PLOT_SURFACE: &str = "plots/sliding_surface";
/// +s_s, mm.
pub const PLOT_THRESHOLD_UPPER: &str = "plots/switching_threshold/upper";
/// −s_s, mm.
pub const PLOT_THRESHOLD_LOWER: &str = "plots/switching_threshold/lower";
/// True deflection error e = y − y_d, mm.
pub const PLOT_ERROR_TRUE: &str = "plots/deflection_error/truth";
/// Measured deflection error (last accepted tracker reading − y_d), mm.
pub const PLOT_ERROR_MEASURED: &str = "plots/deflection_error/measured";
/// The arrival law's predicted error y − y_d at the target's depth with the bevel kept, mm
/// (in the runs of `controller.law = "arrival"` only, so not in [`PLOTS`]).
pub const PLOT_ARRIVAL_KEPT: &str = "plots/deflection_error/arrival_kept";
/// Tip angle θ, rad.
pub const PLOT_TIP_ANGLE: &str = "plots/tip_angle";
/// Commanded insertion speed, mm/s.
pub const PLOT_SPEED: &str = "plots/insertion_speed";
/// Bevel side, ±1.
pub const PLOT_BEVEL: &str = "plots/bevel";
/// Lateral tip position x, mm.
pub const PLOT_LATERAL: &str = "plots/lateral";
/// Roll of the needle's base (the motor), rad; logged when the shaft twists (`needle.torsion`).
pub const PLOT_ROLL_BASE: &str = "plots/roll/base";
/// Roll of the tip, rad; logged when the shaft twists (`needle.torsion`).
pub const PLOT_ROLL_TIP: &str = "plots/roll/tip";

/// A 3D controller's transverse plane (`controller.kind = "sliding3d"`): e_x = x − x_d, mm.
pub const PLOT_TRANSVERSE_ERROR_X: &str = "plots/transverse/error/x";
/// e_y = y − y_d as the 3D controller estimates it, mm.
pub const PLOT_TRANSVERSE_ERROR_Y: &str = "plots/transverse/error/y";
/// s_x of the sliding vector, mm.
pub const PLOT_TRANSVERSE_SURFACE_X: &str = "plots/transverse/surface/x";
/// s_y of the sliding vector, mm.
pub const PLOT_TRANSVERSE_SURFACE_Y: &str = "plots/transverse/surface/y";
/// The bevel's angle the controller ordered, rad in [0, 2π): 0 bends toward +y, π/2 toward −x.
pub const PLOT_BEVEL_ANGLE: &str = "plots/bevel_angle";

/// Root of the 2D transverse view of a 3D controller: the plane across the needle at the tip's
/// depth, centred on the target's projection, x right and y up (view y = −y), mm.
pub const TRANSVERSE: &str = "transverse";
/// The target's projection and the s_s circle (logged once).
pub const TRANSVERSE_BAND: &str = "transverse/band";
/// The tip's cross-section, at e = (x − x_d, y − y_d), per tick.
pub const TRANSVERSE_TIP: &str = "transverse/tip";
/// The sliding vector s from the centre, per tick.
pub const TRANSVERSE_SURFACE: &str = "transverse/surface";
/// The bending direction the controller ordered, from the tip, per tick.
pub const TRANSVERSE_BENDING: &str = "transverse/bending";

/// Text log of flips, dropouts, warnings and the final metrics.
pub const EVENTS: &str = "events";
/// The scenario's TOML text (static).
pub const SCENARIO: &str = "scenario";
/// The summary metrics of the run (static, markdown).
pub const SUMMARY: &str = "summary";

/// Every time-series entity, in the order of the plots.
pub const PLOTS: [&str; 9] = [
    PLOT_SURFACE,
    PLOT_THRESHOLD_UPPER,
    PLOT_THRESHOLD_LOWER,
    PLOT_ERROR_TRUE,
    PLOT_ERROR_MEASURED,
    PLOT_TIP_ANGLE,
    PLOT_SPEED,
    PLOT_BEVEL,
    PLOT_LATERAL,
];

/// The entity path part for a tissue layer name: lower case ASCII letters, digits and `_`
/// (so `gelatin 15 %` becomes `gelatin_15`), never empty (`layer_<index>` instead).
pub fn layer_part(name: &str, index: usize) -> String {
    let mut out = String::with_capacity(name.len());
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.is_empty() && !out.ends_with('_') {
            out.push('_');
        }
    }
    while out.ends_with('_') {
        out.pop();
    }
    if out.is_empty() {
        format!("layer_{index}")
    } else {
        out
    }
}

/// The entity path of tissue layer `index` named `name`: `world/tissue/<part>`.
pub fn layer_entity(name: &str, index: usize) -> String {
    format!("{TISSUE}/{}", layer_part(name, index))
}

/// Every entity path a recording of `layer_names` holds (tissue layers first).
pub fn all_entities(layer_names: &[String]) -> Vec<String> {
    let mut v: Vec<String> = layer_names
        .iter()
        .enumerate()
        .map(|(i, n)| layer_entity(n, i))
        .collect();
    v.extend(
        [
            WORLD,
            TARGET,
            DESIRED_PATH,
            NEEDLE_PATH,
            NEEDLE_TIP,
            ULTRASOUND,
            EVENTS,
            SCENARIO,
            SUMMARY,
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    v.extend(PLOTS.iter().map(|s| s.to_string()));
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layer_names_become_clean_path_parts() {
        assert_eq!(layer_part("gelatin 15 %", 0), "gelatin_15");
        assert_eq!(layer_part("Pork (biological)", 1), "pork_biological");
        assert_eq!(layer_part("%%", 2), "layer_2");
        assert_eq!(layer_entity("gelatin 20 %", 1), "world/tissue/gelatin_20");
    }
}
