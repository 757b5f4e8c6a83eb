//! `[robot]`: the built-in robot a scenario names and its physical parameters, checked against
//! the kind as they are read.

use crate::model::{Car, Declaration, PlanarQuadrotor, Unicycle};
use serde::{Deserialize, Serialize};

/// The robot model, chosen by `kind` in TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", try_from = "RawRobot")]
pub enum RobotConfig {
    /// The unicycle of letter Case A: `q = (x, y, theta)`, `u = (v, omega)` (docs/design.md sec. 3).
    Unicycle,
    /// The planar quadrotor of letter Case B: `q = (x, y, vx, vy, theta, omega)`,
    /// `u = (thrust, torque)` (docs/design.md sec. 3).
    PlanarQuadrotor {
        /// Mass m (kg), default 0.5 (docs/design.md sec. 3 decision).
        mass: f64,
        /// Moment of inertia J (kg m^2), default 0.01 (docs/design.md sec. 3 decision).
        inertia: f64,
        /// Gravitational acceleration g (m/s^2), default 9.81 (docs/design.md sec. 3 decision).
        gravity: f64,
    },
    /// The kinematic car with steering: `q = (x, y, theta, phi)`, `u = (v, phi_dot)`
    /// ([`crate::model::Car`]).
    Car {
        /// Wheelbase l (m), default 0.5.
        wheelbase: f64,
    },
}

/// Default quadrotor mass (kg), docs/design.md sec. 3 decision.
const DEFAULT_MASS: f64 = 0.5;
/// Default quadrotor moment of inertia (kg m^2), docs/design.md sec. 3 decision.
const DEFAULT_INERTIA: f64 = 0.01;
/// Default gravitational acceleration (m/s^2), docs/design.md sec. 3 decision.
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

    /// The model's declaration (names and relative degree).
    pub(crate) fn declaration(&self) -> Declaration {
        match self {
            Self::Unicycle => Declaration::of(&Unicycle),
            Self::PlanarQuadrotor { .. } => Declaration::of(&PlanarQuadrotor::default()),
            Self::Car { .. } => Declaration::of(&Car::default()),
        }
    }

    /// Names of the components of the state `q`, in order (keys of `bounds.state`).
    pub fn state_names(&self) -> &'static [&'static str] {
        self.declaration().state_names
    }

    /// Names of the components of the input `u`, in order (keys of `bounds.input`).
    pub fn input_names(&self) -> &'static [&'static str] {
        self.declaration().input_names
    }

    /// Names of the extended states absent from `q`, which follow `q` in `q_e` (docs/design.md sec. 3).
    pub fn extended_names(&self) -> &'static [&'static str] {
        self.declaration().extended_names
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

    /// Common relative degree r of the flat outputs after extension (docs/design.md sec. 3).
    pub fn relative_degree(&self) -> usize {
        self.declaration().relative_degree
    }
}
