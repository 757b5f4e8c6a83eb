//! The states, inputs and singularity margin of a trajectory at points of its curve between its
//! half-step samples: what the bounds of Problem 1 are checked and constrained at between the
//! samples.

use super::sampler::{SampleState, sample_state};
use super::{Sampler, Trajectory, TrajectoryError};
use crate::Real;
use crate::model::FlatSystem;
use nalgebra::SVector;

/// What the flatness maps give at one point of the curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstantState<T, const N: usize, const K: usize> {
    /// the curve parameter `s`
    pub parameter: f64,
    /// state `q`
    pub state: SVector<T, N>,
    /// physical input `u`
    pub input: SVector<T, K>,
    /// the model's singularity margin
    pub margin: T,
}

impl Sampler {
    /// The states, inputs and margins at the curve parameters `parameters` of the curve with
    /// control points `points`, into `out` (cleared), in their order. `reference` is this
    /// sampler's trajectory of the same control points (any scalar: its values are read): each
    /// angle lies on the branch of the sample before its parameter.
    pub fn states_at<M, T, R, const N: usize, const K: usize, const NE: usize>(
        &self,
        model: &M,
        points: &[SVector<T, K>],
        reference: &Trajectory<R, N, K, NE>,
        parameters: &[f64],
        out: &mut Vec<InstantState<T, N, K>>,
    ) -> Result<(), TrajectoryError>
    where
        M: FlatSystem<N, K, NE>,
        T: Real,
        R: Real,
    {
        out.clear();
        let mut jets = Vec::new();
        self.jet_sampler().jets_at(points, parameters, &mut jets)?;
        let width = self.jet_sampler().order() + 1;
        let horizon = self.horizon();
        for (i, &s) in parameters.iter().enumerate() {
            let j = reference.jets.s.partition_point(|x| x.value() <= s).saturating_sub(1);
            let angles = reference.extended_state.get(j).map(|q| q.map(|x| x.value()));
            let jet = &jets[i * width..(i + 1) * width];
            let at: SampleState<T, K, NE> = sample_state(model, jet, horizon.time(j), j, angles.as_ref())?;
            out.push(InstantState {
                parameter: s,
                state: at.extended_state.fixed_rows::<N>(0).into_owned(),
                input: at.input,
                margin: at.margin,
            });
        }
        Ok(())
    }

    /// The time at which the curve with control points `points` reaches parameter `s`.
    pub fn time_at<const K: usize>(&self, points: &[SVector<f64, K>], s: f64) -> f64 {
        self.jet_sampler().time_at(points, s)
    }
}
