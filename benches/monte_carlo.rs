//! Monte Carlo throughput of the closed loop (paper set 1: 20 Hz tracker, noise, polyfit degree 2
//! over 5 s, 120 mm at 2 mm/s). `cargo bench --bench monte_carlo` prints trials per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use needlesteer::montecarlo::run_trials;
use needlesteer::scenario;
use needlesteer::session::Session;

fn bench(c: &mut Criterion) {
    let sc = scenario::load("paper-set1").expect("bundled").scenario;
    let mut group = c.benchmark_group("paper-set1");
    group.throughput(Throughput::Elements(1));
    group.bench_function("one trial (single thread)", |b| {
        let mut i = 0;
        b.iter(|| {
            i += 1;
            Session::simulate(&sc, 1, i)
        })
    });
    let n = 4096;
    group.throughput(Throughput::Elements(n));
    group.sample_size(10);
    group.bench_function("4096 trials (rayon, all cores)", |b| {
        b.iter(|| run_trials(&sc, 1, n, |_| {}))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
