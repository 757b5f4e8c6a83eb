//! Scenario files: everything one experiment needs, read from TOML and validated.
//!
//! A scenario names the robot (letter Sec. IV Case A or B), the range sensor, the prior, the
//! bounds of letter Problem 1, the B-spline, the timing law, the horizon and the settings of the
//! objective, the solver, the random baseline and the experiment. The shipped scenarios are
//! `scenarios/unicycle.toml` and `scenarios/quadrotor.toml`, also reachable by name through
//! [`Scenario::builtin`]. Every error names the field in TOML dotted form and its value:
//!
//! ```
//! use flatsense::scenario::Scenario;
//!
//! let text = Scenario::builtin("unicycle").unwrap_or_default();
//! let broken = text.replace("degree = 2", "degree = 7");
//! let error = Scenario::from_toml_str(&broken).unwrap_err();
//! assert_eq!(
//!     error.to_string(),
//!     "spline.degree = 7 must be smaller than spline.control_points = 6"
//! );
//! ```

mod build;
mod checks;
mod config;
mod input;
mod limits;
mod pairs;
mod robot;
mod spec_checks;
mod validate;

pub use crate::problem::{Algorithm, ConstraintRows, RandomConfig, SolverConfig};
pub use config::{
    BoundsConfig, Covariance, DEFAULT_EXTENDED_PRIOR_VARIANCE, ESTIMATOR_NAMES, EstimationConfig, ExecutionConfig,
    ExperimentConfig, HorizonConfig, InformationConfig, METHOD_NAMES, OnlineConfig, Scenario, SensorConfig, SensorKind,
    SplineConfig,
};
pub use input::{MAX_INPUT_BYTES, NON_REGULAR_TIMEOUT, read_input_file, read_input_file_within};
pub use limits::{
    BYTES_PER_PATH, BYTES_PER_STEP, FALLBACK_MEMORY_BUDGET, MAX_MARKERS, MAX_PATHS, MAX_RUNS, check_experiment_size,
    check_plan_memory, experiment_memory_estimate, memory_budget,
};
pub use robot::RobotConfig;
pub use spec_checks::MAX_CONTROL_POINTS;
pub use validate::MARKER_TOLERANCE;

/// Names accepted by [`Scenario::builtin`] and [`Scenario::load`].
pub const BUILTIN_NAMES: [&str; 5] = ["unicycle", "quadrotor", "car", "unicycle-bearing", "quadrotor-position"];

/// Why a scenario could not be read or is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The text is not TOML or does not match the schema; toml's message names the key and line.
    #[error("invalid scenario: {message}")]
    Parse {
        /// The message of the TOML parser or of serde.
        message: String,
    },
    /// A scenario file could not be read.
    #[error("cannot read scenario file {path}: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A number is NaN or infinite.
    #[error("{field} = {value} must be finite")]
    NotFinite {
        /// The field, in TOML dotted form.
        field: String,
        /// The offending value.
        value: f64,
    },
    /// A vector or matrix has the wrong length.
    #[error("{field} has length {found}, expected {expected} ({reason})")]
    DimensionMismatch {
        /// The field, in TOML dotted form (a matrix row is `field[i]`).
        field: String,
        /// The length required.
        expected: usize,
        /// The length found.
        found: usize,
        /// Why that length is required.
        reason: String,
    },
    /// A symmetric matrix with a positive diagonal that is still not positive definite.
    #[error("{field} is not positive definite (smallest eigenvalue {smallest_eigenvalue})")]
    NotPositiveDefinite {
        /// The field, in TOML dotted form.
        field: String,
        /// Its smallest eigenvalue (NaN if it could not be computed).
        smallest_eigenvalue: f64,
    },
    /// Any other invalid value; the message starts with `= value` where there is one.
    #[error("{field} {message}")]
    Invalid {
        /// The field, in TOML dotted form.
        field: String,
        /// What is wrong, e.g. `= 7 must be smaller than spline.control_points = 6`.
        message: String,
    },
}

impl ScenarioError {
    /// The field the error is about, in TOML dotted form (`None` for parse and I/O errors).
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Parse { .. } | Self::Io { .. } => None,
            Self::NotFinite { field, .. }
            | Self::DimensionMismatch { field, .. }
            | Self::NotPositiveDefinite { field, .. }
            | Self::Invalid { field, .. } => Some(field),
        }
    }
}

impl Scenario {
    /// Parses a scenario from TOML text and validates it.
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
        let scenario: Scenario =
            toml::from_str(text).map_err(|error| ScenarioError::Parse { message: error.to_string() })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// The TOML text of a shipped scenario (see [`BUILTIN_NAMES`]).
    pub fn builtin(name: &str) -> Option<&'static str> {
        match name {
            "unicycle" => Some(include_str!("../../../../scenarios/unicycle.toml")),
            "quadrotor" => Some(include_str!("../../../../scenarios/quadrotor.toml")),
            "car" => Some(include_str!("../../../../scenarios/car.toml")),
            "unicycle-bearing" => Some(include_str!("../../../../scenarios/unicycle-bearing.toml")),
            "quadrotor-position" => Some(include_str!("../../../../scenarios/quadrotor-position.toml")),
            _ => None,
        }
    }

    /// Loads a built-in scenario by name, or else the TOML file at the path `name_or_path`. A
    /// built-in name that is also a regular file in the working folder is an error (which one
    /// was meant cannot be told): `./unicycle` names the file.
    pub fn load(name_or_path: &str) -> Result<Scenario, ScenarioError> {
        if let Some(text) = Self::builtin(name_or_path) {
            if std::path::Path::new(name_or_path).is_file() {
                return Err(ScenarioError::Io {
                    path: name_or_path.to_owned(),
                    message: format!(
                        "is both a built-in scenario and a file here: write ./{name_or_path} for the file, or \
                         rename the file to load the built-in one"
                    ),
                });
            }
            return Self::from_toml_str(text);
        }
        let text = read_input_file(std::path::Path::new(name_or_path), "scenario file")?;
        Self::from_toml_str(&text)
    }

    /// The fully resolved scenario as TOML, every default written out ([`Scenario::resolved`]).
    ///
    /// A scenario read from TOML always serialises; a value TOML cannot hold (an integer above
    /// `i64::MAX`, e.g. a seed set in code) yields a TOML comment that reports the failure.
    pub fn to_toml_string(&self) -> String {
        match toml::to_string(&self.resolved()) {
            Ok(text) => compact_floats(&text),
            Err(error) => format!("# this scenario cannot be written as TOML: {error}\n"),
        }
    }
}

/// Longest decimal a float keeps in [`Scenario::to_toml_string`]: the TOML writer spells every
/// digit (`1e300` as 301 of them), so a longer one is written in exponent form, which reads
/// back as the same `f64` (Rust's `{:e}` is the shortest form that does).
const MAX_DECIMAL_LENGTH: usize = 24;

/// `text` (TOML written by `toml`) with every float literal longer than [`MAX_DECIMAL_LENGTH`]
/// in exponent form. Only the values of lines without a string are touched, so no quoted text
/// changes.
fn compact_floats(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let Some((key, value)) = line.split_once(" = ").filter(|(_, v)| !v.contains('"') && !v.contains('\'')) else {
            out.push_str(line);
            continue;
        };
        out.push_str(key);
        out.push_str(" = ");
        let mut token = String::new();
        for c in value.chars() {
            if c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E') {
                token.push(c);
                continue;
            }
            out.push_str(&compact(&token));
            token.clear();
            out.push(c);
        }
        out.push_str(&compact(&token));
    }
    out
}

/// A float literal longer than [`MAX_DECIMAL_LENGTH`] in exponent form; anything else as it is.
fn compact(token: &str) -> String {
    match token.parse::<f64>() {
        Ok(x) if token.len() > MAX_DECIMAL_LENGTH && token.contains('.') && x.is_finite() => format!("{x:e}"),
        _ => token.to_owned(),
    }
}

#[cfg(test)]
mod toml_tests {
    use super::*;

    #[test]
    fn long_floats_are_written_in_exponent_form_and_read_back_exactly() {
        let text = Scenario::builtin("unicycle").unwrap().replacen("x = [0.0, 15.0]", "x = [-1e-300, 1e300]", 1);
        let scenario = Scenario::from_toml_str(&text).unwrap();
        let shown = scenario.to_toml_string();
        assert!(shown.contains("x = [-1e-300, 1e300]"), "{shown}");
        assert!(shown.lines().all(|l| l.len() < 200), "{shown}");
        assert_eq!(Scenario::from_toml_str(&shown).unwrap(), scenario.resolved());
        let plain = Scenario::load("unicycle").unwrap();
        assert_eq!(plain.to_toml_string(), toml::to_string(&plain.resolved()).unwrap(), "short floats unchanged");
    }
}
