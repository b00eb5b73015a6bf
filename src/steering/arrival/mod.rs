//! The arrival law (`controller.law = "arrival"`, `docs/arrival.md`): the controller side
//! predicts, at every reading, where the tip will be at the target's depth if the bevel is kept
//! and if it is rotated now toward the side that helps most, and rotates exactly when waiting
//! any longer would leave the target out of reach of the rotation. After it, the kept arc runs
//! through the target, so the needle lands on it rather than a surface lag beside it.
//!
//! Why that moment: with the bevel kept the tip's arrival is fixed (it runs one arc); a
//! rotation now moves it by about κ·D²/2 toward the rotated side (D the depth still to go,
//! after the rotation's own travel), and that reach shrinks as D does. While the target lies
//! inside the reach there is no hurry; the reading at which it would slip out is the last one
//! at which a rotation can land on it, and the rotation then lands on it exactly. Each
//! prediction runs exact arcs from the [`TipFilter`]'s estimate, its curvature learnt on the
//! way, so each later correction is smaller than the one before.
//!
//! The band: no rotation unless the kept arrival misses by more than
//! `controller.arrival_tolerance`, so noise near the end cannot chatter the bevel. Units: mm, s,
//! rad.

mod arcs;
mod filter;
mod funnel;
mod lane;

pub use arcs::{Pose, planar_arc};
pub use filter::{ProcessNoise, TipFilter};
pub use funnel::funnel_is_clear;
pub(crate) use lane::ArrivalLaneConstants;

use glam::DVec2;

use crate::control::Reason;
use crate::control::sliding3d::{bending_direction, roll_toward, wrap_angle};
use crate::mechanics::SpeedCurvature;
use crate::scenario::Scenario;
use crate::sensing::Estimate;

/// What the arrival law predicts at one reading (errors relative to the target, x then y, mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrivalPrediction {
    /// Depth still to go to the target, mm.
    pub to_go: f64,
    /// The error at the target's depth if the bevel is kept.
    pub kept: DVec2,
    /// The error at the target's depth after a rotation now toward the side that helps most.
    pub rotated: DVec2,
    /// The roll that rotation would add, rad (π: a flip).
    pub rotation: f64,
    /// The curvature the prediction runs, 1/mm (the filter's estimate).
    pub kappa: f64,
}

/// What the law decided at one reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArrivalDecision {
    /// Keep the bevel, for this reason.
    Keep(Reason),
    /// Rotate by this roll, rad, now.
    Rotate(f64),
}

/// Depth after which a decision to keep the bevel on target (or at its best) is made again,
/// mm.
const RECHECK_KEPT: f64 = 0.5;
/// The most depth a decision to rotate later is kept for, mm.
const RECHECK_LATER_MAX: f64 = 5.0;

/// The tip where a rotation ordered now would take effect.
#[derive(Debug, Clone, Copy)]
enum Turn {
    /// (y, dy/dz) at the depth.
    Planar(f64, f64, f64),
    /// The pose.
    Spatial(Pose),
}

/// The arrivals from one estimate (errors to the target at its depth, mm).
struct Outcomes {
    kept: DVec2,
    coast: DVec2,
    turn: Turn,
}

/// The filter in the plane or in 3D.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Filter {
    Planar(TipFilter<3>),
    Spatial(TipFilter<5>),
}

/// The roll the tip has as the controller side believes it: a ramp from `from` to `to` over
/// the rotation's duration from `start` (the actuator's speed), then `to`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RollRamp {
    start: f64,
    duration: f64,
    from: f64,
    to: f64,
    /// The bending direction at `to`.
    to_bend: DVec2,
}

impl RollRamp {
    fn at(&self, t: f64) -> f64 {
        if self.duration <= 0.0 || t >= self.start + self.duration {
            self.to
        } else if t <= self.start {
            self.from
        } else {
            self.from + (self.to - self.from) * (t - self.start) / self.duration
        }
    }
}

/// What the arrival law knows of the needle, the tissue and the actuator (from the scenario).
#[derive(Debug, Clone)]
struct Known {
    /// The needle's nominal curvature, 1/mm, and its relative uncertainty.
    nominal_kappa: f64,
    kappa_spread: f64,
    /// (start depth mm, curvature scale) of each tissue layer.
    layers: Vec<(f64, f64)>,
    speed_law: Option<SpeedCurvature>,
    /// The actuator's roll speed, rad/s (infinite: instantaneous).
    rotation_rate: f64,
    /// The tissue's relative variation of curvature along depth.
    variation: f64,
}

/// The arrival law's state: the tip filter, what it knows of the needle and the tissue, and
/// the rotation under way.
#[derive(Debug, Clone)]
pub struct ArrivalLaw {
    filter: Option<Filter>,
    planar: bool,
    tolerance: f64,
    /// The tracker's variance on y and x, mm².
    variance: [f64; 2],
    /// How far behind the tip the tracker reads, mm.
    behind: f64,
    /// What it knows of the needle, the tissue and the actuator.
    known: Known,
    noise: ProcessNoise,
    ramp: RollRamp,
    /// Capture time (s) and depth (mm) of the filter's state.
    at: Option<(f64, f64)>,
    prediction: Option<ArrivalPrediction>,
    /// The last decision was to keep, for this reason, and is not made again before this
    /// depth (mm) unless someone watches.
    kept_until: Option<(f64, Reason)>,
}

impl ArrivalLaw {
    /// The law for `sc` (its needle, tissue, tracker and actuator), steering in the plane or
    /// (`planar` false) in 3D, the bevel starting at roll `roll`.
    pub fn for_scenario(sc: &Scenario, planar: bool, roll: f64) -> Self {
        let noise_y = sc.sensing.noise.max(0.01);
        let noise_x = sc.sensing.noise_x.unwrap_or(sc.sensing.noise).max(0.01);
        Self {
            filter: None,
            planar,
            tolerance: sc.controller.arrival_tolerance,
            variance: [noise_y * noise_y, noise_x * noise_x],
            behind: sc.sensing.behind_tip.max(0.0),
            known: Known {
                nominal_kappa: sc.needle.curvature,
                kappa_spread: (2.0 * sc.monte_carlo.curvature_std).clamp(0.1, 0.5),
                layers: sc
                    .tissue
                    .layers
                    .iter()
                    .map(|l| (l.start, l.curvature_scale))
                    .collect(),
                speed_law: SpeedCurvature::for_scenario(sc),
                rotation_rate: sc.needle.rotation_speed.rad_per_s(),
                variation: sc.tissue.variation_std.max(0.0),
            },
            noise: ProcessNoise {
                slope: 1e-8,
                // A tissue whose curvature varies along depth (`tissue.variation_std` over
                // `variation_length`) as a random walk of the same spread per correlation
                // length; a homogeneous one barely drifts.
                curvature: (2.0 * (sc.tissue.variation_std * sc.needle.curvature).powi(2)
                    / sc.tissue.variation_length.max(1.0))
                .max(1e-12 * (sc.needle.curvature / 0.003).powi(2)),
            },
            ramp: RollRamp {
                start: 0.0,
                duration: 0.0,
                from: roll,
                to: roll,
                to_bend: DVec2::from(bending_direction(roll)),
            },
            at: None,
            prediction: None,
            kept_until: None,
        }
    }

    /// The curvature scale of the tissue at depth `z` times the speed law at `speed`.
    fn scale(&self, z: f64, speed: f64) -> f64 {
        let layer = self
            .known
            .layers
            .iter()
            .rev()
            .find(|(start, _)| *start <= z)
            .map_or(1.0, |(_, s)| *s);
        layer * self.known.speed_law.map_or(1.0, |l| l.factor(speed))
    }

    /// A rotation from roll `from` to `to` (rad) ordered at `time` s: the tip turns at the
    /// actuator's speed from then on.
    pub fn rotated(&mut self, time: f64, from: f64, to: f64) {
        let duration = if self.known.rotation_rate.is_finite() && self.known.rotation_rate > 0.0 {
            (to - from).abs() / self.known.rotation_rate
        } else {
            0.0
        };
        self.kept_until = None;
        self.ramp = RollRamp {
            start: time,
            duration,
            from: self.ramp.at(time),
            to,
            to_bend: DVec2::from(bending_direction(to)),
        };
    }

    /// The bending direction at time `t`.
    fn bend_at(&self, t: f64) -> DVec2 {
        if t >= self.ramp.start + self.ramp.duration {
            self.ramp.to_bend
        } else {
            DVec2::from(bending_direction(self.ramp.at(t)))
        }
    }

    /// The bending direction's component on each steered axis averaged over the roll from
    /// time `t0` to `t1` (x then y in 3D, y alone in the plane).
    fn mean_bend(&self, t0: f64, t1: f64) -> DVec2 {
        if t0 >= self.ramp.start + self.ramp.duration {
            return self.ramp.to_bend;
        }
        let (a, b) = (self.ramp.at(t0), self.ramp.at(t1));
        if (b - a).abs() < 1e-9 {
            return DVec2::from(bending_direction(b));
        }
        // The means of −sin φ and cos φ over [a, b].
        DVec2::new((b.cos() - a.cos()) / (b - a), (b.sin() - a.sin()) / (b - a))
    }

    /// Take one reading captured at `time` s with the tip at `depth` mm inserting at `speed`
    /// mm/s: `y` and (in 3D) `x` as read (`None`: not found). Returns the estimates after it,
    /// y's then x's (x's `None` in the plane), or `None` before the first reading found the
    /// tip. `rejected` says whether the gate refused y.
    #[inline(always)] // its estimates then stay in registers for the decision that reads them
    pub fn observe(
        &mut self,
        time: f64,
        depth: f64,
        speed: f64,
        y: Option<f64>,
        x: Option<f64>,
    ) -> Option<(Estimate, Option<Estimate>, bool)> {
        let bend_now = self.bend_at(time);
        let behind = self.behind.min(depth.max(0.0));
        let scale = self.scale(depth, speed);
        let (var_y, var_x) = (self.variance[0], self.variance[1]);
        let mean_bend = self.at.map(|(t0, _)| self.mean_bend(t0, time));
        // The step from the last reading to this one: depth and bending (none at the first).
        let (filter, step) = match (&mut self.filter, self.at, mean_bend) {
            (Some(f), Some((_, z0)), Some(mean_bend)) => {
                let dz = depth - z0;
                let m = DVec2::new(Self::slope_of(f, 0), Self::slope_of(f, 1));
                // (1 + m²)^{3/2}, the depth-domain factor of a curvature along the needle, to
                // within 1e-6 for slopes below 0.15 (its series to m⁴; the exact power is slow).
                let m2 = m.length_squared();
                let g = scale * (1.0 + m2 * (1.5 + 0.375 * m2));
                (f, Some((dz, mean_bend * g)))
            }
            _ => {
                let first = y?;
                let kappa = self.known.nominal_kappa;
                // Bent from the entry with the bevel it started with.
                let slope = bend_now * (kappa * scale * depth);
                let at_tip =
                    |r: f64, u: f64, m: f64| r + behind * m - 0.5 * u * kappa * behind * behind;
                let y0 = at_tip(first, bend_now.y, slope.y);
                let spread = self.known.kappa_spread * kappa;
                let slope_sigma = 0.01 + 0.5 * spread * depth;
                let position_sigma = 3.0 * var_y.sqrt();
                self.filter = Some(if self.planar {
                    Filter::Planar(TipFilter::new(
                        &[y0],
                        &[slope.y],
                        position_sigma,
                        slope_sigma,
                        kappa,
                        spread,
                    ))
                } else {
                    let x0 = at_tip(x.unwrap_or(0.0), bend_now.x, slope.x);
                    Filter::Spatial(TipFilter::new(
                        &[x0, y0],
                        &[slope.x, slope.y],
                        position_sigma,
                        slope_sigma,
                        kappa,
                        spread,
                    ))
                });
                self.at = Some((time, depth));
                (self.filter.as_mut().expect("just made"), None)
            }
        };
        let g_now = scale * bend_now;
        let (y, x) = (y.filter(|v| v.is_finite()), x.filter(|v| v.is_finite()));
        let noise = &self.noise;
        let estimate = |p: f64, m: f64| Estimate {
            y: p,
            dy_dt: m * speed,
            dy_dz: m,
        };
        // The step and the update on a copy of the filter, written back once: the update and
        // the estimates read the predicted state from registers.
        let out = match filter {
            Filter::Planar(kept) => {
                let mut f = *kept;
                if let Some((dz, bend)) = step {
                    f.predict(dz, &[bend.y], noise);
                }
                let rejected = y.is_some_and(|v| !f.update(0, v, var_y, behind, g_now.y));
                *kept = f;
                (estimate(f.position(0), f.slope(0)), None, rejected)
            }
            Filter::Spatial(kept) => {
                let mut f = *kept;
                if let Some((dz, bend)) = step {
                    f.predict(dz, &[bend.x, bend.y], noise);
                }
                if let Some(v) = x {
                    f.update(0, v, var_x, behind, g_now.x);
                }
                let rejected = y.is_some_and(|v| !f.update(1, v, var_y, behind, g_now.y));
                *kept = f;
                (
                    estimate(f.position(1), f.slope(1)),
                    Some(estimate(f.position(0), f.slope(0))),
                    rejected,
                )
            }
        };
        self.at = Some((time, depth));
        Some(out)
    }

    /// Slope of axis `a` (0: x, 1: y) in the filter (x is 0 in the plane).
    fn slope_of(f: &Filter, a: usize) -> f64 {
        match f {
            Filter::Planar(p) => {
                if a == 1 {
                    p.slope(0)
                } else {
                    0.0
                }
            }
            Filter::Spatial(s) => s.slope(a),
        }
    }

    /// The filter's estimate of the tip at its last reading and the curvature.
    fn tip(&self) -> Option<(Pose, f64)> {
        let (f, (_, z)) = (self.filter.as_ref()?, self.at?);
        Some(match f {
            Filter::Planar(p) => (
                Pose::from_slopes(0.0, p.position(0), z, 0.0, p.slope(0)),
                p.kappa(),
            ),
            Filter::Spatial(s) => (
                Pose::from_slopes(s.position(0), s.position(1), z, s.slope(0), s.slope(1)),
                s.kappa(),
            ),
        })
    }

    /// The curvature the filter has learnt, 1/mm, and its standard deviation.
    pub fn kappa(&self) -> Option<(f64, f64)> {
        Some(match self.filter.as_ref()? {
            Filter::Planar(p) => (p.kappa(), p.kappa_sigma()),
            Filter::Spatial(s) => (s.kappa(), s.kappa_sigma()),
        })
    }

    /// The next depth after `z` where a layer starts, or `depth` if none comes before it, mm.
    fn next_boundary(&self, z: f64, depth: f64) -> f64 {
        self.known
            .layers
            .iter()
            .map(|(start, _)| *start)
            .find(|s| *s > z + 1e-9)
            .map_or(depth, |s| s.min(depth))
    }

    /// Run `pose` bending toward `bend` from its depth to `depth` through the tissue's
    /// layers (each its own exact arc), at insertion speed `speed`, the needle's curvature
    /// `kappa`.
    fn run(&self, mut pose: Pose, bend: DVec2, kappa: f64, depth: f64, speed: f64) -> Pose {
        while pose.position.z < depth {
            let z = pose.position.z;
            let next = self.next_boundary(z, depth);
            pose = pose.arc_to_depth(bend, kappa * self.scale(z, speed), next);
            if pose.position.z < next - 1e-6 {
                break;
            }
        }
        pose
    }

    /// Run the planar tip (`y`, `slope`) at depth `z` bending toward `side` (±1) to `depth`
    /// through the tissue's layers, at insertion speed `speed`, the needle's curvature `kappa`.
    fn run_planar(
        &self,
        (mut y, mut slope, mut z): (f64, f64, f64),
        side: f64,
        kappa: f64,
        depth: f64,
        speed: f64,
    ) -> (f64, f64) {
        while z < depth {
            let next = self.next_boundary(z, depth);
            (y, slope) = planar_arc(y, slope, side * kappa * self.scale(z, speed), next - z);
            z = next;
        }
        (y, slope)
    }

    /// What the needle does from the tip's estimate until the target's depth if it keeps
    /// bending toward `u` or rotates, at the depth `z_turn`, to bend toward `to` instead (with
    /// the curvature `kappa`, and `weak` for the second): (kept, rotated, rotated with `weak`)
    /// errors to `target`, and the straight line's from the turn (coast).
    #[allow(clippy::too_many_arguments)]
    fn outcomes(
        &self,
        tip: Pose,
        u: DVec2,
        kappa: f64,
        z_turn: f64,
        target: DVec2,
        target_depth: f64,
        speed: f64,
    ) -> Outcomes {
        let turn = if self.planar {
            let slope = tip.tangent.y / tip.tangent.z;
            let (y, m) = self.run_planar(
                (tip.position.y, slope, tip.position.z),
                u.y.signum(),
                kappa,
                z_turn,
                speed,
            );
            Turn::Planar(y, m, z_turn)
        } else {
            Turn::Spatial(self.run(tip, u, kappa, z_turn, speed))
        };
        let coast = match turn {
            Turn::Planar(y, m, z) => DVec2::new(0.0, y + m * (target_depth - z) - target.y),
            Turn::Spatial(p) => p.straight_to_depth(target_depth).transverse() - target,
        };
        Outcomes {
            kept: self.landing_from(&turn, u, kappa, target, target_depth, speed),
            coast,
            turn,
        }
    }

    /// The error at the target's depth from `turn` on, bending toward `to` with `kappa`.
    fn landing_from(
        &self,
        turn: &Turn,
        to: DVec2,
        kappa: f64,
        target: DVec2,
        target_depth: f64,
        speed: f64,
    ) -> DVec2 {
        match *turn {
            Turn::Planar(y, m, z) => DVec2::new(
                0.0,
                self.run_planar((y, m, z), to.y.signum(), kappa, target_depth, speed)
                    .0
                    - target.y,
            ),
            Turn::Spatial(p) => self.run(p, to, kappa, target_depth, speed).transverse() - target,
        }
    }

    /// Decide at a reading delivered with the tip at `depth` mm, inserting at `speed` mm/s,
    /// the ordered roll `roll` (rad), to land on `target` (x, y at the depth `target_depth`),
    /// which may be `uncertainty` mm from there (a moving target). In the plane only flips are
    /// considered. A reading far from any change of decision keeps the last one (the
    /// predictions change by less than the margin it had), watched or not; `watched`: someone
    /// shows the prediction, so it is made at every reading all the same.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)] // most readings keep the last decision: that answer costs no call
    pub fn decide(
        &mut self,
        depth: f64,
        speed: f64,
        roll: f64,
        target: DVec2,
        target_depth: f64,
        uncertainty: f64,
        watched: bool,
    ) -> Option<ArrivalDecision> {
        // A decision kept to a depth holds whether or not someone watches (a watched run and
        // a Monte Carlo trial of the same draw steer alike); watched, the prediction is still
        // made at every reading, for the display.
        let kept = self
            .kept_until
            .filter(|(until, _)| depth < *until)
            .map(|(_, reason)| reason);
        if kept.is_some() && !watched {
            return kept.map(ArrivalDecision::Keep);
        }
        self.predict_and_decide(depth, speed, roll, target, target_depth, uncertainty, kept)
    }

    /// [`decide`](Self::decide) past a kept decision's depth, or watched: the prediction made,
    /// and the decision (`kept`'s reason while one is kept).
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn predict_and_decide(
        &mut self,
        depth: f64,
        speed: f64,
        roll: f64,
        target: DVec2,
        target_depth: f64,
        uncertainty: f64,
        kept: Option<Reason>,
    ) -> Option<ArrivalDecision> {
        if kept.is_none() {
            self.kept_until = None;
        }
        let (tip, kappa) = self.tip()?;
        let u = DVec2::from(bending_direction(roll));
        // Where the tip is when a rotation ordered now has turned half way (its effect is then
        // that of an instant flip there).
        let flip_angle = std::f64::consts::PI;
        let half_turn = if self.known.rotation_rate.is_finite() && self.known.rotation_rate > 0.0 {
            0.5 * flip_angle / self.known.rotation_rate
        } else {
            0.0
        };
        let z_turn = (depth + speed * half_turn).max(tip.position.z);
        let to_go = target_depth - z_turn;
        let out = self.outcomes(tip, u, kappa, z_turn, target, target_depth, speed);
        // The best side to bend from the turn on is against where a straight needle would go.
        let best = if self.planar {
            DVec2::new(0.0, -out.coast.y.signum())
        } else {
            -out.coast.normalize_or(u)
        };
        let rotation = if self.planar {
            if best.y * u.y < 0.0 { flip_angle } else { 0.0 }
        } else {
            wrap_angle(roll_toward(best.x, best.y) - roll)
        };
        let kept_landing = out.kept;
        let rotated = if rotation == 0.0 {
            kept_landing
        } else {
            self.landing_from(&out.turn, best, kappa, target, target_depth, speed)
        };
        self.prediction = Some(ArrivalPrediction {
            to_go,
            kept: kept_landing,
            rotated,
            rotation,
            kappa,
        });
        if let Some(reason) = kept {
            return Some(ArrivalDecision::Keep(reason));
        }
        let kept = kept_landing;
        let kept_miss = kept.length();
        // A needle that keeps its bevel lands where it is predicted to; only the estimate
        // moves that, by far less than the band in a reading or two.
        let settle = depth + RECHECK_KEPT;
        if kept_miss <= self.tolerance {
            self.kept_until = Some((settle, Reason::ArrivalWithinTolerance));
            return Some(ArrivalDecision::Keep(Reason::ArrivalWithinTolerance));
        }
        if rotation == 0.0 || to_go <= 0.0 {
            self.kept_until = Some((settle, Reason::ArrivalKeepIsBest));
            return Some(ArrivalDecision::Keep(Reason::ArrivalKeepIsBest));
        }
        // The rotation now still overshoots along the side it bends to: one later lands closer.
        // Asked of the worst case, a needle that bends less than the estimate by two of its
        // deviations and a target as far along that side as it may be: a rotation that
        // overshoots is corrected by the next, one that falls short leaves the target out of
        // reach for good.
        let spread = self.kappa_sigma().hypot(self.known.variation * kappa);
        let weak = (kappa - 2.0 * spread).max(0.5 * kappa);
        let overshoot = self
            .landing_from(&out.turn, best, weak, target, target_depth, speed)
            .dot(best)
            - uncertainty;
        if overshoot > 0.0 {
            // The overshoot shrinks by about (κ + κ_weak)·D per mm (the kept arc turns away
            // from the target as the reach of the rotation shrinks): no decision changes
            // before a third of the margin that gives.
            let closing = ((kappa + weak) * to_go).max(1e-9);
            self.kept_until = Some((
                depth + (overshoot / (3.0 * closing)).min(RECHECK_LATER_MAX),
                Reason::ArrivalRotateLater,
            ));
            return Some(ArrivalDecision::Keep(Reason::ArrivalRotateLater));
        }
        if rotated.length() + 0.5 * self.tolerance >= kept_miss {
            self.kept_until = Some((settle, Reason::ArrivalKeepIsBest));
            return Some(ArrivalDecision::Keep(Reason::ArrivalKeepIsBest));
        }
        Some(ArrivalDecision::Rotate(rotation))
    }

    /// The filter's standard deviation of the curvature, 1/mm.
    fn kappa_sigma(&self) -> f64 {
        self.kappa().map_or(0.0, |(_, s)| s)
    }

    /// Forget the decision kept to a depth: the next reading decides afresh (the world was
    /// edited, so the margins it was kept by no longer hold).
    pub fn reconsider(&mut self) {
        self.kept_until = None;
    }

    /// The last prediction.
    pub fn prediction(&self) -> Option<ArrivalPrediction> {
        self.prediction
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Set 1 with instant flips, no hold-off and a tracker that reads the tip exactly.
    fn law() -> (ArrivalLaw, f64) {
        let mut sc = crate::scenario::load("paper-set1")
            .expect("bundled")
            .scenario;
        sc.needle.rotation_speed = crate::scenario::RotationSpeed::Instantaneous;
        (
            ArrivalLaw::for_scenario(&sc, true, 0.0),
            sc.needle.curvature,
        )
    }

    #[test]
    fn it_flips_before_one_flip_could_no_longer_land_and_corrects_once() {
        let (mut law, kappa) = law();
        let (depth, dz, speed) = (120.0, 0.1, 2.0);
        // The truth: from the entry straight along z, bending toward +y, on exact arcs.
        let (mut y, mut m, mut side) = (0.0, 0.0, 1.0);
        let mut flips = Vec::new();
        let mut z = 0.0;
        while z < depth - 1e-9 {
            (y, m) = planar_arc(y, m, side * kappa, dz);
            z += dz;
            if z < 5.0 {
                continue;
            }
            let time = z / speed;
            law.observe(time, z, speed, Some(y), None)
                .expect("an estimate");
            let d = law.decide(
                z,
                speed,
                if side > 0.0 {
                    0.0
                } else {
                    std::f64::consts::PI
                },
                DVec2::ZERO,
                depth,
                0.0,
                true,
            );
            if let Some(ArrivalDecision::Rotate(angle)) = d {
                let from = if side > 0.0 {
                    0.0
                } else {
                    std::f64::consts::PI
                };
                law.rotated(time, from, from + angle);
                side = -side;
                flips.push(z);
            }
        }
        // One flip at 35.17 mm lands a needle bending from the entry on its own axis (on exact
        // arcs; L·(1 − 1/√2) = 35.1 mm for small angles). Asked of a needle weaker by two of
        // the curvature's deviations, the law flips before that (a later flip could not
        // land), overshoots, and one correction lands it.
        assert!((1..=2).contains(&flips.len()), "{flips:?}");
        assert!((30.0..35.17).contains(&flips[0]), "{flips:?}");
        assert!(y.abs() < 0.02, "landed {y} mm off");
        let p = law.prediction().expect("a prediction");
        assert!(p.kept.y.abs() < 0.02, "{p:?}");
        let (k, sigma) = law.kappa().expect("a filter");
        assert!((k - kappa).abs() < 3.0 * sigma.max(1e-6), "{k} ± {sigma}");
    }

    #[test]
    fn within_the_band_it_keeps_and_an_unreachable_target_is_kept_for() {
        let (mut law, _) = law();
        for i in 0..100 {
            let z = 5.0 + 0.1 * f64::from(i);
            law.observe(z / 2.0, z, 2.0, Some(0.0), None);
        }
        // Straight on the axis, bending toward +y: a target 30 mm up is beyond any reach…
        let d = law.decide(15.0, 2.0, 0.0, DVec2::new(0.0, 30.0), 120.0, 0.0, true);
        assert_eq!(d, Some(ArrivalDecision::Keep(Reason::ArrivalKeepIsBest)));
        // …one where the kept arc lands (within the band) is kept for…
        let kept = law.prediction().expect("a prediction").kept.y + 30.0;
        // (Each probe moves the target: the decision kept for the last one no longer holds.)
        law.reconsider();
        let d = law.decide(15.0, 2.0, 0.0, DVec2::new(0.0, kept), 120.0, 0.0, true);
        assert_eq!(
            d,
            Some(ArrivalDecision::Keep(Reason::ArrivalWithinTolerance))
        );
        // …and one below the axis is reached by a flip later, not now.
        law.reconsider();
        let d = law.decide(15.0, 2.0, 0.0, DVec2::new(0.0, -1.0), 120.0, 0.0, true);
        assert_eq!(d, Some(ArrivalDecision::Keep(Reason::ArrivalRotateLater)));
    }
}
