//! The tracker's latency over the link (docs/link.md, "Latency"): measured from the timestamps
//! when the clocks are synced (the rig stamps each frame with its capture instant on the same
//! machine's clock and sends it after `--latency`), given as `link.tracker_latency`, refused
//! when both are given.

use std::time::{Duration, Instant};

use super::support::{linked_to, rig_on_a_free_port, short_scenario};
use needlesteer::events::Trace;
use needlesteer::link::LinkedRun;
use needlesteer::link::rig::RigOptions;
use needlesteer::scenario::violations;
use needlesteer::steering::Resume;

#[test]
fn with_synced_clocks_the_rigs_latency_is_measured_and_compensated() {
    let mut sc = short_scenario();
    sc.sensing.latency = 0.1;
    let rig = rig_on_a_free_port(&sc, RigOptions::default());
    let mut linked = linked_to(sc, rig.addr());
    linked.link.clock_synced = true;
    let mut run = LinkedRun::new(&linked, Resume::AfterFresh).expect("linked");
    run.wait_connected().expect("connected");
    let mut trace = Trace::default();
    let end = Instant::now() + Duration::from_secs(4);
    while Instant::now() < end && run.stats().latency_measured_s.is_none() {
        run.pump(5.0, Duration::from_millis(20), &mut trace);
    }
    let stats = run.stats().clone();
    drop(run);
    let _ = rig.stop();
    let measured = stats.latency_measured_s.expect("measured after 20 samples");
    // The rig sends each frame 100 ms after its capture, on a 1 ms plant step (more when a
    // busy machine delays its thread).
    assert!(
        (0.099..0.15).contains(&measured),
        "measured {measured} s, problem {:?}",
        stats.latency_problem
    );
    assert_eq!(stats.latency_compensated_s, measured);
    assert!(stats.latency_problem.is_none());
}

#[test]
fn a_known_latency_is_compensated_and_both_at_once_are_refused() {
    let mut sc = short_scenario();
    sc.link.tracker_latency = 0.15;
    assert!(violations(&sc).is_empty());
    // Nothing listens there: the run's controller side is built all the same.
    let run = LinkedRun::new(
        &linked_to(sc.clone(), ([127, 0, 0, 1], 9).into()),
        Resume::AfterFresh,
    )
    .expect("linked");
    assert_eq!(run.steering().latency_compensation(), 0.15);
    assert_eq!(run.stats().latency_compensated_s, 0.15);
    drop(run);
    sc.link.clock_synced = true;
    let v = violations(&sc);
    assert!(
        v.iter()
            .any(|v| v.key == "link.tracker_latency" && v.message.contains("give one")),
        "{v:?}"
    );
    sc.link.clock_synced = false;
    sc.link.tracker_latency = 2.5;
    let v = violations(&sc);
    assert!(
        v.iter()
            .any(|v| v.key == "link.tracker_latency" && v.message.contains("[0, 2]")),
        "{v:?}"
    );
}
