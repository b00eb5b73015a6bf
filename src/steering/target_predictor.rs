//! Where a tracked target will be when the tip arrives. Breathing moves a target
//! quasi-periodically, so the predictor fits the tracked positions of the last minute with one
//! sinusoid per axis, y(t) = a + b·sin ωt + c·cos ωt, at the one ω of a grid of periods (2–60 s)
//! that fits all axes best (linear least squares for each ω). When no period explains the motion
//! (a step, a drift, too little history), it says so and the target is taken where it was last
//! seen. Units: mm, s.

use std::collections::VecDeque;

use glam::DVec3;

/// History kept, s.
const WINDOW: f64 = 60.0;
/// The fit is redone at most this often, s of target time.
const REFIT_EVERY: f64 = 1.0;
/// Samples closer than this to the last one kept are not kept (breathing is slow), s.
const SPACING: f64 = 0.2;
/// A period is fitted once this share of it has been seen (three quarters of a sine fix its
/// phase and period well: a target breathing with a 20 s period is predicted from 15 s on).
const SEEN_SHARE_TO_FIT: f64 = 1.0 / 0.75;
/// Candidate periods, s: log-spaced from the first to the last.
const PERIODS: (f64, f64, usize) = (2.0, 60.0, 48);

/// One sinusoid per axis at a shared angular frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fit {
    omega: f64,
    /// The positions are fitted relative to this one (the first kept), for conditioning.
    origin: DVec3,
    /// Per axis (x, y, z): a, b, c.
    coefficients: [[f64; 3]; 3],
    /// The RMS residual of the fit, mm.
    rms: f64,
}

impl Fit {
    fn at(&self, t: f64) -> DVec3 {
        let (s, c) = (self.omega * t).sin_cos();
        let v = |k: [f64; 3]| k[0] + k[1] * s + k[2] * c;
        self.origin
            + DVec3::new(
                v(self.coefficients[0]),
                v(self.coefficients[1]),
                v(self.coefficients[2]),
            )
    }
}

/// The angular frequency of grid period `i`, rad/s.
fn grid_omega(i: usize) -> f64 {
    let (p_lo, p_hi, count) = PERIODS;
    let period = p_lo * (p_hi / p_lo).powf(i as f64 / (count - 1) as f64);
    std::f64::consts::TAU / period
}

/// [`grid_omega`] of each grid period, computed once.
fn grid_omegas() -> &'static [f64; PERIODS.2] {
    static OMEGAS: std::sync::OnceLock<[f64; PERIODS.2]> = std::sync::OnceLock::new();
    OMEGAS.get_or_init(|| std::array::from_fn(grid_omega))
}

/// (sin ωt, cos ωt) of one sample's time at each grid period's ω.
type Phases = [(f64, f64); PERIODS.2];

/// The tracked target's recent positions and the motion fitted to them.
#[derive(Debug, Clone, Default)]
pub struct TargetPredictor {
    samples: VecDeque<(f64, DVec3)>,
    /// Each sample's phases at the grid's periods, made once when it is taken: every refit of
    /// the window reuses them (the same products, so the same fits, bit for bit).
    phases: VecDeque<Phases>,
    fit: Option<Fit>,
    fitted_at: Option<f64>,
}

impl TargetPredictor {
    /// Take where the target was seen at `time`.
    pub fn push(&mut self, time: f64, position: DVec3) {
        if self
            .samples
            .back()
            .is_some_and(|(t, _)| time - *t < SPACING)
        {
            return;
        }
        self.samples.push_back((time, position));
        let omegas = grid_omegas();
        self.phases
            .push_back(std::array::from_fn(|i| (omegas[i] * time).sin_cos()));
        while self.samples.front().is_some_and(|(t, _)| time - t > WINDOW) {
            self.samples.pop_front();
            self.phases.pop_front();
        }
        if self.fitted_at.is_none_or(|f| time - f >= REFIT_EVERY) {
            self.fit = self.fitted();
            self.fitted_at = Some(time);
        }
    }

    /// Where the target will be at `time` by the fitted motion; `None` when no period explains
    /// what was seen.
    pub fn predict(&self, time: f64) -> Option<DVec3> {
        self.fit.map(|f| f.at(time))
    }

    /// How far the target may be from [`predict`](Self::predict)'s answer (or, with no
    /// fit, from where it was last seen), mm: twice the fit's RMS residual, or half the range
    /// the target was seen to move over on its widest axis; 0 while it has not been seen to
    /// move.
    pub fn uncertainty(&self) -> f64 {
        if let Some(f) = &self.fit {
            return 2.0 * f.rms;
        }
        let Some(first) = self.samples.front().map(|(_, p)| *p) else {
            return 0.0;
        };
        let (lo, hi) = self
            .samples
            .iter()
            .fold((first, first), |(lo, hi), (_, p)| (lo.min(*p), hi.max(*p)));
        0.5 * (hi - lo).max_element()
    }

    /// The best fit over the candidate periods, if it explains the motion: its amplitude at
    /// least 0.2 mm and its RMS residual at most 0.1 mm or 15 % of the amplitude.
    fn fitted(&self) -> Option<Fit> {
        let n = self.samples.len();
        let (t0, t1) = (self.samples.front()?.0, self.samples.back()?.0);
        let span = t1 - t0;
        if n < 10 {
            return None;
        }
        let (p_lo, p_hi, count) = PERIODS;
        let window = Window::of(&self.samples)?;
        // (ω, residual) at each grid period fitted, and the best of them.
        let mut grid: Vec<(f64, f64)> = Vec::with_capacity(count);
        let mut best: Option<(f64, Fit, usize)> = None;
        for i in 0..count {
            let period = p_lo * (p_hi / p_lo).powf(i as f64 / (count - 1) as f64);
            // A period is fitted only once most of it has been seen.
            if period > SEEN_SHARE_TO_FIT * span {
                break;
            }
            let omega = grid_omegas()[i];
            let Some((fit, residual)) = self.fit_at(omega, Some(i), &window) else {
                grid.push((omega, f64::INFINITY));
                continue;
            };
            grid.push((omega, residual));
            if best.is_none_or(|(r, _, _)| residual < r) {
                best = Some((residual, fit, i));
            }
        }
        let (mut residual, mut fit, i) = best?;
        // Between grid periods (7.5 % apart) the phase of a period that falls between two
        // drifts by a radian a minute: refine ω by successive parabolas through the best three.
        if i > 0 && i + 1 < grid.len() && grid[i - 1].1.is_finite() && grid[i + 1].1.is_finite() {
            let mut three = [grid[i - 1], grid[i], grid[i + 1]];
            for _ in 0..REFINE_STEPS {
                let Some(omega) = parabola_vertex(three) else {
                    break;
                };
                let Some((f, r)) = self.fit_at(omega, None, &window) else {
                    break;
                };
                if r < residual {
                    (residual, fit) = (r, f);
                }
                // Keep the best three of the four, in order of ω.
                let mut four = [three[0], three[1], three[2], (omega, r)];
                four.sort_by(|a, b| a.0.total_cmp(&b.0));
                let worst = (0..4)
                    .max_by(|&a, &b| four[a].1.total_cmp(&four[b].1))
                    .expect("four");
                let kept: Vec<(f64, f64)> =
                    (0..4).filter(|&k| k != worst).map(|k| four[k]).collect();
                three = [kept[0], kept[1], kept[2]];
            }
        }
        let amplitude = fit
            .coefficients
            .iter()
            .map(|k| k[1].hypot(k[2]))
            .fold(0.0, f64::max);
        let rms = (residual / n as f64).sqrt();
        (amplitude >= 0.2 && rms <= 0.1_f64.max(0.15 * amplitude)).then_some(Fit { rms, ..fit })
    }

    /// The least-squares sinusoids at `omega` (grid period `grid`'s, whose phases are kept,
    /// or another) and their summed squared residual (from the normal equations: Σv² −
    /// kᵀ·Aᵀv per axis, with no second pass over the samples). `window`: the samples relative
    /// to the first kept, and their summed squares.
    fn fit_at(&self, omega: f64, grid: Option<usize>, window: &Window) -> Option<(Fit, f64)> {
        // Normal equations of [1, sin, cos], shared by the three axes: the six sums of the
        // symmetric matrix (each term as the outer product makes it: 1·s is s, s·c is c·s)
        // and, per axis, Σv, Σs·v, Σc·v.
        let (mut n, mut sum_s, mut sum_c) = (0.0, 0.0, 0.0);
        let (mut sum_ss, mut sum_sc, mut sum_cc) = (0.0, 0.0, 0.0);
        let mut sums = [[0.0; 3]; 3];
        for (k, (p, (t, _))) in window.relative.iter().zip(&self.samples).enumerate() {
            let (s, c) = match grid {
                Some(i) => self.phases[k][i],
                None => (omega * t).sin_cos(),
            };
            n += 1.0;
            sum_s += s;
            sum_c += c;
            sum_ss += s * s;
            sum_sc += s * c;
            sum_cc += c * c;
            for (axis, v) in [p.x, p.y, p.z].into_iter().enumerate() {
                let r = &mut sums[axis];
                r[0] += v;
                r[1] += s * v;
                r[2] += c * v;
            }
        }
        let m = nalgebra::Matrix3::new(
            n, sum_s, sum_c, sum_s, sum_ss, sum_sc, sum_c, sum_sc, sum_cc,
        );
        let chol = m.cholesky()?;
        let mut coefficients = [[0.0; 3]; 3];
        let mut explained = 0.0;
        for k in 0..3 {
            let rhs = nalgebra::Vector3::from(sums[k]);
            let sol = chol.solve(&rhs);
            explained += sol.dot(&rhs);
            coefficients[k] = [sol[0], sol[1], sol[2]];
        }
        let fit = Fit {
            omega,
            origin: window.origin,
            coefficients,
            rms: 0.0,
        };
        Some((fit, (window.squares - explained).max(0.0)))
    }
}

/// The samples as every fit of one refit takes them.
struct Window {
    /// The first kept position, mm: the others are relative to it.
    origin: DVec3,
    /// Each sample's position less the origin, mm.
    relative: Vec<DVec3>,
    /// Σ |relative|², mm².
    squares: f64,
}

impl Window {
    fn of(samples: &VecDeque<(f64, DVec3)>) -> Option<Self> {
        let origin = samples.front()?.1;
        let relative: Vec<DVec3> = samples.iter().map(|(_, p)| *p - origin).collect();
        let squares = relative.iter().fold(0.0, |acc, p| acc + p.length_squared());
        Some(Self {
            origin,
            relative,
            squares,
        })
    }
}

/// Parabolic refinements of the best grid period.
const REFINE_STEPS: usize = 3;

/// The ω at the vertex of the parabola through three (ω, residual) points, if it lies within
/// their span.
fn parabola_vertex(p: [(f64, f64); 3]) -> Option<f64> {
    let [(a, fa), (b, fb), (c, fc)] = p;
    let num = (b - a).powi(2) * (fb - fc) - (b - c).powi(2) * (fb - fa);
    let den = (b - a) * (fb - fc) - (b - c) * (fb - fa);
    if den.abs() < 1e-300 {
        return None;
    }
    let v = b - 0.5 * num / den;
    let (lo, hi) = (a.min(c), a.max(c));
    (v.is_finite() && v > lo && v < hi).then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_breathing_target_is_predicted_a_quarter_period_ahead() {
        let mut p = TargetPredictor::default();
        let truth = |t: f64| DVec3::new(0.0, 5.0 * (std::f64::consts::TAU * t / 20.0).sin(), 120.0);
        for i in 0..=500 {
            let t = i as f64 * 0.05;
            p.push(t, truth(t));
        }
        // 25 s seen: the 20 s period, between two of the grid's, is found by the refinement.
        let ahead = p.predict(30.0).expect("a fit");
        assert!(
            (ahead - truth(30.0)).length() < 0.05,
            "{ahead} vs {}",
            truth(30.0)
        );
    }

    #[test]
    fn a_step_or_too_little_history_is_not_predicted() {
        let mut p = TargetPredictor::default();
        for i in 0..=600 {
            let t = i as f64 * 0.05;
            let y = if t < 15.0 { 0.0 } else { 1.5 };
            p.push(t, DVec3::new(0.0, y, 120.0));
            if t < 2.0 {
                assert_eq!(p.predict(t + 5.0), None);
            }
        }
        assert_eq!(p.predict(35.0), None);
    }
}
