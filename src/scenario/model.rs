//! The scenario file's schema: every key, its unit and its default. Validation lives in
//! `validate.rs`; the README's "Scenario keys" table documents the same keys.

use serde::{Deserialize, Serialize};

pub use super::link::LinkSpec;
pub use super::motion::{MotionKind, TargetMotionSpec};
pub use super::obstacles::{ObstacleKind, ObstacleSpec, PlannerSpec, Shape};

/// A whole scenario: needle, tissue, insertion, target, controller, sensing, design, Monte Carlo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Human-readable title.
    pub name: String,
    /// Optional longer description.
    #[serde(default)]
    pub description: String,
    /// Needle parameters.
    pub needle: NeedleSpec,
    /// Tissue layers along depth and inhomogeneity.
    #[serde(default)]
    pub tissue: TissueSpec,
    /// Insertion speed, depth and speed schedule.
    pub insertion: InsertionSpec,
    /// The target: desired deflection at the insertion depth.
    #[serde(default)]
    pub target: TargetSpec,
    /// The bevel-flip controller.
    #[serde(default)]
    pub controller: ControllerSpec,
    /// The ultrasound tracker and the derivative estimator.
    #[serde(default)]
    pub sensing: SensingSpec,
    /// The synthetic B-mode probe and its image tracker (with `sensing.kind = "image"`).
    #[serde(default)]
    pub ultrasound: super::UltrasoundSpec,
    /// Inputs to the parameter design of eq. 11, 20, 21.
    #[serde(default)]
    pub design: DesignSpec,
    /// Per-trial randomness for Monte Carlo runs.
    #[serde(default)]
    pub monte_carlo: MonteCarloSpec,
    /// The OpenIGTLink link to a tracker and a robot (unused by simulated runs).
    #[serde(default, skip_serializing_if = "LinkSpec::is_default")]
    pub link: LinkSpec,
    /// The path planner around the obstacles.
    #[serde(default, skip_serializing_if = "PlannerSpec::is_default")]
    pub planner: PlannerSpec,
    /// What the needle must not touch; any obstacle turns planning on (`docs/planning.md`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleSpec>,
}

/// Axial rotation speed: a finite rate in rad/s or `"inf"` for instantaneous flips.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RotationSpeed {
    /// Finite rate, rad/s: flips take π / rate seconds and the tip drifts laterally.
    Finite(f64),
    /// Instantaneous flips: the model is exactly the paper's planar unicycle.
    Instantaneous,
}

impl RotationSpeed {
    /// The rate in rad/s (infinite for instantaneous flips).
    pub fn rad_per_s(self) -> f64 {
        match self {
            RotationSpeed::Finite(r) => r,
            RotationSpeed::Instantaneous => f64::INFINITY,
        }
    }
}

impl Serialize for RotationSpeed {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            RotationSpeed::Finite(r) => s.serialize_f64(*r),
            RotationSpeed::Instantaneous => s.serialize_str("inf"),
        }
    }
}

impl<'de> Deserialize<'de> for RotationSpeed {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Number(f64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Number(r) if r.is_infinite() && r > 0.0 => Ok(RotationSpeed::Instantaneous),
            Raw::Number(r) => Ok(RotationSpeed::Finite(r)),
            Raw::Text(t) if t.eq_ignore_ascii_case("inf") => Ok(RotationSpeed::Instantaneous),
            Raw::Text(t) => Err(serde::de::Error::custom(format!(
                "expected a number of rad/s or \"inf\", found \"{t}\""
            ))),
        }
    }
}

/// Which way successive 180° flips turn the needle base. During a flip the bevel sweeps through
/// ±x, so the tip drifts laterally toward the side it sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RotationDirection {
    /// Every flip +180°: consecutive flips sweep opposite sides, so drift cancels pairwise, but
    /// the cable winds up by half a turn per flip.
    Same,
    /// +180°, −180°, …: no wind-up, but every flip sweeps the same side, so drift accumulates.
    Alternate,
    /// +180°, +180°, −180°, −180°, …: drift cancels pairwise and wind-up stays within one turn.
    #[default]
    Balanced,
}

/// `[needle]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeedleSpec {
    /// True path curvature k0 in the reference tissue, 1/mm.
    pub curvature: f64,
    /// Initial tip angle θ(0), rad.
    #[serde(default)]
    pub initial_angle: f64,
    /// +1: bevel curves toward +y (mode 1, k > 0); −1 toward −y (mode 2).
    #[serde(default = "one_i8")]
    pub initial_bevel: i8,
    /// Axial rotation speed for a flip, rad/s, or "inf".
    #[serde(default = "default_rotation_speed")]
    pub rotation_speed: RotationSpeed,
    /// same | alternate.
    #[serde(default)]
    pub rotation_direction: RotationDirection,
    /// Depth before the ultrasound tracker sees the tip, mm.
    #[serde(default = "default_pre_insertion")]
    pub pre_insertion: f64,
    /// Needle outer radius for display, mm (18 G: 0.635).
    #[serde(default = "default_radius")]
    pub radius: f64,
    /// Torsion of the shaft between the rotation motor and the tip (off by default: the tip
    /// turns with the base).
    #[serde(default)]
    pub torsion: TorsionSpec,
    /// Lateral offset x(0) of the entry point, mm.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub initial_lateral: f64,
    /// Initial yaw, rad: the tangent turned toward +x about the y axis (0: in the y–z plane).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub initial_yaw: f64,
    /// Initial roll error, rad: how far the bevel truly is from where the controller believes
    /// it (right-handed about +z; bending direction (−sin φ, cos φ) in (x, y)).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub initial_roll: f64,
}

/// `[needle.torsion]`: the shaft's torsional compliance against Coulomb friction along the
/// inserted length (Reed et al., IEEE TBME 2011, quasi-static). `friction = 0` is a rigid shaft.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorsionSpec {
    /// Friction torque per inserted length while the shaft turns in the tissue, N·mm/mm
    /// (0 = off).
    #[serde(default)]
    pub friction: f64,
    /// Shaft length outside the tissue, between the rotation motor and the entry point, mm.
    #[serde(default = "default_free_length")]
    pub free_length: f64,
    /// Shear modulus of the shaft, N/mm² (stainless steel: 77 000).
    #[serde(default = "default_shaft_shear_modulus")]
    pub shaft_shear_modulus: f64,
    /// Outer diameter of the tube, mm (18 G: 1.27).
    #[serde(default = "default_outer_diameter")]
    pub outer_diameter: f64,
    /// Inner diameter of the tube, mm (the paper's needle: 1.0; 0 = solid wire).
    #[serde(default = "default_inner_diameter")]
    pub inner_diameter: f64,
}

/// `[tissue]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TissueSpec {
    /// Layers in order of depth; the first starts at 0 mm.
    #[serde(default = "default_layers")]
    pub layers: Vec<LayerSpec>,
    /// Relative std of the smooth curvature variation along depth (0 = homogeneous).
    #[serde(default)]
    pub variation_std: f64,
    /// Correlation length of that variation, mm.
    #[serde(default = "default_variation_length")]
    pub variation_length: f64,
    /// The variation is piecewise constant over bins of this length, mm.
    #[serde(default = "default_variation_step")]
    pub variation_step: f64,
    /// Half-height (y) and half-width (x) of the drawn tissue block, mm.
    #[serde(default = "default_half_extent")]
    pub half_extent: f64,
    /// Curvature ∝ (v / reference_speed)^(−speed_exponent): how the path curvature falls
    /// (> 0) or rises (< 0) with insertion speed (0 = off, speed-independent).
    #[serde(default)]
    pub speed_exponent: f64,
    /// The speed at which the layers' curvature is the stated one, mm/s.
    #[serde(default = "default_reference_speed")]
    pub reference_speed: f64,
    /// Shear modulus of the tissue, kPa (for the target's motion, `target.bevel_force`).
    #[serde(default = "default_tissue_shear_modulus")]
    pub shear_modulus: f64,
    /// Poisson's ratio of the tissue (gels and soft tissue are nearly incompressible).
    #[serde(default = "default_poisson_ratio")]
    pub poisson_ratio: f64,
}

/// `[[tissue.layers]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerSpec {
    /// Layer name (shown in the UI and the Rerun entity path).
    pub name: String,
    /// Depth at which the layer starts, mm.
    pub start: f64,
    /// Multiplies the needle's curvature inside this layer.
    #[serde(default = "one_f64")]
    pub curvature_scale: f64,
}

/// `[insertion]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InsertionSpec {
    /// Constant (autopilot) insertion speed, mm/s.
    pub speed: f64,
    /// Target depth, mm: the run ends exactly there.
    pub depth: f64,
    /// Give up after this many simulated seconds (default: 4 × depth / speed + 10).
    #[serde(default)]
    pub max_time: Option<f64>,
    /// Optional speed schedule: from `at` seconds on, insert at `speed` mm/s.
    #[serde(default)]
    pub schedule: Vec<SpeedStep>,
}

/// `[[insertion.schedule]]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedStep {
    /// Time at which this speed starts, s.
    pub at: f64,
    /// Insertion speed from then on, mm/s (0 = pause).
    pub speed: f64,
}

/// `[target]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Desired deflection y_d at the target depth, mm.
    #[serde(default)]
    pub deflection: f64,
    /// Desired lateral position x_d at the target depth, mm (0: in the steering plane).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lateral: f64,
    /// Radius of the drawn target, mm.
    #[serde(default = "one_f64")]
    pub radius: f64,
    /// Lateral force of the bevel on the tissue, N: it displaces the tissue around the tip, and
    /// the target with it, away from the bevel side (Kelvin's point force; 0 = the target
    /// stays where it was planned).
    #[serde(default)]
    pub bevel_force: f64,
    /// How the target moves on its own (breathing, a step).
    #[serde(default, skip_serializing_if = "TargetMotionSpec::is_none")]
    pub motion: TargetMotionSpec,
}

/// Controller kinds available through the common interface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The paper's sliding surface with Table I hysteresis.
    #[default]
    Sliding,
    /// Never flip.
    None,
    /// Flip on every sign change of s (no hysteresis).
    BangBang,
    /// Flip when |e| exceeds a deflection threshold (ref. [15]).
    Threshold,
    /// Duty-cycled spinning for a desired curvature (eq. 22–23).
    DutyCycle,
    /// The sliding law in 3D: s = b·ė + c·e in the transverse plane, the bevel rolled so the
    /// curvature points along −s (`docs/steering3d.md`).
    #[serde(rename = "sliding3d")]
    Sliding3d,
    /// A baseline in 3D after Rucker et al. (T-RO 2013): the needle spins at its rotation speed,
    /// the direction switching on the side of the target in the tip frame.
    #[serde(rename = "spin3d")]
    Spin3d,
    /// A baseline in 3D after Minhas et al. (EMBC 2007): duty-cycled spinning as a proportional
    /// law, the duty factor from the curvature one arc needs to reach the target.
    #[serde(rename = "duty3d")]
    Duty3d,
}

/// Which derivative the sliding surface uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceKind {
    /// s = b·ė + c·e (b in s), eq. 5.
    #[default]
    Time,
    /// s = b_z·de/dz + c·e (b_z in mm).
    Depth,
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// sliding | none | bang-bang | threshold | duty-cycle.
    #[serde(default)]
    pub kind: ControllerKind,
    /// time | depth.
    #[serde(default)]
    pub surface: SurfaceKind,
    /// b of eq. 5, s.
    #[serde(default = "default_b")]
    pub b: f64,
    /// b_z of the depth surface, mm (default b × insertion.speed).
    #[serde(default)]
    pub b_depth: Option<f64>,
    /// c of eq. 5, dimensionless.
    #[serde(default = "one_f64")]
    pub c: f64,
    /// s_s of Table I, mm.
    #[serde(default = "one_f64")]
    pub switching_threshold: f64,
    /// No flips for this long after sensing starts, s.
    #[serde(default = "default_holdoff")]
    pub holdoff: f64,
    /// Flip budget (180° rotations).
    #[serde(default = "default_max_rotations")]
    pub max_rotations: u32,
    /// |e| that triggers a flip for kind = "threshold", mm.
    #[serde(default = "default_deflection_threshold")]
    pub deflection_threshold: f64,
    /// Desired curvature k_des for kind = "duty-cycle", 1/mm (0 = continuous spinning).
    #[serde(default)]
    pub duty_cycle_curvature: f64,
    /// Duty-cycle period T_rot + T_ins, s.
    #[serde(default = "one_f64")]
    pub duty_cycle_period: f64,
    /// For kind = "sliding3d": past s_s, roll once the bending direction is this far from −s,
    /// rad (default π/3).
    #[serde(
        default = "default_reorient_threshold",
        skip_serializing_if = "is_default_reorient_threshold"
    )]
    pub reorient_threshold: f64,
    /// Which law decides the flips of `sliding` and `sliding3d`: the paper's Table I on the
    /// surface (`paper`, the default) or the predicted arrival error (`arrival`,
    /// `docs/arrival.md`).
    #[serde(default, skip_serializing_if = "is_default_law")]
    pub law: SteeringLaw,
    /// For `law = "arrival"`: the predicted arrival error, mm, within which the bevel is kept
    /// (the law's hysteresis band).
    #[serde(
        default = "default_arrival_tolerance",
        skip_serializing_if = "is_default_arrival_tolerance"
    )]
    pub arrival_tolerance: f64,
}

/// Which law decides the rotations of the sliding controllers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum SteeringLaw {
    /// The paper's: Table I's hysteresis on s = b·ė + c·e (3D: the sliding vector).
    #[default]
    Paper,
    /// Flip (or roll) when the tip's predicted arrival at the target depth, kept or after a
    /// rotation now, says so: the needle lands on the target rather than beside it.
    Arrival,
}

impl SteeringLaw {
    /// The name used in scenario files and reports.
    pub fn name(self) -> &'static str {
        match self {
            SteeringLaw::Paper => "paper",
            SteeringLaw::Arrival => "arrival",
        }
    }
}

fn is_default_law(l: &SteeringLaw) -> bool {
    *l == SteeringLaw::Paper
}
fn default_arrival_tolerance() -> f64 {
    0.05
}
fn is_default_arrival_tolerance(v: &f64) -> bool {
    *v == default_arrival_tolerance()
}

/// How the derivative of the deflection is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum DerivativeKind {
    /// Least-squares polynomial over a sliding window (the paper's filter).
    #[default]
    Polyfit,
    /// The truth (for verification).
    Exact,
}

/// What the tracker is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum SensingKind {
    /// The true deflection plus Gaussian noise, dropouts and outliers (`sensing.noise` …).
    #[default]
    Noise,
    /// Synthetic transverse B-mode images, needle detection and a RANSAC shape fit
    /// (`[ultrasound]`).
    Image,
}

/// `[sensing]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensingSpec {
    /// `noise` (Gaussian tracker) or `image` (B-mode images, detection, shape fit).
    #[serde(default)]
    pub kind: SensingKind,
    /// Tracker rate, Hz.
    #[serde(default = "default_rate")]
    pub rate: f64,
    /// Gaussian noise std on y, mm.
    #[serde(default = "default_noise")]
    pub noise: f64,
    /// Gaussian noise std on x, mm (the lateral coordinate of the cross-section; default
    /// `noise`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_x: Option<f64>,
    /// Delay from image to controller, s.
    #[serde(default)]
    pub latency: f64,
    /// The controller knows `latency` (calibrated) and predicts the estimate forward by it
    /// with the fitted derivative before it decides (`link.tracker_latency` in a linked run).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub compensate_latency: bool,
    /// Probability that a sample is missing.
    #[serde(default)]
    pub dropout: f64,
    /// Probability that a sample is an outlier.
    #[serde(default)]
    pub outlier_rate: f64,
    /// Size of an outlier (uniform in ±magnitude), mm.
    #[serde(default = "default_outlier_magnitude")]
    pub outlier_magnitude: f64,
    /// Reject samples farther than this from the fit's prediction, mm (0 = no gate).
    #[serde(default)]
    pub outlier_gate: f64,
    /// polyfit | exact.
    #[serde(default)]
    pub derivative: DerivativeKind,
    /// Polyfit window, s (the depth surface uses window × speed mm).
    #[serde(default = "default_window")]
    pub window: f64,
    /// Polyfit degree (1–3).
    #[serde(default = "default_degree")]
    pub degree: u32,
    /// The Gaussian tracker measures the needle this far behind the tip along the shaft, mm
    /// (a transverse image plane that trails the tip; 0 = at the tip).
    #[serde(default)]
    pub behind_tip: f64,
    /// The curvature (1/mm) a 3D controller takes the shaft behind the tip to bend with when
    /// it carries a `behind_tip` reading to the tip (`steering::ShaftLookback`): the
    /// calibrated nominal, not the trial's truth. None: `needle.curvature`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaft_curvature: Option<f64>,
}

/// `[design]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Conservative curvature estimate k0 used for the design, 1/mm.
    #[serde(default = "default_curvature_estimate")]
    pub curvature_estimate: f64,
    /// Maximum tip angle θ*, rad.
    #[serde(default = "default_theta_max")]
    pub theta_max: f64,
}

/// `[monte_carlo]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSpec {
    /// Default number of trials.
    #[serde(default = "one_u64")]
    pub trials: u64,
    /// Master seed.
    #[serde(default = "one_u64")]
    pub seed: u64,
    /// Std of the initial tip angle, rad.
    #[serde(default)]
    pub initial_angle_std: f64,
    /// Relative std of the per-trial curvature scale.
    #[serde(default)]
    pub curvature_std: f64,
    /// Std of the entry point's lateral offset, mm.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub initial_lateral_std: f64,
    /// Std of the initial yaw, rad.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub initial_yaw_std: f64,
    /// Std of the initial roll error, rad.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub initial_roll_std: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}
fn default_reorient_threshold() -> f64 {
    std::f64::consts::FRAC_PI_3
}
fn is_default_reorient_threshold(v: &f64) -> bool {
    *v == default_reorient_threshold()
}
fn one_i8() -> i8 {
    1
}
fn one_f64() -> f64 {
    1.0
}
fn one_u64() -> u64 {
    1
}
fn default_rotation_speed() -> RotationSpeed {
    RotationSpeed::Finite(5.0 * std::f64::consts::PI)
}
fn default_pre_insertion() -> f64 {
    5.0
}
fn default_radius() -> f64 {
    0.635
}
fn default_layers() -> Vec<LayerSpec> {
    vec![LayerSpec {
        name: "tissue".into(),
        start: 0.0,
        curvature_scale: 1.0,
    }]
}
fn default_free_length() -> f64 {
    50.0
}
fn default_shaft_shear_modulus() -> f64 {
    77_000.0
}
fn default_outer_diameter() -> f64 {
    1.27
}
fn default_inner_diameter() -> f64 {
    1.0
}
fn default_reference_speed() -> f64 {
    2.0
}
fn default_tissue_shear_modulus() -> f64 {
    8.0
}
fn default_poisson_ratio() -> f64 {
    0.49
}
fn default_variation_length() -> f64 {
    20.0
}
fn default_variation_step() -> f64 {
    5.0
}
fn default_half_extent() -> f64 {
    20.0
}
fn default_b() -> f64 {
    15.0
}
fn default_holdoff() -> f64 {
    2.0
}
fn default_max_rotations() -> u32 {
    20
}
fn default_deflection_threshold() -> f64 {
    1.0
}
fn default_rate() -> f64 {
    20.0
}
fn default_noise() -> f64 {
    0.05
}
fn default_outlier_magnitude() -> f64 {
    3.0
}
fn default_window() -> f64 {
    5.0
}
fn default_degree() -> u32 {
    2
}
fn default_curvature_estimate() -> f64 {
    1e-3
}
fn default_theta_max() -> f64 {
    0.03
}

impl Default for TissueSpec {
    fn default() -> Self {
        Self {
            layers: default_layers(),
            variation_std: 0.0,
            variation_length: default_variation_length(),
            variation_step: default_variation_step(),
            half_extent: default_half_extent(),
            speed_exponent: 0.0,
            reference_speed: default_reference_speed(),
            shear_modulus: default_tissue_shear_modulus(),
            poisson_ratio: default_poisson_ratio(),
        }
    }
}

impl Default for TorsionSpec {
    fn default() -> Self {
        Self {
            friction: 0.0,
            free_length: default_free_length(),
            shaft_shear_modulus: default_shaft_shear_modulus(),
            outer_diameter: default_outer_diameter(),
            inner_diameter: default_inner_diameter(),
        }
    }
}

impl Default for TargetSpec {
    fn default() -> Self {
        Self {
            deflection: 0.0,
            lateral: 0.0,
            radius: 1.0,
            bevel_force: 0.0,
            motion: TargetMotionSpec::default(),
        }
    }
}

impl Default for ControllerSpec {
    fn default() -> Self {
        Self {
            kind: ControllerKind::Sliding,
            surface: SurfaceKind::Time,
            b: default_b(),
            b_depth: None,
            c: 1.0,
            switching_threshold: 1.0,
            holdoff: default_holdoff(),
            max_rotations: default_max_rotations(),
            deflection_threshold: default_deflection_threshold(),
            duty_cycle_curvature: 0.0,
            duty_cycle_period: 1.0,
            reorient_threshold: default_reorient_threshold(),
            law: SteeringLaw::Paper,
            arrival_tolerance: default_arrival_tolerance(),
        }
    }
}

impl Default for SensingSpec {
    fn default() -> Self {
        Self {
            kind: SensingKind::Noise,
            rate: default_rate(),
            noise: default_noise(),
            noise_x: None,
            latency: 0.0,
            compensate_latency: false,
            dropout: 0.0,
            outlier_rate: 0.0,
            outlier_magnitude: default_outlier_magnitude(),
            outlier_gate: 0.0,
            derivative: DerivativeKind::Polyfit,
            window: default_window(),
            degree: default_degree(),
            behind_tip: 0.0,
            shaft_curvature: None,
        }
    }
}

impl Default for DesignSpec {
    fn default() -> Self {
        Self {
            curvature_estimate: default_curvature_estimate(),
            theta_max: default_theta_max(),
        }
    }
}

impl Default for MonteCarloSpec {
    fn default() -> Self {
        Self {
            trials: 1,
            seed: 1,
            initial_angle_std: 0.0,
            curvature_std: 0.0,
            initial_lateral_std: 0.0,
            initial_yaw_std: 0.0,
            initial_roll_std: 0.0,
        }
    }
}

impl ControllerSpec {
    /// Whether the controller steers out of the plane (it reads the tracker's x).
    pub fn kind_is_3d(&self) -> bool {
        matches!(
            self.kind,
            ControllerKind::Sliding3d | ControllerKind::Spin3d | ControllerKind::Duty3d
        )
    }

    /// b_z of the depth surface in mm: explicit, or b × the scenario's nominal speed.
    pub fn depth_b(&self, nominal_speed: f64) -> f64 {
        self.b_depth.unwrap_or(self.b * nominal_speed)
    }
}

impl Scenario {
    /// Simulated time after which an unfinished run is abandoned, s.
    pub fn max_time(&self) -> f64 {
        self.insertion
            .max_time
            .unwrap_or(4.0 * self.insertion.depth / self.insertion.speed + 10.0)
    }

    /// True when the insertion leaves the steering plane by design: a target off it, an entry
    /// pose off it (nominal or drawn), or the 3D controller. Such a run needs the spatial
    /// needle model.
    pub fn is_3d(&self) -> bool {
        let n = &self.needle;
        let mc = &self.monte_carlo;
        matches!(
            self.controller.kind,
            ControllerKind::Sliding3d | ControllerKind::Spin3d | ControllerKind::Duty3d
        ) || self.target.lateral != 0.0
            || n.initial_lateral != 0.0
            || n.initial_yaw != 0.0
            || n.initial_roll != 0.0
            || mc.initial_lateral_std != 0.0
            || mc.initial_yaw_std != 0.0
            || mc.initial_roll_std != 0.0
    }

    /// Commanded speed at time `t` (s) from the schedule, mm/s.
    pub fn scheduled_speed(&self, t: f64) -> f64 {
        let mut v = self.insertion.speed;
        for step in &self.insertion.schedule {
            if step.at <= t {
                v = step.speed;
            } else {
                break;
            }
        }
        v
    }
}
