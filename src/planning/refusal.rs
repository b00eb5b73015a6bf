//! What a planner's refusal asks of the scenario: the key to change and by how much. A
//! [`NoPlan`] says what the planner found; [`RefusalKeys::remedy`] turns it into the change
//! that would let it plan, naming the scenario's keys with their values now.

use glam::DVec3;

use super::arc::Arc;
use super::rrt::NoPlan;
use crate::scenario::Scenario;

/// The scenario's keys a refusal may point at, with their values.
#[derive(Debug, Clone, PartialEq)]
pub struct RefusalKeys {
    /// `design.curvature_estimate`, 1/mm.
    pub curvature_estimate: f64,
    /// `planner.curvature_safety`.
    pub curvature_safety: f64,
    /// `needle.curvature`, 1/mm: the most a plan's bound can usefully be raised to.
    pub needle_curvature: f64,
    /// `planner.clearance`, mm (added to every margin).
    pub clearance: f64,
    /// Each obstacle's name and its own `margin`, mm.
    pub margins: Vec<(String, f64)>,
    /// `needle.pre_insertion`, mm.
    pub pre_insertion: f64,
    /// `controller.holdoff`, s.
    pub holdoff: f64,
    /// `insertion.speed`, mm/s.
    pub speed: f64,
    /// `needle.initial_bevel` (±1).
    pub initial_bevel: i32,
    /// `planner.time_budget`, s.
    pub time_budget: f64,
    /// `planner.max_nodes`.
    pub max_nodes: usize,
    /// `planner.max_samples`.
    pub max_samples: usize,
}

impl RefusalKeys {
    /// The keys of `sc`.
    pub fn of(sc: &Scenario) -> Self {
        Self {
            curvature_estimate: sc.design.curvature_estimate,
            curvature_safety: sc.planner.curvature_safety,
            needle_curvature: sc.needle.curvature,
            clearance: sc.planner.clearance,
            margins: sc
                .obstacles
                .iter()
                .map(|o| (o.name.clone(), o.margin))
                .collect(),
            pre_insertion: sc.needle.pre_insertion,
            holdoff: sc.controller.holdoff,
            speed: sc.insertion.speed,
            initial_bevel: if sc.needle.initial_bevel >= 0 { 1 } else { -1 },
            time_budget: sc.planner.time_budget,
            max_nodes: sc.planner.max_nodes,
            max_samples: sc.planner.max_samples,
        }
    }

    /// " (most often \"a\" (margin m mm), …)" for the obstacles `closing`; nothing for none.
    fn named(&self, closing: &[String]) -> String {
        if closing.is_empty() {
            return String::new();
        }
        let names: Vec<String> = closing
            .iter()
            .map(|n| match self.margin(n) {
                Some(m) => format!("\"{n}\" (margin {m:.2} mm)"),
                None => format!("\"{n}\""),
            })
            .collect();
        format!(" (most often {})", names.join(", "))
    }

    /// The margin of obstacle `name`, mm, as the scenario gives it.
    fn margin(&self, name: &str) -> Option<f64> {
        self.margins
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, m)| *m)
    }

    /// Lowering obstacle `name`'s margin and `planner.clearance` by `by` mm in all.
    fn lower_margin(&self, name: &str, by: f64) -> String {
        let own = self
            .margin(name)
            .map_or(String::new(), |m| format!(" (now {m:.2} mm)"));
        format!(
            "lower obstacle \"{name}\"'s margin{own} and planner.clearance (now {:.2} mm) by \
             {by:.2} mm in all",
            self.clearance
        )
    }

    /// What to change so that the planner can answer `why` with a plan: one sentence naming
    /// the scenario's keys and by how much.
    pub fn remedy(&self, why: &NoPlan) -> String {
        match why {
            NoPlan::Unreachable {
                needed,
                available,
                from,
                tangent,
                target,
            } => self.unreachable(*needed, *available, *from, *tangent, *target),
            NoPlan::StartBlocked {
                obstacle,
                clearance,
            } => format!(
                "to start there, {}",
                self.lower_margin(obstacle, -clearance)
            ),
            NoPlan::TargetBlocked {
                obstacle,
                clearance,
            } => format!(
                "move the target {:.2} mm farther from \"{obstacle}\" (target.deflection, \
                 target.lateral), or {}",
                -clearance,
                self.lower_margin(obstacle, -clearance)
            ),
            NoPlan::CommittedBlocked {
                obstacle,
                enters_at,
                ..
            } => {
                let before_roll = enters_at - self.pre_insertion;
                let shorten = if before_roll > 0.0 && self.speed > 0.0 {
                    format!(
                        "controller.holdoff below {:.1} s at insertion.speed {:.1} mm/s (now \
                         {:.1} s), ",
                        before_roll / self.speed,
                        self.speed,
                        self.holdoff
                    )
                } else {
                    format!(
                        "needle.pre_insertion below {enters_at:.1} mm (now {:.1} mm), ",
                        self.pre_insertion
                    )
                };
                format!(
                    "it enters the margin {enters_at:.1} mm along: set {shorten}or \
                     needle.initial_bevel = {} to bend away from it, or move \"{obstacle}\"",
                    -self.initial_bevel
                )
            }
            NoPlan::Blocked { closing, .. } => format!(
                "every way found enters a margin{}: lower the margins or planner.clearance \
                 (now {:.2} mm, added to each), or move the target",
                self.named(closing),
                self.clearance
            ),
            NoPlan::NotFound { closing, .. } => format!(
                "every way the tree tried enters a margin{}: lower the margins or \
                 planner.clearance (now {:.2} mm, added to each), move the target, or let it \
                 search longer (planner.max_samples, now {}; planner.max_nodes, now {})",
                self.named(closing),
                self.clearance,
                self.max_samples,
                self.max_nodes
            ),
            NoPlan::OutOfTime { .. } => format!(
                "raise planner.time_budget (now {:.3} s), or lower planner.clearance (now {:.2} \
                 mm) to widen the way",
                self.time_budget, self.clearance
            ),
        }
    }

    /// The remedy for a target that needs κ = `needed` where the plan may bend `available`.
    fn unreachable(
        &self,
        needed: f64,
        available: f64,
        from: DVec3,
        tangent: DVec3,
        target: DVec3,
    ) -> String {
        if !needed.is_finite() {
            return format!(
                "the target is not ahead of the tip: insertion.depth must be beyond {:.1} mm",
                from.z
            );
        }
        let bound = format!(
            "the bound is design.curvature_estimate {:.5} × planner.curvature_safety {:.2} = \
             {available:.5} 1/mm",
            self.curvature_estimate, self.curvature_safety
        );
        let own = self.needle_curvature;
        let safety = self.curvature_safety;
        if needed <= own * safety {
            format!(
                "{bound}: raise design.curvature_estimate to at least {:.5} 1/mm (it may go up \
                 to the needle's own, needle.curvature = {own:.5})",
                needed / safety
            )
        } else if needed <= own {
            format!(
                "{bound}: set design.curvature_estimate to the needle's {own:.5} and \
                 planner.curvature_safety to at least {:.2}",
                needed / own
            )
        } else {
            let reach = match in_plane_reach(from, tangent, target.z, own * safety) {
                Some((lo, hi)) => format!(
                    "move the target to a deflection within [{lo:+.2}, {hi:+.2}] mm \
                     (target.deflection, now {:+.2})",
                    target.y
                ),
                None => "move the target".into(),
            };
            format!(
                "{bound}, and even the needle's own curvature (needle.curvature {own:.5}) falls \
                 short: {reach}, or shorten the arc run before the controller may roll it \
                 (controller.holdoff {:.1} s, needle.pre_insertion {:.1} mm)",
                self.holdoff, self.pre_insertion
            )
        }
    }
}

/// The deflections (y, mm) at depth `z` that one arc from (`from`, `tangent`) bending at most
/// `kappa` in the plane of the tangent and y reaches: bending hardest down and up.
fn in_plane_reach(from: DVec3, tangent: DVec3, z: f64, kappa: f64) -> Option<(f64, f64)> {
    let up = (DVec3::Y - tangent * tangent.y).try_normalize()?;
    let at = |normal: DVec3| {
        let arc = Arc {
            start: from,
            tangent,
            normal,
            kappa,
            length: 10.0 * (z - from.z).abs().max(1.0),
        };
        arc.length_at_depth(z).map(|s| arc.point(s).y)
    };
    let (lo, hi) = (at(-up)?, at(up)?);
    Some((lo.min(hi), lo.max(hi)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys() -> RefusalKeys {
        RefusalKeys::of(
            &crate::scenario::load("paper-set1")
                .expect("bundled")
                .scenario,
        )
    }

    #[test]
    fn a_bound_below_the_needles_curvature_names_the_estimate_and_its_value() {
        let k = keys();
        let why = NoPlan::Unreachable {
            needed: 0.00141,
            available: 0.0009,
            from: DVec3::new(0.0, 1.0, 30.0),
            tangent: DVec3::Z,
            target: DVec3::new(0.0, 0.0, 120.0),
        };
        let r = k.remedy(&why);
        assert!(r.contains("design.curvature_estimate 0.00100"), "{r}");
        assert!(r.contains("planner.curvature_safety 0.90"), "{r}");
        // 0.00141 / 0.9 = 0.00157, within the needle's 0.003 × 0.9.
        assert!(r.contains("at least 0.00157"), "{r}");
        assert!(r.contains("needle.curvature = 0.00300"), "{r}");
    }

    #[test]
    fn past_the_needles_own_curvature_it_gives_the_deflections_within_reach() {
        let k = keys();
        let (from, tangent) = (DVec3::new(0.0, 2.0, 37.0), DVec3::new(0.0, 0.11, 1.0));
        let tangent = tangent.normalize();
        let why = NoPlan::Unreachable {
            needed: 0.00326,
            available: 0.0009,
            from,
            tangent,
            target: DVec3::new(0.0, 0.0, 120.0),
        };
        let r = k.remedy(&why);
        assert!(r.contains("falls short"), "{r}");
        let (lo, hi) = in_plane_reach(from, tangent, 120.0, 0.0027).expect("ahead");
        // The straight line lands near 2 + 0.11·83 ≈ 11 mm; the reach is ±κ·D²/2 ≈ ±9.3 mm.
        assert!(lo > 0.5 && lo < 3.0 && hi > 18.0 && hi < 22.0, "{lo} {hi}");
        assert!(r.contains(&format!("[{lo:+.2}, {hi:+.2}]")), "{r}");
        assert!(r.contains("controller.holdoff 8.0 s"), "{r}");
    }

    #[test]
    fn a_blocked_start_or_target_says_how_much_margin_to_give_up() {
        let mut k = keys();
        k.margins = vec![("ball".into(), 0.5)];
        let r = k.remedy(&NoPlan::TargetBlocked {
            obstacle: "ball".into(),
            clearance: -0.3,
        });
        assert!(r.contains("0.30 mm farther from \"ball\""), "{r}");
        assert!(r.contains("margin (now 0.50 mm)"), "{r}");
        assert!(
            r.contains("planner.clearance (now 1.00 mm) by 0.30 mm"),
            "{r}"
        );
    }

    #[test]
    fn a_blocked_committed_arc_gives_the_hold_off_that_ends_it_before_the_margin() {
        let k = keys();
        let r = k.remedy(&NoPlan::CommittedBlocked {
            obstacle: "ball".into(),
            length: 21.0,
            enters_at: 15.0,
        });
        // (15 − 5) mm at 2 mm/s: 5 s.
        assert!(r.contains("controller.holdoff below 5.0 s"), "{r}");
        assert!(r.contains("needle.initial_bevel = -1"), "{r}");
    }
}
