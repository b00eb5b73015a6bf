//! A quantile of a stream in bounded memory: exact (nearest rank) up to [`EXACT_LIMIT`] values,
//! then a log-spaced histogram whose bins are [`RELATIVE_WIDTH`] wide, so a quantile of any
//! number of values is within that relative error and memory stays under 1 MB.

/// Values kept exactly before switching to the histogram (512 KiB of f64).
pub const EXACT_LIMIT: usize = 1 << 16;
/// Relative width of a histogram bin (a quantile is within this fraction of the exact value).
pub const RELATIVE_WIDTH: f64 = 1e-3;
/// Values at or below this (mm) share the first bin.
const FLOOR: f64 = 1e-9;
/// Values at or above this share the last bin.
const CEILING: f64 = 1e6;

/// Non-negative values seen so far, exact or binned.
#[derive(Debug, Clone, Default)]
pub struct StreamQuantile {
    exact: Vec<f64>,
    bins: Vec<u64>,
    count: u64,
    max: f64,
}

fn bin_count() -> usize {
    ((CEILING / FLOOR).ln() / RELATIVE_WIDTH.ln_1p()).ceil() as usize + 2
}

fn bin_of(v: f64) -> usize {
    if v <= FLOOR {
        return 0;
    }
    let i = ((v / FLOOR).ln() / RELATIVE_WIDTH.ln_1p()).floor() as usize + 1;
    i.min(bin_count() - 1)
}

/// The upper edge of bin `i`.
fn bin_top(i: usize) -> f64 {
    FLOOR * (i as f64 * RELATIVE_WIDTH.ln_1p()).exp()
}

impl StreamQuantile {
    /// Add one value (negative and non-finite values count as their absolute value / the top).
    pub fn push(&mut self, v: f64) {
        let v = if v.is_nan() { f64::INFINITY } else { v.abs() };
        self.count += 1;
        self.max = self.max.max(v);
        if self.bins.is_empty() {
            self.exact.push(v);
            if self.exact.len() > EXACT_LIMIT {
                self.bins = vec![0; bin_count()];
                for x in std::mem::take(&mut self.exact) {
                    self.bins[bin_of(x)] += 1;
                }
            }
        } else {
            self.bins[bin_of(v)] += 1;
        }
    }

    /// True while every value is kept (quantiles are exact).
    pub fn is_exact(&self) -> bool {
        self.bins.is_empty()
    }

    /// Nearest-rank quantile `q` in [0, 1] (0 when empty). Binned: the bin's upper edge,
    /// never above the largest value seen.
    pub fn quantile(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).clamp(1, self.count);
        if self.is_exact() {
            let mut v = self.exact.clone();
            v.sort_by(f64::total_cmp);
            return v[rank as usize - 1];
        }
        let mut seen = 0;
        for (i, &n) in self.bins.iter().enumerate() {
            seen += n;
            if seen >= rank {
                return bin_top(i).min(self.max);
            }
        }
        self.max
    }
}
