//! [`Sampler`]: control points in, a [`Trajectory`] out, through the timing law's jets and the
//! model's flatness maps (allocate once, sample many times).

use super::{PartialTrajectory, Trajectory, TrajectoryError};
use crate::Real;
use crate::horizon::Horizon;
use crate::model::FlatSystem;
use crate::real::Grad;
use crate::spline::BSpline;
use crate::timing::{JetSampler, JetTangents, TimingLaw};
use nalgebra::SVector;

/// Builds [`Trajectory`] values, holding the work memory (allocate once, sample many times).
#[derive(Debug, Clone)]
pub struct Sampler {
    jets: JetSampler,
}

impl Sampler {
    /// A sampler for curves of `spline`, timed by `law` over `horizon`, with jets up to `order`
    /// (the model's relative degree).
    pub fn new(spline: BSpline, law: TimingLaw, horizon: Horizon, order: usize) -> Self {
        Self { jets: JetSampler::new(spline, law, horizon, order) }
    }

    /// The same sampler, evaluating the uniform law's jets from the curve's pieces at every call
    /// ([`JetSampler::direct`]): for a sampler that samples a few times only.
    pub fn direct(self) -> Self {
        Self { jets: self.jets.direct() }
    }

    /// The spline basis.
    pub fn spline(&self) -> &BSpline {
        self.jets.spline()
    }

    /// The same sampler over the first `steps` steps of its horizon (`T`, `dT` and the timing law
    /// unchanged; at most the full horizon): its samples are the full horizon's samples at
    /// `t <= steps dT`, bit for bit (the arc-length solve and the angle unwrapping run forward in
    /// time), so a violation it finds is one of the full trajectory.
    pub fn prefix(&self, steps: usize) -> Sampler {
        Self { jets: self.jets.prefix(steps) }
    }

    /// The horizon.
    pub fn horizon(&self) -> &Horizon {
        self.jets.horizon()
    }

    /// The timing law.
    pub fn law(&self) -> &TimingLaw {
        self.jets.law()
    }

    /// The jets' sampler.
    pub(super) fn jet_sampler(&self) -> &JetSampler {
        &self.jets
    }

    /// Samples the trajectory of `model` along the curve with control points `points`,
    /// reusing the buffers of `out`.
    pub fn sample<M, T, const N: usize, const K: usize, const NE: usize>(
        &mut self,
        model: &M,
        points: &[SVector<T, K>],
        out: &mut Trajectory<T, N, K, NE>,
    ) -> Result<(), TrajectoryError>
    where
        M: FlatSystem<N, K, NE>,
        T: Real,
    {
        self.jets.jets(points, &mut out.jets)?;
        self.states_and_inputs(model, out)
    }

    /// [`Self::sample`] for a gradient pass, reusing the jets' derivative parts of the pass
    /// before when they cannot have changed ([`JetSampler::jets_reusing`]): the same trajectory.
    pub(crate) fn sample_reusing<M, const W: usize, const N: usize, const K: usize, const NE: usize>(
        &mut self,
        model: &M,
        points: &[SVector<Grad<W>, K>],
        kept: &mut JetTangents<W, K>,
        out: &mut Trajectory<Grad<W>, N, K, NE>,
    ) -> Result<(), TrajectoryError>
    where
        M: FlatSystem<N, K, NE>,
    {
        self.jets.jets_reusing(points, kept, None, &mut out.jets)?;
        self.states_and_inputs(model, out)
    }

    /// [`Self::sample_reusing`] where only some samples need derivatives, for a model whose
    /// sensed position is its flat output ([`FlatSystem::flat_output_is_position`]): the
    /// positions at every sample, and the jets, states, inputs and margins at the samples
    /// `wanted` (sorted), by the same operations as a full pass (bit for bit). `reference` is
    /// this sampler's `f64` trajectory of the control points' values: its jets give the values,
    /// its angles the branch of each wanted sample's.
    pub(crate) fn sample_partial<M, const W: usize, const N: usize, const K: usize, const NE: usize>(
        &mut self,
        model: &M,
        points: &[SVector<Grad<W>, K>],
        kept: &mut JetTangents<W, K>,
        reference: &Trajectory<f64, N, K, NE>,
        wanted: &[usize],
        out: &mut PartialTrajectory<Grad<W>, N, K, NE>,
    ) -> Result<(), TrajectoryError>
    where
        M: FlatSystem<N, K, NE>,
    {
        self.jets.jets_partial(points, kept, &reference.jets, wanted, &mut out.flat)?;
        let horizon = *self.jets.horizon();
        let order = self.jets.order();
        out.horizon = horizon;
        out.order = order;
        let n = horizon.samples();
        out.samples.clear();
        out.samples.extend(wanted.iter().copied().filter(|&j| j < n));
        out.extended_state.clear();
        out.extended_input.clear();
        out.input.clear();
        out.state.clear();
        out.margin.clear();
        for (i, &j) in out.samples.iter().enumerate() {
            let angles = reference.extended_state.get(j).map(|q| q.map(|x| x.value()));
            let jet = &out.flat.jets[i * (order + 1)..(i + 1) * (order + 1)];
            let at = sample_state(model, jet, horizon.time(j), j, angles.as_ref())?;
            out.state.push(at.extended_state.fixed_rows::<N>(0).into_owned());
            out.extended_state.push(at.extended_state);
            out.extended_input.push(at.extended_input);
            out.input.push(at.input);
            out.margin.push(at.margin);
        }
        Ok(())
    }

    /// States, inputs and margins from the jets in `out`.
    fn states_and_inputs<M, T, const N: usize, const K: usize, const NE: usize>(
        &self,
        model: &M,
        out: &mut Trajectory<T, N, K, NE>,
    ) -> Result<(), TrajectoryError>
    where
        M: FlatSystem<N, K, NE>,
        T: Real,
    {
        let horizon = *self.jets.horizon();
        out.horizon = horizon;
        let n = horizon.samples();
        for buf in [&mut out.extended_input, &mut out.input] {
            buf.clear();
        }
        out.extended_state.clear();
        out.state.clear();
        out.margin.clear();
        let r = NE / K;
        for j in 0..n {
            // angles continuous along the path: on the branch of the sample before
            let previous = out.extended_state.last().map(|q| q.map(|x| x.value()));
            let at = sample_state(model, out.jets.at(j), horizon.time(j), j, previous.as_ref())?;
            out.state.push(at.extended_state.fixed_rows::<N>(0).into_owned());
            out.extended_state.push(at.extended_state);
            out.extended_input.push(at.extended_input);
            out.input.push(at.input);
            out.margin.push(at.margin);
        }
        out.left_limits.clear();
        for (j, jet) in out.jets.left_jets() {
            let qe = out.extended_state[j];
            let time = horizon.time(j);
            let ue = model.extended_input(&qe, &jet[r]).ok_or(TrajectoryError::Singular {
                sample: j,
                time,
                value: out.margin[j].value(),
            })?;
            out.left_limits.push((j, model.physical_input(&qe, &ue), ue));
        }
        Ok(())
    }
}

/// The Brunovsky state `eta = (xi, xi', ..., xi^(r-1))` of one jet (blocks of `K`).
pub(super) fn jet_eta<T: Real, const K: usize, const NE: usize>(jet: &[SVector<T, K>]) -> SVector<T, NE> {
    SVector::from_fn(|i, _| jet[i / K][i % K])
}

/// What the flatness maps give at one sample.
pub(super) struct SampleState<T, const K: usize, const NE: usize> {
    pub(super) extended_state: SVector<T, NE>,
    pub(super) extended_input: SVector<T, K>,
    pub(super) input: SVector<T, K>,
    pub(super) margin: T,
}

/// The extended state, extended input, physical input and singularity margin at half-step sample
/// `j` (time `time`) from its jet, each angle on the branch nearest `angles` (the extended state
/// of the sample before, or the same sample's in a value pass; atan2 jumps by 2 pi, derivatives
/// are unaffected).
pub(super) fn sample_state<M, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    jet: &[SVector<T, K>],
    time: f64,
    j: usize,
    angles: Option<&SVector<f64, NE>>,
) -> Result<SampleState<T, K, NE>, TrajectoryError>
where
    M: FlatSystem<N, K, NE>,
    T: Real,
{
    let r = NE / K;
    let eta = jet_eta::<T, K, NE>(jet);
    let v = jet[r];
    let mut qe = model.eta_to_extended(&eta);
    if let Some(previous) = angles {
        for &c in model.angle_components() {
            let turns = ((previous[c] - qe[c].value()) / std::f64::consts::TAU).round();
            if turns != 0.0 {
                qe[c] += T::cst(turns * std::f64::consts::TAU);
            }
        }
    }
    let margin = model.singularity_margin(&qe);
    if margin.value().is_nan() || margin.value() <= 1e-12 {
        return Err(TrajectoryError::Singular { sample: j, time, value: margin.value() });
    }
    let ue =
        model.extended_input(&qe, &v).ok_or(TrajectoryError::Singular { sample: j, time, value: margin.value() })?;
    let u = model.physical_input(&qe, &ue);
    if qe.iter().chain(ue.iter()).any(|x| !x.value().is_finite()) {
        return Err(TrajectoryError::NonFinite { what: "state or input", sample: j, time });
    }
    Ok(SampleState { extended_state: qe, extended_input: ue, input: u, margin })
}
