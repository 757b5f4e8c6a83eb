//! The closed loop (`[execution] control = "tracking"`): the true robot receives the inputs of
//! the feedback-linearising flat tracking law evaluated on the running estimate,
//!
//! `u_e = E(q_hat_e)^-1 (v_plan + K (eta_plan - eta_hat) - Gamma(q_hat_e))`,
//!
//! with `K` from pole locations ([`TrackingLaw`]), and the filter estimating it predicts with
//! the inputs applied (the tracking term is a known input: nothing is differentiated through the
//! law).
//!
//! The controller is a dynamic compensator: its state is the extension of `q` (unicycle `v`,
//! quadrotor `f, f'`), which it integrates itself and so knows exactly; its extended estimate is
//! `q_hat_e = (q_hat, extension)` with `q_hat` the filter's. Between two measurements it predicts
//! that estimate under its own law, which in Brunovsky coordinates is linear and solved exactly:
//! `eta_hat(t_i + s) = eta_plan(t_i + s) + exp(A_cl s) (eta_hat(t_i) - eta_plan(t_i))`,
//! `A_cl = A_b - B_b K`. The law is evaluated there at the integrator's stages `s = 0, dT/2, dT`
//! (the end as a left limit), and the physical inputs `u = physical_input(q_hat_e, u_e)` drive
//! the truth through the same RK4 step as open-loop.

use super::filter::{AppliedStep, Filter};
use super::run::{FilterSetup, measure};
use super::{ControlProtocol, EstimateError, Estimator, EstimatorKind};
use crate::linalg::brunovsky_exp;
use crate::model::{FlatSystem, rk4_step};
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::{DMatrix, SMatrix, SVector};
use rand::Rng;
use thiserror::Error;

/// Singularity margins at or below this value count as singular (as for the flat filters).
const SINGULAR_MARGIN: f64 = 1e-12;

/// How the true robot receives its inputs: the plan's open-loop, or a tracking law's.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// the planned physical inputs (the letter's)
    #[default]
    OpenLoop,
    /// the law on the running estimate of each run's filter
    Tracking(TrackingLaw),
}

impl Control {
    /// The protocol's name.
    pub fn protocol(&self) -> ControlProtocol {
        match self {
            Control::OpenLoop => ControlProtocol::OpenLoop,
            Control::Tracking(_) => ControlProtocol::Tracking,
        }
    }
}

/// The gains of the tracking law, from the closed-loop poles of every flat output's error
/// `e = xi_plan - xi`: `e^(r) + k_(r-1) e^(r-1) + ... + k_0 e = 0` has the roots `poles`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingLaw {
    poles: Vec<f64>,
    gains: Vec<f64>,
}

/// A law is written as its poles and read back through [`TrackingLaw::from_poles`].
impl serde::Serialize for TrackingLaw {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.poles.serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for TrackingLaw {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let poles = Vec::<f64>::deserialize(d)?;
        TrackingLaw::from_poles(&poles).map_err(serde::de::Error::custom)
    }
}

/// Poles a tracking law cannot have.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrackingError {
    /// Not one pole per derivative of a flat output.
    #[error("{count} poles given; the robot's relative degree is {degree}, so it needs {degree}")]
    Count {
        /// poles given
        count: usize,
        /// the robot's relative degree `r`
        degree: usize,
    },
    /// A pole that is not a finite negative number (the error would not decay).
    #[error("pole {index} = {value} is not strictly negative")]
    Unstable {
        /// position in the list
        index: usize,
        /// its value, 1/s
        value: f64,
    },
}

impl TrackingLaw {
    /// The law with these real poles (1/s), each strictly negative.
    pub fn from_poles(poles: &[f64]) -> Result<Self, TrackingError> {
        if poles.is_empty() {
            return Err(TrackingError::Count { count: 0, degree: 1 });
        }
        if let Some((index, &value)) = poles.iter().enumerate().find(|(_, p)| !(p.is_finite() && **p < 0.0)) {
            return Err(TrackingError::Unstable { index, value });
        }
        // prod (s - p): coefficients in increasing powers of s, the leading 1 dropped
        let mut coefficients = vec![1.0];
        for &p in poles {
            let mut next = vec![0.0; coefficients.len() + 1];
            for (power, &c) in coefficients.iter().enumerate() {
                next[power + 1] += c;
                next[power] -= p * c;
            }
            coefficients = next;
        }
        coefficients.pop();
        Ok(Self { poles: poles.to_vec(), gains: coefficients })
    }

    /// The default poles for relative degree `r`: the first `ceil(r / 2)` at -1, the others at
    /// -2 (unicycle -1, -2; quadrotor -1, -1, -2, -2).
    pub fn default_poles(relative_degree: usize) -> Vec<f64> {
        (0..relative_degree).map(|i| if i < relative_degree.div_ceil(2) { -1.0 } else { -2.0 }).collect()
    }

    /// The poles, 1/s.
    pub fn poles(&self) -> &[f64] {
        &self.poles
    }

    /// `k_0 .. k_(r-1)`: the gain on the error's `d`-th derivative is `k_d` (1/s^(r-d)).
    pub fn gains(&self) -> &[f64] {
        &self.gains
    }

    /// `Count` unless there is one pole per derivative for relative degree `degree`.
    pub fn check_degree(&self, degree: usize) -> Result<(), TrackingError> {
        match self.poles.len() == degree {
            true => Ok(()),
            false => Err(TrackingError::Count { count: self.poles.len(), degree }),
        }
    }

    /// `A_cl = A_b - B_b K` for `k` flat outputs: `eta` in blocks of `k` derivatives.
    fn closed_loop<const NE: usize>(&self, k: usize) -> SMatrix<f64, NE, NE> {
        let mut a = SMatrix::<f64, NE, NE>::zeros();
        for i in 0..NE - k {
            a[(i, i + k)] = 1.0;
        }
        for j in 0..k {
            for (d, gain) in self.gains.iter().enumerate() {
                a[(NE - k + j, d * k + j)] = -gain;
            }
        }
        a
    }
}

/// `exp(a s)` (dynamic storage: nalgebra's exponential of a generic `SMatrix` needs typenum).
fn exp<const NE: usize>(a: &SMatrix<f64, NE, NE>, s: f64) -> SMatrix<f64, NE, NE> {
    let e = DMatrix::from_fn(NE, NE, |i, j| a[(i, j)] * s).exp();
    SMatrix::from_fn(|i, j| e[(i, j)])
}

/// The compensator between two measurements: the law's transitions and its extension state.
pub(crate) struct Controller<const NE: usize> {
    gains: Vec<f64>,
    half: SMatrix<f64, NE, NE>,
    whole: SMatrix<f64, NE, NE>,
    open: SMatrix<f64, NE, NE>,
    /// the controller's extended state; its leading `n` components are replaced by `q_hat`
    extended: SVector<f64, NE>,
}

impl<const NE: usize> Controller<NE> {
    /// The compensator of `law` at the start of `traj` (its extension the plan's at `t0`).
    pub(crate) fn new<const N: usize, const K: usize>(law: &TrackingLaw, traj: &Trajectory<f64, N, K, NE>) -> Self {
        let (a, dt) = (law.closed_loop::<NE>(K), traj.horizon.step);
        Self {
            gains: law.gains.clone(),
            half: exp(&a, 0.5 * dt),
            whole: exp(&a, dt),
            open: brunovsky_exp::<NE>(K, dt),
            extended: traj.extended_state[0],
        }
    }

    /// The controller's extended state: `q_hat` at the last step's start, then its extension at
    /// the step's end (the compensator's own state).
    pub(crate) fn extended_state(&self) -> &SVector<f64, NE> {
        &self.extended
    }

    /// The inputs over step `i` of `traj` from the estimate `q_hat` at its start (the plan may
    /// change between steps: the compensator's state carries over).
    pub(crate) fn step<M, const N: usize, const K: usize>(
        &mut self,
        model: &M,
        traj: &Trajectory<f64, N, K, NE>,
        i: usize,
        q_hat: &SVector<f64, N>,
        filter: EstimatorKind,
    ) -> Result<AppliedStep<K, NE>, EstimateError>
    where
        M: FlatSystem<N, K, NE>,
    {
        self.extended.fixed_rows_mut::<N>(0).copy_from(q_hat);
        let offset = model.extended_to_eta(&self.extended) - traj.eta(2 * i);
        let (end, end_state) = (2 * i + 2, traj.extended_state[2 * i + 2]);
        let (e_end, gamma_end) = model.decoupling(&end_state);
        let planned_v_end = e_end * traj.extended_input_left(end) + gamma_end;
        let stages = [
            (2 * i, SMatrix::<f64, NE, NE>::identity(), traj.flat_input(2 * i)),
            (2 * i + 1, self.half, traj.flat_input(2 * i + 1)),
            (end, self.whole, planned_v_end),
        ];
        let mut applied = AppliedStep {
            inputs: [SVector::zeros(); 3],
            extended_inputs: [SVector::zeros(); 3],
            tracking_offset: (self.whole - self.open) * offset,
        };
        for (stage, (sample, transition, planned_v)) in stages.into_iter().enumerate() {
            let error = transition * offset;
            let qe = model.eta_to_extended(&(traj.eta(sample) + error));
            let v = planned_v
                - SVector::<f64, K>::from_fn(|j, _| {
                    self.gains.iter().enumerate().map(|(d, k)| k * error[d * K + j]).sum::<f64>()
                });
            let margin = model.singularity_margin(&qe);
            let ue = match model.extended_input(&qe, &v) {
                Some(ue) if margin > SINGULAR_MARGIN && ue.iter().all(|x| x.is_finite()) => ue,
                _ => return Err(EstimateError::SingularControl { filter, step: i, margin }),
            };
            applied.inputs[stage] = model.physical_input(&qe, &ue);
            applied.extended_inputs[stage] = ue;
            if stage == 2 {
                self.extended = qe;
            }
        }
        Ok(applied)
    }
}

/// A closed-loop run: the true states at `t_0 .. t_N` and the filter at `t_N`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingRun<const N: usize, const K: usize, const NE: usize> {
    /// the true states
    pub truth: Vec<SVector<f64, N>>,
    /// the filter that estimated them and drove the law
    pub filter: Filter<N, K, NE>,
}

/// Executes `traj` in closed loop: the truth from `q_true0`, the estimator `kind` from `q_hat0`,
/// the law on its estimate; after every step the truth is measured with noise drawn from `rng`
/// ([`measure`]: the draws of the open-loop run) and the filter updates.
pub fn run_tracking<M, S, R, const N: usize, const K: usize, const NE: usize>(
    kind: EstimatorKind,
    setup: &FilterSetup<'_, M, N, NE, S>,
    traj: &Trajectory<f64, N, K, NE>,
    law: &TrackingLaw,
    q_true0: &SVector<f64, N>,
    q_hat0: &SVector<f64, N>,
    rng: &mut R,
) -> Result<TrackingRun<N, K, NE>, EstimateError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    R: Rng + ?Sized,
{
    let (model, steps) = (setup.model, traj.horizon.steps);
    if traj.len() != 2 * steps + 1 {
        return Err(EstimateError::Dimension {
            what: "trajectory samples",
            expected: 2 * steps + 1,
            found: traj.len(),
        });
    }
    law.check_degree(model.relative_degree())?;
    let mut filter = Filter::start(kind, setup, traj, q_hat0)?;
    let mut controller = Controller::new(law, traj);
    let mut truth = Vec::with_capacity(steps + 1);
    truth.push(*q_true0);
    let mut q = *q_true0;
    for i in 0..steps {
        let applied = controller.step(model, traj, i, &filter.q_hat(), kind)?;
        let [u0, u_mid, u1] = &applied.inputs;
        q = rk4_step(model, &q, u0, u_mid, u1, traj.horizon.step);
        truth.push(q);
        let z = measure(model, setup.sensor, &q, rng);
        filter.predict(model, traj, i, &applied)?;
        filter.update(model, setup.sensor, &z)?;
    }
    Ok(TrackingRun { truth, filter })
}

#[cfg(test)]
#[path = "tracking_tests.rs"]
mod tests;
