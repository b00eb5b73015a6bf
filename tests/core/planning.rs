//! The planner around obstacles (`docs/planning.md`): what it finds clears every margin, bends
//! no harder than its bound and is deterministic; where there is no way it says why.

use glam::DVec3;
use needlesteer::planning::{
    self, FieldSpec, NoPlan, Obstacle, Plan, Problem, Shape, obstacles_of, random_field,
};
use needlesteer::scenario::PlannerSpec;

const KAPPA: f64 = 0.0018;

fn sphere(name: &str, center: DVec3, radius: f64) -> Obstacle {
    Obstacle {
        name: name.into(),
        shape: Shape::Sphere { center, radius },
        margin: 0.5,
    }
}

/// The default planner without a wall-clock budget (debug builds are slow; the plans are
/// the same).
fn spec() -> PlannerSpec {
    PlannerSpec {
        time_budget: 60.0,
        ..PlannerSpec::default()
    }
}

fn problem(obstacles: &[Obstacle], target: DVec3, planar: bool) -> Problem<'_> {
    Problem {
        start: DVec3::ZERO,
        tangent: DVec3::Z,
        target,
        obstacles,
        kappa_max: KAPPA,
        planar,
    }
}

/// Checked finely, not with the planner's own bound: continuous in position and tangent, ends
/// at the target, every arc within κ_max, every point 0.01 mm apart outside every margin.
fn assert_valid(plan: &Plan, p: &Problem) {
    let (mut at, mut tangent) = (p.start, p.tangent);
    for arc in &plan.arcs {
        assert!((arc.start - at).length() < 1e-9 && (arc.tangent - tangent).length() < 1e-9);
        assert!(arc.kappa <= p.kappa_max * (1.0 + 1e-12), "κ {}", arc.kappa);
        let n = (arc.length / 0.01).ceil() as usize;
        for i in 0..=n {
            let q = arc.point(arc.length * i as f64 / n as f64);
            for o in p.obstacles {
                assert!(o.clearance(q) >= 0.0, "{q:?} inside {}'s margin", o.name);
            }
            if p.planar {
                assert!(q.x.abs() < 1e-9, "off the plane at {q:?}");
            }
        }
        (at, tangent) = (arc.end(), arc.end_tangent());
    }
    assert!((at - p.target).length() < 1e-9, "ends at {at:?}");
    assert!(plan.clearance >= 0.0);
}

#[test]
fn a_clear_way_is_the_one_direct_arc() {
    let target = DVec3::new(1.0, 2.0, 120.0);
    let planned = planning::plan(&problem(&[], target, false), &spec()).unwrap();
    assert_eq!(planned.plan.arcs.len(), 1);
    assert_eq!(planned.nodes, 0);
    assert_valid(&planned.plan, &problem(&[], target, false));
}

#[test]
fn an_obstacle_on_the_direct_arc_is_planned_around_in_the_plane_and_in_3d() {
    let target = DVec3::new(0.0, 0.0, 120.0);
    let field = [sphere("lesion", DVec3::new(0.0, 0.0, 60.0), 1.0)];
    for planar in [true, false] {
        let p = problem(&field, target, planar);
        let planned = planning::plan(&p, &spec()).expect("a way round");
        assert!(planned.plan.arcs.len() >= 2, "{planar}: {:?}", planned.plan);
        assert_valid(&planned.plan, &p);
        // The same seed, the same plan.
        let again = planning::plan(&p, &spec()).unwrap();
        assert_eq!(again.plan, planned.plan);
    }
}

#[test]
fn where_there_is_no_way_it_says_why() {
    let spec = spec();
    let target = DVec3::new(0.0, 0.0, 120.0);
    // A ball wider than the band any arc of κ_max reaches at its depth (±3.2 mm at 60 mm).
    let wall = [sphere("wall", DVec3::new(0.0, 0.0, 60.0), 20.0)];
    let blocked = planning::plan(&problem(&wall, target, false), &spec);
    assert!(
        matches!(&blocked, Err(NoPlan::NotFound { closing, .. }) if closing == &["wall"]),
        "{blocked:?}"
    );
    // In the plane the lattice search shows it: blocked, not merely not found.
    let flat = planning::plan(&problem(&wall, target, true), &spec);
    assert!(
        matches!(flat, Err(NoPlan::Blocked { poses, .. }) if poses > 0),
        "{flat:?}"
    );
    assert!(flat.unwrap_err().to_string().starts_with("blocked"));
    // In the plane, a way closed by two of three obstacles names those two, the one ahead of
    // the target not at all (the search never gets there; in 3D a way goes round them).
    let closed = [
        sphere("upper", DVec3::new(0.0, 1.6, 50.0), 1.5),
        sphere("lower", DVec3::new(0.0, -1.6, 50.0), 1.5),
        sphere("beyond", DVec3::new(0.0, 6.0, 100.0), 0.5),
    ];
    {
        let answer = planning::plan(&problem(&closed, target, true), &spec);
        let closing = match &answer {
            Err(NoPlan::Blocked { closing, .. } | NoPlan::NotFound { closing, .. }) => closing,
            other => panic!("{other:?}"),
        };
        let mut names = closing.clone();
        names.sort();
        assert_eq!(names, ["lower", "upper"], "{answer:?}");
        assert!(answer.unwrap_err().to_string().contains("\"upper\""));
    }
    // The tree's sample budget bounds a search that grows but never gets through.
    let few = PlannerSpec {
        max_samples: 50,
        ..spec
    };
    let early = planning::plan(&problem(&wall, target, false), &few);
    assert!(
        matches!(early, Err(NoPlan::NotFound { samples, .. }) if samples <= 50),
        "{early:?}"
    );
    let far = DVec3::new(0.0, 30.0, 120.0);
    let out = planning::plan(&problem(&[], far, false), &spec);
    assert!(
        matches!(out, Err(NoPlan::Unreachable { needed, .. }) if needed > KAPPA),
        "{out:?}"
    );
    let on_target = [sphere("node", target, 1.0)];
    let at = planning::plan(&problem(&on_target, target, false), &spec);
    assert!(
        matches!(&at, Err(NoPlan::TargetBlocked { obstacle, .. }) if obstacle == "node"),
        "{at:?}"
    );
    let at_entry = [sphere("skin", DVec3::ZERO, 1.0)];
    let start = planning::plan(&problem(&at_entry, target, false), &spec);
    assert!(
        matches!(start, Err(NoPlan::StartBlocked { .. })),
        "{start:?}"
    );
    let tight = PlannerSpec {
        time_budget: 1e-9,
        ..spec
    };
    let crowded = field(20, 3, false);
    let late = planning::plan(&problem(&crowded, target, false), &tight);
    assert!(
        matches!(late, Err(NoPlan::OutOfTime { .. }) | Ok(_)),
        "{late:?}"
    );
    assert!(blocked.unwrap_err().to_string().contains("blocked"));
}

fn field(count: usize, seed: u64, planar: bool) -> Vec<Obstacle> {
    obstacles_of(&random_field(
        &FieldSpec {
            count,
            entry: DVec3::ZERO,
            target: DVec3::new(0.0, 2.0, 120.0),
            kappa_max: KAPPA,
            margin: 0.5,
            planar,
            from_depth: 15.0,
        },
        seed,
    ))
}

#[test]
fn plans_over_random_fields_clear_every_margin_and_repeat() {
    // A small budget keeps the debug build quick; what is found must be valid and repeat.
    let spec = PlannerSpec {
        max_nodes: 600,
        ..spec()
    };
    let target = DVec3::new(0.0, 2.0, 120.0);
    let mut found = 0;
    for seed in 0..12 {
        let planar = seed % 2 == 0;
        let obstacles = field(1 + seed as usize % 6, seed, planar);
        let p = problem(&obstacles, target, planar);
        match planning::plan(&p, &spec) {
            Ok(planned) => {
                found += 1;
                assert_valid(&planned.plan, &p);
                assert_eq!(planning::plan(&p, &spec).unwrap().plan, planned.plan);
            }
            Err(NoPlan::NotFound { .. }) if !planar => {}
            Err(NoPlan::Blocked { .. }) if planar => {}
            Err(other) => panic!("field {seed}: {other}"),
        }
    }
    assert!(found >= 3, "{found} of 12 fields planned");
}

#[test]
fn after_a_step_of_the_target_the_controller_re_plans_and_lands_on_it() {
    use needlesteer::events::{Event, Trace};
    use needlesteer::plant::TrialDraw;
    use needlesteer::scenario::{self, MotionKind};
    use needlesteer::session::Session;
    let mut sc = scenario::load("avoid-obstacles").unwrap().scenario;
    sc.target.motion.kind = MotionKind::Step;
    sc.target.motion.at_depth = 70.0;
    sc.target.motion.by = [0.0, 1.5, 0.0];
    assert!(scenario::violations(&sc).is_empty());
    let mean_error = |sc: &scenario::Scenario| {
        let trials: Vec<_> = (0..8).map(|i| Session::simulate(sc, 1, i)).collect();
        let mean = trials.iter().map(|m| m.target_error_mm.abs()).sum::<f64>() / 8.0;
        (mean, trials)
    };
    let (replanned, trials) = mean_error(&sc);
    // Where the step takes the target out of the plan's reach from the tip's pose, no plan
    // follows it (a warning says so): most trials re-plan, none enters a margin.
    let moved = trials.iter().filter(|m| m.replans >= 1).count();
    assert!(
        moved >= 6 && trials.iter().all(|m| !m.margin_entered),
        "{moved} of 8 re-planned: {trials:?}"
    );
    // The error is to the moved target: without re-planning it is most of the step.
    let mut fixed = sc.clone();
    fixed.planner.rate = 0.0;
    let (kept, fixed_trials) = mean_error(&fixed);
    assert!(fixed_trials.iter().all(|m| m.replans == 0));
    eprintln!("re-planned {replanned:.3} mm, kept {kept:.3} mm");
    assert!(replanned < 0.6 && kept > 1.0, "{replanned} vs {kept}");
    // The event says when, why and to where (in a trial that re-planned).
    let index = trials.iter().position(|m| m.replans >= 1).unwrap() as u64;
    let mut trace = Trace::default();
    Session::new(&sc, &TrialDraw::draw(&sc, 1, index)).run_to_end(&mut trace);
    let replans: Vec<_> = trace
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Replanned { depth, target, .. } => Some((*depth, *target)),
            _ => None,
        })
        .collect();
    assert!(!replans.is_empty());
    // At the step or, where no plan reaches the new target from there yet, at a later try.
    let (depth, target) = replans[0];
    assert!((70.0..120.0).contains(&depth), "{depth}");
    assert!((target[1] - 1.5).abs() < 1e-12);
}

#[test]
fn without_a_plan_the_run_says_so_and_the_guard_stops_before_the_obstacle() {
    use needlesteer::events::{Alarm, Event, Trace, WarningKind};
    use needlesteer::plant::TrialDraw;
    use needlesteer::session::Session;
    let mut sc = needlesteer::scenario::load("avoid-obstacles")
        .unwrap()
        .scenario;
    // The lesion grown across every way the plan's curvature reaches.
    sc.obstacles[0].center = Some([0.0, 0.0, 55.0]);
    sc.obstacles[0].radius = Some(6.0);
    sc.planner.max_nodes = 200;
    let mut trace = Trace::default();
    let mut session = Session::new(&sc, &TrialDraw::draw(&sc, 1, 0));
    let m = session.run_to_end(&mut trace);
    let warned = trace.events.iter().any(|e| {
        matches!(e, Event::Warning { kind: WarningKind::NoPlan, message, .. }
            if message.contains("steers straight at the target"))
    });
    assert!(warned, "{:?}", trace.events);
    // Steered straight at the target, the path ahead meets the lesion's margin and no re-plan
    // finds a way: the needle stops outside it, with the alarm, and stays stopped.
    let stops: Vec<_> = trace
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Alarm {
                alarm: Alarm::ObstacleAhead,
                depth,
                ..
            } => Some(*depth),
            _ => None,
        })
        .collect();
    assert_eq!(stops.len(), 1, "{:?}", trace.events);
    assert!(
        !m.reached && !m.margin_entered && m.obstacle_stops == 1,
        "{m:?}"
    );
    let clearance = m.min_clearance_mm.unwrap();
    assert!(
        (0.0..sc.planner.look_ahead).contains(&clearance),
        "{clearance}"
    );
    assert_eq!(session.alarm(), Some(Alarm::ObstacleAhead));
    assert!(
        (session.tip_position().z - stops[0]).abs() < 0.5,
        "{stops:?}"
    );
    let hold = session.steering().obstacle_hold().expect("held");
    assert_eq!(hold.obstacle, sc.obstacles[0].name);
}

#[test]
fn a_flip_that_clears_the_way_releases_the_hold() {
    use needlesteer::events::{Alarm, Event, Trace};
    use needlesteer::plant::TrialDraw;
    use needlesteer::session::Session;
    // A vessel below the way, the bevel bending toward it, a long look-ahead and no
    // re-planning: the guard stops the needle; the clinician's flip turns the path ahead away
    // from it and the needle goes on.
    let mut sc = needlesteer::scenario::load("avoid-obstacles")
        .unwrap()
        .scenario;
    sc.obstacles.truncate(1);
    sc.obstacles[0].center = Some([0.0, -4.0, 60.0]);
    sc.obstacles[0].radius = Some(1.5);
    sc.planner.rate = 0.0;
    sc.planner.look_ahead = 40.0;
    assert!(needlesteer::scenario::violations(&sc).is_empty());
    let mut trace = Trace::default();
    let mut session = Session::new(&sc, &TrialDraw::draw(&sc, 1, 0));
    session.set_plan(None);
    let mut stopped_at = None;
    for _ in 0..4000 {
        session.step(0.05, sc.insertion.speed, &mut trace);
        if session.alarm().is_some() {
            stopped_at = Some(session.tip_position());
            break;
        }
        if session.is_finished() {
            break;
        }
    }
    let Some(at) = stopped_at else {
        panic!("no stop: {:?}", session.metrics());
    };
    // Held: time passes, the needle does not advance.
    for _ in 0..20 {
        session.step(0.05, sc.insertion.speed, &mut trace);
    }
    assert!((session.tip_position() - at).length() < 1e-9);
    let hold = session.steering().obstacle_hold().expect("held").clone();
    let ahead = session.steering().ahead().expect("a look-ahead").clone();
    assert!(ahead.clearance < 0.0 && ahead.obstacle == hold.obstacle);
    session.clinician_flip(&mut trace);
    for _ in 0..200 {
        session.step(0.05, sc.insertion.speed, &mut trace);
        if session.alarm().is_none() {
            break;
        }
    }
    assert_eq!(session.alarm(), None, "{:?}", session.steering().ahead());
    assert!(trace.events.iter().any(|e| matches!(
        e,
        Event::AlarmCleared {
            alarm: Alarm::ObstacleAhead,
            ..
        }
    )));
    for _ in 0..40 {
        session.step(0.05, sc.insertion.speed, &mut trace);
    }
    assert!(session.tip_position().z > at.z + 1.0);
}

/// Step `session` at the scenario's speed until the tip is at `depth` mm (or the run ends).
fn insert_to(
    session: &mut needlesteer::session::Session,
    depth: f64,
    speed: f64,
    trace: &mut needlesteer::events::Trace,
) {
    while session.tip_position().z < depth && !session.is_finished() {
        session.step(0.05, speed, trace);
    }
}

#[test]
fn a_teaching_edit_moves_the_true_world_and_the_plan_follows_it() {
    use needlesteer::events::{Event, ReplanReason, Trace};
    use needlesteer::plant::TrialDraw;
    use needlesteer::scenario::{self, WorldEdit};
    use needlesteer::session::Session;
    let sc = scenario::load("avoid-obstacles").unwrap().scenario;
    let mut trace = Trace::default();
    let mut session = Session::new(&sc, &TrialDraw::draw(&sc, 1, 0));
    let first = session.steering().plan().expect("a plan").clone();
    // Before the insertion: a small sphere placed just under the first plan, 75 mm deep,
    // closer to it than the planner keeps.
    let on_plan = first.desired(75.0).expect("the plan reaches 75 mm");
    let add = WorldEdit::AddSphere {
        center: [0.0, on_plan.y - 2.2, 75.0],
        radius: 0.5,
        margin: 0.5,
    };
    let edited = add.applied(&sc).expect("clear of the entry and the target");
    session.on_world_edited(&edited, &add.describe(&sc), &mut trace);
    let plan = session
        .steering()
        .plan()
        .unwrap_or_else(|| panic!("{:?}", session.steering().no_plan()))
        .clone();
    assert_ne!(plan, first);
    let widened = needlesteer::planning::planning_obstacles(&edited);
    let clearance = plan
        .arcs
        .iter()
        .map(|a| a.clearance(&widened, needlesteer::planning::CLEARANCE_SPACING))
        .fold(f64::INFINITY, f64::min);
    assert!(clearance >= 0.0, "{clearance}: {plan:?}");
    // Half way: the target moved 1.5 mm up; the plan ends there and the tip lands on it.
    insert_to(&mut session, 60.0, sc.insertion.speed, &mut trace);
    let shift = WorldEdit::MoveTarget { x: 0.0, y: 1.5 };
    let edited = shift.applied(&edited).expect("reachable");
    session.on_world_edited(&edited, &shift.describe(&sc), &mut trace);
    assert_eq!(session.target_position(), scenario::target_point(&edited));
    let end = session
        .steering()
        .plan()
        .expect("re-planned")
        .end()
        .unwrap();
    assert!((end.y - 1.5).abs() < 1e-6, "{end}");
    insert_to(&mut session, 200.0, sc.insertion.speed, &mut trace);
    let m = session.metrics();
    assert!(m.reached && !m.margin_entered, "{m:?}");
    assert!(m.target_error_mm.abs() < 1.0, "{m:?}");
    let edits = trace
        .events
        .iter()
        .filter(|e| matches!(e, Event::WorldEdited { .. }))
        .count();
    let replans = trace
        .events
        .iter()
        .filter(|e| {
            matches!(
                e,
                Event::Replanned {
                    reason: ReplanReason::WorldEdited,
                    ..
                }
            )
        })
        .count();
    assert_eq!((edits, replans), (2, 2));
    // Every obstacle taken away: no plan, the fixed target.
    let mut bare = edited.clone();
    let mut session = Session::new(&sc, &TrialDraw::draw(&sc, 1, 0));
    for index in (0..edited.obstacles.len()).rev() {
        let cut = WorldEdit::RemoveObstacle { index };
        bare = cut.applied(&bare).unwrap();
        session.on_world_edited(&bare, &cut.describe(&sc), &mut trace);
    }
    assert!(session.steering().plan().is_none() && !session.steering().guards_obstacles());
}

#[test]
fn an_obstacle_moved_onto_the_way_ahead_is_never_entered() {
    use needlesteer::events::Trace;
    use needlesteer::plant::TrialDraw;
    use needlesteer::scenario::{self, WorldEdit, anchor};
    use needlesteer::session::Session;
    // Mid-insertion the clinician drags the lesion to just ahead of the tip: the plan goes
    // around it or the guard holds the needle, and no margin is entered either way.
    let sc = scenario::load("avoid-obstacles").unwrap().scenario;
    for trial in 0..4 {
        let mut trace = Trace::default();
        let mut session = Session::new(&sc, &TrialDraw::draw(&sc, 7, trial));
        insert_to(&mut session, 40.0, sc.insertion.speed, &mut trace);
        let tip = session.tip_position();
        let to = [0.0, tip.y, tip.z + 6.0];
        assert_ne!(anchor(&sc.obstacles[0]), Some(to));
        let drag = WorldEdit::MoveObstacle { index: 0, to };
        let edited = drag
            .applied(&sc)
            .expect("clear of the entry and the target");
        session.on_world_edited(&edited, &drag.describe(&sc), &mut trace);
        for _ in 0..6000 {
            session.step(0.05, sc.insertion.speed, &mut trace);
            if session.is_finished() || session.alarm().is_some() {
                break;
            }
        }
        let m = session.metrics();
        eprintln!(
            "trial {trial}: reached {}, re-plans {}, guard stops {}, least clearance {:?}",
            m.reached, m.replans, m.obstacle_stops, m.min_clearance_mm
        );
        assert!(!m.margin_entered, "trial {trial}: {m:?}");
        assert!(
            m.reached || session.alarm().is_some(),
            "trial {trial}: neither reached nor held: {m:?}"
        );
    }
}
