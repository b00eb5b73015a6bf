//! The image tracker's parts against known truths.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::*;

fn params() -> UltrasoundSpec {
    UltrasoundSpec::default()
}

fn content(needle: Option<[f64; 2]>) -> PlaneContent {
    PlaneContent {
        needle,
        echogenicity: 1.0,
    }
}

#[test]
fn seeded_frames_are_bit_identical_and_a_window_is_a_crop_of_the_whole() {
    let p = params();
    let c = content(Some([0.3, -0.4]));
    let full = synthesize(&p, 7, 3, &c, Window::full(&p));
    assert_eq!(full, synthesize(&p, 7, 3, &c, Window::full(&p)));
    assert_ne!(
        full,
        synthesize(&p, 7, 4, &c, Window::full(&p)),
        "frames differ"
    );
    let w = Window::around(&p, 0.3, 0.2, 2.0).unwrap();
    let part = synthesize(&p, 7, 3, &c, w);
    for r in w.row0..w.row0 + w.height {
        for col in w.col0..w.col0 + w.width {
            assert_eq!(part.at(col, r), full.at(col, r), "pixel ({col}, {r})");
        }
    }
}

#[test]
fn speckle_is_fully_developed() {
    // A Rayleigh envelope: mean/std = √(π/(4−π)) ≈ 1.91; mean ≈ the echogenicity at the probe.
    let p = UltrasoundSpec {
        attenuation_db_per_mm: 0.0,
        ..params()
    };
    let img = synthesize(&p, 1, 0, &content(None), Window::full(&p));
    let n = img.values.len() as f64;
    let mean = img.values.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = img
        .values
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / n;
    assert!((mean - 1.0).abs() < 0.05, "mean {mean}");
    let snr = mean / var.sqrt();
    assert!((snr - 1.91).abs() < 0.15, "speckle SNR {snr}");
}

#[test]
fn detection_is_sub_pixel_at_the_default_snr() {
    let p = params();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (mut sum_sq, mut n) = (0.0, 0);
    for frame in 0..60 {
        let truth = [rng.random_range(-3.0..3.0), rng.random_range(-2.0..2.0)];
        let img = synthesize(&p, 11, frame, &content(Some(truth)), Window::full(&p));
        let d = detect(&p, &img).expect("the needle is in the plane");
        sum_sq += (d.x - truth[0]).powi(2) + (d.y - truth[1]).powi(2);
        n += 1;
        assert!(d.confidence >= p.detection_threshold);
    }
    let rms = (sum_sq / n as f64).sqrt();
    assert!(
        rms < 0.5 * p.pixel,
        "RMS detection error {rms} mm at {} mm pixels",
        p.pixel
    );
}

#[test]
fn no_needle_is_found_past_the_tip() {
    let p = params();
    let found = (0..100)
        .filter(|&f| detect(&p, &synthesize(&p, 3, f, &content(None), Window::full(&p))).is_some())
        .count();
    assert!(
        found <= 2,
        "{found} false detections in 100 frames of tissue only"
    );
}

#[test]
fn the_ransac_fit_survives_30_percent_outliers() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let shape = |z: f64| (0.4 + 0.01 * z - 0.0004 * z * z, 0.05 * z / 30.0);
    let points: Vec<CrossSection> = (0..120)
        .map(|i| {
            let z = 60.0 + 0.25 * i as f64;
            let (y, x) = shape(z);
            let noise = 0.03 * (rng.random::<f64>() - 0.5);
            let outlier = i % 10 < 3;
            let dy = if outlier {
                rng.random_range(-2.0..2.0)
            } else {
                noise
            };
            CrossSection { z, x, y: y + dy }
        })
        .collect();
    let z_tip = 95.0;
    let fitted = fit(&points, z_tip, 2, 40, 0.1, &mut rng).unwrap();
    let (y_true, x_true) = shape(z_tip);
    assert!((fitted.y - y_true).abs() < 0.05, "{} vs {y_true}", fitted.y);
    assert!((fitted.x - x_true).abs() < 0.02);
    assert!(fitted.inliers >= 80 && fitted.inliers <= 90, "{fitted:?}");
    // Least squares over every detection is pulled off by the outliers.
    let plain = fit(&points, z_tip, 2, 0, 0.1, &mut rng).unwrap();
    assert!((plain.y - y_true).abs() > (fitted.y - y_true).abs());
}

#[test]
fn the_fit_drops_its_degree_when_the_detections_span_no_depth() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let points: Vec<CrossSection> = (0..20)
        .map(|i| CrossSection {
            z: 40.0,
            x: 0.0,
            y: 0.5 + 0.001 * (i % 3) as f64,
        })
        .collect();
    let f = fit(&points, 45.0, 2, 20, 0.1, &mut rng).unwrap();
    assert_eq!(f.degree, 0);
    assert!((f.y - 0.501).abs() < 0.002, "{f:?}");
}

#[test]
fn the_tracker_follows_a_curving_needle_from_behind() {
    let p = params();
    let mut t = ImageTracker::new(p.clone(), Xoshiro256PlusPlus::seed_from_u64(2));
    let dt = 0.05;
    let k = 0.0005; // θ ≤ 0.03 rad, as under control: depth and inserted length agree
    let mut errors = Vec::new();
    for i in 0..600 {
        let z = 5.0 + 0.1 * i as f64;
        let y = 0.5 * k * z * z;
        t.observe_tip(glam::DVec3::new(0.0, y, z));
        let out = t.measure(dt, 1.0);
        assert!(
            out.plane_z <= z - p.plane_offset + 0.05,
            "the plane stays behind the tip"
        );
        if let Some(e) = out.estimate
            && z > 30.0
        {
            errors.push(e.y - y);
        }
    }
    assert!(
        errors.len() > 340,
        "{} estimates of 349 frames",
        errors.len()
    );
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    assert!(rms < 0.15, "tip RMS error {rms} mm");
}

#[test]
fn the_view_image_is_the_image_the_detector_read() {
    let mut t = ImageTracker::new(params(), Xoshiro256PlusPlus::seed_from_u64(4));
    for i in 0..100 {
        let z = 5.0 + 0.1 * i as f64;
        t.observe_tip(glam::DVec3::new(0.0, 0.0002 * z * z, z));
        t.measure(0.05, 1.0);
    }
    let frame = t.render_last_frame().expect("a frame");
    let r = frame.record;
    assert!(
        r.searched.width < frame.image.window.width,
        "the detector read a window"
    );
    let p = params();
    let read = synthesize(&p, t.speckle_seed, r.index, &r.content, r.searched);
    assert_eq!(frame.image.crop(r.searched), read);
    assert_eq!(detect(&p, &read), r.detection);
    assert_eq!(frame.gray.len(), (p.width * p.height) as usize);
}

#[test]
fn off_the_plane_the_fit_carries_x_to_the_tip_as_it_does_y() {
    // A needle curving out of the plane (toward +x) and in it: the detection's x is where the
    // shaft crosses the plane behind the tip; the shape fit's x is at the tip.
    let p = params();
    let mut t = ImageTracker::new(p.clone(), Xoshiro256PlusPlus::seed_from_u64(3));
    let (kx, ky) = (0.0004, 0.0003);
    let (mut fit_sq, mut plane_sq, mut n) = (0.0, 0.0, 0);
    for i in 0..600 {
        let z = 5.0 + 0.1 * i as f64;
        let (x, y) = (0.5 * kx * z * z, 0.5 * ky * z * z);
        t.observe_tip(glam::DVec3::new(x, y, z));
        let out = t.measure(0.05, 1.0);
        if let (Some(e), Some(d)) = (out.estimate, out.detection)
            && z > 30.0
        {
            fit_sq += (e.x - x).powi(2);
            plane_sq += (d.x - x).powi(2);
            n += 1;
        }
    }
    assert!(n > 340, "{n} estimates");
    let (fit, plane) = ((fit_sq / n as f64).sqrt(), (plane_sq / n as f64).sqrt());
    assert!(fit < 0.15, "x at the tip: RMS {fit} mm");
    assert!(
        plane > 2.0 * fit,
        "x at the plane: RMS {plane} mm against {fit}"
    );
}
