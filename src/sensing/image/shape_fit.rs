//! The needle's shape from its detected cross-sections (Waine et al., ICRA 2015): RANSAC
//! polynomial fits of x(z) and y(z) over the detections along the insertion, extrapolated to
//! the tip depth. Least squares by SVD (nalgebra), in a centred, scaled depth so the fit stays
//! well conditioned; the degree drops when the detections span too little depth to carry it.

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// One detected cross-section at the plane's depth.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrossSection {
    /// Plane depth, mm.
    pub z: f64,
    /// Lateral position, mm.
    pub x: f64,
    /// Deflection, mm.
    pub y: f64,
}

/// The fit evaluated at the tip.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShapeEstimate {
    /// x at the tip depth, mm.
    pub x: f64,
    /// y at the tip depth, mm.
    pub y: f64,
    /// dy/dz at the tip depth.
    pub slope: f64,
    /// Detections the fit kept (RANSAC inliers).
    pub inliers: usize,
    /// Detections offered.
    pub total: usize,
    /// Degree used.
    pub degree: usize,
}

/// The degree a depth span supports: 0 below 0.5 mm, 1 below 4 mm, else `wanted`.
fn usable_degree(span: f64, wanted: usize, points: usize) -> usize {
    let by_span = if span < 0.5 {
        0
    } else if span < 4.0 {
        1
    } else {
        wanted
    };
    by_span.min(wanted).min(points.saturating_sub(1))
}

/// Least-squares polynomial coefficients (in u = (z − z0)/scale) of `values` at `us`.
fn lsq(us: &[f64], values: &[f64], degree: usize) -> Option<DVector<f64>> {
    let a = DMatrix::from_fn(us.len(), degree + 1, |i, j| us[i].powi(j as i32));
    let b = DVector::from_column_slice(values);
    a.svd(true, true).solve(&b, 1e-12).ok()
}

fn eval(coef: &DVector<f64>, u: f64) -> f64 {
    coef.iter().rev().fold(0.0, |acc, c| acc * u + c)
}

fn eval_slope(coef: &DVector<f64>, u: f64) -> f64 {
    coef.iter()
        .enumerate()
        .skip(1)
        .map(|(j, c)| j as f64 * c * u.powi(j as i32 - 1))
        .sum()
}

/// The coefficients (in u, lowest first, up to degree 3) of the polynomial of degree
/// `s.len() − 1` through the sample points `s` of `values`, by Newton's divided differences.
fn through(us: &[f64], values: &[f64], s: &[usize]) -> [f64; 4] {
    let k = s.len();
    let mut d = [0.0; 4];
    for (j, &i) in s.iter().enumerate() {
        d[j] = values[i];
    }
    for level in 1..k {
        for j in (level..k).rev() {
            d[j] = (d[j] - d[j - 1]) / (us[s[j]] - us[s[j - level]]);
        }
    }
    // Newton form → monomial coefficients.
    let mut c = [0.0; 4];
    for j in (0..k).rev() {
        // c ← c·(u − u_j) + d_j
        let uj = us[s[j]];
        let mut next = [0.0; 4];
        for m in 0..k {
            if m + 1 < 4 {
                next[m + 1] += c[m];
            }
            next[m] -= uj * c[m];
        }
        next[0] += d[j];
        c = next;
    }
    c
}

fn horner(c: &[f64; 4], u: f64) -> f64 {
    ((c[3] * u + c[2]) * u + c[1]) * u + c[0]
}

/// Fit `points` and evaluate at depth `z_tip`: RANSAC over minimal samples (inliers within
/// `threshold` mm in the x–y plane), then least squares on the best consensus. `None` without
/// points.
pub fn fit(
    points: &[CrossSection],
    z_tip: f64,
    degree: usize,
    iterations: u32,
    threshold: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> Option<ShapeEstimate> {
    if points.is_empty() {
        return None;
    }
    let (lo, hi) = points
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(p.z), h.max(p.z)));
    let degree = usable_degree(hi - lo, degree, points.len());
    let scale = (hi - lo).max(1.0);
    let us: Vec<f64> = points.iter().map(|p| (p.z - z_tip) / scale).collect();
    let xs: Vec<f64> = points.iter().map(|p| p.x).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.y).collect();
    let n = points.len();
    let mut best: Vec<usize> = (0..n).collect();
    if n > degree + 1 {
        let mut best_count = 0;
        let mut best_sample: Option<[usize; 4]> = None;
        let mut sample = [0usize; 4];
        let k = degree + 1;
        for _ in 0..iterations {
            let mut got = 0;
            while got < k {
                let i = rng.random_range(0..n);
                if !sample[..got].contains(&i) {
                    sample[got] = i;
                    got += 1;
                }
            }
            let s = &sample[..k];
            if (0..k).any(|a| (a + 1..k).any(|b| (us[s[a]] - us[s[b]]).abs() < 1e-9)) {
                continue;
            }
            let (cx, cy) = (through(&us, &xs, s), through(&us, &ys, s));
            let inlier = |i: usize| {
                let (dx, dy) = (xs[i] - horner(&cx, us[i]), ys[i] - horner(&cy, us[i]));
                dx * dx + dy * dy <= threshold * threshold
            };
            let count = (0..n).filter(|&i| inlier(i)).count();
            if count > best_count {
                best_count = count;
                best_sample = Some(sample);
            }
        }
        if let Some(bs) = best_sample {
            let s = &bs[..k];
            let (cx, cy) = (through(&us, &xs, s), through(&us, &ys, s));
            best = (0..n)
                .filter(|&i| {
                    let (dx, dy) = (xs[i] - horner(&cx, us[i]), ys[i] - horner(&cy, us[i]));
                    dx * dx + dy * dy <= threshold * threshold
                })
                .collect();
        }
        if best.len() <= degree {
            best = (0..n).collect();
        }
    }
    let pick = |v: &[f64]| best.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let bu = pick(&us);
    let cx = lsq(&bu, &pick(&xs), degree)?;
    let cy = lsq(&bu, &pick(&ys), degree)?;
    Some(ShapeEstimate {
        x: eval(&cx, 0.0),
        y: eval(&cy, 0.0),
        slope: eval_slope(&cy, 0.0) / scale,
        inliers: best.len(),
        total: n,
        degree,
    })
}
