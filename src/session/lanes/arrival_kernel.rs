//! The arrival law's lock-step tick of [`LANES`] trials: `cruise_arrival.rs`'s period (the
//! arc, the reading, the tip filter's predict and update, the paper's s for the band, the
//! metric samples) with every lane's arithmetic in the same order as the scalar code's
//! (`TipFilter::predict` and `update` for one axis, `ArrivalLaw::observe`,
//! `Steering::on_arrival_reading`), so the results are the scalar loop's to the last bit. The
//! filters' dependency chains of four trials run side by side instead of one after another.
//!
//! A decision past the depth a kept one holds to goes back to the lane's own session (the
//! `decide` callback), which decides exactly as reading by reading. A lane leaves before a
//! tick it cannot take here (its stop, a layer, a reading the gate would refuse or that is not
//! finite, no depth gained), or after a tick whose decision is a rotation.

// Lane loops index several arrays with the same lane: the index form is the vector form.
#![allow(clippy::needless_range_loop)]

use super::kernel::{Exits, F, LANES, mask, readings};
use crate::control::{Action, Reason};
use crate::steering::{ArrivalLaneConstants, TipFilter};

const GATE_SIGMAS: f64 = TipFilter::<3>::GATE_SIGMAS;
const MAX_REFUSED: u32 = TipFilter::<3>::MAX_REFUSED;

/// What every lane shares: the scenario's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ArrivalShared {
    /// Tracker period, s.
    pub period: f64,
    /// Target deflection y_d, mm (the metric's).
    pub y_d: f64,
    /// tan θ*, the angle warning's limit.
    pub tan_max: f64,
    /// Tracker noise std, mm.
    pub noise: f64,
    /// Insertion speed, mm/s.
    pub speed: f64,
    /// The law's.
    pub law: ArrivalLaneConstants,
}

/// A lane's reading handed to its session for a decision: the filter's numbers after it
/// (state y, dy/dz, κ; covariance), its delivery time and time since sensing started, s, and
/// the tip's depth, mm.
#[derive(Debug, Clone, Copy)]
pub(super) struct LaneReading {
    pub state: [f64; 3],
    pub covariance: [[f64; 3]; 3],
    pub time: f64,
    pub since: f64,
    pub depth: f64,
}

/// A session's decision on a [`LaneReading`]: the action, its reason, and the decision it now
/// keeps (depth mm, −∞ for none, and reason).
pub(super) type LaneDecision = (Action, Reason, f64, Reason);

/// The lanes' state, one entry per lane: the tip (position p, body axes y and z), one period's
/// arc, the stop time and depth, the clock, the generators, the filter, the layer's scale, the
/// kept decision, the metric sums and the last tick's reading and decision.
#[derive(Debug, Clone)]
pub(super) struct ArrivalLanes {
    pub px: F,
    pub py: F,
    pub pz: F,
    pub yx: F,
    pub yy: F,
    pub yz: F,
    pub zx: F,
    pub zy: F,
    pub zz: F,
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
    /// Generator state word k of each lane.
    pub rng: [[u64; LANES]; 4],
    /// The filter: state (y, dy/dz, κ) and covariance, refusals in a row, its reading's depth.
    pub state: [F; 3],
    pub cov: [[F; 3]; 3],
    pub refused: [u32; LANES],
    pub at_depth: F,
    /// The layer: its scale and depths, the bending direction's y and the scale times it.
    pub scale: F,
    pub layer_start: F,
    pub layer_end: F,
    pub bend: F,
    pub bend_now: F,
    /// The kept decision: its depth (−∞: none) and reason.
    pub kept_until: F,
    pub kept_reason: [Reason; LANES],
    pub sum_abs: F,
    pub sum_sq: F,
    pub max_abs: F,
    pub max_tan: F,
    pub max_x: F,
    /// Time past Table I's band after the hold-off, s.
    pub band: F,
    pub count: [u64; LANES],
    pub warned: [bool; LANES],
    /// The last tick's reading, s, decision and band (valid where `ticked`).
    pub measured: F,
    pub s: F,
    pub action: [Action; LANES],
    pub reason: [Reason; LANES],
    pub outside: [bool; LANES],
    pub ticked: [bool; LANES],
}

impl ArrivalLanes {
    /// Empty lanes.
    pub fn new() -> Self {
        let z = [0.0; LANES];
        Self {
            px: z,
            py: z,
            pz: z,
            yx: z,
            yy: z,
            yz: z,
            zx: z,
            zy: z,
            zz: z,
            along: z,
            toward: z,
            cos_phi: z,
            sin_phi: z,
            limit: z,
            boundary: z,
            clock: z,
            time: z,
            sensing_since: z,
            rng: [[0; LANES]; 4],
            state: [z; 3],
            cov: [[z; 3]; 3],
            refused: [0; LANES],
            at_depth: z,
            scale: z,
            layer_start: z,
            layer_end: z,
            bend: z,
            bend_now: z,
            kept_until: z,
            kept_reason: [Reason::Holdoff; LANES],
            sum_abs: z,
            sum_sq: z,
            max_abs: z,
            max_tan: z,
            max_x: z,
            band: z,
            count: [0; LANES],
            warned: [false; LANES],
            measured: z,
            s: z,
            action: [Action::Keep; LANES],
            reason: [Reason::Holdoff; LANES],
            outside: [false; LANES],
            ticked: [false; LANES],
        }
    }
}

/// Tick every lane until one leaves, vectorised for AVX2 where the CPU has it; `decide` is
/// lane `l`'s session deciding on a reading.
pub(super) fn tick<D: FnMut(usize, &LaneReading) -> LaneDecision>(
    sh: &ArrivalShared,
    ln: &mut ArrivalLanes,
    decide: &mut D,
) -> Exits {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { tick_avx2(sh, ln, decide) };
    }
    ticks(sh, ln, decide)
}

/// [`ticks`] compiled for AVX2: the same source, each lane loop one vector instruction.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn tick_avx2<D: FnMut(usize, &LaneReading) -> LaneDecision>(
    sh: &ArrivalShared,
    ln: &mut ArrivalLanes,
    decide: &mut D,
) -> Exits {
    ticks(sh, ln, decide)
}

/// The loop lane by lane.
#[inline(always)]
pub(super) fn ticks<D: FnMut(usize, &LaneReading) -> LaneDecision>(
    sh: &ArrivalShared,
    ln: &mut ArrivalLanes,
    decide: &mut D,
) -> Exits {
    let k = &sh.law;
    let tan_warn_off = 0.9 * sh.tan_max;
    let speed = sh.speed;
    loop {
        // Before the tick: may every lane take it? The tip's depth after it, and the reading.
        let mut next = [0.0; LANES];
        let mut depth = [0.0; LANES];
        let mut before = [false; LANES];
        for l in 0..LANES {
            next[l] = ln.clock[l] * sh.period;
            depth[l] = ln.pz[l] + (ln.zz[l] * ln.along[l] + ln.yz[l] * ln.toward[l]);
            before[l] = next[l] >= ln.limit[l]
                || depth[l] >= ln.boundary[l]
                || depth[l] >= ln.layer_end[l]
                || depth[l] < ln.layer_start[l];
        }
        let mut y_new = [0.0; LANES];
        for l in 0..LANES {
            y_new[l] = ln.py[l] + (ln.zy[l] * ln.along[l] + ln.yy[l] * ln.toward[l]);
        }
        let (rng, measured) = readings(sh.noise, &ln.rng, &y_new);
        // The filter's step (`ArrivalLaw::observe`, `TipFilter::predict`) on copies.
        // Written entry by entry from the lanes' own (a copy of the whole covariance is a call
        // to memcpy at every tick).
        let mut st = ln.state;
        let o = &ln.cov;
        let mut c = [[[0.0; LANES]; 3]; 3];
        let mut dz = [0.0; LANES];
        for l in 0..LANES {
            dz[l] = depth[l] - ln.at_depth[l];
            let m = st[1][l];
            let m2 = 0.0 * 0.0 + m * m;
            let g = ln.scale[l] * (1.0 + m2 * (1.5 + 0.375 * m2));
            let by = ln.bend[l] * g;
            let (dz, kappa) = (dz[l], st[2][l]);
            let half_dz2 = 0.5 * dz * dz;
            st[0][l] += st[1][l] * dz + by * kappa * half_dz2;
            st[1][l] += by * kappa * dz;
            // P ← F·P·Fᵀ as `TipFilter::predict` makes it: the rows, then the columns.
            let (c1, c2) = (by * half_dz2, by * dz);
            for j in 0..3 {
                let (cp, cm, ck) = (o[0][j][l], o[1][j][l], o[2][j][l]);
                c[0][j][l] = cp + (dz * cm + c1 * ck);
                c[1][j][l] = cm + c2 * ck;
                c[2][j][l] = ck;
            }
            for i in 0..3 {
                let (cp, cm, ck) = (c[i][0][l], c[i][1][l], c[i][2][l]);
                c[i][0][l] = cp + (dz * cm + c1 * ck);
                c[i][1][l] = cm + c2 * ck;
            }
            c[1][1][l] += k.noise_slope * dz;
            c[2][2][l] += k.noise_curvature * dz;
        }
        // The update (`TipFilter::update` on y, the shaft `behind` the tip).
        let mut ph = [[0.0; LANES]; 3];
        let mut inv = [0.0; LANES];
        let mut innovation = [0.0; LANES];
        for l in 0..LANES {
            let behind = k.behind.min(depth[l].max(0.0));
            let h_k = 0.5 * ln.bend_now[l] * behind * behind;
            let predicted = st[0][l] - behind * st[1][l] + h_k * st[2][l];
            innovation[l] = measured[l] - predicted;
            for i in 0..3 {
                ph[i][l] = c[i][0][l] - behind * c[i][1][l] + h_k * c[i][2][l];
            }
            let s = ph[0][l] - behind * ph[1][l] + h_k * ph[2][l] + k.variance;
            let refused = s.is_nan()
                || s <= 0.0
                || (innovation[l] * innovation[l] > GATE_SIGMAS * GATE_SIGMAS * s
                    && ln.refused[l] < MAX_REFUSED);
            // No depth gained (NaN too): the filter would skip its step.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            let still = !(dz[l] > 0.0);
            before[l] |= !measured[l].is_finite() || still || refused;
            inv[l] = 1.0 / s;
        }
        let before = mask(before);
        if before != 0 {
            return Exits {
                before,
                ..Exits::default()
            };
        }
        // Every lane takes the tick.
        ln.rng = rng;
        for l in 0..LANES {
            let (y_b, z_b) = (
                [ln.yx[l], ln.yy[l], ln.yz[l]],
                [ln.zx[l], ln.zy[l], ln.zz[l]],
            );
            let (a, t, co, si) = (ln.along[l], ln.toward[l], ln.cos_phi[l], ln.sin_phi[l]);
            ln.px[l] += z_b[0] * a + y_b[0] * t;
            ln.py[l] += z_b[1] * a + y_b[1] * t;
            ln.pz[l] += z_b[2] * a + y_b[2] * t;
            ln.zx[l] = z_b[0] * co + y_b[0] * si;
            ln.zy[l] = z_b[1] * co + y_b[1] * si;
            ln.zz[l] = z_b[2] * co + y_b[2] * si;
            ln.yx[l] = y_b[0] * co - z_b[0] * si;
            ln.yy[l] = y_b[1] * co - z_b[1] * si;
            ln.yz[l] = y_b[2] * co - z_b[2] * si;
            ln.time[l] = next[l];
            ln.clock[l] += 1.0;
        }
        let mut tan = [0.0; LANES];
        for l in 0..LANES {
            tan[l] = (ln.zy[l] / ln.zz[l]).abs();
            ln.max_tan[l] = ln.max_tan[l].max(tan[l]);
            ln.max_x[l] = ln.max_x[l].max(ln.px[l].abs());
        }
        for l in 0..LANES {
            for i in 0..3 {
                st[i][l] += ph[i][l] * inv[l] * innovation[l];
            }
            for i in 0..3 {
                let gi = ph[i][l] * inv[l];
                for j in 0..3 {
                    ln.cov[i][j][l] = c[i][j][l] - gi * ph[j][l];
                }
            }
        }
        ln.state = st;
        ln.refused = [0; LANES];
        ln.at_depth = depth;
        ln.measured = measured;
        ln.ticked = [true; LANES];
        // The paper's s on the filter's estimate, and the decision.
        let mut armed = [false; LANES];
        for l in 0..LANES {
            let e = st[0][l] - k.want_y;
            let de_dt = st[1][l] * speed - 0.0 * speed;
            ln.s[l] = k.b * de_dt + k.c * e;
            // Exactly the controller side's `since < holdoff`, negated.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            let past = !(next[l] - ln.sensing_since[l] < k.holdoff);
            armed[l] = past;
            ln.outside[l] = past && ln.s[l].abs() > k.s_s;
        }
        let mut flip = [false; LANES];
        for l in 0..LANES {
            (ln.action[l], ln.reason[l]) = if !armed[l] {
                (Action::Keep, Reason::Holdoff)
            } else if depth[l] < ln.kept_until[l] {
                (Action::Keep, ln.kept_reason[l])
            } else {
                let reading = LaneReading {
                    state: [st[0][l], st[1][l], st[2][l]],
                    covariance: std::array::from_fn(|i| std::array::from_fn(|j| ln.cov[i][j][l])),
                    time: next[l],
                    since: next[l] - ln.sensing_since[l],
                    depth: depth[l],
                };
                let (action, reason, until, kept) = decide(l, &reading);
                (ln.kept_until[l], ln.kept_reason[l]) = (until, kept);
                (action, reason)
            };
            flip[l] = ln.action[l] != Action::Keep;
        }
        // The error sample, the band and the angle latch, for lanes that keep their mode.
        for l in 0..LANES {
            if flip[l] {
                continue;
            }
            let e = ln.py[l] - sh.y_d;
            let a = e.abs();
            ln.sum_abs[l] += a;
            ln.sum_sq[l] += e * e;
            ln.count[l] += 1;
            ln.max_abs[l] = ln.max_abs[l].max(a);
            if ln.outside[l] {
                ln.band[l] += sh.period;
            }
            if !ln.warned[l] && tan[l] > sh.tan_max {
                ln.warned[l] = true;
            } else if tan[l] < tan_warn_off {
                ln.warned[l] = false;
            }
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
    use crate::sensing::rng::Xoshiro256pp;

    #[test]
    fn the_vector_and_portable_builds_agree() {
        // Both compile the same source; on a CPU with AVX2 this checks the vector build.
        let sh = ArrivalShared {
            period: 0.05,
            y_d: 0.0,
            tan_max: 0.03,
            noise: 0.08,
            speed: 2.0,
            law: ArrivalLaneConstants {
                behind: 0.0,
                variance: 0.0064,
                noise_slope: 1e-8,
                noise_curvature: 1e-12,
                want_y: 0.0,
                b: 15.0,
                c: 1.0,
                s_s: 1.0,
                holdoff: 0.5,
            },
        };
        let mut ln = ArrivalLanes::new();
        for l in 0..LANES {
            ln.zz[l] = 1.0;
            ln.yy[l] = 1.0;
            ln.pz[l] = 20.0;
            ln.along[l] = 0.1;
            ln.toward[l] = 1e-4 * (l as f64 + 1.0);
            ln.cos_phi[l] = (0.002f64 * (l as f64 + 1.0)).cos();
            ln.sin_phi[l] = (0.002f64 * (l as f64 + 1.0)).sin();
            ln.limit[l] = 0.05 * (30.0 + 10.0 * l as f64);
            (ln.boundary[l], ln.layer_start[l], ln.layer_end[l]) = (1e9, 0.0, 1e9);
            ln.at_depth[l] = 19.9;
            (ln.scale[l], ln.bend[l], ln.bend_now[l]) = (1.0, 1.0, 1.0);
            ln.state[2][l] = 0.003;
            for i in 0..3 {
                ln.cov[i][i][l] = [0.01, 1e-4, 4e-7][i];
            }
            ln.kept_until[l] = f64::NEG_INFINITY;
            let st = Xoshiro256pp::seed_from_u64(l as u64).state();
            for (k, w) in st.into_iter().enumerate() {
                ln.rng[k][l] = w;
            }
        }
        // A stand-in for the sessions: rotate when the estimate is past 0.05 mm, else keep
        // for 0.3 mm.
        let mut decide = |_: usize, r: &LaneReading| -> LaneDecision {
            if r.state[0].abs() > 0.05 {
                (
                    Action::Flip,
                    Reason::ArrivalRotateNow,
                    f64::NEG_INFINITY,
                    Reason::Holdoff,
                )
            } else {
                (
                    Action::Keep,
                    Reason::ArrivalKeepIsBest,
                    r.depth + 0.3,
                    Reason::ArrivalKeepIsBest,
                )
            }
        };
        let (mut a, mut b) = (ln.clone(), ln);
        let (mut flips, mut stops) = (0, 0);
        for _ in 0..40 {
            let ea = tick(&sh, &mut a, &mut decide);
            let eb = ticks(&sh, &mut b, &mut decide);
            assert_eq!(ea, eb);
            (flips, stops) = (flips | ea.flip, stops | ea.before);
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
            // Take the flips as done and move the stops on, so both go on.
            for l in 0..LANES {
                if ea.flip & (1 << l) != 0 {
                    a.bend[l] = -a.bend[l];
                    b.bend[l] = -b.bend[l];
                }
                if ea.before & (1 << l) != 0 {
                    a.limit[l] += 1.25;
                    b.limit[l] += 1.25;
                }
            }
        }
        assert!(
            flips != 0 && stops != 0,
            "both kinds of exit were exercised"
        );
    }
}
