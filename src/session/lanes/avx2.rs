//! [`ticks`](super::kernel) written with AVX2 intrinsics: one `__m256d` per quantity, the four
//! lanes' state in registers for the whole loop. Every line is the portable kernel's line on
//! four lanes at once, in the same order (no fused multiply-add), so the two agree bit for bit
//! (tested). Only the fit's ring (one slot per lane and tick) and the rare ziggurat rejections
//! are done lane by lane.

use std::arch::x86_64::*;

use rand_distr::{Distribution, StandardNormal};

use super::kernel::{Exits, Lanes, Shared};
use super::lane_state::LANES;
use super::ziggurat::ZIG_NORM_X;
use crate::sensing::rng::Xoshiro256pp;

macro_rules! ld {
    ($a:expr) => {
        // SAFETY: `$a` is a `[f64; LANES]`, four contiguous f64.
        unsafe { _mm256_loadu_pd($a.as_ptr()) }
    };
}
macro_rules! st {
    ($a:expr, $v:expr) => {
        // SAFETY: as for `ld`.
        unsafe { _mm256_storeu_pd($a.as_mut_ptr(), $v) }
    };
}

#[inline(always)]
fn rotl<const L: i32, const R: i32>(x: __m256i) -> __m256i {
    // SAFETY: AVX2 is enabled in every caller (`run`).
    unsafe { _mm256_or_si256(_mm256_slli_epi64::<L>(x), _mm256_srli_epi64::<R>(x)) }
}

/// The ziggurat's tail or wedge test for the lanes not in `accepted`: `rand_distr` itself, from
/// each lane's state before the draw. Out of line, so the loop keeps its registers.
#[cold]
#[inline(never)]
#[target_feature(enable = "avx2")]
fn reject(accepted: i32, before: &[__m256i; 4], after: &mut [__m256i; 4], g: &mut __m256d) {
    let mut g_lanes = [0.0; LANES];
    st!(g_lanes, *g);
    let mut words = [[0u64; LANES]; 4];
    let mut old = [[0u64; LANES]; 4];
    for k in 0..4 {
        // SAFETY: four u64 each.
        unsafe {
            _mm256_storeu_si256(words[k].as_mut_ptr().cast(), after[k]);
            _mm256_storeu_si256(old[k].as_mut_ptr().cast(), before[k]);
        }
    }
    for l in 0..LANES {
        if accepted & (1 << l) == 0 {
            let mut r = Xoshiro256pp::from_state(std::array::from_fn(|k| old[k][l]));
            g_lanes[l] = StandardNormal.sample(&mut r);
            for (k, w) in r.state().into_iter().enumerate() {
                words[k][l] = w;
            }
        }
    }
    *g = ld!(g_lanes);
    // SAFETY: four u64 each.
    *after = std::array::from_fn(|k| unsafe { _mm256_loadu_si256(words[k].as_ptr().cast()) });
}

/// The lock-step loop on AVX2. Callers must have checked that the CPU has AVX2.
#[target_feature(enable = "avx2")]
pub(super) fn tick(sh: &Shared, ln: &mut Lanes) -> Exits {
    let n = sh.window;
    let splat = |x: f64| _mm256_set1_pd(x);
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fff_ffff_ffff_ffff));
    let abs = |x: __m256d| _mm256_and_pd(x, abs_mask);
    let (period, y_d, tan_max) = (splat(sh.period), splat(sh.y_d), splat(sh.tan_max));
    let tan_off = splat(0.9 * sh.tan_max);
    let (b, c, s_s, neg_s_s) = (splat(sh.b), splat(sh.c), splat(sh.s_s), splat(-sh.s_s));
    let holdoff = splat(sh.holdoff);
    let noise = splat(sh.noise);
    let [c10, c20, c21, c30, c31, c32] = sh.coef.map(splat);
    let [r0, r1] = sh.rows.map(|r| r.map(splat));
    let (one, minus_one, three) = (splat(1.0), splat(-1.0), splat(3.0));
    let inf = splat(f64::INFINITY);
    let low_byte = _mm256_set1_epi64x(0xff);
    let exponent = _mm256_set1_epi64x((1023 + 1) << 52);

    let (mut px, mut py, mut pz) = (ld!(ln.tip.px), ld!(ln.tip.py), ld!(ln.tip.pz));
    let (mut yx, mut yy, mut yz) = (ld!(ln.tip.yx), ld!(ln.tip.yy), ld!(ln.tip.yz));
    let (mut zx, mut zy, mut zz) = (ld!(ln.tip.zx), ld!(ln.tip.zy), ld!(ln.tip.zz));
    let (along, toward) = (ld!(ln.span.along), ld!(ln.span.toward));
    let (cos_phi, sin_phi) = (ld!(ln.span.cos_phi), ld!(ln.span.sin_phi));
    let (limit, boundary) = (ld!(ln.span.limit), ld!(ln.span.boundary));
    let (sensing_since, bevel) = (ld!(ln.span.sensing_since), ld!(ln.bevel));
    let mut clock = ld!(ln.span.clock);
    // SAFETY: each `ln.rng[k]` is four contiguous u64.
    let mut s: [__m256i; 4] =
        std::array::from_fn(|k| unsafe { _mm256_loadu_si256(ln.rng[k].as_ptr().cast()) });
    let mut m: [__m256d; 4] = std::array::from_fn(|j| ld!(ln.fit.m[j]));
    let (mut sum_abs, mut sum_sq, mut max_abs) = (
        ld!(ln.sums.sum_abs),
        ld!(ln.sums.sum_sq),
        ld!(ln.sums.max_abs),
    );
    let (mut max_tan, mut max_x) = (ld!(ln.sums.max_tan), ld!(ln.sums.max_x));
    let mut band = ld!(ln.sums.band);
    let warned_f: [f64; LANES] = ln
        .sums
        .warned
        .map(|w| if w { f64::from_bits(u64::MAX) } else { 0.0 });
    let mut warned = ld!(warned_f);
    let mut ticked = false;
    // SAFETY (loads below): each array is four contiguous u64.
    let mut pushes = unsafe { _mm256_loadu_si256(ln.fit.pushes.as_ptr().cast()) };
    let mut count = unsafe { _mm256_loadu_si256(ln.sums.count.as_ptr().cast()) };
    let recompute_every = _mm256_set1_epi64x(sh.recompute_every as i64);
    let one_i = _mm256_set1_epi64x(1);
    let mut head = ln.fit.head;
    assert_eq!(ln.fit.ring.len(), n * LANES);
    let ring = ln.fit.ring.as_mut_ptr();

    let exits = loop {
        let next = _mm256_mul_pd(clock, period);
        let z_after = _mm256_add_pd(
            pz,
            _mm256_add_pd(_mm256_mul_pd(zz, along), _mm256_mul_pd(yz, toward)),
        );
        let recompute = _mm256_castsi256_pd(_mm256_cmpeq_epi64(
            _mm256_add_epi64(pushes, one_i),
            recompute_every,
        ));
        let mut before = _mm256_movemask_pd(_mm256_or_pd(
            _mm256_or_pd(
                _mm256_cmp_pd::<_CMP_GE_OQ>(next, limit),
                _mm256_cmp_pd::<_CMP_GE_OQ>(z_after, boundary),
            ),
            recompute,
        )) as u8;
        let y_new = _mm256_add_pd(
            py,
            _mm256_add_pd(_mm256_mul_pd(zy, along), _mm256_mul_pd(yy, toward)),
        );
        let mut s_new = s;
        let mut measured = y_new;
        if sh.noise > 0.0 {
            let [s0, s1, s2, s3] = s;
            let bits = _mm256_add_epi64(rotl::<23, 41>(_mm256_add_epi64(s0, s3)), s0);
            let t = _mm256_slli_epi64::<17>(s1);
            let n2 = _mm256_xor_si256(s2, s0);
            let n3 = _mm256_xor_si256(s3, s1);
            let n1 = _mm256_xor_si256(s1, n2);
            let n0 = _mm256_xor_si256(s0, n3);
            s_new = [n0, n1, _mm256_xor_si256(n2, t), rotl::<45, 19>(n3)];
            let i = _mm256_and_si256(bits, low_byte);
            let u = _mm256_sub_pd(
                _mm256_castsi256_pd(_mm256_or_si256(_mm256_srli_epi64::<12>(bits), exponent)),
                three,
            );
            // SAFETY: i ≤ 255 and the table has 257 entries, so i and i + 1 are in bounds.
            let (x_i, x_next) = unsafe {
                (
                    _mm256_i64gather_pd::<8>(ZIG_NORM_X.as_ptr(), i),
                    _mm256_i64gather_pd::<8>(ZIG_NORM_X.as_ptr().add(1), i),
                )
            };
            let mut g = _mm256_mul_pd(u, x_i);
            let accepted = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(abs(g), x_next));
            if accepted != 0b1111 {
                reject(accepted, &s, &mut s_new, &mut g);
            }
            measured = _mm256_add_pd(y_new, _mm256_mul_pd(noise, g));
        }
        before |= _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NLT_UQ>(abs(measured), inf)) as u8;
        if before != 0 {
            break Exits {
                before,
                ..Exits::default()
            };
        }
        // Every lane takes the tick.
        s = s_new;
        ticked = true;
        px = _mm256_add_pd(
            px,
            _mm256_add_pd(_mm256_mul_pd(zx, along), _mm256_mul_pd(yx, toward)),
        );
        py = _mm256_add_pd(
            py,
            _mm256_add_pd(_mm256_mul_pd(zy, along), _mm256_mul_pd(yy, toward)),
        );
        pz = _mm256_add_pd(
            pz,
            _mm256_add_pd(_mm256_mul_pd(zz, along), _mm256_mul_pd(yz, toward)),
        );
        let (ox, oy, oz) = (zx, zy, zz);
        zx = _mm256_add_pd(_mm256_mul_pd(ox, cos_phi), _mm256_mul_pd(yx, sin_phi));
        zy = _mm256_add_pd(_mm256_mul_pd(oy, cos_phi), _mm256_mul_pd(yy, sin_phi));
        zz = _mm256_add_pd(_mm256_mul_pd(oz, cos_phi), _mm256_mul_pd(yz, sin_phi));
        yx = _mm256_sub_pd(_mm256_mul_pd(yx, cos_phi), _mm256_mul_pd(ox, sin_phi));
        yy = _mm256_sub_pd(_mm256_mul_pd(yy, cos_phi), _mm256_mul_pd(oy, sin_phi));
        yz = _mm256_sub_pd(_mm256_mul_pd(yz, cos_phi), _mm256_mul_pd(oz, sin_phi));
        clock = _mm256_add_pd(clock, one);
        let tan = abs(_mm256_div_pd(zy, zz));
        max_tan = _mm256_max_pd(tan, max_tan);
        max_x = _mm256_max_pd(abs(px), max_x);
        // The fit (`TimePolyfit::push_full`): the lanes' slots are one vector.
        head += 1;
        if head == n {
            head = 0;
        }
        // SAFETY: head < n and the ring holds n · LANES values.
        let slot = unsafe { ring.add(head * LANES) };
        let leaving = unsafe { _mm256_loadu_pd(slot) };
        unsafe { _mm256_storeu_pd(slot, measured) };
        pushes = _mm256_add_epi64(pushes, one_i);
        let [m0, m1, m2, m3] = m;
        let n1 = _mm256_add_pd(m1, _mm256_mul_pd(c10, m0));
        let n2 = _mm256_add_pd(
            _mm256_add_pd(m2, _mm256_mul_pd(c20, m0)),
            _mm256_mul_pd(c21, m1),
        );
        let n3 = _mm256_add_pd(
            _mm256_add_pd(
                _mm256_add_pd(m3, _mm256_mul_pd(c30, m0)),
                _mm256_mul_pd(c31, m1),
            ),
            _mm256_mul_pd(c32, m2),
        );
        m = [
            _mm256_add_pd(_mm256_sub_pd(m0, leaving), measured),
            _mm256_sub_pd(n1, leaving),
            _mm256_sub_pd(n2, leaving),
            _mm256_sub_pd(n3, leaving),
        ];
        let dot = |r: [__m256d; 4]| {
            _mm256_add_pd(
                _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(r[0], m[0]), _mm256_mul_pd(r[1], m[1])),
                    _mm256_mul_pd(r[2], m[2]),
                ),
                _mm256_mul_pd(r[3], m[3]),
            )
        };
        let (value, slope) = (dot(r0), dot(r1));
        // Stored, not carried: fewer registers to spill.
        st!(ln.last.measured, measured);
        st!(ln.last.value, value);
        st!(ln.last.slope, slope);
        // `SlidingController::decide` on the time surface, and Table I.
        let surface = _mm256_add_pd(
            _mm256_mul_pd(b, slope),
            _mm256_mul_pd(c, _mm256_sub_pd(value, y_d)),
        );
        let armed = _mm256_cmp_pd::<_CMP_NLT_UQ>(_mm256_sub_pd(next, sensing_since), holdoff);
        let up = _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_GT_OQ>(surface, s_s),
            _mm256_cmp_pd::<_CMP_NEQ_UQ>(bevel, minus_one),
        );
        let down = _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_LT_OQ>(surface, neg_s_s),
            _mm256_cmp_pd::<_CMP_NEQ_UQ>(bevel, one),
        );
        let flip = _mm256_and_pd(armed, _mm256_or_pd(up, down));
        // The error sample and the angle latch, for lanes that keep their mode.
        let e = _mm256_sub_pd(py, y_d);
        let a = abs(e);
        sum_abs = _mm256_blendv_pd(_mm256_add_pd(sum_abs, a), sum_abs, flip);
        sum_sq = _mm256_blendv_pd(_mm256_add_pd(sum_sq, _mm256_mul_pd(e, e)), sum_sq, flip);
        max_abs = _mm256_blendv_pd(_mm256_max_pd(a, max_abs), max_abs, flip);
        // The time past the band after the hold-off, for lanes that keep their mode (adding
        // +0.0 elsewhere leaves the sum as it is).
        let outside = _mm256_andnot_pd(
            flip,
            _mm256_and_pd(armed, _mm256_cmp_pd::<_CMP_GT_OQ>(abs(surface), s_s)),
        );
        band = _mm256_add_pd(band, _mm256_and_pd(outside, period));
        let flip_mask = _mm256_movemask_pd(flip) as u8;
        count = _mm256_add_epi64(count, _mm256_andnot_si256(_mm256_castpd_si256(flip), one_i));
        // `Session::check_angle` without an event (the lanes' observer takes none): the latch
        // sets above θ* and clears below 0.9 θ*.
        let over = _mm256_andnot_pd(warned, _mm256_cmp_pd::<_CMP_GT_OQ>(tan, tan_max));
        let clear = _mm256_andnot_pd(
            _mm256_or_pd(flip, over),
            _mm256_cmp_pd::<_CMP_LT_OQ>(tan, tan_off),
        );
        warned = _mm256_or_pd(
            _mm256_andnot_pd(clear, warned),
            _mm256_andnot_pd(flip, over),
        );
        if flip_mask != 0 {
            break Exits {
                before: 0,
                flip: flip_mask,
            };
        }
    };

    st!(ln.tip.px, px);
    st!(ln.tip.py, py);
    st!(ln.tip.pz, pz);
    st!(ln.tip.yx, yx);
    st!(ln.tip.yy, yy);
    st!(ln.tip.yz, yz);
    st!(ln.tip.zx, zx);
    st!(ln.tip.zy, zy);
    st!(ln.tip.zz, zz);
    st!(ln.span.clock, clock);
    if ticked {
        // The last tick's time: (clock − 1)·period is exactly the product it was computed as.
        st!(
            ln.span.time,
            _mm256_mul_pd(_mm256_sub_pd(clock, one), period)
        );
    }
    for (k, v) in s.into_iter().enumerate() {
        // SAFETY: four u64.
        unsafe { _mm256_storeu_si256(ln.rng[k].as_mut_ptr().cast(), v) };
    }
    for (j, v) in m.into_iter().enumerate() {
        st!(ln.fit.m[j], v);
    }
    st!(ln.sums.sum_abs, sum_abs);
    st!(ln.sums.sum_sq, sum_sq);
    st!(ln.sums.max_abs, max_abs);
    st!(ln.sums.max_tan, max_tan);
    st!(ln.sums.max_x, max_x);
    st!(ln.sums.band, band);
    let w = _mm256_movemask_pd(warned);
    ln.sums.warned = std::array::from_fn(|l| w & (1 << l) != 0);
    ln.fit.head = head;
    // SAFETY: four u64 each.
    unsafe {
        _mm256_storeu_si256(ln.fit.pushes.as_mut_ptr().cast(), pushes);
        _mm256_storeu_si256(ln.sums.count.as_mut_ptr().cast(), count);
    }
    if ticked {
        ln.last.ticked = [true; LANES];
    }
    exits
}
