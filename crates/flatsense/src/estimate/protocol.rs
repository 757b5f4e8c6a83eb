//! The execution protocols: [`TruthProtocol`], where the true robot starts relative to the plan
//! and the estimate, and [`ControlProtocol`], whether the plan's inputs are applied open-loop or
//! through a tracking law on the estimate.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Where the truth and the estimate start (`[execution] truth`, `--truth`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TruthProtocol {
    /// The letter's: the truth starts at the plan's `q0` and the estimate at
    /// `q_hat0 ~ N(q0, P0)`; the truth follows the plan.
    #[default]
    OnPlan,
    /// The truth starts at `q0 + N(0, P0)` and the estimate at `q0`: the robot is not where the
    /// plan starts, and the open-loop truth leaves the plan.
    Perturbed,
}

impl TruthProtocol {
    /// Both protocols.
    pub const ALL: [TruthProtocol; 2] = [TruthProtocol::OnPlan, TruthProtocol::Perturbed];

    /// The name in scenarios, on the command line and in JSON.
    pub const fn name(self) -> &'static str {
        match self {
            TruthProtocol::OnPlan => "on_plan",
            TruthProtocol::Perturbed => "perturbed",
        }
    }
}

impl fmt::Display for TruthProtocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown protocol name.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("unknown truth protocol `{0}` (expected on_plan or perturbed)")]
pub struct UnknownProtocol(pub String);

impl FromStr for TruthProtocol {
    type Err = UnknownProtocol;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL.into_iter().find(|p| p.name() == s).ok_or_else(|| UnknownProtocol(s.to_string()))
    }
}

/// How the true robot receives its inputs (`[execution] control`, `--control`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlProtocol {
    /// The letter's: the planned physical inputs, open-loop.
    #[default]
    OpenLoop,
    /// The flat tracking law on the running estimate ([`crate::estimate::TrackingLaw`]).
    Tracking,
}

impl ControlProtocol {
    /// Both protocols.
    pub const ALL: [ControlProtocol; 2] = [ControlProtocol::OpenLoop, ControlProtocol::Tracking];

    /// The name in scenarios, on the command line and in JSON.
    pub const fn name(self) -> &'static str {
        match self {
            ControlProtocol::OpenLoop => "open_loop",
            ControlProtocol::Tracking => "tracking",
        }
    }
}

impl fmt::Display for ControlProtocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown control protocol name.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("unknown control protocol `{0}` (expected open_loop or tracking)")]
pub struct UnknownControl(pub String);

impl FromStr for ControlProtocol {
    type Err = UnknownControl;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL.into_iter().find(|p| p.name() == s).ok_or_else(|| UnknownControl(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protocol_names_round_trip() {
        for protocol in TruthProtocol::ALL {
            assert_eq!(protocol.name().parse::<TruthProtocol>(), Ok(protocol));
            assert_eq!(protocol.to_string(), protocol.name());
        }
        assert_eq!("perturb".parse::<TruthProtocol>(), Err(UnknownProtocol("perturb".into())));
        assert_eq!(TruthProtocol::default(), TruthProtocol::OnPlan);
        for protocol in ControlProtocol::ALL {
            assert_eq!(protocol.name().parse::<ControlProtocol>(), Ok(protocol));
            assert_eq!(protocol.to_string(), protocol.name());
        }
        assert_eq!("closed_loop".parse::<ControlProtocol>(), Err(UnknownControl("closed_loop".into())));
        assert_eq!(ControlProtocol::default(), ControlProtocol::OpenLoop);
    }
}
