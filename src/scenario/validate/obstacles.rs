//! Range checks for `[[obstacles]]` and `[planner]`: each failure names the obstacle, the key
//! and what is allowed; an obstacle whose margin holds the entry point or the target is refused.

use super::Checker;
use crate::scenario::{ObstacleKind, ObstacleSpec, Scenario};

/// The point keys of an obstacle table, and which kinds have each.
const POINT_KEYS: [(&str, &[ObstacleKind]); 5] = [
    ("center", &[ObstacleKind::Sphere]),
    ("from", &[ObstacleKind::Capsule]),
    ("to", &[ObstacleKind::Capsule]),
    ("point", &[ObstacleKind::Halfspace]),
    ("normal", &[ObstacleKind::Halfspace]),
];

fn point_key(o: &ObstacleSpec, key: &str) -> Option<[f64; 3]> {
    match key {
        "center" => o.center,
        "from" => o.from,
        "to" => o.to,
        "point" => o.point,
        _ => o.normal,
    }
}

/// What the keys of a kind are, for messages.
fn keys_of(kind: ObstacleKind) -> &'static str {
    match kind {
        ObstacleKind::Sphere => "name, kind, center, radius, margin",
        ObstacleKind::Capsule => "name, kind, from, to, radius, margin",
        ObstacleKind::Halfspace => "name, kind, point, normal, margin",
    }
}

/// `[[obstacles]]`.
pub(super) fn check_obstacles(c: &mut Checker, sc: &Scenario) {
    for (i, o) in sc.obstacles.iter().enumerate() {
        let at = format!("obstacles[{i}]");
        let kind = o.kind.name();
        for (key, kinds) in POINT_KEYS {
            let has = point_key(o, key);
            let wanted = kinds.contains(&o.kind);
            match (has, wanted) {
                (None, true) => c.fail(
                    &format!("{at}.{key}"),
                    format!("is missing: a {kind} needs it ([x, y, z] in mm)"),
                ),
                (Some(_), false) => c.fail(
                    &format!("{at}.{key}"),
                    format!("is not a key of a {kind} (its keys: {})", keys_of(o.kind)),
                ),
                (Some(v), true) => {
                    for (axis, value) in ["x", "y", "z"].iter().zip(v) {
                        c.range(
                            &format!("{at}.{key} ({axis})"),
                            value,
                            -1000.0,
                            1000.0,
                            false,
                            "mm",
                        );
                    }
                }
                (None, false) => {}
            }
        }
        let needs_radius = o.kind != ObstacleKind::Halfspace;
        match (o.radius, needs_radius) {
            (None, true) => c.fail(
                &format!("{at}.radius"),
                format!("is missing: a {kind} needs it (mm, in (0, 500])"),
            ),
            (Some(_), false) => c.fail(
                &format!("{at}.radius"),
                format!("is not a key of a {kind} (its keys: {})", keys_of(o.kind)),
            ),
            (Some(r), true) => c.range(&format!("{at}.radius"), r, 0.0, 500.0, true, "mm"),
            (None, false) => {}
        }
        if let Some(n) = o.normal
            && o.kind == ObstacleKind::Halfspace
            && n.iter().all(|v| *v == 0.0)
        {
            c.fail(
                &format!("{at}.normal"),
                "is zero: it must point into the obstacle".to_string(),
            );
        }
        c.range(&format!("{at}.margin"), o.margin, 0.0, 50.0, false, "mm");
    }
}

/// An obstacle whose margin holds the entry point or the target: no plan can start or end.
pub(super) fn check_obstacle_ends(c: &mut Checker, sc: &Scenario) {
    let (entry, _) = crate::scenario::entry_pose(sc);
    let target = crate::scenario::target_point(sc);
    for (i, o) in sc.obstacles.iter().enumerate() {
        for (what, p) in [("the entry point", entry), ("the target", target)] {
            if let Some(clearance) = o.clearance(p)
                && clearance < 0.0
            {
                c.fail(
                    &format!("obstacles[{i}]"),
                    format!(
                        "{} holds {what} ({:.1}, {:.1}, {:.1}) mm within its margin of {} mm \
                         (clearance {clearance:.2} mm): move it or shrink it",
                        o.label(i),
                        p.x,
                        p.y,
                        p.z,
                        o.margin
                    ),
                );
            }
        }
    }
}

/// `[planner]`.
pub(super) fn check_planner(c: &mut Checker, sc: &Scenario) {
    let p = &sc.planner;
    c.range(
        "planner.curvature_safety",
        p.curvature_safety,
        0.0,
        1.0,
        true,
        "(a fraction of design.curvature_estimate)",
    );
    c.range(
        "planner.max_nodes",
        p.max_nodes as f64,
        1.0,
        1_000_000.0,
        false,
        "nodes",
    );
    c.range(
        "planner.max_samples",
        p.max_samples as f64,
        1.0,
        100_000_000.0,
        false,
        "samples",
    );
    c.range("planner.time_budget", p.time_budget, 0.0, 60.0, true, "s");
    c.range("planner.step", p.step, 0.0, 200.0, true, "mm");
    c.range("planner.goal_bias", p.goal_bias, 0.0, 1.0, false, "");
    c.range("planner.clearance", p.clearance, 0.0, 20.0, false, "mm");
    c.range(
        "planner.rate",
        p.rate,
        0.0,
        1000.0,
        false,
        "Hz (0: never re-plan)",
    );
    c.range("planner.tube", p.tube, 0.0, 50.0, true, "mm");
    c.range("planner.look_ahead", p.look_ahead, 0.0, 50.0, true, "mm");
}

/// `[target.motion]`.
pub(super) fn check_motion(c: &mut Checker, sc: &Scenario) {
    use crate::scenario::MotionKind;
    let m = &sc.target.motion;
    let axes = |c: &mut Checker, key: &str, v: [f64; 3]| {
        for (axis, value) in ["x", "y", "z"].iter().zip(v) {
            c.range(&format!("{key} ({axis})"), value, -50.0, 50.0, false, "mm");
        }
    };
    match m.kind {
        MotionKind::None => {}
        MotionKind::Sine => {
            axes(c, "target.motion.amplitude", m.amplitude);
            c.range("target.motion.period", m.period, 0.0, 600.0, true, "s");
        }
        MotionKind::Step => {
            axes(c, "target.motion.by", m.by);
            c.range(
                "target.motion.at_depth",
                m.at_depth,
                0.0,
                sc.insertion.depth,
                true,
                "mm (up to insertion.depth)",
            );
        }
    }
}
