//! Least-squares polynomial of the deflection against insertion depth over the last
//! `window` mm, evaluated at the newest sample: the estimator of de/dz for the depth-based
//! surface. Depth samples are not evenly spaced when the speed varies, so the fit is recomputed
//! over the window each sample: O(window) with a preallocated ring, no allocation per sample.

use std::collections::VecDeque;

use super::polyfit::{MAX_DEGREE, solve_gram};

/// Value and slope of the depth fit at the newest sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthFitValue {
    /// Fitted deflection at the newest sample, mm.
    pub value: f64,
    /// Fitted dy/dz at the newest sample (dimensionless).
    pub slope: f64,
}

/// Sliding-window polynomial fit of y against depth z.
#[derive(Debug, Clone)]
pub struct DepthPolyfit {
    degree: usize,
    window: f64,
    capacity: usize,
    samples: VecDeque<(f64, f64)>,
    last: Option<DepthFitValue>,
}

impl DepthPolyfit {
    /// A fit of `degree` over the last `window_mm` mm, holding at most `capacity` samples.
    pub fn new(degree: usize, window_mm: f64, capacity: usize) -> Self {
        Self {
            degree,
            window: window_mm,
            capacity: capacity.max(degree + 2),
            samples: VecDeque::with_capacity(capacity.max(degree + 2)),
            last: None,
        }
    }

    /// Forget all samples.
    pub fn reset(&mut self) {
        self.samples.clear();
        self.last = None;
    }

    /// Add a sample at depth `z` (mm) with deflection `y` (mm), or `None` when it is missing.
    /// Returns the fit at the newest sample; while the window spans too little depth (the
    /// needle is paused) the previous fit is held.
    pub fn push(&mut self, z: f64, y: Option<f64>) -> Option<DepthFitValue> {
        if let Some(y) = y.filter(|v| v.is_finite()) {
            if self.samples.len() == self.capacity {
                self.samples.pop_front();
            }
            self.samples.push_back((z, y));
        }
        let newest = self.samples.back()?.0;
        while let Some(&(z0, _)) = self.samples.front() {
            if newest - z0 > self.window {
                self.samples.pop_front();
            } else {
                break;
            }
        }
        if let Some(fit) = self.fit(newest) {
            self.last = Some(fit);
        }
        self.last
    }

    fn fit(&self, newest: f64) -> Option<DepthFitValue> {
        let d = self.degree;
        if self.samples.len() <= d {
            return None;
        }
        let oldest = self.samples.front()?.0;
        if newest - oldest < 0.05 * self.window {
            return None;
        }
        let scale = 1.0 / self.window;
        let mut gram = [0.0; 2 * MAX_DEGREE + 1];
        let mut data = [0.0; MAX_DEGREE + 1];
        for &(z, y) in &self.samples {
            let u = (z - newest) * scale;
            let mut p = 1.0;
            for j in 0..=2 * d {
                if j <= d {
                    data[j] += p * y;
                }
                gram[j] += p;
                p *= u;
            }
        }
        let coef = solve_gram(&gram, &data, d)?;
        Some(DepthFitValue {
            value: coef[0],
            slope: coef[1] * scale,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_on_a_quadratic_with_uneven_spacing() {
        let f = |z: f64| 0.1 + 0.02 * z - 1e-4 * z * z;
        let mut fit = DepthPolyfit::new(2, 10.0, 400);
        let mut z = 0.0;
        let mut last = None;
        for i in 0..300 {
            z += 0.05 + 0.1 * ((i % 5) as f64);
            last = fit.push(z, Some(f(z)));
        }
        let v = last.unwrap();
        assert!((v.value - f(z)).abs() < 1e-9);
        assert!((v.slope - (0.02 - 2e-4 * z)).abs() < 1e-9);
    }

    #[test]
    fn holds_the_last_fit_while_paused() {
        let mut fit = DepthPolyfit::new(1, 10.0, 50);
        for i in 0..100 {
            fit.push(i as f64 * 0.1, Some(0.5 * i as f64 * 0.1));
        }
        let before = fit.push(9.9, None).unwrap();
        for _ in 0..200 {
            fit.push(9.9, Some(4.95));
        }
        let after = fit.push(9.9, None).unwrap();
        assert!((before.slope - 0.5).abs() < 1e-9);
        assert!((after.slope - 0.5).abs() < 1e-9);
    }
}
