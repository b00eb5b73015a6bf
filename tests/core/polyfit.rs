//! The paper's derivative filter against a from-scratch least-squares fit, with noise, and its
//! noise gain against theory.

use needlesteer::sensing::TimePolyfit;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Ordinary least squares of degree `d` on (t, y), solved by Gaussian elimination on the normal
/// equations in centred time; returns (value, slope) at `t_eval`.
#[allow(clippy::needless_range_loop)] // textbook index form on purpose: independent of the code under test
fn naive_fit(ts: &[f64], ys: &[f64], d: usize, t_eval: f64) -> (f64, f64) {
    let n = d + 1;
    let mut a = vec![vec![0.0; n + 1]; n];
    for (&t, &y) in ts.iter().zip(ys) {
        let x = t - t_eval;
        for i in 0..n {
            for j in 0..n {
                a[i][j] += x.powi((i + j) as i32);
            }
            a[i][n] += x.powi(i as i32) * y;
        }
    }
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))
            .unwrap();
        a.swap(col, piv);
        for row in 0..n {
            if row != col {
                let f = a[row][col] / a[col][col];
                for k in col..=n {
                    a[row][k] -= f * a[col][k];
                }
            }
        }
    }
    (a[0][n] / a[0][0], a[1][n] / a[1][1])
}

#[test]
fn noisy_polynomial_matches_from_scratch_least_squares() {
    let (period, window) = (0.05, 100);
    let truth = |t: f64| 0.2 + 0.03 * t - 0.004 * t * t + 1e-5 * t * t * t;
    let noise = Normal::new(0.0, 0.05).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for degree in 1..=3 {
        let mut fit = TimePolyfit::new(degree, window, period);
        let (mut ts, mut ys) = (Vec::new(), Vec::new());
        for i in 0..700 {
            let t = i as f64 * period;
            // Every 13th sample missing.
            let y = (i % 13 != 5).then(|| truth(t) + noise.sample(&mut rng));
            let got = fit.push(y);
            ts.push(t);
            ys.push(y);
            if i >= 150 && i % 37 == 0 {
                let lo = ts.len() - window;
                let (wt, wy): (Vec<f64>, Vec<f64>) = ts[lo..]
                    .iter()
                    .zip(&ys[lo..])
                    .filter_map(|(t, y)| y.map(|y| (*t, y)))
                    .unzip();
                let (v, s) = naive_fit(&wt, &wy, degree, t);
                let got = got.expect("fit");
                // Cubic normal equations are less well conditioned (u⁶ moments): looser bound.
                let tol = if degree == 3 { 1e-7 } else { 1e-9 };
                assert!(
                    (got.value - v).abs() < tol * v.abs().max(1.0),
                    "degree {degree} i {i}: {} vs {v}",
                    got.value
                );
                assert!(
                    (got.slope - s).abs() < 10.0 * tol * s.abs().max(1.0),
                    "degree {degree} i {i}: {} vs {s}",
                    got.slope
                );
            }
        }
    }
}

#[test]
fn slope_noise_matches_least_squares_theory() {
    // For white noise σ the slope of a degree-2 fit over N samples spaced h has variance
    // σ²·(H⁻¹)₁₁ with H the Gram matrix of (1, t, t²) — computed here by brute force.
    let (period, n, sigma) = (0.05, 100, 0.05);
    let noise = Normal::new(0.0, sigma).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mut fit = TimePolyfit::new(2, n, period);
    let mut slopes = Vec::new();
    for i in 0..60_000 {
        let v = fit.push(Some(noise.sample(&mut rng)));
        if i > n && i % 5 == 0 {
            slopes.push(v.unwrap().slope);
        }
    }
    let mean = slopes.iter().sum::<f64>() / slopes.len() as f64;
    let std = (slopes.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / slopes.len() as f64).sqrt();
    // Theory: impulse response of the slope estimator.
    let mut impulse = TimePolyfit::new(2, n, period);
    let mut taps = Vec::new();
    for k in 0..n {
        let mut f = impulse.clone();
        for j in 0..n {
            f.push(Some(if j == k { 1.0 } else { 0.0 }));
        }
        taps.push(f.current().unwrap().slope);
    }
    impulse.push(Some(0.0));
    let theory = sigma * taps.iter().map(|a| a * a).sum::<f64>().sqrt();
    assert!(mean.abs() < 0.1 * theory, "bias {mean}");
    assert!(
        (std / theory - 1.0).abs() < 0.1,
        "std {std} vs theory {theory}"
    );
}
