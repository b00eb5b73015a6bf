//! The rig's plant on the wall clock: the core's [`Plant`] (the same needle, tissue and
//! actuator an in-process session steps) driven by a robot's speed and roll commands in
//! wall-clock steps, with the scenario's tracker noise and, with `link.image_device`, the
//! transverse probe. A new roll target starts a rotation from where the base is; a rotation's
//! end, the tip starting to turn and a layer boundary inside a step split it. Given the
//! commands a session's controller gave, it moves the tip where the session did, to rounding
//! (`the_rig_and_the_session_give_the_same_tip_for_the_same_commands`). Units: mm, s, rad.

use glam::{DMat3, DVec3};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::plant::{Moved, NeedleModel, Plant, TrialDraw};
use crate::scenario::Scenario;
use crate::sensing::image::{ImageFrame, ImageTracker};
use crate::sensing::rng::Xoshiro256pp;
use crate::sensing::{GaussianTracker, LateralNoise};

/// The simulated needle, tissue and tracker of `needlesteer rig`.
pub struct RigPlant {
    plant: Plant,
    /// The plant's time, s (the rig's clock since it started).
    time: f64,
    /// The cumulative roll the robot was last told to reach, rad.
    roll_target: f64,
    /// Rotations started (a new roll target each).
    rotations: u32,
    sensor: GaussianTracker,
    /// The tracked pose's x axis, for a scenario steered in 3D (`None`: x is sent as it is).
    lateral: Option<LateralNoise>,
    /// The transverse probe on its stage (with `link.image_device`): the synthetic probe of
    /// `sensing.kind = "image"`, whose frames the rig sends as IMAGE.
    probe: Option<ImageTracker>,
    inserted: f64,
    pre_insertion: f64,
}

impl RigPlant {
    /// Trial `draw` of `sc` (the same draws as an in-process run of that trial), at rest.
    pub fn new(sc: &Scenario, draw: &TrialDraw) -> Self {
        let mut plant = Plant::new(sc, draw, NeedleModel::for_scenario(sc));
        plant.set_speed(0.0);
        let probe = sc.link.image_device.as_ref().map(|_| {
            let mut probe = ImageTracker::new(
                sc.ultrasound.clone(),
                Xoshiro256PlusPlus::seed_from_u64(draw.sensor_seed ^ 0x9E37_79B9),
            );
            probe.observe_tip(plant.tip());
            probe
        });
        Self {
            roll_target: plant.roll(),
            plant,
            time: 0.0,
            rotations: 0,
            sensor: GaussianTracker::new(
                &sc.sensing,
                Xoshiro256pp::seed_from_u64(draw.sensor_seed),
            ),
            lateral: sc.is_3d().then(|| LateralNoise::new(sc, draw.sensor_seed)),
            probe,
            inserted: 0.0,
            pre_insertion: sc.needle.pre_insertion,
        }
    }

    /// Record the tip for the probe (call at every tracker instant; nothing without a probe).
    pub fn follow_tip(&mut self) {
        let tip = self.plant.tip();
        if let Some(p) = self.probe.as_mut() {
            p.observe_tip(tip);
        }
    }

    /// The probe's next frame, `dt` s after its last (the stage follows the tip); `None`
    /// without a probe.
    pub fn image(&mut self, dt: f64) -> Option<ImageFrame> {
        let echo = self.plant.echogenicity_at_the_plane();
        let probe = self.probe.as_mut()?;
        probe.measure(dt, echo);
        probe.render_last_frame()
    }

    /// Advance `dt` s at insertion speed `speed` mm/s, rolling toward the cumulative target
    /// `roll_target` rad at the needle's rotation speed.
    pub fn advance(&mut self, dt: f64, speed: f64, roll_target: f64) {
        self.plant.set_speed(speed);
        if roll_target.is_finite() && roll_target != self.roll_target {
            self.roll_to(roll_target);
        }
        let end = self.time + dt.max(0.0);
        while self.time < end {
            let until = self
                .plant
                .next_change_after(self.time)
                .map_or(end, |t| t.min(end));
            let step = until - self.time;
            let moved = match self.plant.step(step, self.time, self.plant.segment_end()) {
                Moved::Whole => step,
                Moved::ToBoundary(tb) => {
                    self.plant.enter_next_segment();
                    tb
                }
            };
            self.inserted += self.plant.speed() * moved;
            self.time = if moved < step {
                self.time + moved
            } else {
                until
            };
            self.plant.end_rotation_due(self.time);
        }
    }

    /// A new roll target: rotate the base from where it is, at the actuator's speed.
    fn roll_to(&mut self, target: f64) {
        self.roll_target = target;
        self.plant.end_rotation();
        let angle = target - self.plant.roll();
        if angle.abs() < 1e-12 {
            return;
        }
        self.rotations += 1;
        let to_bevel = self.plant.bevel_at(target);
        let duration = angle.abs() / self.plant.rotation_rate();
        self.plant
            .start_rotation(self.rotations, angle, to_bevel, duration, self.time);
    }

    /// The true tip position, mm.
    pub fn tip(&self) -> DVec3 {
        self.plant.tip()
    }

    /// Where the true target is now, mm (the plant's: moved by `[target.motion]` and the
    /// bevel's push, as in a session).
    pub fn target(&self) -> DVec3 {
        self.plant.target_at(self.time)
    }

    /// The true tip frame (columns x_b, y_b = bevel side, z_b = tangent).
    pub fn frame(&self) -> DMat3 {
        self.plant.frame()
    }

    /// Inserted length, mm.
    pub fn inserted(&self) -> f64 {
        self.inserted
    }

    /// Cumulative roll of the base, rad.
    pub fn roll(&self) -> f64 {
        self.plant.roll()
    }

    /// Cumulative roll of the tip, rad (lags the base's with `needle.torsion`).
    pub fn tip_roll(&self) -> f64 {
        self.plant.tip_roll()
    }

    /// True once the tip has reached the ultrasound plane (the pre-insertion depth).
    pub fn visible(&self) -> bool {
        self.plant.needle().z() >= self.pre_insertion
    }

    /// One tracker reading of the deflection, mm (`None`: a dropout).
    pub fn measure(&mut self) -> Option<f64> {
        self.sensor.measure(self.plant.sensed_deflection()).value()
    }

    /// The reading's lateral x, mm: with the tracker's x noise in a scenario steered in
    /// 3D, the true x otherwise.
    pub fn measure_lateral(&mut self) -> f64 {
        let x = self.plant.sensed_lateral();
        self.lateral.as_mut().map_or(x, |l| l.measure(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::Torsion;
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
    fn a_rotation_turns_the_needle_while_it_stands() {
        // The rig: stopped, a half turn ordered; after it the bevel bends the other way, and
        // the tip has not moved.
        let sc = bundled("paper-set1").unwrap();
        let mut p = plant(&sc);
        p.advance(3.0, 2.0, 0.0);
        let (tip, frame) = (p.tip(), p.plant.needle().frame(p.plant.bevel()));
        p.advance(1.0, 0.0, std::f64::consts::PI);
        let after = p.plant.needle().frame(p.plant.bevel());
        assert!((p.tip() - tip).length() < 1e-12, "the tip stood still");
        assert!((p.roll() - std::f64::consts::PI).abs() < 1e-12);
        assert!(
            (after.y_axis + frame.y_axis).length() < 1e-9,
            "the bending direction turned half way round: {frame:?} → {after:?}"
        );
        // The session, stopped while the clinician flips: the same (before, its plant did not
        // turn while the needle stood, and the flip was lost).
        use crate::session::Session;
        use crate::steering::Authority;
        let mut s = Session::new(&sc, &TrialDraw::draw(&sc, 1, 0));
        s.set_authority(Authority::Manual);
        s.step(6.0, 2.0, &mut ());
        let (before, at) = (s.tip_frame(), s.tip_position());
        assert!(s.clinician_flip(&mut ()).is_some(), "the flip was taken");
        s.step(2.0, 0.0, &mut ());
        let after = s.tip_frame();
        assert!((s.tip_position() - at).length() < 1e-12);
        assert!(
            (after.y_axis + before.y_axis).length() < 1e-9,
            "{before:?} → {after:?}"
        );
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
        // clinician-varying-speed pauses, and its controller flips while the needle stands:
        // both plants turn it then.
        let cases = [
            "paper-set1",
            "paper-set1-physics",
            "teaching",
            "clinician-varying-speed",
        ]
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
                worst < 1e-8,
                "{name}: the rig's tip is {worst} mm from the session's"
            );
        }
    }
}
