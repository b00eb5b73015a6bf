//! Planning around obstacles (`docs/planning.md`): the obstacles' geometry, constant-curvature
//! arcs in closed form, the plan they make, the planner that finds one and the thread that
//! answers re-plans off the control loop. Core: no UI import.

mod arc;
mod field;
mod lattice;
mod look_ahead;
mod no_plan;
mod plan;
mod problem;
mod refusal;
mod request;
mod rrt;
mod shape;

pub use arc::{Arc, CLEARANCE_TOLERANCE};
pub use field::{FieldSpec, random_field};
pub use lattice::{HEADING_CELL, LATERAL_CELL, SLICE};
pub use look_ahead::{Ahead, AheadSamples, look_ahead, look_ahead_with};
pub use plan::{CLEARANCE_SPACING, Desired, Plan};
pub use problem::{Problem, reaches};
pub use refusal::RefusalKeys;
pub use request::{PlanAnswer, PlanRequest, PlanWorker};
pub use rrt::{NoPlan, Planned, plan};
pub use shape::{Obstacle, Shape, fingerprint, nearest, obstacles_of, plane_in_box};

use crate::scenario::Scenario;

/// The curvature a plan for `sc` may use, 1/mm: the design's estimate (what the needle is
/// sure to reach) times the planner's safety factor.
pub fn kappa_max(sc: &Scenario) -> f64 {
    sc.design.curvature_estimate * sc.planner.curvature_safety
}

/// `sc`'s obstacles as the planner keeps clear of them: each margin widened by
/// `planner.clearance` for the following error.
pub fn planning_obstacles(sc: &Scenario) -> Vec<Obstacle> {
    let mut obstacles = obstacles_of(&sc.obstacles);
    for o in &mut obstacles {
        o.margin += sc.planner.clearance;
    }
    obstacles
}

/// The arc the needle runs before the controller may roll it: from the entry pose, bending
/// toward the initial bevel with the needle's nominal curvature, through the pre-insertion and
/// the controller's hold-off at the insertion speed.
pub fn committed_arc(sc: &Scenario) -> Arc {
    let (start, tangent) = crate::scenario::entry_pose(sc);
    let up = (glam::DVec3::Y - tangent * tangent.y).normalize();
    let side = if sc.needle.initial_bevel >= 0 {
        1.0
    } else {
        -1.0
    };
    Arc {
        start,
        tangent,
        normal: up * side,
        kappa: sc.needle.curvature,
        length: sc.needle.pre_insertion + sc.controller.holdoff * sc.insertion.speed,
    }
}

/// Plan `sc` around its obstacles, each margin widened by `planner.clearance` for the
/// following error: the committed arc ([`committed_arc`]), then arcs within the curvature
/// bound from its end to the target.
pub fn plan_scenario(sc: &Scenario) -> Result<Planned, NoPlan> {
    let obstacles = planning_obstacles(sc);
    let target = crate::scenario::target_point(sc);
    let first = committed_arc(sc);
    let first = match first.length_at_depth(target.z) {
        Some(s) => first.cut(s),
        None => first,
    };
    if !first.clears(&obstacles, CLEARANCE_SPACING) {
        let (_, i) = obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| {
                (
                    first.clearance(std::slice::from_ref(o), CLEARANCE_SPACING),
                    i,
                )
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("an obstacle is in the way");
        let o = std::slice::from_ref(&obstacles[i]);
        let steps = (first.length / CLEARANCE_SPACING).ceil().max(1.0) as usize;
        let enters_at = (0..=steps)
            .map(|k| (k as f64 * CLEARANCE_SPACING).min(first.length))
            .find(|&s| o[0].clearance(first.point(s)) < 0.0)
            .unwrap_or(first.length);
        return Err(NoPlan::CommittedBlocked {
            obstacle: obstacles[i].name.clone(),
            length: first.length,
            enters_at,
        });
    }
    let mut planned = plan(
        &Problem {
            start: first.end(),
            tangent: first.end_tangent(),
            target,
            obstacles: &obstacles,
            kappa_max: kappa_max(sc),
            planar: !sc.controller.kind_is_3d(),
        },
        &sc.planner,
    )?;
    let mut arcs = vec![first];
    arcs.append(&mut planned.plan.arcs);
    planned.plan = Plan::new(arcs, planned.plan.kappa_max, &obstacles).committed(1);
    Ok(planned)
}
