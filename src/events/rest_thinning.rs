//! Thinning the ticks of a needle at rest, for what is written to disk or a viewer: a session
//! left open for hours must grow its recording with what happened, not with idle time. While
//! the needle rests (not inserting, not turning, not moved since the last kept tick) one tick
//! per [`REST_TICK_EVERY`] is kept, plus the rest's last tick right before the needle moves
//! again; every other tick is kept. "Not moved" is judged by the robot's state in a linked run
//! (its reported depth and roll: the tracked tip moves by its noise even at rest), by the tip
//! itself in simulation. Units: mm, s, rad.

use crate::events::Tick;

/// While the needle rests, one tick is kept per this much simulated time, s.
pub const REST_TICK_EVERY: f64 = 1.0;

/// A robot whose reported depth (mm) and roll (rad) moved less than this since the last kept
/// tick has not moved (encoder jitter, the f32 of the wire).
pub const ROBOT_AT_REST: f64 = 1e-3;

/// True when the needle did not move from `last` to `tick`.
fn unmoved(last: &Tick, tick: &Tick) -> bool {
    match (last.robot_depth, tick.robot_depth) {
        (Some(a), Some(b)) => {
            (a - b).abs() <= ROBOT_AT_REST && (last.roll - tick.roll).abs() <= ROBOT_AT_REST
        }
        _ => tick.position == last.position,
    }
}

/// The ticks to keep of one admitted tick, oldest first.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Kept {
    /// The rest's last tick, held until the needle moved again.
    pub held: Option<Tick>,
    /// The admitted tick, unless it was held.
    pub tick: Option<Tick>,
    /// True when `tick` is a resting tick kept for the once-per-[`REST_TICK_EVERY`] record
    /// (the needle has not moved since the last kept tick).
    pub resting: bool,
}

impl Kept {
    /// The kept ticks, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &Tick> {
        self.held.iter().chain(self.tick.iter())
    }
}

/// Decides which ticks of a stream to keep (see the module doc).
#[derive(Debug, Clone, Default)]
pub struct RestThinner {
    last_kept: Option<Tick>,
    held: Option<Tick>,
}

impl RestThinner {
    /// A thinner that has kept nothing yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Admit the next tick.
    pub fn admit(&mut self, tick: &Tick) -> Kept {
        if let Some(last) = &self.last_kept
            && tick.speed == 0.0
            && !tick.rotating
            && !last.rotating
            && unmoved(last, tick)
        {
            if tick.time - last.time < REST_TICK_EVERY {
                self.held = Some(*tick);
                return Kept::default();
            }
            self.held = None;
            self.last_kept = Some(*tick);
            return Kept {
                held: None,
                tick: Some(*tick),
                resting: true,
            };
        }
        self.last_kept = Some(*tick);
        Kept {
            held: self.held.take(),
            tick: Some(*tick),
            resting: false,
        }
    }

    /// True while the latest admitted tick was held back.
    pub fn holding(&self) -> bool {
        self.held.is_some()
    }

    /// The held tick, at the end of the stream.
    pub fn finish(&mut self) -> Option<Tick> {
        self.held.take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn tick(time: f64, z: f64, speed: f64) -> Tick {
        Tick {
            time,
            position: DVec3::new(0.0, 0.0, z),
            theta: 0.0,
            roll: 0.0,
            tip_roll: Some(0.0),
            bevel: 1,
            rotating: false,
            speed,
            error: None,
            sensed: true,
            measured: Some(0.1),
            estimate: None,
            surface: None,
            reason: None,
            flips: 0,
            target: None,
            robot_depth: None,
            transverse: None,
            arrival_kept: None,
        }
    }

    #[test]
    fn a_rest_keeps_one_tick_a_second_and_its_last() {
        let mut t = RestThinner::new();
        let mut kept = Vec::new();
        // 2 s of motion, 10 s of rest, 1 s of motion, at 20 Hz.
        for i in 0..260 {
            let time = f64::from(i) / 20.0;
            let (z, v) = match time {
                t if t < 2.0 => (t, 1.0),
                t if t < 12.0 => (2.0, 0.0),
                t => (2.0 + (t - 12.0), 1.0),
            };
            kept.extend(t.admit(&tick(time, z, v)).iter().map(|k| k.time));
        }
        let rest: Vec<f64> = kept
            .iter()
            .copied()
            .filter(|&x| (2.0..12.0).contains(&x))
            .collect();
        // The rest's first tick (2.0, the needle moved since 1.95) is kept, then one a second,
        // then the last one (11.95) when the needle moves again.
        assert_eq!(rest.len(), 11, "{rest:?}");
        assert!((rest[rest.len() - 1] - 11.95).abs() < 1e-9, "{rest:?}");
        assert_eq!(kept.len(), 40 + 11 + 20);
        assert!(!t.holding());
    }

    #[test]
    fn a_linked_rest_is_judged_by_the_robot_not_the_noisy_tracked_tip() {
        let mut t = RestThinner::new();
        let mut kept = 0;
        // 10 s at rest at 20 Hz: the tracked tip jitters, the robot reports the same depth.
        for i in 0..200 {
            let time = f64::from(i) / 20.0;
            let mut k = tick(time, 30.0 + 0.01 * f64::from(i % 3), 0.0);
            k.robot_depth = Some(30.0);
            kept += t.admit(&k).iter().count();
        }
        assert_eq!(kept, 10, "one a second");
        // The robot moving again is kept at once.
        let mut k = tick(10.0, 30.5, 0.0);
        k.robot_depth = Some(30.5);
        let out = t.admit(&k);
        assert!(out.tick.is_some() && out.held.is_some());
    }

    #[test]
    fn the_held_tick_comes_out_at_the_end() {
        let mut t = RestThinner::new();
        assert!(t.admit(&tick(0.0, 1.0, 0.0)).tick.is_some());
        assert!(t.admit(&tick(0.05, 1.0, 0.0)).tick.is_none());
        assert!(t.holding());
        assert_eq!(t.finish().map(|k| k.time), Some(0.05));
    }
}
