//! The lane state both kernels share, structure-of-arrays (one entry per lane): the tips, the
//! spans they cruise, and the metric sums.

/// Trials per lock-step batch: one AVX2 register of f64.
pub const LANES: usize = 4;

/// One f64 per lane.
pub(super) type F = [f64; LANES];

/// Each lane's tip: position p and body axes y and z.
#[derive(Debug, Clone, Default)]
pub(super) struct LaneTips {
    pub px: F,
    pub py: F,
    pub pz: F,
    pub yx: F,
    pub yy: F,
    pub yz: F,
    pub zx: F,
    pub zy: F,
    pub zz: F,
}

/// Each lane's span: one period's arc, the stop time and depth, the clock.
#[derive(Debug, Clone, Default)]
pub(super) struct LaneSpans {
    pub along: F,
    pub toward: F,
    pub cos_phi: F,
    pub sin_phi: F,
    pub limit: F,
    pub boundary: F,
    /// The next clock slot's index, as a float (exact below 2^53).
    pub clock: F,
    pub time: F,
    pub sensing_since: F,
}

/// Each lane's metric sums (`TrialMetrics`' accumulator) and angle latch.
#[derive(Debug, Clone, Default)]
pub(super) struct LaneSums {
    pub sum_abs: F,
    pub sum_sq: F,
    pub max_abs: F,
    pub max_tan: F,
    pub max_x: F,
    /// Time past Table I's band after the hold-off, s (`TrialMetrics::outside_band_s`).
    pub band: F,
    pub count: [u64; LANES],
    pub warned: [bool; LANES],
}
