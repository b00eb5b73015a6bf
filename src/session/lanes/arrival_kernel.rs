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

use super::kernel::{Exits, mask, readings};
use super::lane_state::{F, LANES, LaneRngs, LaneSpans, LaneSums, LaneTips, SharedLanes};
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

/// The lanes' state, structure-of-arrays by concern: the tips, their spans, the generators,
/// the filters, the layers, the kept decisions, the metric sums and the last tick.
#[derive(Debug, Clone, Default)]
pub(super) struct ArrivalLanes {
    pub tip: LaneTips,
    pub span: LaneSpans,
    /// Generator state word k of each lane.
    pub rng: [[u64; LANES]; 4],
    pub filter: LaneFilters,
    pub layer: LaneLayers,
    pub kept: LaneKept,
    pub sums: LaneSums,
    pub last: LaneDecisions,
}

/// Each lane's tip filter: state (y, dy/dz, κ), covariance, refusals in a row, and the depth
/// of its last reading.
#[derive(Debug, Clone, Default)]
pub(super) struct LaneFilters {
    pub state: [F; 3],
    pub cov: [[F; 3]; 3],
    pub refused: [u32; LANES],
    pub at_depth: F,
}

/// Each lane's layer: its scale and depths, the bending direction's y and the scale times it.
#[derive(Debug, Clone, Default)]
pub(super) struct LaneLayers {
    pub scale: F,
    pub layer_start: F,
    pub layer_end: F,
    pub bend: F,
    pub bend_now: F,
}

/// Each lane's kept decision: its depth (−∞: none) and reason.
#[derive(Debug, Clone)]
pub(super) struct LaneKept {
    pub kept_until: F,
    pub kept_reason: [Reason; LANES],
}

impl Default for LaneKept {
    fn default() -> Self {
        Self {
            kept_until: [0.0; LANES],
            kept_reason: [Reason::Holdoff; LANES],
        }
    }
}

/// Each lane's last tick: the reading, s, the decision and whether s was past the band (valid
/// where `ticked`).
#[derive(Debug, Clone)]
pub(super) struct LaneDecisions {
    pub measured: F,
    pub s: F,
    pub action: [Action; LANES],
    pub reason: [Reason; LANES],
    pub outside: [bool; LANES],
    pub ticked: [bool; LANES],
}

impl Default for LaneDecisions {
    fn default() -> Self {
        Self {
            measured: [0.0; LANES],
            s: [0.0; LANES],
            action: [Action::Keep; LANES],
            reason: [Reason::Holdoff; LANES],
            outside: [false; LANES],
            ticked: [false; LANES],
        }
    }
}

impl SharedLanes for ArrivalLanes {
    fn shared_mut(&mut self) -> (&mut LaneTips, &mut LaneSpans, &mut LaneSums, &mut LaneRngs) {
        (&mut self.tip, &mut self.span, &mut self.sums, &mut self.rng)
    }

    fn shared(&self) -> (&LaneTips, &LaneSpans, &LaneSums, &LaneRngs) {
        (&self.tip, &self.span, &self.sums, &self.rng)
    }
}

impl ArrivalLanes {
    /// Empty lanes.
    pub fn new() -> Self {
        Self::default()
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
        let depth = ln.tip.z_after(&ln.span);
        let mut before = [false; LANES];
        for l in 0..LANES {
            next[l] = ln.span.clock[l] * sh.period;
            before[l] = next[l] >= ln.span.limit[l]
                || depth[l] >= ln.span.boundary[l]
                || depth[l] >= ln.layer.layer_end[l]
                || depth[l] < ln.layer.layer_start[l];
        }
        let y_new = ln.tip.y_after(&ln.span);
        let (rng, measured) = readings(sh.noise, &ln.rng, &y_new);
        // The filter's step (`ArrivalLaw::observe`, `TipFilter::predict`) on copies.
        // Written entry by entry from the lanes' own (a copy of the whole covariance is a call
        // to memcpy at every tick).
        let mut st = ln.filter.state;
        let o = &ln.filter.cov;
        let mut c = [[[0.0; LANES]; 3]; 3];
        let mut dz = [0.0; LANES];
        for l in 0..LANES {
            dz[l] = depth[l] - ln.filter.at_depth[l];
            let m = st[1][l];
            let m2 = 0.0 * 0.0 + m * m;
            let g = ln.layer.scale[l] * (1.0 + m2 * (1.5 + 0.375 * m2));
            let by = ln.layer.bend[l] * g;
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
            let h_k = 0.5 * ln.layer.bend_now[l] * behind * behind;
            let predicted = st[0][l] - behind * st[1][l] + h_k * st[2][l];
            innovation[l] = measured[l] - predicted;
            for i in 0..3 {
                ph[i][l] = c[i][0][l] - behind * c[i][1][l] + h_k * c[i][2][l];
            }
            let s = ph[0][l] - behind * ph[1][l] + h_k * ph[2][l] + k.variance;
            let refused = s.is_nan()
                || s <= 0.0
                || (innovation[l] * innovation[l] > GATE_SIGMAS * GATE_SIGMAS * s
                    && ln.filter.refused[l] < MAX_REFUSED);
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
        ln.tip.advance(&mut ln.span, &next);
        let tan = ln.sums.pose_sample(&ln.tip);
        for l in 0..LANES {
            for i in 0..3 {
                st[i][l] += ph[i][l] * inv[l] * innovation[l];
            }
            for i in 0..3 {
                let gi = ph[i][l] * inv[l];
                for j in 0..3 {
                    ln.filter.cov[i][j][l] = c[i][j][l] - gi * ph[j][l];
                }
            }
        }
        ln.filter.state = st;
        ln.filter.refused = [0; LANES];
        ln.filter.at_depth = depth;
        ln.last.measured = measured;
        ln.last.ticked = [true; LANES];
        // The paper's s on the filter's estimate, and the decision.
        let mut armed = [false; LANES];
        for l in 0..LANES {
            let e = st[0][l] - k.want_y;
            let de_dt = st[1][l] * speed - 0.0 * speed;
            ln.last.s[l] = k.b * de_dt + k.c * e;
            // Exactly the controller side's `since < holdoff`, negated.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            let past = !(next[l] - ln.span.sensing_since[l] < k.holdoff);
            armed[l] = past;
            ln.last.outside[l] = past && ln.last.s[l].abs() > k.s_s;
        }
        let mut flip = [false; LANES];
        for l in 0..LANES {
            (ln.last.action[l], ln.last.reason[l]) = if !armed[l] {
                (Action::Keep, Reason::Holdoff)
            } else if depth[l] < ln.kept.kept_until[l] {
                (Action::Keep, ln.kept.kept_reason[l])
            } else {
                let reading = LaneReading {
                    state: [st[0][l], st[1][l], st[2][l]],
                    covariance: std::array::from_fn(|i| {
                        std::array::from_fn(|j| ln.filter.cov[i][j][l])
                    }),
                    time: next[l],
                    since: next[l] - ln.span.sensing_since[l],
                    depth: depth[l],
                };
                let (action, reason, until, kept) = decide(l, &reading);
                (ln.kept.kept_until[l], ln.kept.kept_reason[l]) = (until, kept);
                (action, reason)
            };
            flip[l] = ln.last.action[l] != Action::Keep;
        }
        // The error sample, the band and the angle latch, for lanes that keep their mode.
        for l in 0..LANES {
            if flip[l] {
                continue;
            }
            let e = ln.tip.py[l] - sh.y_d;
            ln.sums.tick_sample(
                l,
                e,
                ln.last.outside[l],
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
        super::super::lane_state::test_lanes(&mut ln.tip, &mut ln.span, &mut ln.rng);
        for l in 0..LANES {
            ln.tip.pz[l] = 20.0;
            (ln.layer.layer_start[l], ln.layer.layer_end[l]) = (0.0, 1e9);
            ln.filter.at_depth[l] = 19.9;
            (ln.layer.scale[l], ln.layer.bend[l], ln.layer.bend_now[l]) = (1.0, 1.0, 1.0);
            ln.filter.state[2][l] = 0.003;
            for i in 0..3 {
                ln.filter.cov[i][i][l] = [0.01, 1e-4, 4e-7][i];
            }
            ln.kept.kept_until[l] = f64::NEG_INFINITY;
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
                    a.layer.bend[l] = -a.layer.bend[l];
                    b.layer.bend[l] = -b.layer.bend[l];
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
