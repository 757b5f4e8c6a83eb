//! Partial trajectories (the states at a few samples) and [`FlatPath`], what the `as-fl*`
//! Gramians read from a sampled path.

use super::Trajectory;
use super::sampler::jet_eta;
use crate::Real;
use crate::horizon::Horizon;
use crate::timing::PartialJets;
use nalgebra::SVector;

/// A trajectory with its states and inputs at some samples only ([`super::Sampler::sample_partial`]):
/// what a gradient pass needs when the objective reads only the positions and the end points
/// (the `as-fl*` Gramians of a model whose position is its flat output) and the constraint rows
/// it differentiates are few.
#[derive(Debug, Clone)]
pub struct PartialTrajectory<T, const N: usize, const K: usize, const NE: usize> {
    /// the horizon sampled
    pub horizon: Horizon,
    /// the jets' highest order `r`
    pub order: usize,
    /// the flat output `xi(t_j)` (the position) at every half-step sample, the jets `xi..xi^(r)`
    /// at each of `samples` (`r + 1` entries each; right limits on a knot), and the curve length
    /// when the pass computed it (not when the uniform law's kept derivative parts served: no
    /// constraint reads it then)
    pub flat: PartialJets<T, K>,
    /// the samples below hold jets, states and inputs for (increasing)
    pub samples: Vec<usize>,
    /// extended state `q_e` at each of `samples`
    pub extended_state: Vec<SVector<T, NE>>,
    /// extended input `u_e` at each of `samples`
    pub extended_input: Vec<SVector<T, K>>,
    /// state `q` at each of `samples`
    pub state: Vec<SVector<T, N>>,
    /// physical input `u` at each of `samples`
    pub input: Vec<SVector<T, K>>,
    /// singularity margin at each of `samples`
    pub margin: Vec<T>,
}

impl<T: Real, const N: usize, const K: usize, const NE: usize> PartialTrajectory<T, N, K, NE> {
    /// Empty buffers.
    pub fn new() -> Self {
        Self {
            horizon: Horizon::new(1.0, 1.0),
            order: 0,
            flat: PartialJets::default(),
            samples: Vec::new(),
            extended_state: Vec::new(),
            extended_input: Vec::new(),
            state: Vec::new(),
            input: Vec::new(),
            margin: Vec::new(),
        }
    }

    /// Where half-step sample `j` is in [`Self::samples`], if there.
    pub fn index_of(&self, j: usize) -> Option<usize> {
        self.samples.binary_search(&j).ok()
    }

    /// The jet at half-step sample `j`, if sampled.
    pub fn jet(&self, j: usize) -> Option<&[SVector<T, K>]> {
        let w = self.order + 1;
        self.index_of(j).map(|i| &self.flat.jets[i * w..(i + 1) * w])
    }
}

impl<T: Real, const N: usize, const K: usize, const NE: usize> Default for PartialTrajectory<T, N, K, NE> {
    fn default() -> Self {
        Self::new()
    }
}

/// What the `as-fl*` Gramians read from a sampled path: the position at every sample, the
/// Brunovsky state and the flat input at the end points, the extended state at the last one.
/// [`Trajectory`] and [`PartialTrajectory`] (where it holds those samples) provide it.
pub trait FlatPath<T, const N: usize, const K: usize, const NE: usize> {
    /// the horizon sampled
    fn horizon(&self) -> &Horizon;
    /// the planar position at half-step sample `j`, the state components `components`
    fn position(&self, j: usize, components: [usize; 2]) -> SVector<T, 2>;
    /// the Brunovsky state at half-step sample `j` (`None` if not sampled)
    fn eta_at(&self, j: usize) -> Option<SVector<T, NE>>;
    /// the flat input `xi^(r)` at half-step sample `j` (`None` if not sampled)
    fn flat_input_at(&self, j: usize) -> Option<SVector<T, K>>;
    /// the extended state at half-step sample `j` (`None` if not sampled)
    fn extended_state_at(&self, j: usize) -> Option<SVector<T, NE>>;
    /// index of the last sample (`t_f`)
    fn last_sample(&self) -> usize {
        self.horizon().samples() - 1
    }
}

impl<T: Real, const N: usize, const K: usize, const NE: usize> FlatPath<T, N, K, NE> for Trajectory<T, N, K, NE> {
    fn horizon(&self) -> &Horizon {
        &self.horizon
    }
    fn position(&self, j: usize, components: [usize; 2]) -> SVector<T, 2> {
        SVector::from_fn(|d, _| self.state[j][components[d]])
    }
    fn eta_at(&self, j: usize) -> Option<SVector<T, NE>> {
        (j < self.len()).then(|| self.eta(j))
    }
    fn flat_input_at(&self, j: usize) -> Option<SVector<T, K>> {
        (j < self.len()).then(|| self.flat_input(j))
    }
    fn extended_state_at(&self, j: usize) -> Option<SVector<T, NE>> {
        self.extended_state.get(j).copied()
    }
}

impl<T: Real, const N: usize, const K: usize, const NE: usize> FlatPath<T, N, K, NE>
    for PartialTrajectory<T, N, K, NE>
{
    fn horizon(&self) -> &Horizon {
        &self.horizon
    }
    /// The flat output (the position, [`crate::model::FlatSystem::flat_output_is_position`]).
    fn position(&self, j: usize, _components: [usize; 2]) -> SVector<T, 2> {
        SVector::from_fn(|d, _| self.flat.zeroth[j][d])
    }
    fn eta_at(&self, j: usize) -> Option<SVector<T, NE>> {
        self.jet(j).map(jet_eta::<T, K, NE>)
    }
    fn flat_input_at(&self, j: usize) -> Option<SVector<T, K>> {
        self.jet(j).map(|jet| jet[NE / K])
    }
    fn extended_state_at(&self, j: usize) -> Option<SVector<T, NE>> {
        self.index_of(j).map(|i| self.extended_state[i])
    }
}
