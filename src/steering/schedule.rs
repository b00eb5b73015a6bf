//! How the controller side turns the needle: a decision under the clinician's authority (carry
//! out, advise, or leave to them), the flip budget, the rotation direction's policy, and the
//! roll it has ordered so far.

use super::*;

/// The flip schedule's state.
pub(crate) struct FlipSchedule {
    pub(super) max_rotations: u32,
    pub(super) direction: RotationDirection,
    pub(super) authority: Authority,
    pub(super) advice: Option<Advice>,
    pub(super) flips: u32,
    pub(crate) bevel: i8,
    /// The roll the controller side ordered so far (where it believes the bevel is), rad.
    pub(super) roll: f64,
    pub(super) budget_warned: bool,
}

impl FlipSchedule {
    /// `sc`'s schedule, the needle at its initial bevel.
    pub(super) fn for_scenario(sc: &Scenario) -> Self {
        Self {
            max_rotations: sc.controller.max_rotations,
            direction: sc.needle.rotation_direction,
            authority: Authority::Automatic,
            advice: None,
            flips: 0,
            bevel: if sc.needle.initial_bevel >= 0 { 1 } else { -1 },
            roll: if sc.needle.initial_bevel >= 0 {
                0.0
            } else {
                std::f64::consts::PI
            },
            budget_warned: false,
        }
    }
}

impl Steering {
    /// What a decision means under the current authority: a rotation to carry out now, advice
    /// for the clinician, or nothing (always nothing while `hold`).
    pub(crate) fn apply<O: Observer>(
        &mut self,
        d: Decision,
        time: f64,
        depth: f64,
        hold: bool,
        obs: &mut O,
    ) -> Option<RollOrder> {
        match d.action {
            Action::Keep => {
                if self.schedule.authority != Authority::Automatic {
                    self.schedule.advice = None;
                }
                None
            }
            Action::Flip | Action::Roll { .. } if hold => None,
            Action::Flip | Action::Roll { .. } => match self.schedule.authority {
                Authority::Automatic => self.rotate(d, time, depth, obs),
                Authority::Advisory | Authority::Manual => {
                    if self.schedule.advice.is_none() {
                        self.schedule.advice = Some(Advice {
                            since: time,
                            decision: d,
                        });
                        if self.schedule.authority == Authority::Advisory {
                            obs.on_event(&Event::FlipAdvised {
                                time,
                                depth,
                                surface: d.s,
                                reason: d.reason,
                            });
                        }
                    }
                    None
                }
            },
            Action::Spin { .. } if hold => None,
            Action::Spin { duration, turns } => {
                self.schedule.flips += 1;
                self.schedule.roll += std::f64::consts::TAU * turns as f64;
                Some(RollOrder {
                    number: self.schedule.flips,
                    angle: std::f64::consts::TAU * turns as f64,
                    half_turns: 2 * turns,
                    to_bevel: self.schedule.bevel,
                    spin_duration: Some(duration),
                    decision: d,
                })
            }
        }
    }

    /// The rotation decision `d` asks for (a 180° flip, or a 3D controller's roll), if the
    /// budget allows (a spent budget is warned about once).
    pub(super) fn rotate<O: Observer>(
        &mut self,
        d: Decision,
        time: f64,
        depth: f64,
        obs: &mut O,
    ) -> Option<RollOrder> {
        // A spinning controller's continuous rolls are not flips: no budget, no half turns.
        let spins = self.controller.spins();
        if !spins && self.schedule.flips >= self.schedule.max_rotations {
            if !self.schedule.budget_warned {
                self.schedule.budget_warned = true;
                obs.on_event(&Event::Warning {
                    time,
                    depth,
                    kind: WarningKind::BudgetSpent,
                    message: format!(
                        "flip budget of {} spent: no more flips",
                        self.schedule.max_rotations
                    ),
                });
            }
            return None;
        }
        use std::f64::consts::{PI, TAU};
        let policy = match self.schedule.direction {
            RotationDirection::Same => 1.0,
            RotationDirection::Alternate => [1.0, -1.0][(self.schedule.flips % 2) as usize],
            RotationDirection::Balanced => {
                [1.0, 1.0, -1.0, -1.0][(self.schedule.flips % 4) as usize]
            }
        };
        let angle = match d.action {
            // A spin step goes the way the controller says.
            Action::Roll { angle } if spins => angle,
            Action::Roll { angle } if angle.abs() < PI - 1e-9 => match self.schedule.direction {
                // Always the same way: the positive roll to the same direction.
                RotationDirection::Same => angle.rem_euclid(TAU),
                _ => angle,
            },
            // A flip, or a half turn (within rounding of the summed rolls): the policy's way.
            _ => PI * policy,
        };
        self.schedule.flips += 1;
        if let Some(a) = self.arrival.as_mut() {
            a.law
                .rotated(time, self.schedule.roll, self.schedule.roll + angle);
        }
        self.schedule.roll += angle;
        self.schedule.bevel = if self.schedule.roll.cos() >= 0.0 {
            1
        } else {
            -1
        };
        Some(RollOrder {
            number: self.schedule.flips,
            angle,
            half_turns: u32::from(!spins),
            to_bevel: self.schedule.bevel,
            spin_duration: None,
            decision: d,
        })
    }

    /// The clinician flips now (confirming advice, or on their own in manual mode). Returns the
    /// order and the reaction time to the advice (s) if there was one; `None` when the budget
    /// is spent.
    pub fn clinician_flip<O: Observer>(
        &mut self,
        time: f64,
        depth: f64,
        obs: &mut O,
    ) -> Option<(RollOrder, Option<f64>)> {
        let advice = self.schedule.advice.take();
        let decision = Decision {
            action: advice.map_or(Action::Flip, |a| a.decision.action),
            reason: advice.map_or(Reason::Never, |a| a.decision.reason),
            s: self.last_decision.map_or(0.0, |d| d.s),
        };
        let order = self.rotate(decision, time, depth, obs)?;
        Some((order, advice.map(|a| time - a.since)))
    }

    /// Choose who executes flips. Switching clears any pending advice.
    pub fn set_authority(&mut self, authority: Authority) {
        self.schedule.authority = authority;
        self.schedule.advice = None;
    }

    /// Who executes flips.
    pub fn authority(&self) -> Authority {
        self.schedule.authority
    }

    /// The flip waiting for the clinician (advisory) or recommended (manual).
    pub fn advice(&self) -> Option<Advice> {
        self.schedule.advice
    }

    /// Rotations ordered so far.
    pub fn flips(&self) -> u32 {
        self.schedule.flips
    }

    /// The flip budget.
    pub fn max_rotations(&self) -> u32 {
        self.schedule.max_rotations
    }

    /// The bevel side the controller has ordered: +1 (mode 1) or −1.
    pub fn bevel(&self) -> i8 {
        self.schedule.bevel
    }

    /// The roll the controller side ordered so far, rad (0: bending toward +y).
    pub fn roll(&self) -> f64 {
        self.schedule.roll
    }
}
