//! The scenario schema: one serde struct per TOML table, with the defaults of the optional tables.

use super::RobotConfig;
use crate::estimate::{ControlProtocol, EstimatorKind, TruthProtocol};
use crate::sensor::NoiseCovariance;
use std::collections::BTreeMap;

use crate::experiment::PathMethod;
use crate::problem::{RandomConfig, SolverConfig};
use crate::timing::TimingLaw;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Names of the methods an experiment may compare (`experiment.methods`): the random baseline,
/// AS (the letter's reference \[11\]), AS-FL (letter eq. 21) and its two variants
/// (docs/design.md sec. 5).
pub const METHOD_NAMES: [&str; 5] = PathMethod::NAMES;

/// The estimators `experiment.estimators` and `--estimators` take.
pub const ESTIMATOR_NAMES: [&str; 5] = EstimatorKind::NAMES;

/// Prior variance of each extended state absent from `q` when the scenario gives none
/// (docs/design.md sec. 5 decision).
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
    /// How the plans are executed (`[execution]`, defaulted; not written into the resolved
    /// scenario when it is the default, so that the identity of a scenario that does not set it
    /// stays as it was).
    #[serde(default, skip_serializing_if = "ExecutionConfig::is_default")]
    pub execution: ExecutionConfig,
    /// Online receding-horizon runs (`[online]`, defaulted; not written when it is the default).
    #[serde(default, skip_serializing_if = "OnlineConfig::is_default")]
    pub online: OnlineConfig,
}

/// Online receding-horizon runs (`[online]`, `flatsense online`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OnlineConfig {
    /// Replan every this many steps (count), default 5 (2 Hz at `dT = 0.1 s`).
    pub replan_every: usize,
    /// The budget of one replan, ms, default 20.
    pub max_replan_ms: f64,
    /// The filter the tracking law and the replans read, default `ekf`.
    pub estimator: String,
    /// Relative tolerance on the objective of a replan's solve (no unit), default 1e-4.
    pub ftol_rel: f64,
    /// Most objective evaluations of one replan (count), default 50.
    pub max_replan_evaluations: usize,
    /// NLopt's tolerance on each constraint in a replan's solve, in the unit of the constrained
    /// quantity, default 1e-6 (the library's feasibility tolerance).
    pub constraint_tolerance: f64,
}

impl Default for OnlineConfig {
    fn default() -> Self {
        Self {
            replan_every: crate::online::DEFAULT_REPLAN_EVERY,
            max_replan_ms: crate::online::DEFAULT_MAX_REPLAN_MS,
            estimator: EstimatorKind::Ekf.name().to_string(),
            ftol_rel: crate::online::DEFAULT_REPLAN_FTOL_REL,
            max_replan_evaluations: crate::online::DEFAULT_MAX_REPLAN_EVALUATIONS,
            constraint_tolerance: crate::online::DEFAULT_REPLAN_CONSTRAINT_TOLERANCE,
        }
    }
}

impl OnlineConfig {
    /// Whether every field has its default.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// How the experiment executes its plans (`[execution]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExecutionConfig {
    /// Where the truth and the estimate start: `on_plan` (the letter's, default) or `perturbed`.
    pub truth: TruthProtocol,
    /// How the truth receives its inputs: `open_loop` (the letter's, default) or `tracking`.
    pub control: ControlProtocol,
    /// The tracking law's closed-loop poles, 1/s: one per derivative of a flat output (`r`),
    /// each strictly negative (default: the first `ceil(r / 2)` at -1, the others at -2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poles: Option<Vec<f64>>,
}

impl ExecutionConfig {
    /// Whether every field has its default.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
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

/// The sensor (docs/design.md sec. 3): ranges or bearings to markers, or the position.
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

/// The nominal initial state and the estimator's prior (letter Sec. IV, docs/design.md sec. 7).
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

/// The clamped B-spline of the flat output (docs/design.md sec. 4).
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

/// The information objective (docs/design.md sec. 5).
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

/// The Monte-Carlo experiment (letter Fig. 1, docs/design.md sec. 9).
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
    /// Estimators run over every path, from `ESTIMATOR_NAMES`; `None` means the letter's two,
    /// `["ekf", "flat_ekf"]` (not written into the resolved scenario, so that the identity of a
    /// scenario that does not set it stays as it was).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimators: Option<Vec<String>>,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        let methods = ["random", "as", "as-fl"].map(String::from).to_vec();
        Self { paths: None, runs: 20, seed: 1, methods, estimators: None }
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
