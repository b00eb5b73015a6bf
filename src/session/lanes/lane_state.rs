//! The lane state both kernels share, structure-of-arrays (one entry per lane): the tips, the
//! spans they cruise, and the metric sums; the steps both kernels take on it (the arc, the pose
//! and error samples), and the load and unload of a session's share of it.

use glam::DVec3;

use crate::plant::Needle;
use crate::sensing::rng::Xoshiro256pp;
use crate::session::Session;
use crate::session::cruise::Span;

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

impl LaneTips {
    /// Each lane's y after one period's arc (`span`), the reading's truth.
    #[inline(always)]
    pub(super) fn y_after(&self, span: &LaneSpans) -> F {
        std::array::from_fn(|l| {
            self.py[l] + (self.zy[l] * span.along[l] + self.yy[l] * span.toward[l])
        })
    }

    /// Each lane's depth after one period's arc (`span`).
    #[inline(always)]
    pub(super) fn z_after(&self, span: &LaneSpans) -> F {
        std::array::from_fn(|l| {
            self.pz[l] + (self.zz[l] * span.along[l] + self.yz[l] * span.toward[l])
        })
    }

    /// Every lane one period on along its arc (`SpatialTip::advance_with`'s arithmetic), and its
    /// clock to the tick at `next` s.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // the index form is the vector form
    pub(super) fn advance(&mut self, span: &mut LaneSpans, next: &F) {
        for l in 0..LANES {
            let (y_b, z_b) = (
                [self.yx[l], self.yy[l], self.yz[l]],
                [self.zx[l], self.zy[l], self.zz[l]],
            );
            let (a, t, c, si) = (
                span.along[l],
                span.toward[l],
                span.cos_phi[l],
                span.sin_phi[l],
            );
            self.px[l] += z_b[0] * a + y_b[0] * t;
            self.py[l] += z_b[1] * a + y_b[1] * t;
            self.pz[l] += z_b[2] * a + y_b[2] * t;
            self.zx[l] = z_b[0] * c + y_b[0] * si;
            self.zy[l] = z_b[1] * c + y_b[1] * si;
            self.zz[l] = z_b[2] * c + y_b[2] * si;
            self.yx[l] = y_b[0] * c - z_b[0] * si;
            self.yy[l] = y_b[1] * c - z_b[1] * si;
            self.yz[l] = y_b[2] * c - z_b[2] * si;
            span.time[l] = next[l];
            span.clock[l] += 1.0;
        }
    }
}

impl LaneSums {
    /// The pose sample of every lane's tip (`TrialAccumulator::pose_sample`): its |tan θ|,
    /// handed back for the angle latch.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(super) fn pose_sample(&mut self, tip: &LaneTips) -> F {
        let mut tan = [0.0; LANES];
        for l in 0..LANES {
            tan[l] = (tip.zy[l] / tip.zz[l]).abs();
            self.max_tan[l] = self.max_tan[l].max(tan[l]);
            self.max_x[l] = self.max_x[l].max(tip.px[l].abs());
        }
        tan
    }

    /// Lane `l`'s error sample (e = y − y_d), its band sample (`outside` for `period` s) and the
    /// angle latch on `tan` against `tan_max` (`Session::check_angle` without an event: the
    /// lanes' observer takes none).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn tick_sample(
        &mut self,
        l: usize,
        e: f64,
        outside: bool,
        period: f64,
        tan: f64,
        tan_max: f64,
        tan_warn_off: f64,
    ) {
        let a = e.abs();
        self.sum_abs[l] += a;
        self.sum_sq[l] += e * e;
        self.count[l] += 1;
        self.max_abs[l] = self.max_abs[l].max(a);
        if outside {
            self.band[l] += period;
        }
        if !self.warned[l] && tan > tan_max {
            self.warned[l] = true;
        } else if tan < tan_warn_off {
            self.warned[l] = false;
        }
    }
}

/// Each lane's generator state, word k of each lane.
pub(super) type LaneRngs = [[u64; LANES]; 4];

/// What every kernel keeps of a session: its tip, its span and clock, its metric sums and angle
/// latch, its tracker's generator; with their load and unload, written once for both kernels.
pub(super) trait SharedLanes {
    /// The shared parts, to fill.
    fn shared_mut(&mut self) -> (&mut LaneTips, &mut LaneSpans, &mut LaneSums, &mut LaneRngs);
    /// The shared parts.
    fn shared(&self) -> (&LaneTips, &LaneSpans, &LaneSums, &LaneRngs);

    /// Copy `s`'s cruising state into lane `l` (a spatial needle, the plain Gaussian tracker:
    /// the kernels' `ready` checked both).
    fn load_shared(&mut self, s: &mut Session, l: usize, span: &Span) {
        let (t, sp, m, rngs) = self.shared_mut();
        let Needle::Spatial(tip) = *s.plant.needle() else {
            unreachable!("the lanes admit spatial needles only");
        };
        let (p, y, z) = (tip.position, tip.frame.y_axis, tip.frame.z_axis);
        (t.px[l], t.py[l], t.pz[l]) = (p.x, p.y, p.z);
        (t.yx[l], t.yy[l], t.yz[l]) = (y.x, y.y, y.z);
        (t.zx[l], t.zy[l], t.zz[l]) = (z.x, z.y, z.z);
        let a = span.arc;
        (sp.along[l], sp.toward[l], sp.cos_phi[l], sp.sin_phi[l]) =
            (a.along, a.toward, a.cos_phi, a.sin_phi);
        (sp.limit[l], sp.boundary[l]) = (span.limit, span.boundary);
        (sp.clock[l], sp.time[l]) = (s.clock.clock_index as f64, s.clock.time);
        sp.sensing_since[l] = span.sensing_since;
        let acc = &s.measured.accumulator;
        (m.sum_abs[l], m.sum_sq[l], m.max_abs[l]) = (acc.sum_abs, acc.sum_sq, acc.max_abs);
        (m.max_tan[l], m.max_x[l]) = (acc.max_tan_theta, acc.max_x);
        (m.band[l], m.count[l]) = (acc.outside_band, acc.n as u64);
        m.warned[l] = s.measured.angle_warned;
        let (_, rng) = s.sensors.tracker.plain_noise().expect("a lane's tracker");
        for (k, w) in rng.state().into_iter().enumerate() {
            rngs[k][l] = w;
        }
    }

    /// Take lane `l`'s state back into `s`, as the tight loop leaves it.
    fn unload_shared(&self, s: &mut Session, l: usize) {
        let (t, sp, m, rngs) = self.shared();
        let Needle::Spatial(tip) = s.plant.needle_mut() else {
            unreachable!("the lanes hold spatial needles only");
        };
        tip.position = DVec3::new(t.px[l], t.py[l], t.pz[l]);
        tip.frame.y_axis = DVec3::new(t.yx[l], t.yy[l], t.yz[l]);
        tip.frame.z_axis = DVec3::new(t.zx[l], t.zy[l], t.zz[l]);
        (s.clock.time, s.clock.clock_index) = (sp.time[l], sp.clock[l] as u64);
        let acc = &mut s.measured.accumulator;
        (acc.sum_abs, acc.sum_sq, acc.max_abs) = (m.sum_abs[l], m.sum_sq[l], m.max_abs[l]);
        (acc.max_tan_theta, acc.max_x) = (m.max_tan[l], m.max_x[l]);
        (acc.outside_band, acc.n) = (m.band[l], m.count[l] as u32);
        s.measured.angle_warned = m.warned[l];
        let (_, rng) = s.sensors.tracker.plain_noise().expect("a lane's tracker");
        *rng = Xoshiro256pp::from_state(std::array::from_fn(|k| rngs[k][l]));
    }
}

/// The lanes both kernels' agreement tests start from: tips along z with their bevel up, each
/// lane on its own slightly curved arc with its own stop, its own generator.
#[cfg(test)]
#[allow(clippy::needless_range_loop)] // the lanes' index is the arrays'
pub(super) fn test_lanes(tip: &mut LaneTips, span: &mut LaneSpans, rngs: &mut LaneRngs) {
    for l in 0..LANES {
        let k = l as f64 + 1.0;
        (tip.zz[l], tip.yy[l]) = (1.0, 1.0);
        (span.along[l], span.toward[l]) = (0.1, 1e-4 * k);
        (span.cos_phi[l], span.sin_phi[l]) = ((0.002 * k).cos(), (0.002 * k).sin());
        span.limit[l] = 0.05 * (30.0 + 10.0 * l as f64);
        span.boundary[l] = 1e9;
        let st = Xoshiro256pp::seed_from_u64(l as u64).state();
        for (w, word) in st.into_iter().enumerate() {
            rngs[w][l] = word;
        }
    }
}
