//! The lock-step tick of [`LANES`] trials in structure-of-arrays form: the tight loop of
//! `cruise.rs` (spatial tip, Gaussian tracker, full time fit, sliding controller on the time
//! surface) with every lane's arithmetic in the same order, so the compiler turns each line
//! into one vector instruction and the results stay the scalar loop's to the last bit. There is
//! no fused multiply-add: Rust never contracts `a * b + c`, whatever the target features.
//!
//! A lane leaves at its events: before a tick it cannot take here (its stop time, a layer
//! boundary, the fit's periodic recomputation, a non-finite reading), or after a tick that asks
//! for a flip. The angle warning is only its latch here: the lanes' observer takes no events. The kernel then returns and the driver hands that lane to
//! the general loop; the others stay loaded.

// Lane loops index several arrays with the same lane: the index form is the vector form.
#![allow(clippy::needless_range_loop)]

use rand_distr::{Distribution, StandardNormal};

use super::lane_state::{F, LANES};
use super::lane_state::{LaneRngs, LaneSpans, LaneSums, LaneTips, SharedLanes};
use super::ziggurat;
use crate::sensing::rng::Xoshiro256pp;

/// What every lane shares: the scenario's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Shared {
    /// Tracker period, s.
    pub period: f64,
    /// Target deflection y_d, mm.
    pub y_d: f64,
    /// tan θ*, the angle warning's limit.
    pub tan_max: f64,
    /// Surface gain b, s.
    pub b: f64,
    /// Surface gain c.
    pub c: f64,
    /// Switching threshold s_s, mm.
    pub s_s: f64,
    /// No flips this long after sensing starts, s.
    pub holdoff: f64,
    /// Tracker noise std, mm.
    pub noise: f64,
    /// The fit's shift coefficients (`TimePolyfit::shift_coefs`).
    pub coef: [f64; 6],
    /// The fit's value and slope rows (`TimePolyfit::full_rows`).
    pub rows: [[f64; 4]; 2],
    /// The fit's window, samples.
    pub window: usize,
    /// The fit recomputes its moments after this many pushes.
    pub recompute_every: u64,
}

/// The lanes' state, structure-of-arrays by concern: the tips, their spans, the bevels, the
/// generators, the fits, the metric sums and the last tick's reading and fit.
#[derive(Debug, Clone)]
pub(super) struct Lanes {
    pub tip: LaneTips,
    pub span: LaneSpans,
    pub bevel: F,
    /// Generator state word k of each lane.
    pub rng: [[u64; LANES]; 4],
    pub fit: LaneFits,
    pub sums: LaneSums,
    pub last: LaneFitTicks,
}

/// Each lane's time fit in its steady state.
#[derive(Debug, Clone)]
pub(super) struct LaneFits {
    /// Fit moment j of each lane.
    pub m: [F; 4],
    /// The fits' rings, interleaved: slot i of lane l is `ring[i * LANES + l]`. The lanes share
    /// the newest slot `head` (a lane's ring is rotated to it when loaded).
    pub ring: Vec<f64>,
    pub head: usize,
    pub pushes: [u64; LANES],
}

/// Each lane's last tick: the reading, the fit's value and slope (valid where `ticked`).
#[derive(Debug, Clone, Default)]
pub(super) struct LaneFitTicks {
    pub measured: F,
    pub value: F,
    pub slope: F,
    pub ticked: [bool; LANES],
}

impl SharedLanes for Lanes {
    fn shared_mut(&mut self) -> (&mut LaneTips, &mut LaneSpans, &mut LaneSums, &mut LaneRngs) {
        (&mut self.tip, &mut self.span, &mut self.sums, &mut self.rng)
    }

    fn shared(&self) -> (&LaneTips, &LaneSpans, &LaneSums, &LaneRngs) {
        (&self.tip, &self.span, &self.sums, &self.rng)
    }
}

impl Lanes {
    /// Empty lanes for fits of `window` samples.
    pub fn new(window: usize) -> Self {
        Self {
            tip: LaneTips::default(),
            span: LaneSpans::default(),
            bevel: [0.0; LANES],
            rng: [[0; LANES]; 4],
            fit: LaneFits {
                m: [[0.0; LANES]; 4],
                ring: vec![0.0; window * LANES],
                head: 0,
                pushes: [0; LANES],
            },
            sums: LaneSums::default(),
            last: LaneFitTicks::default(),
        }
    }
}

/// Why the kernel returned: a bit per lane.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Exits {
    /// Lanes whose next tick the general loop must take (nothing of it was done).
    pub before: u8,
    /// Lanes whose tick asked for a flip (the error sample and the angle check are left).
    pub flip: u8,
}

#[cfg(test)]
impl Exits {
    /// True when some lane left.
    pub fn any(&self) -> bool {
        (self.before | self.flip) != 0
    }
}

pub(super) fn mask(b: [bool; LANES]) -> u8 {
    b.iter()
        .enumerate()
        .fold(0, |m, (l, &x)| m | ((x as u8) << l))
}

/// Each lane's reading of `y_new` (the true y after the tick) with the Gaussian tracker's noise
/// `noise`, drawn from the generators `rng`: the generators after the draws and the readings,
/// exactly as `advanced_and_read` makes them lane by lane.
#[inline(always)]
pub(super) fn readings(noise: f64, rng: &[[u64; LANES]; 4], y_new: &F) -> ([[u64; LANES]; 4], F) {
    let mut s = *rng;
    let mut measured = *y_new;
    if noise > 0.0 {
        let mut bits = [0u64; LANES];
        for l in 0..LANES {
            bits[l] = s[0][l]
                .wrapping_add(s[3][l])
                .rotate_left(23)
                .wrapping_add(s[0][l]);
            let t = s[1][l] << 17;
            s[2][l] ^= s[0][l];
            s[3][l] ^= s[1][l];
            s[1][l] ^= s[2][l];
            s[0][l] ^= s[3][l];
            s[2][l] ^= t;
            s[3][l] = s[3][l].rotate_left(45);
        }
        let mut g = [0.0; LANES];
        let mut accepted = [false; LANES];
        for l in 0..LANES {
            (g[l], accepted[l]) = ziggurat::candidate(bits[l]);
        }
        if !accepted.iter().all(|&a| a) {
            for l in 0..LANES {
                if !accepted[l] {
                    // The tail or wedge test: rand_distr itself, from the state before.
                    let mut r = Xoshiro256pp::from_state(std::array::from_fn(|k| rng[k][l]));
                    g[l] = StandardNormal.sample(&mut r);
                    let st = r.state();
                    for k in 0..4 {
                        s[k][l] = st[k];
                    }
                }
            }
        }
        for l in 0..LANES {
            measured[l] = y_new[l] + noise * g[l];
        }
    }
    (s, measured)
}

/// The loop lane by lane: the reference the AVX2 kernel is tested against, and the kernel on
/// CPUs without AVX2.
pub(super) fn tick_portable(sh: &Shared, ln: &mut Lanes) -> Exits {
    let n = sh.window;
    let [c10, c20, c21, c30, c31, c32] = sh.coef;
    let [r0, r1] = sh.rows;
    let tan_warn_off = 0.9 * sh.tan_max;
    loop {
        // Before the tick: may every lane take it?
        let mut next = [0.0; LANES];
        let mut before = [false; LANES];
        let z_after = ln.tip.z_after(&ln.span);
        for l in 0..LANES {
            next[l] = ln.span.clock[l] * sh.period;
            before[l] = next[l] >= ln.span.limit[l]
                || z_after[l] >= ln.span.boundary[l]
                || ln.fit.pushes[l] + 1 == sh.recompute_every;
        }
        // The tip after the tick (y only: the reading needs it) and the reading.
        let y_new = ln.tip.y_after(&ln.span);
        let (s, measured) = readings(sh.noise, &ln.rng, &y_new);
        for l in 0..LANES {
            before[l] |= !measured[l].is_finite();
        }
        let before = mask(before);
        if before != 0 {
            return Exits {
                before,
                ..Exits::default()
            };
        }
        // Every lane takes the tick.
        ln.rng = s;
        ln.tip.advance(&mut ln.span, &next);
        let tan = ln.sums.pose_sample(&ln.tip);
        // The fit (`TimePolyfit::push_full`).
        ln.fit.head += 1;
        if ln.fit.head == n {
            ln.fit.head = 0;
        }
        let slots = &mut ln.fit.ring[ln.fit.head * LANES..(ln.fit.head + 1) * LANES];
        let mut leaving = [0.0; LANES];
        leaving.copy_from_slice(slots);
        slots.copy_from_slice(&measured);
        for p in &mut ln.fit.pushes {
            *p += 1;
        }
        let mut flip = [false; LANES];
        let mut outside = [false; LANES];
        for l in 0..LANES {
            let [m0, m1, m2, m3] = [
                ln.fit.m[0][l],
                ln.fit.m[1][l],
                ln.fit.m[2][l],
                ln.fit.m[3][l],
            ];
            let n1 = m1 + c10 * m0;
            let n2 = m2 + c20 * m0 + c21 * m1;
            let n3 = m3 + c30 * m0 + c31 * m1 + c32 * m2;
            let d = [
                m0 - leaving[l] + measured[l],
                n1 - leaving[l],
                n2 - leaving[l],
                n3 - leaving[l],
            ];
            (
                ln.fit.m[0][l],
                ln.fit.m[1][l],
                ln.fit.m[2][l],
                ln.fit.m[3][l],
            ) = (d[0], d[1], d[2], d[3]);
            let value = r0[0] * d[0] + r0[1] * d[1] + r0[2] * d[2] + r0[3] * d[3];
            let slope = r1[0] * d[0] + r1[1] * d[1] + r1[2] * d[2] + r1[3] * d[3];
            ln.last.measured[l] = measured[l];
            ln.last.value[l] = value;
            ln.last.slope[l] = slope;
            // `SlidingController::decide` on the time surface, and Table I.
            let s = sh.b * slope + sh.c * (value - sh.y_d);
            // Exactly the controller's `since < holdoff`, negated (true for NaN, as there).
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            let armed = !(next[l] - ln.span.sensing_since[l] < sh.holdoff);
            flip[l] = armed
                && ((s > sh.s_s && ln.bevel[l] != -1.0) || (s < -sh.s_s && ln.bevel[l] != 1.0));
            outside[l] = armed && s.abs() > sh.s_s;
        }
        ln.last.ticked = [true; LANES];
        // The error sample and the angle latch (`Session::check_angle` without an event: the
        // lanes' observer takes none), for lanes that keep their mode.
        for l in 0..LANES {
            if flip[l] {
                continue;
            }
            let e = ln.tip.py[l] - sh.y_d;
            ln.sums.tick_sample(
                l,
                e,
                outside[l],
                sh.period,
                tan[l],
                sh.tan_max,
                tan_warn_off,
            );
        }
        let flip = mask(flip);
        if flip != 0 {
            return Exits { before: 0, flip };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vector_and_portable_kernels_agree() {
        // Both compile the same source; on a CPU with AVX2 this checks the vector build.
        let sh = Shared {
            period: 0.05,
            y_d: 0.0,
            tan_max: 0.03,
            b: 15.0,
            c: 1.0,
            s_s: 1.0,
            holdoff: 0.0,
            noise: 0.08,
            coef: [0.01, 1e-4, 0.02, 1e-6, 3e-4, 0.03],
            rows: [[1.0, 2.0, -3.0, 0.0], [0.5, -1.0, 0.25, 0.0]],
            window: 8,
            recompute_every: 1 << 30,
        };
        let mut ln = Lanes::new(8);
        super::super::lane_state::test_lanes(&mut ln.tip, &mut ln.span, &mut ln.rng);
        ln.bevel = [1.0; LANES];
        let mut a = ln.clone();
        let mut b = ln;
        let (mut flips, mut stops) = (0, 0);
        for _ in 0..40 {
            let ea = super::super::paper::tick_lanes(&sh, &mut a);
            let eb = tick_portable(&sh, &mut b);
            assert!(ea.any());
            assert_eq!(ea, eb);
            (flips, stops) = (flips | ea.flip, stops | ea.before);
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
            // Take the flips as done and move the stops on, so both go on.
            for l in 0..LANES {
                if ea.flip & (1 << l) != 0 {
                    a.bevel[l] = -a.bevel[l];
                    b.bevel[l] = -b.bevel[l];
                }
                if ea.before & (1 << l) != 0 {
                    a.span.limit[l] += 1.25;
                    b.span.limit[l] += 1.25;
                }
            }
        }
        assert!(
            flips != 0 && stops != 0,
            "both kinds of exit were exercised"
        );
    }
}
