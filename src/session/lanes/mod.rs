//! Lock-step Monte Carlo: trials run [`LANES`] at a time, each in its own [`Session`], with
//! their steady ticks (the bulk of a trial) taken together by a vector kernel. A lane that
//! reaches an event (a flip, the angle warning, its stop, a layer, a reading the kernel does
//! not take) is handed to the general loop until it can cruise again, while the others stay
//! loaded; a finished lane takes the next trial. Every trial's metrics are those of
//! [`Session::simulate`] to the last bit (tested), so the lanes are only faster.
//!
//! Two kernels: the paper's law (sensing, fit full, no rotation: `paper.rs`, `kernel.rs`,
//! `avx2.rs`) and the arrival law (its tip filter, the rotation over: `arrival.rs`,
//! `arrival_kernel.rs`). Scenarios neither covers (planar needle, image tracker, dropouts,
//! outliers, latency, other controllers or surfaces) run trial by trial.

mod arrival;
mod arrival_kernel;
#[cfg(target_arch = "x86_64")]
mod avx2;
mod kernel;
mod lane_state;
mod paper;
mod ziggurat;

use std::ops::Range;

use kernel::Exits;
pub use lane_state::LANES;

use super::cruise::{Exit, Span};
use super::{Session, TrialMetrics};
use crate::plant::TrialDraw;
use crate::scenario::Scenario;

/// True when trials of `sc` can run in lock-step lanes.
pub fn covers(sc: &Scenario) -> bool {
    paper::covers(sc) || arrival::covers(sc)
}

/// Trials `trials` of `sc` under master seed `seed`, in order: for each, exactly what
/// [`Session::simulate`] returns.
pub fn simulate_range(sc: &Scenario, seed: u64, trials: Range<u64>) -> Vec<TrialMetrics> {
    if !sc.obstacles.is_empty() {
        // The first plan depends on the scenario alone: made once for the trials here.
        let first = crate::steering::first_plan(sc);
        return trials
            .map(|i| {
                Session::with_first_plan(sc, &TrialDraw::draw(sc, seed, i), first.clone())
                    .run_to_end(&mut ())
            })
            .collect();
    }
    if paper::covers(sc) {
        drive::<paper::PaperKernel>(sc, seed, trials)
    } else if arrival::covers(sc) {
        drive::<arrival::ArrivalKernel>(sc, seed, trials)
    } else {
        trials.map(|i| Session::simulate(sc, seed, i)).collect()
    }
}

/// The sessions in the lanes, each with its trial's position in the range.
type Slots = [Option<(usize, Session)>; LANES];

/// A lock-step kernel and what it needs of a session.
trait Kernel {
    /// What every lane of a batch shares (trials that differ run on the general loop).
    type Shared: PartialEq;
    /// The lanes' state.
    type Lanes;
    /// The span and the shared constants, if `s` can tick in a lane now.
    fn ready(s: &mut Session) -> Option<(Span, Self::Shared)>;
    /// Where the general loop may run to before `s` is asked again whether it is ready (at
    /// least one tick on).
    fn catch_up_to(s: &mut Session) -> f64 {
        s.next_slot_after_now()
    }
    /// Empty lanes for a batch sharing `sh`.
    fn lanes(sh: &Self::Shared) -> Self::Lanes;
    /// Copy `s`'s cruising state into lane `l`.
    fn load(s: &mut Session, ln: &mut Self::Lanes, l: usize, span: &Span);
    /// Take lane `l`'s state back into `s`.
    fn unload(s: &mut Session, ln: &Self::Lanes, l: usize);
    /// Tick every lane until one leaves (the sessions are there for decisions the kernel
    /// hands back to them).
    fn tick(sh: &Self::Shared, ln: &mut Self::Lanes, slots: &mut Slots) -> Exits;
    /// The flip lane `l`'s last tick asked for, once unloaded into `s`.
    fn flip(s: &Session, ln: &Self::Lanes, l: usize) -> Exit;
}

/// Run `trials` of `sc` in lanes of kernel `K`. Not a call of `insertion::drive`: four sessions
/// step at once, each handed to the general loop at its events (bit for bit `Session::simulate`).
fn drive<K: Kernel>(sc: &Scenario, seed: u64, trials: Range<u64>) -> Vec<TrialMetrics> {
    let mut out: Vec<Option<TrialMetrics>> = vec![None; (trials.end - trials.start) as usize];
    let mut shared: Option<K::Shared> = None;
    let mut lanes: Option<K::Lanes> = None;
    let mut slots: Slots = Default::default();
    let mut next = trials.start;
    loop {
        for (l, slot) in slots.iter_mut().enumerate() {
            while slot.is_none() && next < trials.end {
                let pos = (next - trials.start) as usize;
                let mut s = Session::new(sc, &TrialDraw::draw(sc, seed, next));
                next += 1;
                match run_until_ready::<K>(&mut s) {
                    Some((span, sh)) if shared.as_ref().is_none_or(|known| *known == sh) => {
                        let ln = lanes.get_or_insert_with(|| K::lanes(&sh));
                        shared = Some(sh);
                        K::load(&mut s, ln, l, &span);
                        *slot = Some((pos, s));
                    }
                    Some(_) => out[pos] = Some(s.run_to_end(&mut ())),
                    None => out[pos] = Some(s.metrics()),
                }
            }
        }
        let (Some(sh), Some(ln)) = (&shared, &mut lanes) else {
            break;
        };
        if slots.iter().any(Option::is_none) {
            // Fewer trials left than lanes: the general loop finishes them.
            for (l, slot) in slots.iter_mut().enumerate() {
                if let Some((pos, mut s)) = slot.take() {
                    K::unload(&mut s, ln, l);
                    out[pos] = Some(s.run_to_end(&mut ()));
                }
            }
            break;
        }
        let exits = K::tick(sh, ln, &mut slots);
        for (l, slot) in slots.iter_mut().enumerate() {
            let bit = 1 << l;
            if (exits.before | exits.flip) & bit == 0 {
                continue;
            }
            // In place: a session is large, and moving it in and out of its slot at every
            // exit would cost more than the general loop's tick.
            let Some((pos, s)) = slot.as_mut() else {
                continue;
            };
            K::unload(s, ln, l);
            if exits.flip & bit != 0 {
                let exit = K::flip(s, ln, l);
                s.finish_cruise(exit, &mut ());
            } else {
                s.general_tick();
            }
            match run_until_ready::<K>(s) {
                Some((span, lane_sh)) if lane_sh == *sh => K::load(s, ln, l, &span),
                ready => {
                    let pos = *pos;
                    let (_, mut s) = slot.take().expect("just used");
                    out[pos] = Some(match ready {
                        Some(_) => s.run_to_end(&mut ()),
                        None => s.metrics(),
                    });
                }
            }
        }
    }
    out.into_iter()
        .map(|m| m.expect("every trial of the range ran"))
        .collect()
}

/// Run `s` on the general loop until it can tick in a lane of `K`: what the lane needs, or
/// `None` once the run has ended.
fn run_until_ready<K: Kernel>(s: &mut Session) -> Option<(Span, K::Shared)> {
    loop {
        if s.is_finished() {
            return None;
        }
        if let Some(ready) = K::ready(s) {
            return Some(ready);
        }
        let target = K::catch_up_to(s);
        s.advance_to(target.max(s.next_slot_after_now()), &mut ());
    }
}

impl Session {
    /// The general loop's next steps up to and including the next tracker tick.
    fn general_tick(&mut self) {
        self.advance_to(self.next_slot_after_now(), &mut ());
    }

    /// The first tracker slot after the current time: `advance_to` it takes at least one step
    /// (a slot at the current time itself is taken on the way).
    fn next_slot_after_now(&self) -> f64 {
        let mut k = self.clock.clock_index;
        while k as f64 * self.cfg.period <= self.clock.time {
            k += 1;
        }
        k as f64 * self.cfg.period
    }
}
