//! The image tracker's costs (`sensing.kind = "image"`, default `[ultrasound]`, 256×256 at
//! 0.1 mm): one whole B-mode frame (what a view shows), one tracker frame (the window it reads,
//! detection and the RANSAC fit), and a paper-set1 trial with the image tracker.
//! `cargo bench --bench image_tracker` prints the times.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use needlesteer::scenario::{self, SensingKind, UltrasoundSpec};
use needlesteer::sensing::image::{ImageTracker, PlaneContent, Window, synthesize};
use needlesteer::session::Session;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn bench(c: &mut Criterion) {
    let p = UltrasoundSpec::default();
    let content = PlaneContent {
        needle: Some([0.2, 0.4]),
        echogenicity: 1.0,
    };
    let mut group = c.benchmark_group("image tracker");
    group.bench_function("whole 256x256 frame", |b| {
        let mut f = 0;
        b.iter(|| {
            f += 1;
            synthesize(&p, 1, f, &content, Window::full(&p))
        })
    });
    group.bench_function("tracker frame (window, detection, fit)", |b| {
        let mut t = ImageTracker::new(p.clone(), Xoshiro256PlusPlus::seed_from_u64(1));
        let mut z = 5.0;
        for _ in 0..300 {
            z += 0.1;
            t.observe_tip(DVec3::new(0.0, 0.0002 * z * z, z));
            t.measure(0.05, 1.0);
        }
        b.iter(|| {
            z += 0.1;
            t.observe_tip(DVec3::new(0.0, 0.0002 * z * z, z));
            t.measure(0.05, 1.0)
        })
    });
    let mut sc = scenario::load("paper-set1").expect("bundled").scenario;
    sc.sensing.kind = SensingKind::Image;
    group.sample_size(10);
    group.bench_function("paper-set1 trial (single thread)", |b| {
        let mut i = 0;
        b.iter(|| {
            i += 1;
            Session::simulate(&sc, 1, i)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
