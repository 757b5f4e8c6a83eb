//! Reference Gramians that validate the others (docs/design.md section 8), public so that users can
//! check a model of their own the same way: the exact Gramian of the extended state `q_e`,
//! integrated in `q_e` coordinates ([`extended_gramian`]) and in Brunovsky coordinates
//! ([`eta_exact_gramian`]), the closed-form quadrature of letter eq. (9)
//! ([`brunovsky_quadrature`]) and the information-ODE integrator itself
//! ([`integrate_information`]). None of them is on the planner's hot path.

pub use super::brunovsky::brunovsky_quadrature;
pub use super::integrate::{OdeGrid, dense_pattern, integrate_information};

use super::measurement::{eta_information, state_information};
use super::{GramianError, Information};
use crate::linalg::congruence;
use crate::model::FlatSystem;
use crate::real::jacobian;
use crate::sensor::Sensor;
use crate::tangent::Tangent;
use crate::trajectory::Trajectory;
use nalgebra::{Const, SMatrix};

/// Exact Gramian of the extended state `q_e` by the information ODE of the extended system
/// (`u_e` known, prior `blkdiag(P0, extra)^-1`). Its leading `n x n` block equals the `as` Gramian
/// (the extra states do not feed back into `q`'s measurements). Validation only: `f64`.
pub fn extended_gramian<M, S, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    traj: &Trajectory<f64, N, K, NE>,
) -> Result<SMatrix<f64, NE, NE>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    let jumps: Vec<usize> = traj.left_limits.iter().map(|l| l.0).collect();
    let mut failure = None;
    let pattern = dense_pattern(NE);
    let grid = OdeGrid { steps: traj.horizon.steps, h: traj.horizon.step, pattern: &pattern, jumps: &jumps };
    let g = integrate_information(info.extended_prior, &grid, |j, left| {
        let ue = if left { traj.extended_input_left(j) } else { &traj.extended_input[j] };
        let ue = ue.map(Tangent::<f64, Const<NE>>::from_re);
        let a = jacobian(|qe| model.extended_dynamics(qe, &ue), &traj.extended_state[j]);
        let mut w = SMatrix::<f64, NE, NE>::zeros();
        let q = traj.extended_state[j].fixed_rows::<N>(0).into_owned();
        match state_information(model, info, &q, j, traj.horizon.time(j)) {
            Ok(m) => w.fixed_view_mut::<N, N>(0, 0).copy_from(&m),
            Err(e) => {
                failure.get_or_insert(e);
            }
        }
        (a, w)
    });
    failure.map_or(Ok(g), Err)
}

/// Exact Gramian of `q_e` integrated in Brunovsky coordinates: transition of
/// `d eta' = (A_b + B_b dv/d eta |u_e) d eta`, `H_eta = H J_eta`, prior mapped by `J_eta(t0)`, then
/// mapped back with `J_eta(t_f)^-1`. Equals [`extended_gramian`] up to the integrator's error,
/// independently of eq. (21)'s approximation. Validation only: `f64`.
pub fn eta_exact_gramian<M, S, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    traj: &Trajectory<f64, N, K, NE>,
) -> Result<SMatrix<f64, NE, NE>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    let j0 = model.eta_jacobian(&traj.eta(0));
    let prior = congruence(&j0, &info.extended_prior);
    let mut failure = None;
    let jumps: Vec<usize> = traj.left_limits.iter().map(|l| l.0).collect();
    let pattern = dense_pattern(NE);
    let grid = OdeGrid { steps: traj.horizon.steps, h: traj.horizon.step, pattern: &pattern, jumps: &jumps };
    let g = integrate_information(prior, &grid, |j, left| {
        let ue = if left { traj.extended_input_left(j) } else { &traj.extended_input[j] };
        let ue = ue.map(Tangent::<f64, Const<NE>>::from_re);
        let dv = jacobian(
            |e| {
                let qe = model.eta_to_extended(e);
                let (em, gamma) = model.decoupling(&qe);
                em * ue + gamma
            },
            &traj.eta(j),
        );
        let mut a = SMatrix::<f64, NE, NE>::zeros();
        for i in 0..NE - K {
            a[(i, i + K)] = 1.0;
        }
        for r in 0..K {
            for c in 0..NE {
                a[(NE - K + r, c)] = dv[(r, c)];
            }
        }
        let w = match eta_information(model, info, traj, j, 0.0) {
            Ok(w) => w,
            Err(e) => {
                failure.get_or_insert(e);
                SMatrix::zeros()
            }
        };
        (a, w)
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let d = model.eta_jacobian_inverse(&traj.extended_state[traj.last()]);
    Ok(congruence(&d, &g))
}
