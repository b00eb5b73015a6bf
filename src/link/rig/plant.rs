//! The rig simulator's plant: the core's needle and tissue models driven by a robot's speed and
//! roll commands in fixed wall-clock steps, with the scenario's tracker noise. Within a step the
//! needle moves on the exact arc (or twist while rolling); a roll that ends, a shaft that
//! engages or a layer boundary inside a step splits it. Given the commands a session's
//! controller gave, it moves the tip where the session did, to rounding
//! (`the_rig_and_the_session_give_the_same_tip_for_the_same_commands`). Units: mm, s, rad.

use glam::{DMat3, DVec3};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::mechanics::{Mechanics, Torsion};
use crate::scenario::Scenario;
use crate::sensing::GaussianTracker;
use crate::sensing::image::{ImageFrame, ImageTracker, echogenicity};
use crate::sensing::rng::Xoshiro256pp;
use crate::session::{Needle, NeedleModel, TrialDraw, initial_plant};
use crate::tissue::TissueProfile;

/// The simulated needle, tissue and tracker of `needlesteer rig`.
pub struct RigPlant {
    needle: Needle,
    profile: TissueProfile,
    sensor: GaussianTracker,
    inserted: f64,
    roll: f64,
    bevel: i8,
    initial_roll: f64,
    rotation_rate: f64,
    pre_insertion: f64,
    /// The transverse probe on its stage (with `link.image_device`): the synthetic probe of
    /// `sensing.kind = "image"`, whose frames the rig sends as IMAGE.
    probe: Option<ImageTracker>,
    layer_echogenicity: Vec<f64>,
    plane_offset: f64,
    /// The physics beyond the kinematic model (the same as an in-process session's).
    mech: Mechanics,
    /// The tip's roll, rad: the base's unless the shaft twists.
    tip_roll: f64,
    /// The latest insertion speed, mm/s (for the speed law).
    last_speed: f64,
    /// While a rotation is under way with torsion: the shaft's lag where it started, rad.
    rotation_lag: Option<f64>,
}

impl RigPlant {
    /// Trial `draw` of `sc` (the same draws as an in-process run of that trial).
    pub fn new(sc: &Scenario, draw: &TrialDraw) -> Self {
        let (profile, needle, bevel) = initial_plant(sc, draw, NeedleModel::for_scenario(sc));
        let initial_roll = if bevel > 0 { 0.0 } else { std::f64::consts::PI };
        let probe = sc.link.image_device.as_ref().map(|_| {
            let mut probe = ImageTracker::new(
                sc.ultrasound.clone(),
                Xoshiro256PlusPlus::seed_from_u64(draw.sensor_seed ^ 0x9E37_79B9),
            );
            probe.observe_tip(needle.position());
            probe
        });
        Self {
            needle,
            profile,
            sensor: GaussianTracker::new(
                &sc.sensing,
                Xoshiro256pp::seed_from_u64(draw.sensor_seed),
            ),
            inserted: 0.0,
            roll: initial_roll,
            bevel,
            initial_roll,
            rotation_rate: sc.needle.rotation_speed.rad_per_s(),
            pre_insertion: sc.needle.pre_insertion,
            probe,
            layer_echogenicity: sc
                .tissue
                .layers
                .iter()
                .map(|l| echogenicity(&l.name))
                .collect(),
            plane_offset: sc.ultrasound.plane_offset,
            mech: Mechanics::for_scenario(sc),
            tip_roll: initial_roll,
            last_speed: sc.insertion.speed,
            rotation_lag: None,
        }
    }

    /// Record the tip for the probe (call at every tracker instant; nothing without a probe).
    pub fn follow_tip(&mut self) {
        let tip = self.needle.position();
        if let Some(p) = self.probe.as_mut() {
            p.observe_tip(tip);
        }
    }

    /// The probe's next frame, `dt` s after its last (the stage follows the tip); `None`
    /// without a probe.
    pub fn image(&mut self, dt: f64) -> Option<ImageFrame> {
        let plane = (self.inserted - self.plane_offset).max(0.0);
        let layer = self.profile.segments()[self.profile.index_at(plane)].layer;
        let echo = self.layer_echogenicity.get(layer).copied().unwrap_or(1.0);
        let probe = self.probe.as_mut()?;
        probe.measure(dt, echo);
        probe.render_last_frame()
    }

    /// Advance `dt` s at insertion speed `speed` mm/s, rolling toward the cumulative target
    /// `roll_target` rad at the needle's rotation speed.
    pub fn advance(&mut self, dt: f64, speed: f64, roll_target: f64) {
        let speed = if speed.is_finite() {
            speed.max(0.0)
        } else {
            0.0
        };
        if speed > 0.0 {
            self.last_speed = speed;
        }
        let mut left = dt.max(0.0);
        while left > 0.0 {
            let remaining = roll_target - self.roll;
            let (rate, mut t) = if remaining.abs() < 1e-12 {
                self.rotation_lag = None;
                (0.0, left)
            } else if !self.rotation_rate.is_finite() {
                self.set_roll(roll_target);
                continue;
            } else {
                let rate = self.rotation_rate.copysign(remaining);
                (rate, (remaining.abs() / self.rotation_rate).min(left))
            };
            let roll_ends = t < left;
            // With torsion the tip stays while the shaft winds up: split the step there.
            let mut tip_rate = rate;
            if let (Some(torsion), true) = (&self.mech.torsion, rate != 0.0) {
                // The shaft's lag where the rotation started, as the session takes it.
                let z = self.needle.z();
                let lag = *self.rotation_lag.get_or_insert_with(|| torsion.lag(z));
                let slack = Torsion::slack(self.roll, self.tip_roll, lag, rate);
                if slack > 1e-12 {
                    tip_rate = 0.0;
                    t = t.min(slack / rate.abs());
                }
            }
            let z = self.needle.z().max(0.0);
            let kappa = self.mech.curvature(self.profile.curvature_at(z), speed);
            // A layer boundary inside the step ends it there, as in the session: the next
            // piece takes the next layer's curvature (exact, not the step's start value).
            let boundary = self.profile.end_of(self.profile.index_at(z));
            if let Some(tb) = self
                .needle
                .time_to_depth(kappa, self.bevel, speed, tip_rate, t, boundary)
                .filter(|&tb| tb < t)
            {
                t = tb.max(1e-12);
            }
            self.needle.advance(kappa, self.bevel, speed, tip_rate, t);
            self.inserted += speed * t;
            self.tip_roll += tip_rate * t;
            if rate != 0.0 {
                let next = self.roll + rate * t;
                // Land exactly on the target at the end of the roll.
                self.roll = if roll_ends && t >= remaining.abs() / self.rotation_rate {
                    roll_target
                } else {
                    next
                };
                self.bevel = self.bevel_of(self.roll);
            }
            left -= t;
        }
    }

    fn bevel_of(&self, roll: f64) -> i8 {
        if (roll - self.initial_roll).cos() >= 0.0 {
            if self.initial_roll == 0.0 { 1 } else { -1 }
        } else if self.initial_roll == 0.0 {
            -1
        } else {
            1
        }
    }

    /// An instantaneous roll (instantaneous rotation speed): the planar model flips its bevel.
    fn set_roll(&mut self, roll: f64) {
        let before = self.bevel;
        if let Some(torsion) = &self.mech.torsion {
            let tip = Torsion::tip_roll(roll, self.tip_roll, torsion.lag(self.needle.z()));
            self.needle.roll_instantly(tip - self.tip_roll);
            self.tip_roll = tip;
            self.roll = roll;
            self.bevel = self.bevel_of(roll);
            return;
        }
        self.roll = roll;
        self.tip_roll = roll;
        self.bevel = self.bevel_of(roll);
        if self.bevel != before {
            self.needle.flip_instantly();
        }
    }

    /// The true tip position, mm.
    pub fn tip(&self) -> DVec3 {
        self.needle.position()
    }

    /// The true tip frame (columns x_b, y_b = bevel side, z_b = tangent).
    pub fn frame(&self) -> DMat3 {
        self.needle.frame(self.bevel)
    }

    /// Inserted length, mm.
    pub fn inserted(&self) -> f64 {
        self.inserted
    }

    /// Cumulative roll of the base, rad.
    pub fn roll(&self) -> f64 {
        self.roll
    }

    /// Cumulative roll of the tip, rad (lags the base's with `needle.torsion`).
    pub fn tip_roll(&self) -> f64 {
        self.tip_roll
    }

    /// True once the tip has reached the ultrasound plane (the pre-insertion depth).
    pub fn visible(&self) -> bool {
        self.needle.z() >= self.pre_insertion
    }

    /// One tracker reading of the deflection, mm (`None`: a dropout).
    pub fn measure(&mut self) -> Option<f64> {
        // The speed the shaft was cut at is not kept: the law at the latest speed.
        let k = self.mech.curvature(
            self.profile.curvature_at(self.needle.z().max(0.0)),
            self.last_speed,
        );
        let y = self.mech.reading(
            self.needle.y(),
            self.needle.theta(),
            k * self.tip_roll.cos(),
            self.needle.z(),
        );
        self.sensor.measure(y).value()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::RotationSpeed;

    fn bundled(name: &str) -> Option<Scenario> {
        crate::scenario::load(name).ok().map(|l| l.scenario)
    }

    fn plant(sc: &Scenario) -> RigPlant {
        RigPlant::new(sc, &TrialDraw::draw(sc, 1, 0))
    }

    #[test]
    fn straight_commands_follow_the_exact_arc() {
        let mut sc = bundled("paper-set1").unwrap();
        sc.needle.rotation_speed = RotationSpeed::Instantaneous;
        sc.monte_carlo.initial_angle_std = 0.0;
        sc.monte_carlo.curvature_std = 0.0;
        sc.needle.initial_angle = 0.0;
        let mut p = plant(&sc);
        for _ in 0..1000 {
            p.advance(0.01, 2.0, 0.0);
        }
        // 20 mm of arc at k = 0.003: y = (1 − cos(k s)) / k.
        let k = sc.needle.curvature;
        let want_y = (1.0 - (k * 20.0).cos()) / k;
        assert!(
            (p.tip().y - want_y).abs() < 1e-9,
            "{} vs {want_y}",
            p.tip().y
        );
        assert!((p.inserted() - 20.0).abs() < 1e-9);
    }

    #[test]
    fn a_flip_reverses_the_curvature_and_the_roll_lands_on_target() {
        let sc = bundled("paper-set1").unwrap();
        let mut p = plant(&sc);
        for _ in 0..500 {
            p.advance(0.01, 2.0, 0.0);
        }
        let y_before = p.tip().y;
        let pi = std::f64::consts::PI;
        // 5π rad/s: a flip takes 0.2 s, so 0.25 s of steps ends it.
        for _ in 0..25 {
            p.advance(0.01, 2.0, pi);
        }
        assert!((p.roll() - pi).abs() < 1e-12);
        let y_mid = p.tip().y;
        for _ in 0..2000 {
            p.advance(0.01, 2.0, pi);
        }
        assert!(y_mid > y_before);
        assert!(p.tip().y < y_mid, "curvature reversed: the tip comes back");
    }

    #[test]
    fn the_rigs_shaft_twists_like_the_sessions() {
        let pi = std::f64::consts::PI;
        for rotation in [
            RotationSpeed::Finite(5.0 * pi),
            RotationSpeed::Instantaneous,
        ] {
            let mut sc = bundled("paper-set1").unwrap();
            sc.needle.torsion.friction = 1.8;
            sc.needle.rotation_speed = rotation;
            let lag_at = |l: f64| Torsion::for_scenario(&sc).unwrap().lag(l);
            let mut p = plant(&sc);
            for _ in 0..1000 {
                p.advance(0.01, 2.0, 0.0);
            }
            // Half a turn from rest: the tip lags by the steady lag where the rotation
            // started (the tip's depth then, as the session takes it; the needle moves 0.4 mm
            // while the base turns).
            let z0 = p.tip().z;
            for _ in 0..30 {
                p.advance(0.01, 2.0, pi);
            }
            let lag = p.roll() - p.tip_roll();
            assert!((p.roll() - pi).abs() < 1e-12);
            assert!(
                (lag - lag_at(z0)).abs() < 1e-9,
                "{rotation:?}: {lag} vs {}",
                lag_at(z0)
            );
            // Back again: 2Δ of slack, then the tip ends Δ past the base.
            for _ in 0..30 {
                p.advance(0.01, 2.0, 0.0);
            }
            let lag = p.roll() - p.tip_roll();
            assert!(lag < -lag_at(20.0) + 1e-3 && lag > -lag_at(22.0), "{lag}");
        }
    }

    #[test]
    fn the_tracker_sees_the_tip_only_past_the_pre_insertion() {
        let sc = bundled("paper-set1").unwrap();
        let mut p = plant(&sc);
        assert!(!p.visible());
        while p.inserted() < sc.needle.pre_insertion + 0.01 {
            p.advance(0.01, 2.0, 0.0);
        }
        assert!(p.visible());
    }

    /// The worst distance between the session's true tip at each of its ticks and the rig's
    /// tip driven by the same commands: the scenario's speed schedule and, at each flip the
    /// session's controller started, the roll target moved by the flip's angle. The rig is
    /// stepped to each tick and each flip instant exactly.
    fn worst_tip_gap(sc: &Scenario) -> (f64, usize, usize) {
        use crate::events::{Event, Trace};
        use crate::session::Session;
        let draw = TrialDraw::draw(sc, 1, 0);
        let mut session = Session::new(sc, &draw);
        let mut trace = Trace::default();
        session.run_to_end(&mut trace);
        let flips: Vec<(f64, f64)> = trace
            .events
            .iter()
            .filter_map(|e| match e {
                Event::FlipStarted { time, angle, .. } => Some((*time, *angle)),
                _ => None,
            })
            .collect();
        let mut rig = RigPlant::new(sc, &draw);
        let mut roll_target = rig.roll();
        let (mut t, mut next, mut worst) = (0.0_f64, 0, 0.0_f64);
        for tick in &trace.ticks {
            while t < tick.time {
                while next < flips.len() && flips[next].0 <= t {
                    roll_target += flips[next].1;
                    next += 1;
                }
                let until = flips.get(next).map_or(tick.time, |f| f.0.min(tick.time));
                let step = (until - t).min(0.01);
                rig.advance(step, sc.scheduled_speed(t), roll_target);
                t += step;
            }
            worst = worst.max((rig.tip() - tick.position).length());
        }
        (worst, trace.ticks.len(), flips.len())
    }

    #[test]
    fn the_rig_and_the_session_give_the_same_tip_for_the_same_commands() {
        let cases = ["paper-set1", "paper-set1-physics", "teaching"]
            .into_iter()
            .flat_map(|name| {
                let sc = bundled(name).unwrap();
                let mut flips_at_once = sc.clone();
                flips_at_once.needle.rotation_speed = RotationSpeed::Instantaneous;
                [(name, sc), (name, flips_at_once)]
            });
        for (name, sc) in cases {
            let name = format!("{name} ({:?})", sc.needle.rotation_speed);
            let (worst, ticks, flips) = worst_tip_gap(&sc);
            assert!(
                ticks > 500 && flips >= 2,
                "{name}: {ticks} ticks, {flips} flips"
            );
            assert!(
                worst < 1e-3,
                "{name}: the rig's tip is {worst} mm from the session's"
            );
        }
    }
}
