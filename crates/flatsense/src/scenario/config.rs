//! The scenario schema: one serde struct per TOML table, with the defaults of the optional tables.

use crate::sensor::NoiseCovariance;
use std::collections::BTreeMap;

use crate::experiment::PathMethod;
use crate::model::{Car, FlatSystem, PlanarQuadrotor, Unicycle};
use crate::problem::{RandomConfig, SolverConfig};
use crate::timing::TimingLaw;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Names of the methods an experiment may compare (`experiment.methods`): the random baseline,
/// AS (the letter's reference \[11\]), AS-FL (letter eq. 21) and its two variants
/// (DESIGN.md sec. 5).
pub const METHOD_NAMES: [&str; 5] = PathMethod::NAMES;

/// Prior variance of each extended state absent from `q` when the scenario gives none
/// (DESIGN.md sec. 5 decision).
pub const DEFAULT_EXTENDED_PRIOR_VARIANCE: f64 = 0.01;

/// A complete scenario: robot, sensor, prior, constraints, basis, timing, horizon, and the settings
/// of the objective, the solver, the random baseline and the experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free-text name, e.g. "unicycle" (no unit).
    pub name: String,
    /// The robot model and its physical parameters (`[robot]`).
    pub robot: RobotConfig,
    /// The sensor (`[sensor]`).
    pub sensor: SensorConfig,
    /// The nominal initial state and its prior (`[estimation]`).
    pub estimation: EstimationConfig,
    /// State and input bounds and the singularity margin (`[bounds]`, letter Problem 1).
    pub bounds: BoundsConfig,
    /// The B-spline of the flat output (`[spline]`).
    pub spline: SplineConfig,
    /// The timing law mapping time to the spline parameter (`[timing]`).
    pub timing: TimingLaw,
    /// The planning horizon and the sampling step (`[horizon]`).
    pub horizon: HorizonConfig,
    /// The information objective (`[information]`, defaulted).
    #[serde(default)]
    pub information: InformationConfig,
    /// The NLP solver settings (`[solver]`, defaulted).
    #[serde(default)]
    pub solver: SolverConfig,
    /// The random-path generator (`[random]`, defaulted).
    #[serde(default)]
    pub random: RandomConfig,
    /// The Monte-Carlo experiment (`[experiment]`, defaulted).
    #[serde(default)]
    pub experiment: ExperimentConfig,
}

/// The robot model, chosen by `kind` in TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", try_from = "RawRobot")]
pub enum RobotConfig {
    /// The unicycle of letter Case A: `q = (x, y, theta)`, `u = (v, omega)` (DESIGN.md sec. 3).
    Unicycle,
    /// The planar quadrotor of letter Case B: `q = (x, y, vx, vy, theta, omega)`,
    /// `u = (thrust, torque)` (DESIGN.md sec. 3).
    PlanarQuadrotor {
        /// Mass m (kg), default 0.5 (DESIGN.md sec. 3 decision).
        mass: f64,
        /// Moment of inertia J (kg m^2), default 0.01 (DESIGN.md sec. 3 decision).
        inertia: f64,
        /// Gravitational acceleration g (m/s^2), default 9.81 (DESIGN.md sec. 3 decision).
        gravity: f64,
    },
    /// The kinematic car with steering: `q = (x, y, theta, phi)`, `u = (v, phi_dot)`
    /// ([`crate::model::Car`]).
    Car {
        /// Wheelbase l (m), default 0.5.
        wheelbase: f64,
    },
}

/// Default quadrotor mass (kg), DESIGN.md sec. 3 decision.
const DEFAULT_MASS: f64 = 0.5;
/// Default quadrotor moment of inertia (kg m^2), DESIGN.md sec. 3 decision.
const DEFAULT_INERTIA: f64 = 0.01;
/// Default gravitational acceleration (m/s^2), DESIGN.md sec. 3 decision.
const DEFAULT_GRAVITY: f64 = 9.81;

/// `[robot]` as written, before the parameters are checked against the kind.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    /// The model name.
    kind: RobotKind,
    /// Quadrotor mass (kg).
    mass: Option<f64>,
    /// Quadrotor moment of inertia (kg m^2).
    inertia: Option<f64>,
    /// Quadrotor gravitational acceleration (m/s^2).
    gravity: Option<f64>,
    /// Car wheelbase (m).
    wheelbase: Option<f64>,
}

/// The values of `robot.kind`.
#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum RobotKind {
    /// `kind = "unicycle"`.
    Unicycle,
    /// `kind = "planar_quadrotor"`.
    PlanarQuadrotor,
    /// `kind = "car"`.
    Car,
}

impl TryFrom<RawRobot> for RobotConfig {
    type Error = String;

    fn try_from(raw: RawRobot) -> Result<Self, String> {
        let given =
            [("mass", raw.mass), ("inertia", raw.inertia), ("gravity", raw.gravity), ("wheelbase", raw.wheelbase)];
        let (kind, parameters): (&str, &[&str]) = match raw.kind {
            RobotKind::Unicycle => ("unicycle", &[]),
            RobotKind::PlanarQuadrotor => ("planar_quadrotor", &["mass", "inertia", "gravity"]),
            RobotKind::Car => ("car", &["wheelbase"]),
        };
        if let Some((key, _)) = given.iter().find(|(key, value)| value.is_some() && !parameters.contains(key)) {
            return Err(format!("robot.{key} is not a parameter of kind = \"{kind}\""));
        }
        Ok(match raw.kind {
            RobotKind::Unicycle => Self::Unicycle,
            RobotKind::PlanarQuadrotor => Self::PlanarQuadrotor {
                mass: raw.mass.unwrap_or(DEFAULT_MASS),
                inertia: raw.inertia.unwrap_or(DEFAULT_INERTIA),
                gravity: raw.gravity.unwrap_or(DEFAULT_GRAVITY),
            },
            RobotKind::Car => Self::Car { wheelbase: raw.wheelbase.unwrap_or(Car::default().wheelbase) },
        })
    }
}

impl RobotConfig {
    /// The TOML name of the model (`robot.kind`).
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Unicycle => "unicycle",
            Self::PlanarQuadrotor { .. } => "planar_quadrotor",
            Self::Car { .. } => "car",
        }
    }

    /// Names of the components of the state `q`, in order (keys of `bounds.state`).
    pub fn state_names(&self) -> &'static [&'static str] {
        match self {
            Self::Unicycle => Unicycle.state_names(),
            Self::PlanarQuadrotor { .. } => PlanarQuadrotor::default().state_names(),
            Self::Car { .. } => Car::default().state_names(),
        }
    }

    /// Names of the components of the input `u`, in order (keys of `bounds.input`).
    pub fn input_names(&self) -> &'static [&'static str] {
        match self {
            Self::Unicycle => Unicycle.input_names(),
            Self::PlanarQuadrotor { .. } => PlanarQuadrotor::default().input_names(),
            Self::Car { .. } => Car::default().input_names(),
        }
    }

    /// Names of the extended states absent from `q`, which follow `q` in `q_e` (DESIGN.md sec. 3).
    pub fn extended_names(&self) -> &'static [&'static str] {
        match self {
            Self::Unicycle => Unicycle.extended_names(),
            Self::PlanarQuadrotor { .. } => PlanarQuadrotor::default().extended_names(),
            Self::Car { .. } => Car::default().extended_names(),
        }
    }

    /// State dimension n.
    pub fn state_dim(&self) -> usize {
        self.state_names().len()
    }

    /// Input dimension m (2 for every built-in robot).
    pub fn input_dim(&self) -> usize {
        self.input_names().len()
    }

    /// Dimension of the extended state `q_e` (n plus the extra states).
    pub fn extended_dim(&self) -> usize {
        self.state_dim() + self.extended_names().len()
    }

    /// Common relative degree r of the flat outputs after extension (DESIGN.md sec. 3).
    pub fn relative_degree(&self) -> usize {
        match self {
            Self::Unicycle => Unicycle.relative_degree(),
            Self::PlanarQuadrotor { .. } => PlanarQuadrotor::default().relative_degree(),
            Self::Car { .. } => Car::default().relative_degree(),
        }
    }
}

/// What the sensor measures (`[sensor] kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorKind {
    /// one range to each marker, m (the letter's sensor)
    #[default]
    Range,
    /// the bearing of each marker in the robot's frame, rad
    Bearing,
    /// the planar position `(x, y)`, m
    Position,
}

impl SensorKind {
    /// The kind's name in scenarios.
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::Range => "range",
            SensorKind::Bearing => "bearing",
            SensorKind::Position => "position",
        }
    }

    /// Whether the kind measures markers.
    pub fn uses_markers(self) -> bool {
        self != SensorKind::Position
    }

    fn is_range(&self) -> bool {
        *self == SensorKind::Range
    }
}

/// The sensor (DESIGN.md sec. 3): ranges or bearings to markers, or the position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// What is measured; `range` when omitted (and then not written out, so that a range
    /// scenario reads, writes and hashes as it did before the kind existed).
    #[serde(default, skip_serializing_if = "SensorKind::is_range")]
    pub kind: SensorKind,
    /// Marker positions `(x, y)` (m); their count is the output dimension p of a range or
    /// bearing sensor; none for a position sensor.
    #[serde(default, deserialize_with = "super::pairs::markers", skip_serializing_if = "Vec::is_empty")]
    pub markers: Vec<[f64; 2]>,
    /// Noise covariance R per sample, p x p (m^2 for ranges and positions, rad^2 for bearings).
    pub noise_covariance: Covariance,
}

impl SensorConfig {
    /// The number of measurements per sample `p`.
    pub fn measurements(&self) -> usize {
        if self.kind.uses_markers() { self.markers.len() } else { 2 }
    }
}

/// A covariance matrix, written either in full or by its diagonal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged, deny_unknown_fields, expecting = "a covariance: a full matrix [[..], ..] or { diagonal = [..] }")]
pub enum Covariance {
    /// A full symmetric matrix, row by row (squared unit of its quantity).
    Full(Vec<Vec<f64>>),
    /// A diagonal matrix.
    Diagonal {
        /// The variances on the diagonal (squared unit of their quantity).
        diagonal: Vec<f64>,
    },
}

impl Covariance {
    /// The `dim x dim` matrix. Meant for a validated covariance: missing entries read as zero.
    pub fn to_matrix(&self, dim: usize) -> DMatrix<f64> {
        match self {
            Self::Full(rows) => {
                DMatrix::from_fn(dim, dim, |i, j| rows.get(i).and_then(|row| row.get(j)).copied().unwrap_or(0.0))
            }
            Self::Diagonal { diagonal } => {
                DMatrix::from_fn(dim, dim, |i, j| if i == j { diagonal.get(i).copied().unwrap_or(0.0) } else { 0.0 })
            }
        }
    }
}

/// The nominal initial state and the estimator's prior (letter Sec. IV, DESIGN.md sec. 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimationConfig {
    /// Nominal initial state q0 (SI units of each component), length n.
    pub initial_state: Vec<f64>,
    /// Prior covariance P0 of the initial estimate (squared units of the state), n x n.
    pub initial_covariance: Covariance,
    /// Prior variances of the extended states absent from q (unicycle `[v]` in (m/s)^2; quadrotor
    /// `[thrust, thrust_rate]` in N^2 and (N/s)^2); default 0.01 each.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extended_prior_variance: Option<Vec<f64>>,
}

/// Box constraints at every sample (letter Problem 1). A component not listed is unbounded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsConfig {
    /// `[lower, upper]` per state component name (SI unit of the component), e.g. `x = [0, 15]`.
    #[serde(deserialize_with = "super::pairs::state_bounds")]
    pub state: BTreeMap<String, [f64; 2]>,
    /// `[lower, upper]` per input component name (SI unit of the component), e.g. `v = [0, 4]`.
    #[serde(deserialize_with = "super::pairs::input_bounds")]
    pub input: BTreeMap<String, [f64; 2]>,
    /// Distance kept from the flatness singularity: v_min (m/s, unicycle) or f_min (N, quadrotor).
    pub singularity_margin: f64,
}

/// The clamped B-spline of the flat output (DESIGN.md sec. 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplineConfig {
    /// Degree alpha (no unit).
    pub degree: usize,
    /// Number L of control points (no unit).
    pub control_points: usize,
}

/// The horizon `[t0, t0 + T]` with `t0 = 0`, sampled every `dT`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HorizonConfig {
    /// Duration T (s).
    pub duration: f64,
    /// Sampling step dT (s); it must divide T.
    pub step: f64,
}

/// The information objective (DESIGN.md sec. 5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InformationConfig {
    /// Exponent mu > 0 of the mu-norm (no unit), default 10.
    pub mu: f64,
}

impl Default for InformationConfig {
    fn default() -> Self {
        Self { mu: 10.0 }
    }
}

/// The Monte-Carlo experiment (letter Fig. 1, DESIGN.md sec. 9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Number of paths (count); `None` means the robot's default, see `Scenario::default_paths`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paths: Option<usize>,
    /// Estimator runs per path (count), default 20.
    pub runs: usize,
    /// Master seed of every random draw (no unit), default 1.
    pub seed: u64,
    /// Methods compared, from `METHOD_NAMES`, default `["random", "as", "as-fl"]`.
    pub methods: Vec<String>,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        Self { paths: None, runs: 20, seed: 1, methods: ["random", "as", "as-fl"].map(String::from).to_vec() }
    }
}

impl Scenario {
    /// The sensor's noise covariance R per sample, p x p, a diagonal kept diagonal.
    pub fn noise_covariance(&self) -> NoiseCovariance {
        let p = self.sensor.measurements();
        match &self.sensor.noise_covariance {
            Covariance::Diagonal { diagonal } => NoiseCovariance::Diagonal(diagonal.clone()),
            full => NoiseCovariance::Full(full.to_matrix(p)),
        }
    }

    /// Prior covariance P0 of the initial state (squared state units), n x n.
    pub fn initial_covariance(&self) -> DMatrix<f64> {
        let n = self.robot.state_dim();
        self.estimation.initial_covariance.to_matrix(n)
    }

    /// Prior variances of the extended states absent from q, defaults filled.
    pub fn extended_prior_variances(&self) -> Vec<f64> {
        let extra = self.robot.extended_names().len();
        match &self.estimation.extended_prior_variance {
            Some(variances) => variances.clone(),
            None => vec![DEFAULT_EXTENDED_PRIOR_VARIANCE; extra],
        }
    }

    /// The robot's default number of paths: 100 for the unicycle, 10 for the quadrotor
    /// (letter Sec. IV), 100 for the car.
    pub fn default_paths(&self) -> usize {
        match self.robot {
            RobotConfig::Unicycle | RobotConfig::Car { .. } => 100,
            RobotConfig::PlanarQuadrotor { .. } => 10,
        }
    }

    /// Number of paths of the experiment: `experiment.paths`, else `default_paths()`.
    pub fn paths(&self) -> usize {
        self.experiment.paths.unwrap_or_else(|| self.default_paths())
    }

    /// Number of sampling steps N = round(T / dT); the samples are `t_i = i dT`, `i = 0..=N`.
    pub fn steps(&self) -> usize {
        // A float-to-integer `as` saturates: no panic on an unvalidated horizon.
        (self.horizon.duration / self.horizon.step).round() as usize
    }

    /// The same scenario with every optional value made explicit (paths, extended prior, the
    /// solver's evaluation limit under its one name).
    pub fn resolved(&self) -> Scenario {
        let mut resolved = self.clone();
        resolved.experiment.paths = Some(self.paths());
        resolved.estimation.extended_prior_variance = Some(self.extended_prior_variances());
        resolved.solver = self.solver.resolved();
        resolved
    }
}
