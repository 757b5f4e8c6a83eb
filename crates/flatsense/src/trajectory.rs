//! The planned trajectory as a value object: control points in, states and inputs out
//! (DESIGN.md section 2: spline -> timing law -> flat jets -> states and inputs).

use crate::Real;
use crate::model::FlatSystem;
use crate::real::Grad;
use crate::spline::BSpline;
use crate::timing::{
    Horizon, JetTangents, JetWorkspace, Jets, TimingError, TimingLaw, flat_jets, flat_jets_partial, flat_jets_reusing,
};
use nalgebra::SVector;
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

/// Builds [`Trajectory`] values, holding the work memory (allocate once, sample many times).
#[derive(Debug, Clone)]
pub struct Sampler {
    spline: BSpline,
    law: TimingLaw,
    horizon: Horizon,
    workspace: JetWorkspace,
    order: usize,
}

impl Sampler {
    /// A sampler for curves of `spline`, timed by `law` over `horizon`, with jets up to `order`
    /// (the model's relative degree).
    pub fn new(spline: BSpline, law: TimingLaw, horizon: Horizon, order: usize) -> Self {
        let workspace = JetWorkspace::new();
        Self { spline, law, horizon, workspace, order }
    }

    /// The spline basis.
    pub fn spline(&self) -> &BSpline {
        &self.spline
    }

    /// The same sampler over the first `steps` steps of its horizon (`T`, `dT` and the timing law
    /// unchanged; at most the full horizon): its samples are the full horizon's samples at
    /// `t <= steps dT`, bit for bit (the arc-length solve and the angle unwrapping run forward in
    /// time), so a violation it finds is one of the full trajectory.
    pub fn prefix(&self, steps: usize) -> Sampler {
        let mut prefix = self.clone();
        prefix.horizon.steps = steps.min(self.horizon.steps);
        prefix
    }

    /// The horizon.
    pub fn horizon(&self) -> &Horizon {
        &self.horizon
    }

    /// The timing law.
    pub fn law(&self) -> &TimingLaw {
        &self.law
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
        flat_jets(&self.spline, points, &self.law, &self.horizon, self.order, &mut self.workspace, &mut out.jets)?;
        self.states_and_inputs(model, out)
    }

    /// [`Self::sample`] for a gradient pass, reusing the jets' derivative parts of the pass
    /// before when they cannot have changed ([`flat_jets_reusing`]): the same trajectory.
    pub fn sample_reusing<M, const W: usize, const N: usize, const K: usize, const NE: usize>(
        &mut self,
        model: &M,
        points: &[SVector<Grad<W>, K>],
        kept: &mut JetTangents<W, K>,
        out: &mut Trajectory<Grad<W>, N, K, NE>,
    ) -> Result<(), TrajectoryError>
    where
        M: FlatSystem<N, K, NE>,
    {
        let (spline, law, horizon) = (&self.spline, &self.law, &self.horizon);
        flat_jets_reusing(spline, points, law, horizon, self.order, &mut self.workspace, kept, None, &mut out.jets)?;
        self.states_and_inputs(model, out)
    }

    /// [`Self::sample_reusing`] where only some samples need derivatives, for a model whose
    /// sensed position is its flat output ([`FlatSystem::flat_output_is_position`]): the
    /// positions at every sample, and the jets, states, inputs and margins at the samples
    /// `wanted` (sorted), by the same operations as a full pass (bit for bit). `reference` is
    /// this sampler's `f64` trajectory of the control points' values: its jets give the values,
    /// its angles the branch of each wanted sample's.
    pub fn sample_partial<M, const W: usize, const N: usize, const K: usize, const NE: usize>(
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
        let (spline, law, horizon, order) = (&self.spline, &self.law, &self.horizon, self.order);
        let ws = &mut self.workspace;
        let (zeroth, jets, scratch) = (&mut out.zeroth, &mut out.jets, &mut out.scratch);
        out.curve_length = flat_jets_partial(
            spline,
            points,
            law,
            horizon,
            order,
            ws,
            kept,
            &reference.jets,
            wanted,
            zeroth,
            jets,
            scratch,
        )?;
        out.horizon = self.horizon;
        out.order = order;
        let n = self.horizon.samples();
        out.samples.clear();
        out.samples.extend(wanted.iter().copied().filter(|&j| j < n));
        out.extended_state.clear();
        out.extended_input.clear();
        out.input.clear();
        out.state.clear();
        out.margin.clear();
        for (i, &j) in out.samples.iter().enumerate() {
            let angles = reference.extended_state.get(j).map(|q| q.map(|x| x.value()));
            let jet = &out.jets[i * (order + 1)..(i + 1) * (order + 1)];
            let at = sample_state(model, jet, self.horizon.time(j), j, angles.as_ref())?;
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
        out.horizon = self.horizon;
        let n = self.horizon.samples();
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
            let at = sample_state(model, out.jets.at(j), self.horizon.time(j), j, previous.as_ref())?;
            out.state.push(at.extended_state.fixed_rows::<N>(0).into_owned());
            out.extended_state.push(at.extended_state);
            out.extended_input.push(at.extended_input);
            out.input.push(at.input);
            out.margin.push(at.margin);
        }
        out.left_limits.clear();
        for (j, jet) in out.jets.left_jets() {
            let qe = out.extended_state[j];
            let time = self.horizon.time(j);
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
fn jet_eta<T: Real, const K: usize, const NE: usize>(jet: &[SVector<T, K>]) -> SVector<T, NE> {
    SVector::from_fn(|i, _| jet[i / K][i % K])
}

/// What the flatness maps give at one sample.
struct SampleState<T, const K: usize, const NE: usize> {
    extended_state: SVector<T, NE>,
    extended_input: SVector<T, K>,
    input: SVector<T, K>,
    margin: T,
}

/// The extended state, extended input, physical input and singularity margin at half-step sample
/// `j` (time `time`) from its jet, each angle on the branch nearest `angles` (the extended state
/// of the sample before, or the same sample's in a value pass; atan2 jumps by 2 pi, derivatives
/// are unaffected).
fn sample_state<M, T, const N: usize, const K: usize, const NE: usize>(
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

/// A trajectory with its states and inputs at some samples only ([`Sampler::sample_partial`]):
/// what a gradient pass needs when the objective reads only the positions and the end points
/// (the `as-fl*` Gramians of a model whose position is its flat output) and the constraint rows
/// it differentiates are few.
#[derive(Debug, Clone)]
pub struct PartialTrajectory<T, const N: usize, const K: usize, const NE: usize> {
    /// the horizon sampled
    pub horizon: Horizon,
    /// the jets' highest order `r`
    pub order: usize,
    /// the flat output `xi(t_j)` (the position) at every half-step sample
    pub zeroth: Vec<SVector<T, K>>,
    /// the samples below hold jets, states and inputs for (increasing)
    pub samples: Vec<usize>,
    /// the jets `xi..xi^(r)` at each of `samples` (`r + 1` entries each; right limits on a knot)
    pub jets: Vec<SVector<T, K>>,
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
    /// the curve length, when the pass computed it (not when the uniform law's kept derivative
    /// parts served: no constraint reads it then)
    pub curve_length: Option<T>,
    /// work memory: all jets, when they had to be evaluated in dual numbers
    scratch: Jets<T, K>,
}

impl<T: Real, const N: usize, const K: usize, const NE: usize> PartialTrajectory<T, N, K, NE> {
    /// Empty buffers.
    pub fn new() -> Self {
        Self {
            horizon: Horizon::new(1.0, 1.0),
            order: 0,
            zeroth: Vec::new(),
            samples: Vec::new(),
            jets: Vec::new(),
            extended_state: Vec::new(),
            extended_input: Vec::new(),
            state: Vec::new(),
            input: Vec::new(),
            margin: Vec::new(),
            curve_length: None,
            scratch: Jets::new(),
        }
    }

    /// Where half-step sample `j` is in [`Self::samples`], if there.
    pub fn index_of(&self, j: usize) -> Option<usize> {
        self.samples.binary_search(&j).ok()
    }

    /// The jet at half-step sample `j`, if sampled.
    pub fn jet(&self, j: usize) -> Option<&[SVector<T, K>]> {
        let w = self.order + 1;
        self.index_of(j).map(|i| &self.jets[i * w..(i + 1) * w])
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
    /// the planar position at half-step sample `j`
    fn position(&self, j: usize) -> SVector<T, 2>;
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
    fn position(&self, j: usize) -> SVector<T, 2> {
        SVector::from_fn(|d, _| self.state[j][d])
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
    /// The flat output (the position, [`FlatSystem::flat_output_is_position`]).
    fn position(&self, j: usize) -> SVector<T, 2> {
        SVector::from_fn(|d, _| self.zeroth[j][d])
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
