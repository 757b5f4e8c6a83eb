//! The planned trajectory as a value object: control points in, states and inputs out
//! (docs/design.md section 2: spline -> timing law -> flat jets -> states and inputs).
//!
//! - [`Trajectory`]: the jets, states, inputs and margins at every half-step sample;
//! - [`Sampler`]: builds them from control points (work memory allocated once);
//! - `PartialTrajectory` and `FlatPath`: the few samples a partial gradient pass needs;
//! - [`InstantState`]: the states and inputs at instants between the samples.

mod instant;
mod partial;
mod sampler;

pub use instant::InstantState;
pub(crate) use partial::{FlatPath, PartialTrajectory};
pub use sampler::Sampler;

use crate::Real;
use crate::horizon::Horizon;
use crate::timing::{Jets, TimingError};
use nalgebra::SVector;
use sampler::jet_eta;
use thiserror::Error;

/// Why a trajectory could not be sampled.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrajectoryError {
    /// The timing law failed.
    #[error(transparent)]
    Timing(#[from] TimingError),
    /// The path reaches a flatness singularity (unicycle `v = 0`, quadrotor `f = 0`).
    #[error("the path reaches a flatness singularity at sample {sample} (t = {time:.3} s): margin = {value:.3e}")]
    Singular {
        /// half-step sample index (`t = sample dT / 2`)
        sample: usize,
        /// time, s
        time: f64,
        /// the model's singularity margin there
        value: f64,
    },
    /// A non-finite number appeared in the states or inputs.
    #[error("non-finite {what} at sample {sample} (t = {time:.3} s)")]
    NonFinite {
        /// which quantity
        what: &'static str,
        /// half-step sample index
        sample: usize,
        /// time, s
        time: f64,
    },
}

/// Everything the information objectives and constraints need at the half-step samples.
#[derive(Debug, Clone)]
pub struct Trajectory<T, const N: usize, const K: usize, const NE: usize> {
    /// the horizon sampled
    pub horizon: Horizon,
    /// flat jets `xi..xi^(r)` at every half-step sample (the Brunovsky state and the flat input:
    /// [`Trajectory::eta`], [`Trajectory::flat_input`])
    pub jets: Jets<T, K>,
    /// extended state `q_e`
    pub extended_state: Vec<SVector<T, NE>>,
    /// extended input `u_e`
    pub extended_input: Vec<SVector<T, K>>,
    /// state `q` (leading block of `q_e`)
    pub state: Vec<SVector<T, N>>,
    /// physical input `u`
    pub input: Vec<SVector<T, K>>,
    /// the model's singularity margin
    pub margin: Vec<T>,
    /// samples on a spline knot, where the highest flat derivative jumps: `(sample, u(t-),
    /// u_e(t-))`, the left limits (the vectors above hold right limits)
    pub left_limits: Vec<(usize, SVector<T, K>, SVector<T, K>)>,
}

impl<T: Real, const N: usize, const K: usize, const NE: usize> Trajectory<T, N, K, NE> {
    /// Empty buffers.
    pub fn new() -> Self {
        Self {
            horizon: Horizon::new(1.0, 1.0),
            jets: Jets::new(),
            extended_state: Vec::new(),
            extended_input: Vec::new(),
            state: Vec::new(),
            input: Vec::new(),
            margin: Vec::new(),
            left_limits: Vec::new(),
        }
    }

    /// The Brunovsky state `eta = (xi, xi', ..., xi^(r-1))` at sample `j` (blocks of `K`), from
    /// the jets (right limits on a knot).
    pub fn eta(&self, j: usize) -> SVector<T, NE> {
        jet_eta::<T, K, NE>(self.jets.at(j))
    }

    /// The flat input `v = xi^(r)` at sample `j` (the right limit on a knot).
    pub fn flat_input(&self, j: usize) -> SVector<T, K> {
        self.jets.at(j)[NE / K]
    }

    /// The physical input at sample `j` as the end of a step: the left limit on a knot.
    pub fn input_left(&self, j: usize) -> &SVector<T, K> {
        self.left_limits.iter().find(|l| l.0 == j).map_or(&self.input[j], |l| &l.1)
    }

    /// The extended input at sample `j` as the end of a step: the left limit on a knot.
    pub fn extended_input_left(&self, j: usize) -> &SVector<T, K> {
        self.left_limits.iter().find(|l| l.0 == j).map_or(&self.extended_input[j], |l| &l.2)
    }

    /// Whether the inputs jump at sample `j`.
    pub fn jumps_at(&self, j: usize) -> bool {
        self.left_limits.iter().any(|l| l.0 == j)
    }

    /// Number of half-step samples `2N + 1`.
    pub fn len(&self) -> usize {
        self.state.len()
    }

    /// True before the first [`Sampler::sample`].
    pub fn is_empty(&self) -> bool {
        self.state.is_empty()
    }

    /// Index of the last sample (`t_f`).
    pub fn last(&self) -> usize {
        self.state.len() - 1
    }

    /// The planar positions at the measurement times `t_0..t_N` (even samples), m.
    pub fn positions(&self) -> Vec<[f64; 2]> {
        self.state.iter().step_by(2).map(|q| [q[0].value(), q[1].value()]).collect()
    }
}

impl<T: Real, const N: usize, const K: usize, const NE: usize> Default for Trajectory<T, N, K, NE> {
    fn default() -> Self {
        Self::new()
    }
}
