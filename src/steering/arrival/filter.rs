//! The arrival law's estimate of the tip: a Kalman filter over depth whose state is, for each
//! axis the law steers (y; or x and y), the tip's position and slope d·/dz, and the needle's
//! curvature κ, shared. The bending direction the controller side ordered is the known input
//! (including the roll under way), so a flip is in the model rather than a kink that corrupts a
//! window of a polynomial fit; a tracker that reads the shaft `L` mm behind the tip is a
//! measurement of that state (r = p − L·m + u·κ·L²/2, the arc the tip is on), not an offset to
//! subtract; and κ is learnt from the readings, so the prediction of the arrival sharpens with
//! each arc the needle runs. Units: mm, 1/mm.

/// Process noise per mm of depth (variances per mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessNoise {
    /// On each slope, 1/mm.
    pub slope: f64,
    /// On the curvature, 1/mm³.
    pub curvature: f64,
}

/// The filter: `N` = 3 in the plane (y, dy/dz, κ), 5 in 3D (x, dx/dz, y, dy/dz, κ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipFilter<const N: usize> {
    state: [f64; N],
    covariance: [[f64; N]; N],
    /// Readings refused in a row by the innovation gate.
    refused_in_a_row: u32,
}

/// Innovations past this many standard deviations are refused (an outlier).
const GATE_SIGMAS: f64 = 5.0;
/// After this many refusals in a row the filter takes the reading all the same: the model,
/// not the tracker, is wrong, and it must catch up.
const MAX_REFUSED: u32 = 5;

impl<const N: usize> TipFilter<N> {
    /// Axes the filter steers.
    pub const AXES: usize = (N - 1) / 2;
    /// Index of the curvature in the state.
    const K: usize = N - 1;
    /// Innovations past this many standard deviations are refused.
    pub(crate) const GATE_SIGMAS: f64 = GATE_SIGMAS;
    /// Refusals in a row after which a reading is taken all the same.
    pub(crate) const MAX_REFUSED: u32 = MAX_REFUSED;

    /// A filter with each axis at `positions[a]` (σ `position_sigma`) and slope `slopes[a]`
    /// (σ `slope_sigma`), the curvature `kappa` (σ `kappa_sigma`).
    pub fn new(
        positions: &[f64],
        slopes: &[f64],
        position_sigma: f64,
        slope_sigma: f64,
        kappa: f64,
        kappa_sigma: f64,
    ) -> Self {
        let mut state = [0.0; N];
        let mut covariance = [[0.0; N]; N];
        for a in 0..Self::AXES {
            state[2 * a] = positions[a];
            state[2 * a + 1] = slopes[a];
            covariance[2 * a][2 * a] = position_sigma * position_sigma;
            covariance[2 * a + 1][2 * a + 1] = slope_sigma * slope_sigma;
        }
        state[Self::K] = kappa;
        covariance[Self::K][Self::K] = kappa_sigma * kappa_sigma;
        Self {
            state,
            covariance,
            refused_in_a_row: 0,
        }
    }

    /// Position on axis `a`, mm.
    #[inline]
    pub fn position(&self, a: usize) -> f64 {
        self.state[2 * a]
    }

    /// Slope on axis `a`.
    #[inline]
    pub fn slope(&self, a: usize) -> f64 {
        self.state[2 * a + 1]
    }

    /// The curvature, 1/mm.
    #[inline]
    pub fn kappa(&self) -> f64 {
        self.state[Self::K]
    }

    /// The curvature's standard deviation, 1/mm.
    pub fn kappa_sigma(&self) -> f64 {
        self.covariance[Self::K][Self::K].max(0.0).sqrt()
    }

    /// The filter's numbers: state, covariance and refusals in a row (for lock-step lanes,
    /// which run the same arithmetic on several trials' filters at once).
    pub(crate) fn parts(&self) -> ([f64; N], [[f64; N]; N], u32) {
        (self.state, self.covariance, self.refused_in_a_row)
    }

    /// A filter with [`parts`](Self::parts)' numbers.
    pub(crate) fn from_parts(state: [f64; N], covariance: [[f64; N]; N], refused: u32) -> Self {
        Self {
            state,
            covariance,
            refused_in_a_row: refused,
        }
    }

    /// Advance `dz` mm of depth with each axis bending by `bend[a]` × κ (the bending
    /// direction's component on that axis, averaged over the step, times the depth-domain
    /// factor of the tissue and the tip's angle).
    #[inline]
    #[allow(clippy::needless_range_loop)] // the state's indices are the model's
    pub fn predict(&mut self, dz: f64, bend: &[f64], noise: &ProcessNoise) {
        if dz <= 0.0 {
            return;
        }
        let k = Self::K;
        let kappa = self.state[k];
        let half_dz2 = 0.5 * dz * dz;
        for a in 0..Self::AXES {
            let (p, m) = (2 * a, 2 * a + 1);
            self.state[p] += self.state[m] * dz + bend[a] * kappa * half_dz2;
            self.state[m] += bend[a] * kappa * dz;
        }
        // P ← F·P·Fᵀ with F = I + Σ_a (dz at (p, m), c1 at (p, K), c2 at (m, K)): the rows,
        // then the columns (the axes touch disjoint rows and read only their own m and K).
        // On a copy, written back once: the update that follows reads it from registers, not
        // through stores it would wait on.
        let mut c = self.covariance;
        for a in 0..Self::AXES {
            let (p, m) = (2 * a, 2 * a + 1);
            let (c1, c2) = (bend[a] * half_dz2, bend[a] * dz);
            for j in 0..N {
                let (cm, ck) = (c[m][j], c[k][j]);
                c[p][j] += dz * cm + c1 * ck;
                c[m][j] += c2 * ck;
            }
            for row in c.iter_mut() {
                let (cm, ck) = (row[m], row[k]);
                row[p] += dz * cm + c1 * ck;
                row[m] += c2 * ck;
            }
            c[m][m] += noise.slope * dz;
        }
        c[k][k] += noise.curvature * dz;
        self.covariance = c;
    }

    /// Take a reading `value` (mm) of axis `a` with variance `variance`, of the shaft
    /// `behind` mm behind the tip on the arc that bends by `bend_now` × κ (0 behind: the tip
    /// itself). Returns false if the innovation gate refused it.
    #[inline]
    #[allow(clippy::needless_range_loop)]
    pub fn update(
        &mut self,
        a: usize,
        value: f64,
        variance: f64,
        behind: f64,
        bend_now: f64,
    ) -> bool {
        let (p, m, k) = (2 * a, 2 * a + 1, Self::K);
        let h_k = 0.5 * bend_now * behind * behind;
        let predicted = self.state[p] - behind * self.state[m] + h_k * self.state[k];
        let innovation = value - predicted;
        // P·hᵀ, with h = 1 at p, −L at m, h_k at K.
        let c = self.covariance;
        let mut ph = [0.0; N];
        for (i, v) in ph.iter_mut().enumerate() {
            *v = c[i][p] - behind * c[i][m] + h_k * c[i][k];
        }
        let s = ph[p] - behind * ph[m] + h_k * ph[k] + variance;
        if s.is_nan() || s <= 0.0 {
            return false;
        }
        if innovation * innovation > GATE_SIGMAS * GATE_SIGMAS * s
            && self.refused_in_a_row < MAX_REFUSED
        {
            self.refused_in_a_row += 1;
            return false;
        }
        self.refused_in_a_row = 0;
        let inv = 1.0 / s;
        for i in 0..N {
            self.state[i] += ph[i] * inv * innovation;
        }
        let mut c = self.covariance;
        for i in 0..N {
            let gi = ph[i] * inv;
            for j in 0..N {
                c[i][j] -= gi * ph[j];
            }
        }
        self.covariance = c;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOISE: ProcessNoise = ProcessNoise {
        slope: 1e-9,
        curvature: 1e-12,
    };

    /// The small-angle path of a needle bending with `kappa` toward +1 until `z_flip` and −1
    /// after it: (y, dy/dz) at depth z.
    fn path(z: f64, kappa: f64, z_flip: f64) -> (f64, f64) {
        if z <= z_flip {
            (0.5 * kappa * z * z, kappa * z)
        } else {
            let (y0, m0) = (0.5 * kappa * z_flip * z_flip, kappa * z_flip);
            let d = z - z_flip;
            (y0 + m0 * d - 0.5 * kappa * d * d, m0 - kappa * d)
        }
    }

    #[test]
    fn it_learns_the_curvature_through_a_flip_from_a_tracker_behind_the_tip() {
        let (kappa, behind, z_flip) = (0.0033, 8.0, 50.0);
        // Told 0.003 ± 20 %: learns 0.0033 from noiseless readings of the shaft.
        let mut f = TipFilter::<3>::new(&[0.0], &[0.0], 0.05, 0.02, 0.003, 0.0006);
        let mut last = 5.0;
        for i in 0..1000 {
            let z = 5.0 + 0.1 * i as f64;
            let u = if z <= z_flip { 1.0 } else { -1.0 };
            f.predict(z - last, &[u], &NOISE);
            last = z;
            let (y, m) = path(z, kappa, z_flip);
            let shaft = y - behind * m + 0.5 * u * kappa * behind * behind;
            assert!(f.update(0, shaft, 0.05 * 0.05, behind, u));
        }
        let (y, m) = path(last, kappa, z_flip);
        assert!((f.kappa() - kappa).abs() < 2e-5, "{}", f.kappa());
        assert!((f.position(0) - y).abs() < 0.01, "{} vs {y}", f.position(0));
        assert!((f.slope(0) - m).abs() < 1e-3);
    }

    #[test]
    fn an_outlier_is_refused_and_a_run_of_them_is_taken() {
        let mut f = TipFilter::<5>::new(&[0.0, 0.0], &[0.0, 0.0], 0.05, 0.01, 0.003, 0.0006);
        assert!(f.update(1, 0.01, 0.0025, 0.0, 1.0));
        assert!(!f.update(1, 5.0, 0.0025, 0.0, 1.0), "20 σ off");
        for _ in 0..MAX_REFUSED - 1 {
            assert!(!f.update(1, 5.0, 0.0025, 0.0, 1.0));
        }
        assert!(
            f.update(1, 5.0, 0.0025, 0.0, 1.0),
            "the model is wrong, not the tracker"
        );
    }
}
