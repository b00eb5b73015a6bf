//! The paper's derivative filter: a least-squares polynomial of degree `d` over a sliding window
//! of the last N tracker samples, evaluated at the newest sample.
//!
//! Because samples arrive on a fixed clock, the fit is kept as running moments of age
//! (`u = age / N`): shifting the window by one sample is a binomial update of the moments, so
//! each sample costs O(d²) with no allocation, whatever the window length. Missing samples are
//! holes (weight 0). The moments are recomputed from the ring buffer once per window to stop
//! rounding drift.

/// Highest supported degree.
pub const MAX_DEGREE: usize = 3;
const M: usize = MAX_DEGREE + 1;
const G: usize = 2 * MAX_DEGREE + 1;

/// A polynomial fit's value and slope at the newest sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitValue {
    /// Fitted value at the newest sample (mm).
    pub value: f64,
    /// Fitted slope at the newest sample, per second (mm/s).
    pub slope: f64,
}

/// Sliding-window polynomial fit on a fixed sample clock.
#[derive(Debug, Clone)]
pub struct TimePolyfit {
    degree: usize,
    n: usize,
    h: f64,
    period: f64,
    /// Ring buffer of the last N samples (NaN = hole), newest at `head`.
    ring: Vec<f64>,
    head: usize,
    pushes: usize,
    valid: usize,
    /// Σ u^j y over valid samples, j = 0..=degree.
    data: [f64; M],
    /// Σ u^j over valid samples, j = 0..=2·degree.
    gram: [f64; G],
    /// Row 0 of the inverse Gram matrix of a full window without holes (value) and row 1 scaled
    /// to give the slope per second.
    full_rows: [[f64; M]; 2],
    /// C(j, k)·h^(j−k): the shift-by-one-slot coefficients.
    coef: [[f64; G]; G],
}

impl TimePolyfit {
    /// A fit of `degree` (1–3) over `window_samples` samples spaced `period` seconds apart.
    pub fn new(degree: usize, window_samples: usize, period: f64) -> Self {
        assert!((1..=MAX_DEGREE).contains(&degree) && window_samples > degree);
        let n = window_samples;
        let h = 1.0 / n as f64;
        let mut binom = [[0.0; G]; G];
        for j in 0..G {
            binom[j][0] = 1.0;
            for k in 1..=j {
                binom[j][k] = binom[j - 1][k - 1] + if k < j { binom[j - 1][k] } else { 0.0 };
            }
        }
        let mut coef = [[0.0; G]; G];
        for j in 0..G {
            for k in 0..j {
                coef[j][k] = binom[j][k] * h.powi((j - k) as i32);
            }
        }
        let mut fit = Self {
            degree,
            n,
            h,
            period,
            ring: vec![f64::NAN; n],
            head: 0,
            pushes: 0,
            valid: 0,
            data: [0.0; M],
            gram: [0.0; G],
            full_rows: [[0.0; M]; 2],
            coef,
        };
        let mut full_gram = [0.0; G];
        for age in 0..n {
            let u = age as f64 * h;
            let mut p = 1.0;
            for g in full_gram.iter_mut().take(2 * degree + 1) {
                *g += p;
                p *= u;
            }
        }
        for (row, out) in fit.full_rows.iter_mut().enumerate() {
            let mut e = [0.0; M];
            e[row] = 1.0;
            *out = solve_gram(&full_gram, &e, degree).expect("full window Gram matrix is regular");
        }
        // Row 1 gives the slope in u; fold in du/dt = −1/(N·period) once.
        let to_time = -1.0 / (n as f64 * period);
        fit.full_rows[1].iter_mut().for_each(|w| *w *= to_time);
        fit
    }

    /// True when the window is full and has no holes (the steady state).
    pub fn is_full(&self) -> bool {
        self.valid == self.n
    }

    /// Valid samples the window lacks to be full.
    pub(crate) fn missing(&self) -> usize {
        self.n - self.valid
    }

    /// Number of samples in the window.
    pub fn window_samples(&self) -> usize {
        self.n
    }

    /// Forget all samples.
    pub fn reset(&mut self) {
        self.ring.iter_mut().for_each(|v| *v = f64::NAN);
        self.head = 0;
        self.pushes = 0;
        self.valid = 0;
        self.data = [0.0; M];
        self.gram = [0.0; G];
    }

    /// Add the next clock slot: `Some(y)` for a sample, `None` for a missing one. Returns the fit
    /// at this newest slot once at least degree + 1 valid samples are in the window.
    #[inline]
    pub fn push(&mut self, sample: Option<f64>) -> Option<FitValue> {
        if self.valid == self.n
            && let Some(y) = sample.filter(|v| v.is_finite())
        {
            return Some(self.push_full(y));
        }
        self.push_partial(sample);
        self.current()
    }

    /// [`push`](Self::push) without solving for the fit, for a caller that does not need it
    /// now: the moments end where `push` leaves them.
    #[inline]
    pub(crate) fn push_unsolved(&mut self, sample: Option<f64>) {
        if self.valid == self.n
            && let Some(y) = sample.filter(|v| v.is_finite())
        {
            self.push_full(y);
        } else {
            self.push_partial(sample);
        }
    }

    /// [`push`](Self::push) outside the steady state, without solving for the fit: the moments
    /// only. The fit is then [`current`](Self::current), a function of the moments alone, so a
    /// caller that does not need every fit (the controller's hold-off) skips the solves.
    pub(crate) fn push_partial(&mut self, sample: Option<f64>) {
        // Age every sample by one slot: Σ (u+h)^j y = Σ_k C(j,k) h^(j−k) Σ u^k y.
        shift(&mut self.data, M - 1, &self.coef);
        // The slot the new sample overwrites holds the one leaving the window, now at age N
        // (u = 1, so every power of u is 1).
        self.head += 1;
        if self.head == self.n {
            self.head = 0;
        }
        let leaving = self.ring[self.head];
        let y = sample.filter(|v| v.is_finite());
        self.ring[self.head] = y.unwrap_or(f64::NAN);
        let had_holes = self.valid < self.n;
        if had_holes {
            // Moments above 2·degree are never read (the solve uses gram[..=2d]) and a shift
            // of the lower ones does not read them, so they are left for `recompute_gram`.
            shift(&mut self.gram, 2 * self.degree, &self.coef);
        }
        // Moments above the degree are carried along (fixed-size loops vectorise) but never used.
        if !leaving.is_nan() {
            for v in self.data.iter_mut() {
                *v -= leaving;
            }
            if had_holes {
                for g in self.gram.iter_mut() {
                    *g -= 1.0;
                }
            }
            self.valid -= 1;
        }
        if let Some(y) = y {
            self.data[0] += y;
            self.valid += 1;
            if had_holes {
                self.gram[0] += 1.0;
            }
        } else if !had_holes {
            // A hole enters a window that had none: the Gram moments are needed again.
            self.recompute_gram();
        }
        self.pushes += 1;
        if self.pushes == self.n * 16 {
            self.pushes = 0;
            self.recompute();
        }
    }

    /// Steady state: a valid sample replaces a valid one in a full window without holes. The
    /// same arithmetic as the general path, unrolled.
    #[inline]
    pub(crate) fn push_full(&mut self, y: f64) -> FitValue {
        let [m0, m1, m2, m3] = self.data;
        let c = &self.coef;
        let n1 = m1 + c[1][0] * m0;
        let n2 = m2 + c[2][0] * m0 + c[2][1] * m1;
        let n3 = m3 + c[3][0] * m0 + c[3][1] * m1 + c[3][2] * m2;
        self.head += 1;
        if self.head == self.n {
            self.head = 0;
        }
        let leaving = self.ring[self.head];
        self.ring[self.head] = y;
        self.data = [m0 - leaving + y, n1 - leaving, n2 - leaving, n3 - leaving];
        self.pushes += 1;
        if self.pushes == self.n * 16 {
            self.pushes = 0;
            self.recompute();
        }
        FitValue {
            value: dot(&self.full_rows[0], &self.data),
            slope: dot(&self.full_rows[1], &self.data),
        }
    }

    /// The shift-by-one coefficients [`push_full`](Self::push_full) uses:
    /// C(1,0)h, C(2,0)h², C(2,1)h, C(3,0)h³, C(3,1)h², C(3,2)h.
    pub(crate) fn shift_coefs(&self) -> [f64; 6] {
        let c = &self.coef;
        [c[1][0], c[2][0], c[2][1], c[3][0], c[3][1], c[3][2]]
    }

    /// The rows that turn the moments of a full window into the value and the slope per second.
    pub(crate) fn full_rows(&self) -> [[f64; M]; 2] {
        self.full_rows
    }

    /// After this many pushes the moments are recomputed from the ring.
    pub(crate) fn recompute_every(&self) -> u64 {
        (self.n * 16) as u64
    }

    /// The steady state for a lock-step lane to carry: ring, head, pushes and moments.
    pub(crate) fn steady_state(&self) -> (&[f64], usize, usize, [f64; M]) {
        (&self.ring, self.head, self.pushes, self.data)
    }

    /// Take back a lane's steady state, slot `i` of the ring being `slot(i)` (a full window
    /// without holes stays so).
    pub(crate) fn set_steady_state(
        &mut self,
        slot: impl Fn(usize) -> f64,
        head: usize,
        pushes: usize,
        data: [f64; M],
    ) {
        debug_assert!(self.is_full() && head < self.n);
        for (i, v) in self.ring.iter_mut().enumerate() {
            *v = slot(i);
        }
        self.head = head;
        self.pushes = pushes;
        self.data = data;
    }

    /// The fit at the newest slot, if enough valid samples are in the window.
    pub fn current(&self) -> Option<FitValue> {
        let d = self.degree;
        if self.valid <= d {
            return None;
        }
        if self.valid == self.n {
            return Some(FitValue {
                value: dot(&self.full_rows[0], &self.data),
                slope: dot(&self.full_rows[1], &self.data),
            });
        }
        let coef = solve_gram(&self.gram, &self.data, d)?;
        // u grows into the past: t = −u·N·period, so dy/dt = −c1 / (N·period).
        Some(FitValue {
            value: coef[0],
            slope: -coef[1] / (self.n as f64 * self.period),
        })
    }

    /// The fit's prediction for the next slot (one period ahead), mm.
    pub fn predict_next(&self) -> Option<f64> {
        let d = self.degree;
        if self.valid <= d {
            return None;
        }
        let coef = solve_gram(&self.gram, &self.data, d)?;
        let u = -self.h;
        let mut p = 1.0;
        let mut y = 0.0;
        for c in coef.iter().take(d + 1) {
            y += c * p;
            p *= u;
        }
        Some(y)
    }

    fn recompute(&mut self) {
        self.data = [0.0; M];
        for age in 0..self.n {
            let y = self.ring[(self.head + self.n - age) % self.n];
            if y.is_nan() {
                continue;
            }
            let u = age as f64 * self.h;
            let mut p = 1.0;
            for v in self.data.iter_mut() {
                *v += p * y;
                p *= u;
            }
        }
        self.recompute_gram();
    }

    fn recompute_gram(&mut self) {
        self.gram = [0.0; G];
        for age in 0..self.n {
            if self.ring[(self.head + self.n - age) % self.n].is_nan() {
                continue;
            }
            let u = age as f64 * self.h;
            let mut p = 1.0;
            for g in self.gram.iter_mut() {
                *g += p;
                p *= u;
            }
        }
    }
}

#[inline]
fn shift<const L: usize>(m: &mut [f64; L], top: usize, coef: &[[f64; G]; G]) {
    for j in (1..=top).rev() {
        let mut acc = m[j];
        for k in 0..j {
            acc += coef[j][k] * m[k];
        }
        m[j] = acc;
    }
}

/// Dot product over all M entries (`a` is zero beyond the degree).
#[inline]
fn dot(a: &[f64; M], b: &[f64; M]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Solve the (d+1)×(d+1) normal equations H c = r with H[a][b] = gram[a+b] by Cholesky.
#[allow(clippy::needless_range_loop)] // index form mirrors the Cholesky recurrences
pub(crate) fn solve_gram(gram: &[f64], rhs: &[f64], d: usize) -> Option<[f64; M]> {
    let n = d + 1;
    let mut l = [[0.0; M]; M];
    for i in 0..n {
        for j in 0..=i {
            let mut sum = gram[i + j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                let floor = 1e-14 * gram[0].abs().max(1e-300);
                if sum.is_nan() || sum <= floor {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [0.0; M];
    for i in 0..n {
        let mut sum = rhs[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0.0; M];
    for i in (0..n).rev() {
        let mut sum = y[i];
        for k in i + 1..n {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quadratic(t: f64) -> f64 {
        0.3 + 0.05 * t - 0.002 * t * t
    }

    #[test]
    fn exact_on_a_polynomial_of_its_degree() {
        let period = 0.05;
        let mut fit = TimePolyfit::new(2, 100, period);
        let mut last = None;
        for i in 0..600 {
            last = fit.push(Some(quadratic(i as f64 * period)));
        }
        let t = 599.0 * period;
        let v = last.unwrap();
        assert!((v.value - quadratic(t)).abs() < 1e-10, "{}", v.value);
        assert!((v.slope - (0.05 - 0.004 * t)).abs() < 1e-10, "{}", v.slope);
    }

    #[test]
    fn holes_are_handled_exactly() {
        let period = 0.05;
        let mut fit = TimePolyfit::new(2, 100, period);
        let mut last = None;
        for i in 0..350 {
            let y = quadratic(i as f64 * period);
            last = fit.push(if i % 7 == 3 { None } else { Some(y) });
        }
        let t = 349.0 * period;
        let v = last.unwrap();
        assert!((v.value - quadratic(t)).abs() < 1e-10);
        assert!((v.slope - (0.05 - 0.004 * t)).abs() < 1e-9);
    }

    #[test]
    fn needs_degree_plus_one_samples() {
        let mut fit = TimePolyfit::new(2, 10, 0.05);
        assert!(fit.push(Some(1.0)).is_none());
        assert!(fit.push(Some(1.0)).is_none());
        assert!(fit.push(Some(1.0)).is_some());
    }
}
