//! The 3D sliding law's fast path for Monte Carlo: whole tracker periods of the spatial needle
//! with both fits full, the Gaussian tracker's y and x, both estimates and the decision, and
//! nothing else. The same arithmetic in the same order as the general loop (tested bit for
//! bit), with the tip, the generators and the metric sums in locals; it hands back at the first
//! roll, the angle warning, a boundary, the stop or a fit outside its steady state.

use rand_distr::{Distribution, StandardNormal};

use super::Session;
use super::cruise::{Exit, Span, Tip, estimate};
use crate::control::{Action, ControlInput, Decision, LateralInput, Sliding3d};
use crate::events::Observer;
use crate::kinematics::SpatialTip;
use crate::plant::Needle;
use crate::sensing::FitValue;

/// What the loop's last tick leaves for the display state.
enum Last {
    /// Both fits and the decision on them: x and y as read, their fits, the decision.
    Decided(f64, f64, FitValue, FitValue, Decision),
    /// In an unwatched hold-off: the readings only (the general path leaves no estimate).
    Unsolved(f64, f64),
}

impl Session {
    /// The tight loop for `ctl` on the time surface with the noise-only tracker and both time
    /// fits plain and full; anything else goes to the generic fast path (which fills the fits).
    pub(super) fn sliding3d_cruise<O: Observer>(
        &mut self,
        mut tip: SpatialTip,
        ctl: Sliding3d,
        span: &Span,
        obs: &mut O,
    ) {
        let Some(lateral) = self.steer.lateral() else {
            return self.generic_cruise(span, obs, false);
        };
        let (x_d, target_depth) = (lateral.target(), lateral.target_depth());
        let y_d = self.steer.target_deflection();
        let (bevel, roll) = (self.steer.schedule.bevel, self.steer.roll());
        let solves_in_holdoff = self.steer.solves_in_holdoff::<O>();
        let speed = self.plant.speed();
        let period = self.cfg.period;
        let tan_max = self.cfg.tan_theta_max;
        let mut acc = self.measured.accumulator.clone();
        let mut angle_warned = self.measured.angle_warned;
        let mut time = self.clock.time;
        let mut clock = self.clock.clock_index;
        let mut last: Option<Last> = None;
        let exit;
        {
            let Some((noise_y, rng_y)) = self.sensors.tracker.plain_noise() else {
                return self.generic_cruise(span, obs, false);
            };
            let Some(lateral_noise) = self.sensors.lateral.as_mut() else {
                return self.generic_cruise(span, obs, false);
            };
            let (noise_x, rng_x) = lateral_noise.plain();
            let Some((fit_x, fit_y)) = self.steer.plain_time_fits_3d() else {
                return self.generic_cruise(span, obs, false);
            };
            if !fit_x.is_full() || !fit_y.is_full() {
                return self.generic_cruise(span, obs, true);
            }
            let (mut gen_y, mut gen_x) = (rng_y.clone(), rng_x.clone());
            exit = loop {
                let next_clock = clock as f64 * period;
                if next_clock >= span.limit || tip.z_after(&span.arc) >= span.boundary {
                    break Exit::Limit;
                }
                let Some((moved, y, x, drawn_y, drawn_x)) =
                    advanced_and_read_both(tip, &span.arc, (&gen_y, noise_y), (&gen_x, noise_x))
                else {
                    // Cannot happen with validated noise; the general loop takes this tick.
                    break Exit::Limit;
                };
                (tip, gen_y, gen_x) = (moved, drawn_y, drawn_x);
                time = next_clock;
                clock += 1;
                acc.pose_sample(tip.tan_theta().abs(), tip.x());
                let fx = fit_x.push_full(x);
                let fy = fit_y.push_full(y);
                let since_sensing = time - span.sensing_since;
                if solves_in_holdoff || since_sensing >= ctl.holdoff {
                    let ex = estimate(fx.value, fx.slope, speed);
                    let ey = estimate(fy.value, fy.slope, speed);
                    let input = ControlInput {
                        time,
                        since_sensing,
                        e: ey.y - y_d,
                        de_dt: ey.dy_dt,
                        de_dz: ey.dy_dz,
                        bevel,
                        lateral: Some(LateralInput {
                            e: ex.y - x_d,
                            de_dt: ex.dy_dt,
                            de_dz: ex.dy_dz,
                            to_go: target_depth - tip.position.z,
                        }),
                        roll,
                    };
                    let d = ctl.decide(&input);
                    last = Some(Last::Decided(x, y, fx, fy, d));
                    if d.action != Action::Keep {
                        break Exit::Flip(d, true);
                    }
                    let (sx, sy) = ctl.vector(&input);
                    acc.band_sample(
                        since_sensing >= ctl.holdoff
                            && sx * sx + sy * sy
                                > ctl.switching_threshold * ctl.switching_threshold,
                        period,
                    );
                } else {
                    last = Some(Last::Unsolved(x, y));
                }
                acc.error_sample(tip.y() - y_d);
                let tan = tip.tan_theta().abs();
                if !angle_warned && tan > tan_max {
                    break Exit::AngleWarning;
                } else if tan < 0.9 * tan_max {
                    angle_warned = false;
                }
            };
            (*rng_y, *rng_x) = (gen_y, gen_x);
        }
        *self.plant.needle_mut() = Needle::Spatial(tip);
        self.clock.time = time;
        self.clock.clock_index = clock;
        self.measured.accumulator = acc;
        self.measured.angle_warned = angle_warned;
        self.leave_last(last, speed);
        self.finish_cruise(exit, obs);
    }

    /// What the loop's last tick leaves for the display state: the readings, the estimates and
    /// the decision, as the general loop leaves them.
    fn leave_last(&mut self, last: Option<Last>, speed: f64) {
        match last {
            Some(Last::Decided(x, y, fx, fy, d)) => {
                self.steer
                    .set_lateral_last(Some(x), Some(estimate(fx.value, fx.slope, speed)));
                self.steer.estimation.last_measured = Some(y);
                self.steer.estimation.last_estimate = Some(estimate(fy.value, fy.slope, speed));
                self.steer.last_decision = Some(d);
            }
            Some(Last::Unsolved(x, y)) => {
                self.steer.set_lateral_last(Some(x), None);
                self.steer.estimation.last_measured = Some(y);
                self.steer.estimation.last_estimate = None;
                self.steer.last_decision = None;
            }
            None => {}
        }
    }
}

/// The tip advanced along `arc` and read on y and x by their Gaussian trackers (each a
/// generator and its σ): the moved tip, the readings and the generators after their draws;
/// `None` for a non-finite reading.
#[inline]
fn advanced_and_read_both<R: rand::Rng + Clone>(
    tip: SpatialTip,
    arc: &crate::kinematics::ArcStep,
    (gen_y, noise_y): (&R, f64),
    (gen_x, noise_x): (&R, f64),
) -> Option<(SpatialTip, f64, f64, R, R)> {
    let mut moved = tip;
    moved.advance(arc);
    let (mut drawn_y, mut drawn_x) = (gen_y.clone(), gen_x.clone());
    let mut y = moved.y();
    if noise_y > 0.0 {
        let g: f64 = StandardNormal.sample(&mut drawn_y);
        y += noise_y * g;
    }
    let mut x = moved.x();
    if noise_x > 0.0 {
        let g: f64 = StandardNormal.sample(&mut drawn_x);
        x += noise_x * g;
    }
    (y.is_finite() && x.is_finite()).then_some((moved, y, x, drawn_y, drawn_x))
}
