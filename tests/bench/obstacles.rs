//! `bench --obstacles`: the planner and the straight baseline on the same random fields and
//! trials, counted over the fields with a plan, and the same seed giving the same bench.

use needlesteer::bench::obstacles::{FIELD_SIZES, bench_obstacles, field_scenario};
use needlesteer::scenario::{self, violations};

#[test]
fn the_planner_and_the_straight_baseline_run_the_same_fields_and_trials() {
    let mut sc = scenario::load("avoid-obstacles").unwrap().scenario;
    // The node budget decides, not the wall clock (a debug build is slow), so runs repeat.
    sc.planner.time_budget = 60.0;
    sc.planner.max_nodes = 400;
    let run = || bench_obstacles(&sc, 3, 2, 5, false).expect("valid fields");
    let b = run();
    assert_eq!(b.rows.len(), 2 * FIELD_SIZES.len());
    let mut failed = 0;
    for pair in b.rows.chunks(2) {
        let (plan, straight) = (&pair[0], &pair[1]);
        assert!(plan.planner && !straight.planner);
        assert_eq!(plan.obstacles, straight.obstacles);
        assert_eq!(plan.planned_fields, straight.planned_fields);
        assert_eq!(plan.trials, plan.planned_fields * 2);
        assert_eq!(plan.trials, straight.trials);
        for share in [plan.success, plan.margin_entered, straight.success] {
            assert!((0.0..=1.0).contains(&share));
        }
        failed += plan.fields - plan.planned_fields;
    }
    assert_eq!(b.no_plan.values().sum::<usize>(), failed);
    // The same seed: the same fields, plans and trials (the plan times are the wall clock's).
    let again = run();
    for (a, b) in b.rows.iter().zip(&again.rows) {
        assert_eq!(
            (
                a.success,
                a.min_clearance_mm,
                a.target_error_mm,
                a.planned_fields
            ),
            (
                b.success,
                b.min_clearance_mm,
                b.target_error_mm,
                b.planned_fields
            )
        );
    }
    // Every field is a valid scenario with the obstacles asked for.
    for count in FIELD_SIZES {
        let field = field_scenario(&sc, count, 5, 0);
        assert_eq!(field.obstacles.len(), count);
        assert!(violations(&field).is_empty());
    }
}

#[test]
fn with_target_motion_the_planned_trials_run_again_with_each_moving_target() {
    use needlesteer::bench::obstacles::MOTIONS;
    let mut sc = scenario::load("avoid-obstacles").unwrap().scenario;
    sc.planner.time_budget = 60.0;
    let b = bench_obstacles(&sc, 2, 1, 5, true).expect("valid fields");
    assert_eq!(b.rows.len(), (MOTIONS.len() + 1) * FIELD_SIZES.len());
    assert!(b.rows.iter().any(|r| r.motion != "none" && r.trials > 0));
    for size in b.rows.chunks(MOTIONS.len() + 1) {
        let still = &size[0];
        assert_eq!((still.motion, still.planner), ("none", true));
        for (moving, name) in size[2..].iter().zip(&MOTIONS[1..]) {
            // The same fields and draws as the still target, with the target moving.
            assert_eq!((moving.motion, moving.planner), (*name, true));
            assert_eq!(moving.trials, still.trials);
            assert_eq!(moving.planned_fields, still.planned_fields);
            if moving.trials > 0 {
                assert!(
                    moving.target_error_mm != still.target_error_mm,
                    "{moving:?}"
                );
            }
        }
    }
}

#[cfg(feature = "figures")]
#[test]
fn the_field_figure_draws_a_planned_field() {
    let sc = scenario::load("avoid-obstacles").unwrap().scenario;
    let dir = tempfile::tempdir().unwrap();
    let png = needlesteer::bench::figures::field_figure(dir.path(), &sc, 1, 3).expect("drawn");
    let bytes = std::fs::read(&png).unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000,
        "{} bytes",
        bytes.len()
    );
    // A field with no plan says so rather than drawing one.
    let mut blocked = sc.clone();
    blocked.obstacles[0].center = Some([0.0, 0.0, 55.0]);
    blocked.obstacles[0].radius = Some(6.0);
    let e = needlesteer::bench::figures::field_figure(dir.path(), &blocked, 1, 3).unwrap_err();
    assert!(e.to_string().contains("no plan"), "{e}");
}
