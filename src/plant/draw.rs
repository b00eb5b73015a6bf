//! Per-trial randomness: each trial's generators are derived from the master seed and the trial
//! index only, so results are bit-identical whatever the number of threads.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::scenario::Scenario;

/// The random draws that make one trial differ from another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialDraw {
    /// Trial index.
    pub index: u64,
    /// Initial tip angle, rad.
    pub initial_angle: f64,
    /// Curvature scale for the whole trial.
    pub curvature_scale: f64,
    /// Lateral offset of the entry point, mm.
    pub initial_lateral: f64,
    /// Initial yaw (tangent toward +x), rad.
    pub initial_yaw: f64,
    /// Initial roll error of the bevel, rad.
    pub initial_roll: f64,
    /// Seed of the tissue's variation along depth.
    pub tissue_seed: u64,
    /// Seed of the tracker's noise.
    pub sensor_seed: u64,
}

/// SplitMix64 finaliser: a good 64-bit mix of a counter.
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream `stream` of trial `index` under master seed `seed`.
pub fn stream_seed(seed: u64, index: u64, stream: u64) -> u64 {
    mix64(mix64(mix64(seed) ^ index) ^ stream.wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

impl TrialDraw {
    /// Draw trial `index` of a Monte Carlo run with master seed `seed`.
    pub fn draw(sc: &Scenario, seed: u64, index: u64) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(stream_seed(seed, index, 0));
        let mc = &sc.monte_carlo;
        let g1: f64 = StandardNormal.sample(&mut rng);
        let g2: f64 = StandardNormal.sample(&mut rng);
        // Drawn after the in-plane draws, so those stay what they were without them.
        let mut draw_3d = |nominal: f64, std: f64| {
            if std == 0.0 {
                return nominal;
            }
            let g: f64 = StandardNormal.sample(&mut rng);
            nominal + std * g
        };
        let n = &sc.needle;
        let initial_lateral = draw_3d(n.initial_lateral, mc.initial_lateral_std);
        let initial_yaw = draw_3d(n.initial_yaw, mc.initial_yaw_std);
        let initial_roll = draw_3d(n.initial_roll, mc.initial_roll_std);
        Self {
            index,
            initial_angle: sc.needle.initial_angle + mc.initial_angle_std * g1,
            curvature_scale: (1.0 + mc.curvature_std * g2).max(0.05),
            initial_lateral,
            initial_yaw,
            initial_roll,
            tissue_seed: stream_seed(seed, index, 1),
            sensor_seed: stream_seed(seed, index, 2),
        }
    }
}
