//! The design assistant's model: editable θ*, k0, b, c, s_s, y_d (and v) checked live against
//! eq. 11, 20 and 21 (`crate::design`). No GUI types, so it is tested directly.
//! Units: θ* rad, k0 1/mm, v mm/s, b s, c dimensionless, s_s and y_d mm.

use crate::design::{DesignInput, DesignReport, ResidualInput, Verdict, design, suggest};
use crate::scenario::{Scenario, SurfaceKind};

/// How one line of the check reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Holds.
    Ok,
    /// Fails by less than 0.1 % (amber).
    Marginal,
    /// Violated (red).
    Violated,
}

/// One line of the live check.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckLine {
    /// Which equation.
    pub label: &'static str,
    /// Verdict.
    pub status: Status,
    /// The text, with the bound when violated.
    pub text: String,
}

/// The values being edited.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignState {
    /// Inputs of eq. 11/20/21 (θ*, k0, v, b, c, y_d, y(0)).
    pub input: DesignInput,
    /// s_s, mm.
    pub switching_threshold: f64,
    /// Which surface the scenario's controller uses.
    pub surface: SurfaceKind,
    /// What the residual at the target depends on besides b, c, v and y_d.
    pub residual: ResidualInput,
}

impl DesignState {
    /// The scenario's design values.
    pub fn from_scenario(sc: &Scenario) -> Self {
        Self {
            input: DesignInput::from_scenario(sc),
            switching_threshold: sc.controller.switching_threshold,
            surface: sc.controller.surface,
            residual: ResidualInput::from_scenario(sc),
        }
    }

    /// The core's report for the current values.
    pub fn report(&self) -> DesignReport {
        design(self.input)
    }

    /// Eq. 11, 20, 21 as lines for the panel.
    pub fn check(&self) -> Vec<CheckLine> {
        let i = &self.input;
        let r = self.report();
        let b_min = r.tan_theta_max * i.c / (i.curvature * i.speed);
        let b_max = i.c / (i.curvature * i.speed);
        let eq11 = match r.eq11 {
            Verdict::Holds => CheckLine {
                label: "eq. 11",
                status: Status::Ok,
                text: format!(
                    "b·k0·v/c = {:.4} > tan θ* = {:.4}",
                    r.ratio, r.tan_theta_max
                ),
            },
            Verdict::Marginal => CheckLine {
                label: "eq. 11",
                status: Status::Marginal,
                text: format!(
                    "marginal: {:.4} vs tan θ* = {:.4} (holds in the small-angle form)",
                    r.ratio, r.tan_theta_max
                ),
            },
            Verdict::Violated => CheckLine {
                label: "eq. 11",
                status: Status::Violated,
                text: format!(
                    "VIOLATED: b·k0·v/c = {:.4} ≤ tan θ* = {:.4}; need b > {b_min:.2} s",
                    r.ratio, r.tan_theta_max
                ),
            },
        };
        let eq20 = if r.eq20_holds {
            CheckLine {
                label: "eq. 20",
                status: Status::Ok,
                text: format!("b·k0·v/c = {:.4} < 1", r.ratio),
            }
        } else {
            CheckLine {
                label: "eq. 20",
                status: Status::Violated,
                text: format!(
                    "VIOLATED: b·k0·v/c = {:.4} ≥ 1; need b < {b_max:.2} s",
                    r.ratio
                ),
            }
        };
        let bound = r.switching_threshold_max;
        let eq21 = if bound <= 0.0 {
            CheckLine {
                label: "eq. 21",
                status: Status::Violated,
                text: format!(
                    "VIOLATED: no s_s keeps |θ| ≤ θ*: |s(0)| is {:.3} mm too large",
                    -bound
                ),
            }
        } else if self.switching_threshold <= bound {
            CheckLine {
                label: "eq. 21",
                status: Status::Ok,
                text: format!("s_s = {:.3} mm ≤ {bound:.3} mm", self.switching_threshold),
            }
        } else {
            CheckLine {
                label: "eq. 21",
                status: Status::Violated,
                text: format!(
                    "VIOLATED: s_s = {:.3} mm > bound {bound:.3} mm",
                    self.switching_threshold
                ),
            }
        };
        vec![eq11, eq20, eq21, self.residual_line()]
    }

    /// The residual at the target for the values being edited: the surface's decay over the
    /// depth to go (`crate::design::ResidualInput`), amber past half the target's radius.
    pub fn residual_line(&self) -> CheckLine {
        let i = &self.input;
        let r = self
            .residual
            .residual(i.b, i.c, i.speed, i.target_deflection);
        let decay = format!(
            "{:.2} mm at the hold-off's end × {:.0} % over {:.0} mm = {:.3} mm at the target",
            r.initial_error_mm,
            100.0 * r.fraction_left,
            r.depth_to_go_mm,
            r.residual_mm
        );
        if r.exceeds_bound() {
            let hint = r
                .b_max_for_bound
                .map_or(String::new(), |b| format!("; b ≤ {b:.2} s leaves r/2"));
            CheckLine {
                label: "residual",
                status: Status::Marginal,
                text: format!("{decay} > r/2 = {:.2} mm{hint}", r.bound_mm),
            }
        } else {
            CheckLine {
                label: "residual",
                status: Status::Ok,
                text: format!("{decay} ≤ r/2 = {:.2} mm", r.bound_mm),
            }
        }
    }

    /// The safe speed band of eq. 11 and 20 (mm/s), or `None` for the depth-based surface,
    /// whose stability argument does not depend on the speed.
    pub fn speed_band(&self) -> Option<(f64, f64)> {
        match self.surface {
            SurfaceKind::Time => {
                let r = self.report();
                Some((r.speed_min, r.speed_max))
            }
            SurfaceKind::Depth => None,
        }
    }

    /// Replace b, c, s_s by the core's suggestion for θ*; false if there is none.
    pub fn apply_suggestion(&mut self) -> bool {
        let i = self.input;
        match suggest(
            i.theta_max,
            i.curvature,
            i.speed,
            i.target_deflection,
            i.initial_deflection,
        ) {
            Some(s) => {
                self.input.b = s.b;
                self.input.c = s.c;
                self.switching_threshold = s.switching_threshold;
                true
            }
            None => false,
        }
    }

    /// Write these values into a scenario (θ*, k0, b, c, s_s, y_d).
    pub fn apply_to(&self, sc: &mut Scenario) {
        sc.design.theta_max = self.input.theta_max;
        sc.design.curvature_estimate = self.input.curvature;
        sc.controller.b = self.input.b;
        sc.controller.c = self.input.c;
        sc.controller.switching_threshold = self.switching_threshold;
        sc.target.deflection = self.input.target_deflection;
    }
}
