//! Methods `as-fl`, `as-fl-brunovsky`, `as-fl-corrected` (letter Prop. 3, eq. 21, and docs/design.md
//! section 5).
//!
//! With `delta = t0 - t_f` and `s = tau - t_f`:
//! `G^eta(t0, t_f) = integral exp(A_b^T s) H_eta^T W H_eta exp(A_b s) ds` (eq. 9) by Simpson's
//! rule on the half-step grid; prior `G^eta(-inf, t0) = J_eta(t0)^T P_qe0^-1 J_eta(t0)`;
//! `G^qe(-inf, t_f) = J_eta(t_f)^-T (Phi^T G^eta(-inf, t0) Phi + G^eta(t0, t_f)) J_eta(t_f)^-1`,
//! whose leading `n x n` block is returned.

use super::measurement::{eta_information, measurement_factor, position_jacobian};
use super::{GramianError, Information, Method};
use crate::Real;
use crate::error::Error;
use crate::linalg::{brunovsky_exp, brunovsky_input_gain, congruence, lift};
use crate::model::FlatSystem;
use crate::objective::{Spectrum, spectrum_sensitivity};
use crate::real::{Grad, derivative_of, unit};
use crate::sensor::{Sensed, Sensor, pose_information};
use crate::trajectory::{FlatPath, Trajectory};
use nalgebra::{SMatrix, SVector};
use num_dual::{Dual, Dual64};

/// `W(p)` of a position-reading sensor at the position of half-step sample `j` (the flat
/// quadrature's `2 x 2` blocks).
fn position_information_at<M, S, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    traj: &Trajectory<T, N, K, NE>,
    j: usize,
) -> Result<SMatrix<T, 2, 2>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    T: Real,
{
    let q = &traj.state[j];
    let [x, y] = model.position_components();
    pose_information(&info.sensor, &SVector::<T, 2>::new(q[x], q[y]))
        .ok_or(GramianError::ThroughMarker { sample: j, time: traj.horizon.time(j) })
}

/// `G^eta(t0, t_f)` (letter eq. 9) by Simpson's rule on the half-step grid, the transition being
/// `exp(A_b (tau - t_f))` in closed form.
pub fn brunovsky_quadrature<M, S, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    traj: &Trajectory<T, N, K, NE>,
) -> Result<SMatrix<T, NE, NE>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    T: Real,
{
    let last = traj.last();
    let tf = traj.horizon.time(last);
    let h = traj.horizon.step;
    let mut g = SMatrix::<T, NE, NE>::zeros();
    // a position that is the flat output, seen alone, has the constant H_eta = [I 0] (no
    // Jacobian per sample)
    let flat = matches!(Sensed::of(model, &info.sensor), Sensed::Position(_))
        && is_flat_position::<K, NE>(&position_jacobian(model, &traj.eta(0)).map(|x| x.value()));
    for j in 0..=last {
        let weight = simpson_weight(j, last, h);
        let s = traj.horizon.time(j) - tf;
        if flat {
            add_kronecker(&mut g, &powers::<NE>(s, K), &position_information_at(model, info, traj, j)?, weight);
        } else {
            g += eta_information(model, info, traj, j, s)? * T::cst(weight);
        }
    }
    if flat {
        g.fill_lower_triangle_with_upper_triangle();
    }
    Ok(g)
}

/// The Gramian of `q` by letter eq. (21) in the variant `method` (`as-fl`, `as-fl-brunovsky` or
/// `as-fl-corrected`; `as` is rejected with `None`).
pub fn as_fl_gramian<M, S, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    traj: &Trajectory<T, N, K, NE>,
    method: Method,
) -> Option<Result<SMatrix<T, N, N>, GramianError>>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    T: Real,
{
    if method == Method::As {
        return None;
    }
    Some(as_fl_inner(model, info, traj, method))
}

fn as_fl_inner<M, S, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    traj: &Trajectory<T, N, K, NE>,
    method: Method,
) -> Result<SMatrix<T, N, N>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    T: Real,
{
    let quadrature = brunovsky_quadrature(model, info, traj)?;
    end_point_map(model, info, traj, method, quadrature)
}

/// Letter eq. (21) around a given quadrature `G^eta(t0, t_f)`: the prior mapped by `J_eta(t0)` and
/// `Phi_eta`, then everything by `J_eta(t_f)^-1`; the leading `n x n` block.
fn end_point_map<M, S, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    traj: &Trajectory<T, N, K, NE>,
    method: Method,
    quadrature: SMatrix<T, NE, NE>,
) -> Result<SMatrix<T, N, N>, GramianError>
where
    M: FlatSystem<N, K, NE>,
    T: Real,
{
    let last = traj.last();
    let j0 = model.eta_jacobian(&traj.eta(0));
    let prior_eta = congruence(&j0, &info.extended_prior.map(T::cst));
    let end = (&traj.eta(last), &traj.flat_input(last), &traj.extended_state[last]);
    let phi = transition(model, traj.horizon.time(last), end, method);
    let g_eta = congruence(&phi, &prior_eta) + quadrature;
    let d = model.eta_jacobian_inverse(&traj.extended_state[last]);
    let g = congruence(&d, &g_eta).fixed_view::<N, N>(0, 0).into_owned();
    if g.iter().any(|x| !x.value().is_finite()) {
        return Err(GramianError::NonFinite { method });
    }
    Ok(g)
}

/// `Phi_eta` of eq. (21) in the variant `method`, `delta = t0 - t_f`: `exp(A_b delta)` plus
/// `Y Z` (`as-fl`), minus `Y E Z` (`as-fl-corrected`), or alone (`as-fl-brunovsky`).
fn transition<M, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    tf: f64,
    end: (&SVector<T, NE>, &SVector<T, K>, &SVector<T, NE>),
    method: Method,
) -> SMatrix<T, NE, NE>
where
    M: FlatSystem<N, K, NE>,
    T: Real,
{
    let (eta, v, final_state) = end;
    let delta = -tf;
    let exp = lift::<T, NE, NE>(&brunovsky_exp::<NE>(K, delta));
    if method == Method::AsFlBrunovsky {
        return exp;
    }
    let y = lift::<T, NE, K>(&brunovsky_input_gain::<NE, K>(delta));
    let z = model.input_sensitivity(eta, v);
    match method {
        Method::AsFlCorrected => exp - y * model.decoupling(final_state).0 * z,
        _ => exp + y * z,
    }
}

/// Simpson weight of half-step sample `j` of `0..=last` with step `h`.
fn simpson_weight(j: usize, last: usize, h: f64) -> f64 {
    if j == 0 || j == last {
        h / 6.0
    } else if j % 2 == 1 {
        4.0 * h / 6.0
    } else {
        2.0 * h / 6.0
    }
}

/// Methods `as-fl*` with the gradient of `||G||_mu` along the `W` directions of the dual
/// trajectory, for models whose position is linear in `eta` (`H_eta` then depends on the path
/// only through `W(p)`; the caller checks it). `measurement` is work memory.
///
/// Reverse mode through eq. (21): with `S = d ||G||_mu / d G` and `G = D^T M D` (`D` = the first
/// `n` columns of `J_eta(t_f)^-1`, `M = Phi^T P Phi + Q`, `P = J_eta(t0)^T P_qe0^-1 J_eta(t0)`,
/// `Q` the quadrature), the gradient is the sum of `2 <M D S, dD>`, `2 <P Phi S_eta, dPhi>`,
/// `2 <P_qe0^-1 J_eta(t0) Phi S_eta Phi^T, dJ_eta(t0)>` and `<S_eta, dQ>`, with
/// `S_eta = D S D^T`: the end-point matrices `J_eta(t0)`, `Phi`, `D` are
/// differentiated in forward mode (a few samples), every product between them is in `f64`, and
/// the quadrature, a sum of `2N + 1` per-sample terms, is contracted at each sample with
/// `d (w_j L_j^T W(p_j) L_j)`, `L_j = H_eta exp(A_b (t_j - t_f))`, through the gradient of `W`
/// over the position.
pub(crate) fn as_fl_gramian_gradient<M, S, P, const N: usize, const K: usize, const NE: usize, const W: usize>(
    model: &M,
    info: &Information<N, NE, S>,
    traj: &P,
    method: Method,
    mu: f64,
    measurement: &mut Vec<SMatrix<Grad<2>, 2, 2>>,
) -> Result<(Spectrum, SVector<f64, W>), Error>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
    P: FlatPath<Grad<W>, N, K, NE>,
{
    let last = traj.last_sample();
    let horizon = *traj.horizon();
    let tf = horizon.time(last);
    let h = horizon.step;
    let unsampled = |sample: usize| GramianError::Unsampled { sample };
    let final_state = traj.extended_state_at(last).ok_or(unsampled(last))?;
    let (eta_first, eta_last) = (traj.eta_at(0).ok_or(unsampled(0))?, traj.eta_at(last).ok_or(unsampled(last))?);
    let v_last = traj.flat_input_at(last).ok_or(unsampled(last))?;
    let eta0 = eta_first.map(|x| x.re);
    let components = model.position_components();
    let jp = position_jacobian(model, &eta0);
    let factor = |j: usize| measurement_factor::<f64, 2, K, NE>(&jp, horizon.time(j) - tf);
    let flat_position = is_flat_position::<K, NE>(&jp);
    // W(p_j) with its gradient over the position, kept for the reverse sweep below
    measurement.clear();
    let mut quadrature = SMatrix::<f64, NE, NE>::zeros();
    for j in 0..=last {
        let position = traj.position(j, components);
        let p = SVector::<Grad<2>, 2>::from_fn(|d, _| unit(position[d].re, d));
        let w = pose_information(&info.sensor, &p)
            .ok_or(GramianError::ThroughMarker { sample: j, time: horizon.time(j) })?;
        let weight = simpson_weight(j, last, h);
        if flat_position {
            add_kronecker(&mut quadrature, &powers::<NE>(horizon.time(j) - tf, K), &w.map(|x| x.re), weight);
        } else {
            quadrature += congruence(&factor(j), &w.map(|x| x.re)) * weight;
        }
        measurement.push(w);
    }
    if flat_position {
        // only the upper triangle was accumulated
        quadrature.fill_lower_triangle_with_upper_triangle();
    }

    // the end-point maps: dual matrices, their values, and the Gramian in f64
    let j0 = model.eta_jacobian(&eta_first);
    let j0_value = j0.map(|x| x.re);
    let prior_eta = congruence(&j0_value, &info.extended_prior);
    let phi = transition(model, tf, (&eta_last, &v_last, &final_state), method);
    let phi_value = phi.map(|x| x.re);
    let m = congruence(&phi_value, &prior_eta) + quadrature;
    let d = model.eta_jacobian_inverse(&final_state);
    let d_value = d.map(|x| x.re);
    let g = congruence(&d_value, &m).fixed_view::<N, N>(0, 0).into_owned();
    if g.iter().any(|x| !x.is_finite()) {
        return Err(GramianError::NonFinite { method }.into());
    }
    let (spectrum, s) = spectrum_sensitivity(&g, mu)?;

    let dn = d_value.fixed_view::<NE, N>(0, 0).into_owned();
    let s_eta = dn * s * dn.transpose();
    let mut gradient = SVector::<f64, W>::zeros();
    let mut contract = |weights: &SMatrix<f64, NE, NE>, dual: &SMatrix<Grad<W>, NE, NE>| {
        for (w, x) in weights.iter().zip(dual.iter()) {
            gradient += derivative_of(x) * (2.0 * w);
        }
    };
    let mut weights_d = SMatrix::<f64, NE, NE>::zeros();
    weights_d.fixed_view_mut::<NE, N>(0, 0).copy_from(&(m * dn * s));
    contract(&weights_d, &d);
    if method != Method::AsFlBrunovsky {
        contract(&(prior_eta * phi_value * s_eta), &phi);
    }
    contract(&(info.extended_prior * j0_value * (phi_value * s_eta * phi_value.transpose())), &j0);

    for (j, w) in measurement.iter().enumerate() {
        let weights = if flat_position {
            kronecker_weights(&s_eta, &powers::<NE>(horizon.time(j) - tf, K)) * simpson_weight(j, last, h)
        } else {
            let l = factor(j);
            l * s_eta * l.transpose() * simpson_weight(j, last, h)
        };
        let mut dp = SVector::<f64, 2>::zeros();
        for (c, x) in weights.iter().zip(w.iter()) {
            dp += derivative_of(x) * *c;
        }
        let position = traj.position(j, components);
        gradient += derivative_of(&position[0]) * dp[0] + derivative_of(&position[1]) * dp[1];
    }
    Ok((spectrum, gradient))
}

/// `c_b = s^b / b!`, `b < NE / k` (the blocks of `exp(A_b s)`): for a position that is the flat output (`H_eta = [I 0 ...]`,
/// both shipped robots), `L = H_eta exp(A_b s) = c^T (x) I_2` (Kronecker product), so that
/// `L^T W L = (c c^T) (x) W` ([`add_kronecker`]) and `L S L^T = sum_(b,d) c_b c_d S_bd`
/// ([`kronecker_weights`]): a few times fewer multiply-adds than the products of the general
/// `2 x NE` factor, ~400 samples per gradient pass. (Entries `b >= NE / k` stay zero.)
pub(super) fn powers<const NE: usize>(s: f64, k: usize) -> [f64; NE] {
    let mut c = [0.0; NE];
    let mut value = 1.0;
    for (b, entry) in c.iter_mut().enumerate().take(NE / k) {
        if b > 0 {
            value *= s / b as f64;
        }
        *entry = value;
    }
    c
}

/// Whether the position Jacobian `H_eta` is `[I_2 0 ...]` (the position is the flat output).
fn is_flat_position<const K: usize, const NE: usize>(jp: &SMatrix<f64, 2, NE>) -> bool {
    K == 2 && *jp == SMatrix::<f64, 2, NE>::from_fn(|r, c| if r == c { 1.0 } else { 0.0 })
}

/// Adds `weight (c c^T) (x) W` to the upper triangle of `g` (`2 x 2` blocks; the value path and
/// the gradient path share it, so that both see the same numbers).
fn add_kronecker<T: Real, const NE: usize>(
    g: &mut SMatrix<T, NE, NE>,
    c: &[f64; NE],
    w: &SMatrix<T, 2, 2>,
    weight: f64,
) {
    let r = NE / 2;
    for b in 0..r {
        for d in b..r {
            let cc = weight * c[b] * c[d];
            g[(2 * b, 2 * d)] += w[(0, 0)] * cc;
            g[(2 * b, 2 * d + 1)] += w[(0, 1)] * cc;
            g[(2 * b + 1, 2 * d + 1)] += w[(1, 1)] * cc;
            if d > b {
                g[(2 * b + 1, 2 * d)] += w[(1, 0)] * cc;
            }
        }
    }
}

/// `sum_(b,d) c_b c_d S_bd` over the `2 x 2` blocks of a symmetric `S`.
fn kronecker_weights<const NE: usize>(s: &SMatrix<f64, NE, NE>, c: &[f64; NE]) -> SMatrix<f64, 2, 2> {
    let r = NE / 2;
    let mut out = SMatrix::<f64, 2, 2>::zeros();
    for b in 0..r {
        for d in 0..r {
            let cc = c[b] * c[d];
            out[(0, 0)] += cc * s[(2 * b, 2 * d)];
            out[(0, 1)] += cc * s[(2 * b, 2 * d + 1)];
            out[(1, 1)] += cc * s[(2 * b + 1, 2 * d + 1)];
        }
    }
    out[(1, 0)] = out[(0, 1)];
    out
}

/// Whether `model`'s position is linear in `eta` (zero second derivatives at two generic points,
/// as for [`super::sensitivity::dynamics_pattern`]), as [`as_fl_gramian_gradient`] requires.
pub(crate) fn position_is_linear<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    model: &M,
) -> bool {
    [0.0, 0.3719].iter().all(|&shift| {
        let eta = SVector::<f64, NE>::from_fn(|i, _| 0.6113 + shift + 0.2791 * i as f64);
        (0..NE).all(|i| {
            (0..NE).all(|m| {
                let mut e = eta.map(|x| Dual::from_re(Dual64::from_re(x)));
                e[i].eps = Dual64::from_re(1.0);
                e[m].re.eps = 1.0;
                model.position_of_eta(&e).iter().all(|x| x.eps.eps == 0.0)
            })
        })
    })
}
