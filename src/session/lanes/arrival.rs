//! The arrival law in lanes: the [`Kernel`] glue of `arrival_kernel.rs` (spatial tip, Gaussian
//! tracker, the planar law's tip filter after its rotation, the paper's sliding controller on
//! the time surface beside it for s and the band).

use super::arrival_kernel::{self, ArrivalLanes, ArrivalShared, LaneDecision, LaneReading};
use super::kernel::Exits;
use super::lane_state::SharedLanes;
use super::{Kernel, Slots};
use crate::control::{Action, Decision};
use crate::plant::Needle;
use crate::scenario::{Scenario, SensingKind, SteeringLaw, SurfaceKind};
use crate::session::Session;
use crate::session::cruise::{Exit, Span};
use crate::steering::TipFilter;

/// True when trials of `sc` can run in the arrival law's lanes (each trial still goes to them
/// only while [`Steering::arrival_lane`](crate::steering::Steering) says it can).
pub(super) fn covers(sc: &Scenario) -> bool {
    let s = &sc.sensing;
    sc.obstacles.is_empty()
        && sc.target.motion.is_none()
        && crate::mechanics::Mechanics::for_scenario(sc).is_off()
        && s.kind == SensingKind::Noise
        && s.dropout == 0.0
        && s.outlier_rate == 0.0
        && s.latency == 0.0
        && sc.controller.surface == SurfaceKind::Time
        && sc.controller.law == SteeringLaw::Arrival
        && !sc.controller.kind_is_3d()
        && crate::control::Controller::for_scenario(sc)
            .as_sliding()
            .is_some()
}

/// The arrival law's kernel.
pub(super) enum ArrivalKernel {}

impl Kernel for ArrivalKernel {
    type Shared = ArrivalShared;
    type Lanes = ArrivalLanes;

    fn ready(s: &mut Session) -> Option<(Span, ArrivalShared)> {
        // What `Session::cruise` asks before the arrival law's tight loop, and that loop itself.
        if !matches!(s.plant.needle(), Needle::Spatial(_))
            || !s.measured.obstacles.is_empty()
            || s.steer.plan().is_some()
            || !s.cfg.motion.is_none()
            || s.steer.wants_lateral()
            || s.sensors.lateral.is_some()
        {
            return None;
        }
        let span = s.cruise_span(s.cfg.max_time + s.cfg.period)?;
        let (noise, _) = s.sensors.tracker.plain_noise()?;
        let lane = s
            .steer
            .arrival_lane(s.plant.needle().z(), s.plant.speed())?;
        let shared = ArrivalShared {
            period: s.cfg.period,
            y_d: s.cfg.target_deflection,
            tan_max: s.cfg.tan_theta_max,
            noise,
            speed: s.plant.speed(),
            law: lane.constants,
        };
        Some((span, shared))
    }

    fn lanes(_: &ArrivalShared) -> ArrivalLanes {
        ArrivalLanes::new()
    }

    fn load(s: &mut Session, ln: &mut ArrivalLanes, l: usize, span: &Span) {
        ln.load_shared(s, l, span);
        ln.last.ticked[l] = false;
        let z = s.plant.needle().z();
        let lane = s
            .steer
            .arrival_lane(z, s.plant.speed())
            .expect("ready checked");
        let (state, cov, refused) = lane.filter.parts();
        for (i, row) in cov.iter().enumerate() {
            ln.filter.state[i][l] = state[i];
            for (j, v) in row.iter().enumerate() {
                ln.filter.cov[i][j][l] = *v;
            }
        }
        ln.filter.refused[l] = refused;
        ln.filter.at_depth[l] = lane.at_depth;
        ln.layer.scale[l] = lane.scale;
        (ln.layer.layer_start[l], ln.layer.layer_end[l]) = (lane.layer_start, lane.layer_end);
        ln.layer.bend[l] = lane.bend;
        ln.layer.bend_now[l] = lane.scale * lane.bend;
        (ln.kept.kept_until[l], ln.kept.kept_reason[l]) = (lane.kept_until, lane.kept_reason);
    }

    fn unload(s: &mut Session, ln: &ArrivalLanes, l: usize) {
        ln.unload_shared(s, l);
        let filter = TipFilter::from_parts(
            std::array::from_fn(|i| ln.filter.state[i][l]),
            std::array::from_fn(|i| std::array::from_fn(|j| ln.filter.cov[i][j][l])),
            ln.filter.refused[l],
        );
        let last = ln.last.ticked[l].then(|| {
            let decision = Decision {
                action: ln.last.action[l],
                reason: ln.last.reason[l],
                s: ln.last.s[l],
            };
            (
                ln.span.time[l],
                ln.filter.at_depth[l],
                ln.last.measured[l],
                s.plant.speed(),
                decision,
            )
        });
        s.steer.leave_arrival_lane(filter, last);
    }

    fn tick(sh: &ArrivalShared, ln: &mut ArrivalLanes, slots: &mut Slots) -> Exits {
        let speed = sh.speed;
        let mut decide = |l: usize, r: &LaneReading| -> LaneDecision {
            let (_, s) = slots[l].as_mut().expect("every lane is loaded");
            let filter = TipFilter::from_parts(r.state, r.covariance, 0);
            s.steer
                .arrival_lane_decision(filter, r.time, r.since, r.depth, speed)
        };
        arrival_kernel::tick(sh, ln, &mut decide)
    }

    fn flip(s: &Session, ln: &ArrivalLanes, l: usize) -> Exit {
        let d = s
            .steer
            .last_decision
            .expect("a lane that asks for a rotation has ticked");
        debug_assert_ne!(d.action, Action::Keep);
        Exit::Flip(d, ln.last.outside[l])
    }
}

#[cfg(test)]
mod tests {
    use super::super::run_until_ready;
    use super::*;
    use crate::plant::TrialDraw;

    /// What a session's controller side and plant hold, as text (f64's `Debug` is exact).
    fn state(s: &Session) -> String {
        format!(
            "{:?}\n{:?}\n{:?}\n{:?}\n{:?}\n{:?}",
            s.steer.arrival_law(),
            s.steer.last_estimate(),
            s.steer.last_decision(),
            s.plant.needle(),
            s.clock.clock_index,
            s.metrics()
        )
    }

    #[test]
    fn a_lane_leaves_its_session_as_the_general_loop_does() {
        let mut sc = crate::scenario::load("paper-set1").unwrap().scenario;
        sc.controller.law = SteeringLaw::Arrival;
        let session = |i: u64| Session::new(&sc, &TrialDraw::draw(&sc, 3, i));
        let mut slots: Slots = Default::default();
        let mut lanes: Option<ArrivalLanes> = None;
        let mut shared = None;
        for (l, slot) in slots.iter_mut().enumerate() {
            let mut s = session(l as u64);
            let (span, sh) = run_until_ready::<ArrivalKernel>(&mut s).expect("a lane");
            let ln = lanes.get_or_insert_with(|| ArrivalKernel::lanes(&sh));
            ArrivalKernel::load(&mut s, ln, l, &span);
            assert!(shared.is_none_or(|known| known == sh));
            shared = Some(sh);
            *slot = Some((l, s));
        }
        let (sh, mut ln) = (shared.unwrap(), lanes.unwrap());
        // Past the hold-off, through kept decisions and ones made again, to the first exit.
        let exits = ArrivalKernel::tick(&sh, &mut ln, &mut slots);
        let mut decided = 0;
        for (l, slot) in slots.iter_mut().enumerate() {
            let (_, s) = slot.as_mut().unwrap();
            ArrivalKernel::unload(s, &ln, l);
            if exits.flip & (1 << l) != 0 {
                let exit = ArrivalKernel::flip(s, &ln, l);
                s.finish_cruise(exit, &mut ());
            }
            let mut twin = session(l as u64);
            twin.advance_to(s.clock.time, &mut ());
            assert_eq!(state(s), state(&twin), "lane {l}");
            decided += u32::from(s.steer.arrival_law().unwrap().prediction().is_some());
        }
        assert!(exits.flip != 0, "a lane rotated: {exits:?}");
        assert!(decided > 0, "the law decided in the lanes");
    }
}
