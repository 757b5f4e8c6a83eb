//! Method `as` (\[11\]): `G(t0) = P0^-1`, `G' = -A^T G - G A + H^T W H` along the planned trajectory
//! by RK4 with step `dT` (stages at the half-step samples); `G(t_f) = G_c(-inf, t_f)`.

use super::measurement::{state_information, state_information_gradient};
use super::{
    CoefficientSensitivities, GramianError, Information, Method, OdeGrid, information_adjoint, integrate_information,
};
use crate::Real;
use crate::error::Error;
use crate::model::FlatSystem;
use crate::objective::{Spectrum, spectrum_sensitivity};
use crate::real::{Grad, derivative_of};
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::{SMatrix, SVector};
use num_dual::{Dual, Dual64};

/// The entries of `A = df/dq` that are not structurally zero: those non-zero at a generic point
/// (irrational coordinates), so the information ODE skips the rest.
pub fn dynamics_pattern<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    model: &M,
) -> Vec<(usize, usize)> {
    let q = SVector::<f64, N>::from_fn(|i, _| 0.6113 + 0.2791 * i as f64);
    let u = SVector::<f64, K>::from_fn(|i, _| 4.6692 + 0.5281 * i as f64);
    let a = model.dynamics_jacobian(&q, &u);
    let mut out = Vec::new();
    for k in 0..N {
        for i in 0..N {
            if a[(k, i)] != 0.0 || !a[(k, i)].is_finite() {
                out.push((k, i));
            }
        }
    }
    out
}

/// The pairs `(i, m)` for which column `i` of `A = df/dq` may depend on the variable `z_m` of
/// `z = (q, u)` (`m < N`: `q_m`; `m >= N`: `u_(m - N)`), i.e. `d^2 f / dq_i dz_m` is non-zero at
/// either of two generic points (as for [`dynamics_pattern`]). The adjoint gradient of method `as`
/// needs exactly these second derivatives (unicycle: `(theta, theta)`, `(theta, v)`).
pub(crate) fn dynamics_curvature_pattern<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    pattern: &[(usize, usize)],
) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for column in 0..N {
        if !pattern.iter().any(|&(_, i)| i == column) {
            continue;
        }
        for m in 0..N + K {
            let varies = [0.0, 0.3719].iter().any(|&shift| {
                let q = SVector::<f64, N>::from_fn(|i, _| 0.6113 + shift + 0.2791 * i as f64);
                let u = SVector::<f64, K>::from_fn(|i, _| 4.6692 - shift + 0.5281 * i as f64);
                let f = second_derivative(model, &q, &u, column, m);
                pattern.iter().any(|&(k, i)| i == column && (f[k] != 0.0 || !f[k].is_finite()))
            });
            if varies {
                out.push((column, m));
            }
        }
    }
    out
}

/// `d^2 f / dq_i dz_m` at `(q, u)` by hyper-dual numbers (nested scalar duals).
fn second_derivative<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    q: &SVector<f64, N>,
    u: &SVector<f64, K>,
    i: usize,
    m: usize,
) -> SVector<f64, N> {
    let mut qd = q.map(|x| Dual::from_re(Dual64::from_re(x)));
    let mut ud = u.map(|x| Dual::from_re(Dual64::from_re(x)));
    qd[i].eps = Dual64::from_re(1.0);
    if m < N {
        qd[m].re.eps = 1.0;
    } else {
        ud[m - N].re.eps = 1.0;
    }
    model.dynamics(&qd, &ud).map(|x| x.eps.eps)
}

/// The exact Gramian `G_c(-inf, t_f)` of `q` (method `as`).
pub fn as_gramian<M, S, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    pattern: &[(usize, usize)],
    traj: &Trajectory<T, N, K, NE>,
) -> Result<SMatrix<T, N, N>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    T: Real,
{
    let mut failure = None;
    let h = traj.horizon.step;
    let jumps: Vec<usize> = traj.left_limits.iter().map(|l| l.0).collect();
    let grid = OdeGrid { steps: traj.horizon.steps, h, pattern, jumps: &jumps };
    let g = integrate_information(info.prior.map(T::cst), &grid, |j, left| {
        let q = &traj.state[j];
        let u = if left { traj.input_left(j) } else { &traj.input[j] };
        let a = model.dynamics_jacobian(q, u);
        let w = match state_information(model, info, q, j, traj.horizon.time(j)) {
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
    if g.iter().any(|x| !x.value().is_finite()) {
        return Err(GramianError::NonFinite { method: Method::As });
    }
    Ok(g)
}

/// Method `as` with the gradient of `||G||_mu` by the adjoint of the information ODE
/// ([`information_adjoint`]): `G(t_f)` is integrated in `f64` from the values of the dual
/// trajectory `traj`, its sensitivity is propagated back to `dJ/dA_j` and `dJ/dQ_j` at every
/// sample, and those are contracted with the local derivatives of `A(q, u)` and `Q(q)` (small
/// `f64` duals over `q` and `u`) and the `W` tangents `dq_j`, `du_j` that `traj` carries. The
/// forward-mode alternative pushes `W`-wide duals through every RK4 stage.
pub(crate) fn as_gramian_gradient<M, S, const N: usize, const K: usize, const NE: usize, const W: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    pattern: &[(usize, usize)],
    curvature: &[(usize, usize)],
    traj: &Trajectory<Grad<W>, N, K, NE>,
    mu: f64,
    work: &mut CoefficientSensitivities<N>,
) -> Result<(Spectrum, SVector<f64, W>), Error>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    let mut failure = None;
    let mut spectrum_found = None;
    let jumps: Vec<usize> = traj.left_limits.iter().map(|l| l.0).collect();
    let grid = OdeGrid { steps: traj.horizon.steps, h: traj.horizon.step, pattern, jumps: &jumps };
    let result = information_adjoint(
        info.prior,
        &grid,
        |j, left, a, w| {
            let q = traj.state[j].map(|x| x.re);
            let u = if left { traj.input_left(j) } else { &traj.input[j] }.map(|x| x.re);
            *w = state_information(model, info, &q, j, traj.horizon.time(j)).unwrap_or_else(|e| {
                failure.get_or_insert(e);
                SMatrix::zeros()
            });
            *a = model.dynamics_jacobian(&q, &u);
        },
        |g| {
            if g.iter().any(|x| !x.is_finite()) {
                return Err(Error::from(GramianError::NonFinite { method: Method::As }));
            }
            let (s, sensitivity) = spectrum_sensitivity(g, mu)?;
            spectrum_found = Some(s);
            Ok(sensitivity)
        },
        work,
    );
    if let Some(e) = failure {
        return Err(e.into());
    }
    result?;
    let spectrum = spectrum_found.ok_or(GramianError::NonFinite { method: Method::As })?;
    let mut gradient = SVector::<f64, W>::zeros();
    let local = LocalGradient { model, info, pattern, curvature };
    for (j, (a_bar, q_bar)) in work.samples.iter().enumerate() {
        gradient += local.along(&traj.state[j], &traj.input[j], a_bar, q_bar);
    }
    for (j, a_bar, q_bar) in &work.left {
        gradient += local.along(&traj.state[*j], traj.input_left(*j), a_bar, q_bar);
    }
    Ok((spectrum, gradient))
}

/// What the local gradients of method `as` read: the model, the sensor and priors, the sparsity of
/// `A` and the second derivatives of `f` that may be non-zero.
struct LocalGradient<'a, M, S, const N: usize, const NE: usize> {
    model: &'a M,
    info: &'a Information<N, NE, S>,
    pattern: &'a [(usize, usize)],
    curvature: &'a [(usize, usize)],
}

impl<M, S: Sensor, const N: usize, const NE: usize> LocalGradient<'_, M, S, N, NE> {
    /// `d (<A_bar, A(q, u)> + <Q_bar, Q(q)>)` along the `W` tangents of `q` and `u`.
    ///
    /// The local gradient over `z = (q, u)` is formed in `f64` first, from the second derivatives
    /// `d^2 f / dq_i dz_m` of the `curvature` pattern (hyper-dual numbers, one cheap evaluation of
    /// `f` each) and the gradient of `<Q_bar, Q>` over the position; it is then chained with the
    /// `W` tangents the dual trajectory carries.
    fn along<const K: usize, const W: usize>(
        &self,
        q: &SVector<Grad<W>, N>,
        u: &SVector<Grad<W>, K>,
        a_bar: &SMatrix<f64, N, N>,
        q_bar: &SMatrix<f64, N, N>,
    ) -> SVector<f64, W>
    where
        M: FlatSystem<N, K, NE>,
    {
        let Self { model, info, pattern, curvature } = *self;
        let (qv, uv) = (q.map(|x| x.re), u.map(|x| x.re));
        let mut out = SVector::<f64, W>::zeros();
        let mut chain = |m: usize, weight: f64| {
            if weight != 0.0 {
                out += derivative_of(if m < N { &q[m] } else { &u[m - N] }) * weight;
            }
        };
        for &(column, m) in curvature {
            let f = second_derivative(model, &qv, &uv, column, m);
            let weight: f64 = pattern.iter().filter(|&&(_, i)| i == column).map(|&(k, i)| a_bar[(k, i)] * f[k]).sum();
            chain(m, weight);
        }
        if let Some(dq) = state_information_gradient(model, info, &qv, q_bar) {
            for (m, &weight) in dq.iter().enumerate() {
                chain(m, weight);
            }
        }
        out
    }
}
