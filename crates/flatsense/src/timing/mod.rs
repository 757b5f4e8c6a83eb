//! Timing laws `s(t)` along the spline and the flat jets `xi^(j)(t)` they produce
//! (docs/design.md section 4), on the half-step grid of a [`Horizon`](crate::horizon::Horizon).
//!
//! - `jets`: the jets and the [`JetSampler`] that computes them;
//! - `uniform`: `s = t / T`, the jets as fixed linear maps of the control points;
//! - `constant_speed`: the letter's arc-length law, on the quadrature of `arc_length`;
//! - `reuse`: the derivative parts a gradient pass reuses and the jets a partial pass needs;
//! - `instants`: the jets at curve parameters between the samples;
//! - `guard`: the least parametric speed of each piece, the constant-speed law's guard.

mod arc_length;
mod constant_speed;
mod guard;
mod instants;
mod jets;
mod reuse;
mod uniform;

pub use arc_length::curve_length;
pub use jets::{JetSampler, Jets};
pub(crate) use reuse::{JetTangents, PartialJets};

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How the curve parameter advances with time (the scenario's `[timing]` table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", try_from = "RawTiming")]
pub enum TimingLaw {
    /// The letter's arc-length law: `t = (integral_0^s ||gamma'(sigma)|| d sigma) / speed`.
    ConstantSpeed {
        /// speed along the curve, m/s
        speed: f64,
    },
    /// `s = (t - t0) / T`.
    Uniform,
}

/// `[timing]` as written, before the parameters are checked against the law.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTiming {
    /// The law name.
    law: LawName,
    /// Speed of the constant-speed law (m/s).
    speed: Option<f64>,
}

/// The values of `timing.law`.
#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum LawName {
    /// `law = "constant_speed"`.
    ConstantSpeed,
    /// `law = "uniform"`.
    Uniform,
}

impl TryFrom<RawTiming> for TimingLaw {
    type Error = String;

    fn try_from(raw: RawTiming) -> Result<Self, String> {
        match (raw.law, raw.speed) {
            (LawName::ConstantSpeed, Some(speed)) => Ok(Self::ConstantSpeed { speed }),
            (LawName::ConstantSpeed, None) => Err("timing.speed is required by law = \"constant_speed\"".to_owned()),
            (LawName::Uniform, None) => Ok(Self::Uniform),
            (LawName::Uniform, Some(_)) => Err("timing.speed is not a parameter of law = \"uniform\"".to_owned()),
        }
    }
}

/// Samples closer than this (in `s`) to a knot are taken to lie on it, so that the jump of the
/// highest derivative is attributed to the right step.
pub const KNOT_SNAP: f64 = 1e-12;

/// Why flat jets could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TimingError {
    /// The curve's parametric speed vanished: the constant-speed law is undefined there.
    #[error("the curve has zero parametric speed at t = {time:.3} s (s = {s:.4}): the constant-speed law is undefined")]
    ZeroParametricSpeed {
        /// time, s
        time: f64,
        /// curve parameter
        s: f64,
    },
    /// The curve's derivatives overflow (control points far beyond any plausible size).
    #[error("the curve's derivatives are not finite at t = {time:.3} s (control points too large?)")]
    NonFinite {
        /// time, s
        time: f64,
    },
    /// The requested jet order exceeds what is supported.
    #[error("jet order {order} exceeds the supported maximum {max}")]
    OrderTooHigh {
        /// the order asked for
        order: usize,
        /// the maximum
        max: usize,
    },
}
