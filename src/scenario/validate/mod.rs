//! Range checks for a parsed scenario: each failure names the key, the value and the allowed range.

mod obstacles;

use super::link::{IgtlUrl, LinkSpec};
use super::model::{ControllerKind, RotationSpeed, Scenario, SteeringLaw};
use super::ultrasound::UltrasoundSpec;

/// One problem found in a scenario: the dotted key and what is wrong with it.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Dotted key, e.g. `insertion.speed` or `tissue.layers[1].start`.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

pub(super) struct Checker {
    found: Vec<Violation>,
}

impl Checker {
    pub(super) fn range(
        &mut self,
        key: &str,
        value: f64,
        lo: f64,
        hi: f64,
        lo_open: bool,
        unit: &str,
    ) {
        let ok = value.is_finite() && if lo_open { value > lo } else { value >= lo } && value <= hi;
        if !ok {
            let bracket = if lo_open { "(" } else { "[" };
            self.found.push(Violation {
                key: key.to_string(),
                message: format!("is {value}, allowed range {bracket}{lo}, {hi}] {unit}"),
            });
        }
    }

    pub(super) fn fail(&mut self, key: &str, message: String) {
        self.found.push(Violation {
            key: key.to_string(),
            message,
        });
    }
}

/// Every range violation in `sc` (empty when the scenario is valid).
pub fn violations(sc: &Scenario) -> Vec<Violation> {
    let mut c = Checker { found: Vec::new() };
    check_needle(&mut c, sc);
    check_tissue(&mut c, sc);
    check_insertion(&mut c, sc);
    check_target(&mut c, sc);
    check_controller(&mut c, sc);
    check_ultrasound(&mut c, &sc.ultrasound);
    check_sensing(&mut c, sc);
    check_design(&mut c, sc);
    check_monte_carlo(&mut c, sc);
    check_link(&mut c, &sc.link);
    obstacles::check_obstacles(&mut c, sc);
    obstacles::check_planner(&mut c, sc);
    obstacles::check_motion(&mut c, sc);
    if c.found.is_empty() {
        check_reach(&mut c, sc);
        obstacles::check_obstacle_ends(&mut c, sc);
    }
    c.found
}

/// The target must be reachable: one arc with κ ≤ `needle.curvature` from the entry pose
/// (`scenario::reach`).
fn check_reach(c: &mut Checker, sc: &Scenario) {
    let r = super::reach::reach(sc, sc.needle.curvature);
    if r.reachable() {
        return;
    }
    let key = if sc.target.lateral != 0.0 {
        "target.lateral"
    } else {
        "target.deflection"
    };
    let why = if r.along <= 0.0 {
        "it is not ahead of the entry pose".to_string()
    } else {
        format!(
            "it needs κ = {:.5} 1/mm, more than needle.curvature = {:.5} 1/mm: one arc \
             reaches {:.2} mm off the entry axis at {:.1} mm, the target is {:.2} mm off (short by \
             {:.2} mm)",
            r.needed_curvature,
            r.available_curvature,
            r.reach,
            r.along,
            r.offset,
            -r.margin()
        )
    };
    c.fail(
        key,
        format!(
            "puts the target at (x, y) = ({}, {}) mm, which is not reachable: {why}",
            sc.target.lateral, sc.target.deflection
        ),
    );
}

/// `[needle]`, its `[needle.torsion]` included.
fn check_needle(c: &mut Checker, sc: &Scenario) {
    let n = &sc.needle;
    c.range("needle.curvature", n.curvature, 0.0, 0.1, true, "1/mm");
    c.range(
        "needle.initial_angle",
        n.initial_angle,
        -0.5,
        0.5,
        false,
        "rad",
    );
    if n.initial_bevel != 1 && n.initial_bevel != -1 {
        c.fail(
            "needle.initial_bevel",
            format!("is {}, allowed values 1 or -1", n.initial_bevel),
        );
    }
    if let RotationSpeed::Finite(r) = n.rotation_speed {
        c.range(
            "needle.rotation_speed",
            r,
            0.0,
            1e4,
            true,
            "rad/s (or \"inf\")",
        );
    }
    c.range(
        "needle.pre_insertion",
        n.pre_insertion,
        0.0,
        sc.insertion.depth,
        false,
        "mm (below insertion.depth)",
    );
    c.range("needle.radius", n.radius, 0.0, 5.0, true, "mm");
    c.range(
        "needle.initial_lateral",
        n.initial_lateral,
        -20.0,
        20.0,
        false,
        "mm",
    );
    c.range("needle.initial_yaw", n.initial_yaw, -0.5, 0.5, false, "rad");
    let pi = std::f64::consts::PI;
    c.range("needle.initial_roll", n.initial_roll, -pi, pi, false, "rad");
    let tq = &n.torsion;
    c.range(
        "needle.torsion.friction",
        tq.friction,
        0.0,
        100.0,
        false,
        "N·mm/mm",
    );
    c.range(
        "needle.torsion.free_length",
        tq.free_length,
        0.0,
        1000.0,
        false,
        "mm",
    );
    c.range(
        "needle.torsion.shaft_shear_modulus",
        tq.shaft_shear_modulus,
        1.0,
        1e6,
        false,
        "N/mm²",
    );
    c.range(
        "needle.torsion.outer_diameter",
        tq.outer_diameter,
        0.0,
        10.0,
        true,
        "mm",
    );
    c.range(
        "needle.torsion.inner_diameter",
        tq.inner_diameter,
        0.0,
        10.0,
        false,
        "mm",
    );
    if tq.inner_diameter >= tq.outer_diameter && tq.inner_diameter <= 10.0 {
        c.fail(
            "needle.torsion.inner_diameter",
            format!(
                "is {} mm, it must be below needle.torsion.outer_diameter ({} mm)",
                tq.inner_diameter, tq.outer_diameter
            ),
        );
    }
}

/// `[tissue]` and its layers.
fn check_tissue(c: &mut Checker, sc: &Scenario) {
    let t = &sc.tissue;
    if t.layers.is_empty() {
        c.fail(
            "tissue.layers",
            "is empty, at least one layer is needed".into(),
        );
    }
    for (i, layer) in t.layers.iter().enumerate() {
        let key = format!("tissue.layers[{i}]");
        if i == 0 && layer.start != 0.0 {
            c.fail(
                &format!("{key}.start"),
                format!("is {}, the first layer must start at 0 mm", layer.start),
            );
        }
        if i > 0
            && layer.start.partial_cmp(&t.layers[i - 1].start) != Some(std::cmp::Ordering::Greater)
        {
            c.fail(
                &format!("{key}.start"),
                format!(
                    "is {} mm, layers must start deeper than the previous one ({} mm)",
                    layer.start,
                    t.layers[i - 1].start
                ),
            );
        }
        c.range(
            &format!("{key}.start"),
            layer.start,
            0.0,
            1000.0,
            false,
            "mm",
        );
        c.range(
            &format!("{key}.curvature_scale"),
            layer.curvature_scale,
            0.0,
            20.0,
            false,
            "",
        );
        if layer.name.trim().is_empty() {
            c.fail(&format!("{key}.name"), "is empty".into());
        }
    }
    c.range(
        "tissue.variation_std",
        t.variation_std,
        0.0,
        0.5,
        false,
        "(relative)",
    );
    c.range(
        "tissue.variation_length",
        t.variation_length,
        0.0,
        1000.0,
        true,
        "mm",
    );
    c.range(
        "tissue.variation_step",
        t.variation_step,
        0.1,
        100.0,
        false,
        "mm",
    );
    c.range("tissue.half_extent", t.half_extent, 1.0, 200.0, false, "mm");
    c.range(
        "tissue.speed_exponent",
        t.speed_exponent,
        -2.0,
        2.0,
        false,
        "",
    );
    c.range(
        "tissue.reference_speed",
        t.reference_speed,
        0.0,
        50.0,
        true,
        "mm/s",
    );
    c.range(
        "tissue.shear_modulus",
        t.shear_modulus,
        0.0,
        1e5,
        true,
        "kPa",
    );
    c.range("tissue.poisson_ratio", t.poisson_ratio, 0.0, 0.5, false, "");
}

/// `[insertion]` and its speed schedule.
fn check_insertion(c: &mut Checker, sc: &Scenario) {
    let ins = &sc.insertion;
    c.range("insertion.speed", ins.speed, 0.0, 50.0, true, "mm/s");
    c.range("insertion.depth", ins.depth, 0.0, 1000.0, true, "mm");
    if let Some(mt) = ins.max_time {
        c.range("insertion.max_time", mt, 0.0, 1e5, true, "s");
    }
    for (i, step) in ins.schedule.iter().enumerate() {
        let key = format!("insertion.schedule[{i}]");
        c.range(&format!("{key}.at"), step.at, 0.0, 1e5, false, "s");
        c.range(
            &format!("{key}.speed"),
            step.speed,
            0.0,
            50.0,
            false,
            "mm/s",
        );
        if i > 0
            && step.at.partial_cmp(&ins.schedule[i - 1].at) != Some(std::cmp::Ordering::Greater)
        {
            c.fail(
                &format!("{key}.at"),
                format!("is {} s, schedule times must increase", step.at),
            );
        }
    }
}

/// `[target]`.
fn check_target(c: &mut Checker, sc: &Scenario) {
    c.range(
        "target.deflection",
        sc.target.deflection,
        -50.0,
        50.0,
        false,
        "mm",
    );
    c.range(
        "target.lateral",
        sc.target.lateral,
        -50.0,
        50.0,
        false,
        "mm",
    );
    c.range("target.radius", sc.target.radius, 0.0, 20.0, true, "mm");
    c.range(
        "target.bevel_force",
        sc.target.bevel_force,
        0.0,
        10.0,
        false,
        "N",
    );
}

/// `[controller]`.
fn check_controller(c: &mut Checker, sc: &Scenario) {
    let ctl = &sc.controller;
    let n = &sc.needle;
    c.range("controller.b", ctl.b, 0.0, 1e4, true, "s");
    if let Some(bz) = ctl.b_depth {
        c.range("controller.b_depth", bz, 0.0, 1e5, true, "mm");
    }
    c.range("controller.c", ctl.c, 0.0, 1e4, true, "");
    c.range(
        "controller.switching_threshold",
        ctl.switching_threshold,
        0.0,
        1e4,
        false,
        "mm",
    );
    c.range("controller.holdoff", ctl.holdoff, 0.0, 1e4, false, "s");
    if ctl.law == SteeringLaw::Arrival
        && !matches!(
            ctl.kind,
            ControllerKind::Sliding | ControllerKind::Sliding3d
        )
    {
        c.fail(
            "controller.law",
            "is \"arrival\", which decides the flips of kind \"sliding\" or \"sliding3d\"; \
                 this controller's kind has its own rule (allowed: law = \"paper\")"
                .to_string(),
        );
    }
    c.range(
        "controller.arrival_tolerance",
        ctl.arrival_tolerance,
        0.0,
        100.0,
        false,
        "mm",
    );
    c.range(
        "controller.reorient_threshold",
        ctl.reorient_threshold,
        0.0,
        std::f64::consts::PI,
        true,
        "rad",
    );
    c.range(
        "controller.deflection_threshold",
        ctl.deflection_threshold,
        0.0,
        100.0,
        true,
        "mm",
    );
    c.range(
        "controller.duty_cycle_curvature",
        ctl.duty_cycle_curvature,
        -1.0,
        1.0,
        false,
        "1/mm",
    );
    c.range(
        "controller.duty_cycle_period",
        ctl.duty_cycle_period,
        0.01,
        100.0,
        false,
        "s",
    );
    let spinning_3d = match ctl.kind {
        ControllerKind::Spin3d => Some("spin3d"),
        ControllerKind::Duty3d => Some("duty3d"),
        _ => None,
    };
    if let Some(kind) = spinning_3d
        && n.rotation_speed == RotationSpeed::Instantaneous
    {
        c.fail(
            "needle.rotation_speed",
            format!(
                "is \"inf\", but controller.kind = \"{kind}\" spins the needle at it and needs a finite rad/s"
            ),
        );
    }
    if ctl.kind == ControllerKind::DutyCycle {
        if n.rotation_speed == RotationSpeed::Instantaneous {
            c.fail(
                "needle.rotation_speed",
                "is \"inf\", but controller.kind = \"duty-cycle\" spins the needle and needs a finite rad/s".into(),
            );
        }
        if ctl.duty_cycle_curvature.abs() > n.curvature {
            c.fail(
                "controller.duty_cycle_curvature",
                format!(
                    "is {}, |k_des| must not exceed needle.curvature = {} 1/mm (eq. 23: k_des = k_max (1 − α))",
                    ctl.duty_cycle_curvature, n.curvature
                ),
            );
        }
    }
}

/// `[sensing]`.
fn check_sensing(c: &mut Checker, sc: &Scenario) {
    let s = &sc.sensing;
    c.range("sensing.rate", s.rate, 0.0, 1000.0, true, "Hz");
    c.range("sensing.noise", s.noise, 0.0, 10.0, false, "mm");
    if let Some(nx) = s.noise_x {
        c.range("sensing.noise_x", nx, 0.0, 10.0, false, "mm");
    }
    c.range("sensing.latency", s.latency, 0.0, 5.0, false, "s");
    c.range(
        "sensing.dropout",
        s.dropout,
        0.0,
        0.95,
        false,
        "(probability)",
    );
    c.range(
        "sensing.outlier_rate",
        s.outlier_rate,
        0.0,
        0.5,
        false,
        "(probability)",
    );
    c.range(
        "sensing.outlier_magnitude",
        s.outlier_magnitude,
        0.0,
        100.0,
        false,
        "mm",
    );
    c.range(
        "sensing.outlier_gate",
        s.outlier_gate,
        0.0,
        100.0,
        false,
        "mm (0 = off)",
    );
    c.range("sensing.window", s.window, 0.0, 60.0, true, "s");
    c.range("sensing.behind_tip", s.behind_tip, 0.0, 50.0, false, "mm");
    if let Some(k) = s.shaft_curvature {
        c.range("sensing.shaft_curvature", k, 0.0, 0.1, false, "1/mm");
    }
    if s.behind_tip > 0.0 && s.kind == super::model::SensingKind::Image {
        c.fail(
            "sensing.behind_tip",
            format!(
                "is {} mm, but only the Gaussian tracker (sensing.kind = \"noise\") reads behind the tip; the image tracker has ultrasound.plane_offset",
                s.behind_tip
            ),
        );
    }
    if !(1..=3).contains(&s.degree) {
        c.fail(
            "sensing.degree",
            format!("is {}, allowed range [1, 3]", s.degree),
        );
    }
    if s.window.is_finite() && s.rate.is_finite() && s.window * s.rate < (s.degree + 2) as f64 {
        c.fail(
            "sensing.window",
            format!(
                "holds {:.1} samples at {} Hz, need at least degree + 2 = {}",
                s.window * s.rate,
                s.rate,
                s.degree + 2
            ),
        );
    }
    if s.window * s.rate > 20_000.0 {
        c.fail(
            "sensing.window",
            "holds more than 20000 samples; shorten it".into(),
        );
    }
}

/// `[design]`.
fn check_design(c: &mut Checker, sc: &Scenario) {
    c.range(
        "design.curvature_estimate",
        sc.design.curvature_estimate,
        0.0,
        0.1,
        true,
        "1/mm",
    );
    c.range(
        "design.theta_max",
        sc.design.theta_max,
        0.0,
        std::f64::consts::FRAC_PI_4,
        true,
        "rad",
    );
}

/// `[monte_carlo]`.
fn check_monte_carlo(c: &mut Checker, sc: &Scenario) {
    let mc = &sc.monte_carlo;
    if mc.trials == 0 {
        c.fail(
            "monte_carlo.trials",
            "is 0, allowed range [1, 10000000]".into(),
        );
    }
    c.range(
        "monte_carlo.initial_angle_std",
        mc.initial_angle_std,
        0.0,
        0.2,
        false,
        "rad",
    );
    c.range(
        "monte_carlo.curvature_std",
        mc.curvature_std,
        0.0,
        0.5,
        false,
        "(relative)",
    );
    c.range(
        "monte_carlo.initial_lateral_std",
        mc.initial_lateral_std,
        0.0,
        10.0,
        false,
        "mm",
    );
    c.range(
        "monte_carlo.initial_yaw_std",
        mc.initial_yaw_std,
        0.0,
        0.2,
        false,
        "rad",
    );
    c.range(
        "monte_carlo.initial_roll_std",
        mc.initial_roll_std,
        0.0,
        1.0,
        false,
        "rad",
    );
}

fn check_ultrasound(c: &mut Checker, u: &UltrasoundSpec) {
    c.range("ultrasound.pixel", u.pixel, 0.01, 1.0, false, "mm");
    for (key, v) in [
        ("ultrasound.width", u.width),
        ("ultrasound.height", u.height),
    ] {
        if !(16..=2048).contains(&v) {
            c.fail(key, format!("is {v}, allowed range [16, 2048] px"));
        }
    }
    c.range("ultrasound.standoff", u.standoff, 1.0, 200.0, false, "mm");
    c.range(
        "ultrasound.psf_lateral",
        u.psf_lateral,
        0.01,
        5.0,
        false,
        "mm",
    );
    c.range("ultrasound.psf_axial", u.psf_axial, 0.01, 5.0, false, "mm");
    c.range(
        "ultrasound.attenuation_db_per_mm",
        u.attenuation_db_per_mm,
        0.0,
        5.0,
        false,
        "dB/mm",
    );
    c.range(
        "ultrasound.needle_echo",
        u.needle_echo,
        0.0,
        1000.0,
        false,
        "× tissue",
    );
    c.range(
        "ultrasound.reverberation_spacing",
        u.reverberation_spacing,
        0.05,
        10.0,
        false,
        "mm",
    );
    c.range(
        "ultrasound.reverberation_decay",
        u.reverberation_decay,
        0.0,
        0.95,
        false,
        "(ratio)",
    );
    c.range(
        "ultrasound.dynamic_range_db",
        u.dynamic_range_db,
        10.0,
        120.0,
        false,
        "dB",
    );
    c.range(
        "ultrasound.plane_offset",
        u.plane_offset,
        0.0,
        50.0,
        false,
        "mm",
    );
    c.range(
        "ultrasound.stage_speed",
        u.stage_speed,
        0.0,
        1000.0,
        true,
        "mm/s",
    );
    c.range(
        "ultrasound.detection_threshold",
        u.detection_threshold,
        1.0,
        1000.0,
        false,
        "× median echo",
    );
    c.range(
        "ultrasound.search_radius",
        u.search_radius,
        0.2,
        100.0,
        false,
        "mm",
    );
    c.range("ultrasound.fit_span", u.fit_span, 1.0, 500.0, false, "mm");
    if !(1..=3).contains(&u.fit_degree) {
        c.fail(
            "ultrasound.fit_degree",
            format!("is {}, allowed range [1, 3]", u.fit_degree),
        );
    }
    if !(1..=1000).contains(&u.ransac_iterations) {
        c.fail(
            "ultrasound.ransac_iterations",
            format!("is {}, allowed range [1, 1000]", u.ransac_iterations),
        );
    }
    c.range(
        "ultrasound.ransac_threshold",
        u.ransac_threshold,
        0.01,
        10.0,
        false,
        "mm",
    );
}

fn check_link(c: &mut Checker, l: &LinkSpec) {
    for (key, url) in [
        ("link.tracker", &l.tracker),
        ("link.robot", &l.robot),
        ("link.publish", &l.publish),
    ] {
        if let Some(u) = url
            && let Err(e) = IgtlUrl::parse(u)
        {
            c.fail(key, e);
        }
    }
    let image_device = l.image_device.as_ref();
    for (key, name) in [
        ("link.tip_device", &l.tip_device),
        ("link.target_device", &l.target_device),
        ("link.base_device", &l.base_device),
        ("link.command_device", &l.command_device),
    ]
    .into_iter()
    .chain(image_device.map(|d| ("link.image_device", d)))
    {
        let printable = name.bytes().all(|b| (0x21..=0x7e).contains(&b));
        if name.is_empty() || name.len() > 20 || !printable {
            c.fail(
                key,
                format!("is `{name}`: a device name is 1 to 20 printable ASCII characters"),
            );
        }
    }
    if let Err(e) = rigid_problem(&l.reference_to_insertion) {
        c.fail("link.reference_to_insertion", e);
    }
    c.range("link.stale_after", l.stale_after, 0.0, 10.0, true, "s");
    c.range("link.command_period", l.command_period, 0.0, 1.0, true, "s");
    c.range(
        "link.connect_timeout",
        l.connect_timeout,
        0.0,
        60.0,
        true,
        "s",
    );
    c.range("link.max_speed", l.max_speed, 0.0, 50.0, true, "mm/s");
    c.range(
        "link.tracker_latency",
        l.tracker_latency,
        0.0,
        2.0,
        false,
        "s",
    );
    if l.clock_synced && l.tracker_latency != 0.0 {
        c.fail(
            "link.tracker_latency",
            format!(
                "is {} s with link.clock_synced = true: give one, the known latency or synced clocks to measure it",
                l.tracker_latency
            ),
        );
    }
}

/// Why a row-major 4×4 matrix is not a rigid transform (rotation and translation in mm).
pub fn rigid_problem(m: &[f64; 16]) -> Result<(), String> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err("has a non-finite entry: 16 finite numbers, row-major".into());
    }
    if m[12..16] != [0.0, 0.0, 0.0, 1.0] {
        return Err(format!(
            "last row is {:?}: it must be [0, 0, 0, 1] (a rigid transform)",
            &m[12..16]
        ));
    }
    let r = |i: usize, j: usize| m[4 * i + j];
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| r(k, i) * r(k, j)).sum();
            let want = if i == j { 1.0 } else { 0.0 };
            if (dot - want).abs() > 1e-4 {
                return Err(
                    "the upper-left 3×3 block is not a rotation (columns must be orthonormal within 1e-4)"
                        .into(),
                );
            }
        }
    }
    let det = r(0, 0) * (r(1, 1) * r(2, 2) - r(1, 2) * r(2, 1))
        - r(0, 1) * (r(1, 0) * r(2, 2) - r(1, 2) * r(2, 0))
        + r(0, 2) * (r(1, 0) * r(2, 1) - r(1, 1) * r(2, 0));
    if det < 0.0 {
        return Err(
            "the upper-left 3×3 block is a reflection (determinant −1), not a rotation".into(),
        );
    }
    Ok(())
}
