//! The one integrator of the true system and of the filters' predictions: classical RK4 with step
//! `dT` and the input at the step's start, middle and end (half-step samples `2i`, `2i + 1`,
//! `2i + 2`).

use super::FlatSystem;
use crate::Real;
use nalgebra::SVector;

/// One RK4 step of `q' = f(q, u)` over `dt` seconds with the input `u0` at the start, `u_mid` at
/// the middle and `u1` at the end of the step. Generic over the scalar, so that dual numbers give
/// the exact Jacobian of the step (the EKF's `F`).
pub fn rk4_step<M, T, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    q: &SVector<T, N>,
    u0: &SVector<T, K>,
    u_mid: &SVector<T, K>,
    u1: &SVector<T, K>,
    dt: f64,
) -> SVector<T, N>
where
    M: FlatSystem<N, K, NE>,
    T: Real,
{
    let half = T::cst(0.5 * dt);
    let k1 = model.dynamics(q, u0);
    let k2 = model.dynamics(&(q + k1 * half), u_mid);
    let k3 = model.dynamics(&(q + k2 * half), u_mid);
    let k4 = model.dynamics(&(q + k3 * T::cst(dt)), u1);
    q + (k1 + (k2 + k3) * T::cst(2.0) + k4) * T::cst(dt / 6.0)
}
