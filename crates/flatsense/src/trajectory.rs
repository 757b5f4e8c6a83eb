//! The planned trajectory as a value object: control points in, states and inputs out
//! (DESIGN.md section 2: spline -> timing law -> flat jets -> states and inputs).

use crate::Real;
use crate::model::FlatSystem;
use crate::real::Grad;
use crate::spline::BSpline;
use crate::timing::{Horizon, JetTangents, JetWorkspace, Jets, TimingError, TimingLaw, flat_jets, flat_jets_reusing};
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
        flat_jets_reusing(spline, points, law, horizon, self.order, &mut self.workspace, kept, &mut out.jets)?;
        self.states_and_inputs(model, out)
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
            let time = self.horizon.time(j);
            let jet = out.jets.at(j);
            let mut eta = SVector::<T, NE>::zeros();
            for (m, block) in jet.iter().take(r).enumerate() {
                for d in 0..K {
                    eta[m * K + d] = block[d];
                }
            }
            let v = jet[r];
            let mut qe = model.eta_to_extended(&eta);
            // angles continuous along the path (atan2 jumps by 2 pi; derivatives are unaffected)
            if let Some(previous) = out.extended_state.last() {
                for &c in model.angle_components() {
                    let turns = ((previous[c].value() - qe[c].value()) / std::f64::consts::TAU).round();
                    if turns != 0.0 {
                        qe[c] += T::cst(turns * std::f64::consts::TAU);
                    }
                }
            }
            let margin = model.singularity_margin(&qe);
            if margin.value().is_nan() || margin.value() <= 1e-12 {
                return Err(TrajectoryError::Singular { sample: j, time, value: margin.value() });
            }
            let ue = model.extended_input(&qe, &v).ok_or(TrajectoryError::Singular {
                sample: j,
                time,
                value: margin.value(),
            })?;
            let u = model.physical_input(&qe, &ue);
            if qe.iter().chain(ue.iter()).any(|x| !x.value().is_finite()) {
                return Err(TrajectoryError::NonFinite { what: "state or input", sample: j, time });
            }
            out.state.push(qe.fixed_rows::<N>(0).into_owned());
            out.extended_state.push(qe);
            out.extended_input.push(ue);
            out.input.push(u);
            out.margin.push(margin);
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
        let jet = self.jets.at(j);
        SVector::from_fn(|i, _| jet[i / K][i % K])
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
