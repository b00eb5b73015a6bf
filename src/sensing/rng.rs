//! The tracker's noise generator: xoshiro256++ exactly as `rand_xoshiro::Xoshiro256PlusPlus`
//! (same seeding through SplitMix64, same stream; tested), with its state readable and settable
//! so the lock-step Monte Carlo lanes can run four generators side by side in vector registers.

use rand::{RngCore, SeedableRng};
use rand_xoshiro::SplitMix64;

/// xoshiro256++ with an open state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Xoshiro256pp {
    s: [u64; 4],
}

impl Xoshiro256pp {
    /// The generator `Xoshiro256PlusPlus::seed_from_u64(seed)` gives.
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut sm = SplitMix64::seed_from_u64(seed);
        let s = [sm.next_u64(), sm.next_u64(), sm.next_u64(), sm.next_u64()];
        if s == [0; 4] {
            // rand_xoshiro maps an all-zero seed to seed 0 (SplitMix64 never yields it).
            return Self::seed_from_u64(0);
        }
        Self { s }
    }

    /// The four state words.
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// A generator in state `s` (not all zero: that state is a fixed point).
    pub fn from_state(s: [u64; 4]) -> Self {
        debug_assert!(s != [0; 4]);
        Self { s }
    }
}

/// One step of xoshiro256++ on state `s`: the output, and `s` advanced.
#[inline(always)]
pub fn step(s: &mut [u64; 4]) -> u64 {
    let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
    let t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = s[3].rotate_left(45);
    out
}

impl RngCore for Xoshiro256pp {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        step(&mut self.s)
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        rand::rand_core::impls::fill_bytes_via_next(self, dest);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;
    use rand_distr::{Distribution, StandardNormal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn same_stream_as_rand_xoshiro() {
        for seed in [0, 1, 2, 42, u64::MAX, 0x9E37_79B9_7F4A_7C15] {
            let mut ours = Xoshiro256pp::seed_from_u64(seed);
            let mut theirs = Xoshiro256PlusPlus::seed_from_u64(seed);
            for _ in 0..1000 {
                assert_eq!(ours.next_u64(), theirs.next_u64(), "seed {seed}");
            }
            let (a, b): (f64, f64) = (ours.random(), theirs.random());
            assert_eq!(a, b);
            let (a, b): (f64, f64) = (
                StandardNormal.sample(&mut ours),
                StandardNormal.sample(&mut theirs),
            );
            assert_eq!(a, b);
            for len in [3, 13] {
                let mut x = vec![0u8; len];
                let mut y = vec![0u8; len];
                ours.fill_bytes(&mut x);
                theirs.fill_bytes(&mut y);
                assert_eq!(x, y);
            }
            assert_eq!(ours.next_u32(), theirs.next_u32());
        }
    }

    #[test]
    fn state_round_trips() {
        let mut a = Xoshiro256pp::seed_from_u64(7);
        a.next_u64();
        let mut b = Xoshiro256pp::from_state(a.state());
        assert_eq!(a.next_u64(), b.next_u64());
    }
}
