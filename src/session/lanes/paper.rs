//! The paper's law in lanes: the [`Kernel`] glue of `kernel.rs` and `avx2.rs` (spatial tip,
//! Gaussian tracker, full time fit, sliding controller on the time surface).

use super::kernel::{self, Exits, Lanes, Shared};
use super::lane_state::{LANES, SharedLanes};
use super::{Kernel, Slots};
use crate::control::SlidingController;
use crate::plant::Needle;
use crate::scenario::{DerivativeKind, RotationSpeed, Scenario, SensingKind, SurfaceKind};
use crate::session::Session;
use crate::session::cruise::{Exit, Span, control_input, estimate};

/// True when trials of `sc` can run in the paper law's lanes.
pub(super) fn covers(sc: &Scenario) -> bool {
    let s = &sc.sensing;
    sc.obstacles.is_empty()
        && sc.target.motion.is_none()
        && crate::mechanics::Mechanics::for_scenario(sc).is_off()
        && matches!(sc.needle.rotation_speed, RotationSpeed::Finite(_))
        && s.kind == SensingKind::Noise
        && s.dropout == 0.0
        && s.outlier_rate == 0.0
        && s.outlier_gate == 0.0
        && s.latency == 0.0
        && s.derivative == DerivativeKind::Polyfit
        && sc.controller.surface == SurfaceKind::Time
        && sc.controller.law == crate::scenario::SteeringLaw::Paper
        && crate::control::Controller::for_scenario(sc)
            .as_sliding()
            .is_some()
}

/// The paper law's kernel.
pub(super) enum PaperKernel {}

impl Kernel for PaperKernel {
    type Shared = Shared;
    type Lanes = Lanes;

    fn ready(s: &mut Session) -> Option<(Span, Shared)> {
        s.lane_span()
    }

    fn catch_up_to(s: &mut Session) -> f64 {
        if s.clock.sensing_since.is_some()
            && let Some(fit) = s.steer.estimation.estimator.plain_time_fit()
            && fit.missing() > 1
        {
            // The window fills without holes: one call up to the tick that fills it.
            return (s.clock.clock_index + fit.missing() as u64 - 1) as f64 * s.cfg.period;
        }
        s.next_slot_after_now()
    }

    fn lanes(sh: &Shared) -> Lanes {
        Lanes::new(sh.window)
    }

    fn load(s: &mut Session, ln: &mut Lanes, l: usize, span: &Span) {
        s.load_lane(ln, l, span);
    }

    fn unload(s: &mut Session, ln: &Lanes, l: usize) {
        s.unload_lane(ln, l);
    }

    fn tick(sh: &Shared, ln: &mut Lanes, _: &mut Slots) -> Exits {
        tick_lanes(sh, ln)
    }

    fn flip(s: &Session, _: &Lanes, _: usize) -> Exit {
        // A rotation of the paper's law is asked only past the band.
        Exit::Flip(s.lane_decision(), true)
    }
}

impl Session {
    /// The tight loop's span and the lane constants, if this session can tick in a lane now.
    fn lane_span(&mut self) -> Option<(Span, Shared)> {
        if !matches!(self.plant.needle(), Needle::Spatial(_)) {
            return None;
        }
        let ctl = self.sliding_time_controller()?;
        let (noise, _) = self.sensors.tracker.plain_noise()?;
        let fit = self
            .steer
            .estimation
            .estimator
            .plain_time_fit()
            .filter(|f| f.is_full())?;
        let shared = Shared {
            period: self.cfg.period,
            y_d: self.cfg.target_deflection,
            tan_max: self.cfg.tan_theta_max,
            b: ctl.surface.b,
            c: ctl.surface.c,
            s_s: ctl.switching_threshold,
            holdoff: ctl.holdoff,
            noise,
            coef: fit.shift_coefs(),
            rows: fit.full_rows(),
            window: fit.window_samples(),
            recompute_every: fit.recompute_every(),
        };
        // The same stop as `run_to_end`'s.
        let span = self.cruise_span(self.cfg.max_time + self.cfg.period)?;
        Some((span, shared))
    }

    fn sliding_time_controller(&self) -> Option<SlidingController> {
        self.steer
            .controller
            .as_sliding()
            .filter(|c| c.surface.kind == SurfaceKind::Time)
    }

    /// Copy this session's cruising state into lane `l`.
    fn load_lane(&mut self, ln: &mut Lanes, l: usize, span: &Span) {
        ln.load_shared(self, l, span);
        ln.bevel[l] = self.steer.schedule.bevel as f64;
        ln.last.ticked[l] = false;
        let fit = self
            .steer
            .estimation
            .estimator
            .plain_time_fit()
            .expect("lane_span checked");
        let (ring, head, pushes, data) = fit.steady_state();
        let n = ring.len();
        // Rotate the ring so that its newest slot is the lanes' common head: slot i goes to
        // (i + d) mod n.
        let d = (ln.fit.head + n - head) % n;
        let (wrap, rest) = ring.split_at(n - d);
        for (to, v) in ln.fit.ring[d * LANES + l..]
            .iter_mut()
            .step_by(LANES)
            .zip(wrap)
        {
            *to = *v;
        }
        for (to, v) in ln.fit.ring[l..].iter_mut().step_by(LANES).zip(rest) {
            *to = *v;
        }
        ln.fit.pushes[l] = pushes as u64;
        for (j, m) in data.into_iter().enumerate() {
            ln.fit.m[j][l] = m;
        }
    }

    /// Take lane `l`'s state back, as the tight loop leaves it.
    fn unload_lane(&mut self, ln: &Lanes, l: usize) {
        ln.unload_shared(self, l);
        let fit = self
            .steer
            .estimation
            .estimator
            .plain_time_fit()
            .expect("a lane's fit");
        let data = std::array::from_fn(|j| ln.fit.m[j][l]);
        let slot = |i: usize| ln.fit.ring[i * LANES + l];
        fit.set_steady_state(slot, ln.fit.head, ln.fit.pushes[l] as usize, data);
        if ln.last.ticked[l] {
            let speed = self.plant.speed();
            self.steer.estimation.last_measured = Some(ln.last.measured[l]);
            self.steer.estimation.last_estimate =
                Some(estimate(ln.last.value[l], ln.last.slope[l], speed));
            self.steer.last_decision =
                Some(self.lane_decision_at(ln.last.value[l], ln.last.slope[l]));
        }
    }

    /// The controller's decision on the last lane tick (kept in `last_decision`).
    fn lane_decision(&self) -> crate::control::Decision {
        self.steer
            .last_decision
            .expect("a lane that asks for a flip has ticked")
    }

    fn lane_decision_at(&self, value: f64, slope: f64) -> crate::control::Decision {
        let ctl = self
            .sliding_time_controller()
            .expect("lanes run the sliding controller");
        let since = self.clock.sensing_since.expect("lanes run while sensing");
        ctl.decide(&control_input(
            self.clock.time,
            since,
            self.cfg.target_deflection,
            self.plant.speed(),
            self.steer.schedule.bevel,
            value,
            slope,
        ))
    }
}

/// Tick every lane until one leaves, with AVX2 where the CPU has it.
pub(super) fn tick_lanes(sh: &Shared, ln: &mut Lanes) -> Exits {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { super::avx2::tick(sh, ln) };
    }
    kernel::tick_portable(sh, ln)
}
