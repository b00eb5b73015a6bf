//! Monte Carlo throughput of the closed loop (paper set 1: 20 Hz tracker, noise, polyfit degree 2
//! over 5 s, 120 mm at 2 mm/s). `cargo bench --bench monte_carlo` prints trials per second: one
//! trial on the scalar path, 128 trials in lock-step lanes on one thread, and the whole Monte
//! Carlo (lanes, rayon, all cores). The goal is 90,000 trials/s on two cores (docs/bench.md).
//! Then the 3D law's scenario `steer-3d`: one trial, and the whole Monte Carlo; then set 1 under
//! the arrival law (one trial, and the whole Monte Carlo in its lanes); then `obstacle-field` (obstacles, a breathing target, re-planning).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use needlesteer::montecarlo::simulate_trials;
use needlesteer::scenario;
use needlesteer::session::{Session, lanes};

fn bench(c: &mut Criterion) {
    let sc = scenario::load("paper-set1").expect("bundled").scenario;
    let mut group = c.benchmark_group("paper-set1");
    group.throughput(Throughput::Elements(1));
    group.bench_function("one trial, scalar path (single thread)", |b| {
        let mut i = 0;
        b.iter(|| {
            i += 1;
            Session::simulate(&sc, 1, i)
        })
    });
    group.throughput(Throughput::Elements(128));
    group.bench_function("128 trials in lanes (single thread)", |b| {
        let mut i = 0;
        b.iter(|| {
            i += 128;
            lanes::simulate_range(&sc, 1, i..i + 128)
        })
    });
    let n = 4096;
    group.throughput(Throughput::Elements(n));
    group.sample_size(10);
    group.bench_function("4096 trials (lanes, rayon, all cores)", |b| {
        b.iter(|| simulate_trials(&sc, 1, n, |_| {}))
    });
    group.finish();

    // The 3D law (x_d = 3, y_d = 2 mm) on its own tight loop; the goal is 20,000 trials/s on
    // two cores (docs/steering3d.md).
    one_and_many(
        c,
        "steer-3d",
        &scenario::load("steer-3d").expect("bundled").scenario,
        2048,
    );
    // The arrival law (docs/arrival.md) on set 1: its tip filter at every reading, in lanes of
    // its own (one trial alone: the scalar tight loop); the goal is 20,000 trials/s on two
    // cores.
    let mut sc = scenario::load("paper-set1").expect("bundled").scenario;
    sc.controller.law = scenario::SteeringLaw::Arrival;
    one_and_many(c, "paper-set1 arrival law", &sc, 2048);
    // Among obstacles, a breathing target: the target's fit every second, the guard's
    // look-ahead at every reading and a re-plan about every 5 s; the goal is 500 trials/s on
    // two cores (docs/planning.md).
    let sc = scenario::load("obstacle-field").expect("bundled").scenario;
    one_and_many(c, "obstacle-field", &sc, 256);
}

/// One trial on one thread, and `n` trials on all cores, of `sc`, as the group `name`.
fn one_and_many(c: &mut Criterion, name: &str, sc: &scenario::Scenario, n: u64) {
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(1));
    group.bench_function("one trial (single thread)", |b| {
        let mut i = 0;
        b.iter(|| {
            i += 1;
            Session::simulate(sc, 1, i)
        })
    });
    group.throughput(Throughput::Elements(n));
    group.sample_size(10);
    group.bench_function(format!("{n} trials (rayon, all cores)"), |b| {
        b.iter(|| simulate_trials(sc, 1, n, |_| {}))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
