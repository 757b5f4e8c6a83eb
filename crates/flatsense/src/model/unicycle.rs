//! The unicycle, letter Case A (Example 1-2).

use super::FlatSystem;
use crate::Real;
use nalgebra::{SMatrix, SVector};

/// Unicycle `q = (x, y, theta)`, `u = (v, omega)`: `x' = v cos theta`, `y' = v sin theta`,
/// `theta' = omega`. Flat output `(x, y)`; extension `q_e = (x, y, theta, v)`, `u_e = (a, omega)`
/// with `v' = a`; `eta = (x, y, x', y')`, `r = 2`. Singular at `v = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Unicycle;

impl FlatSystem<3, 2, 4> for Unicycle {
    fn name(&self) -> &'static str {
        "unicycle"
    }

    fn state_names(&self) -> &'static [&'static str] {
        &["x", "y", "theta"]
    }

    fn input_names(&self) -> &'static [&'static str] {
        &["v", "omega"]
    }

    fn extended_names(&self) -> &'static [&'static str] {
        &["v"]
    }

    fn state_units(&self) -> &'static [&'static str] {
        &["m", "m", "rad"]
    }

    fn input_units(&self) -> &'static [&'static str] {
        &["m/s", "rad/s"]
    }

    fn extended_units(&self) -> &'static [&'static str] {
        &["m/s"]
    }

    fn position_components(&self) -> [usize; 2] {
        [0, 1]
    }

    fn heading_component(&self) -> Option<usize> {
        Some(2)
    }

    fn dynamics<T: Real>(&self, q: &SVector<T, 3>, u: &SVector<T, 2>) -> SVector<T, 3> {
        let (s, c) = q[2].sin_cos();
        SVector::from([u[0] * c, u[0] * s, u[1]])
    }

    /// `theta = atan2(y', x')`, `v = sqrt(x'^2 + y'^2)`.
    fn eta_to_extended<T: Real>(&self, eta: &SVector<T, 4>) -> SVector<T, 4> {
        let (xd, yd) = (eta[2], eta[3]);
        SVector::from([eta[0], eta[1], yd.atan2(xd), (xd * xd + yd * yd).sqrt()])
    }

    fn extended_to_eta<T: Real>(&self, qe: &SVector<T, 4>) -> SVector<T, 4> {
        let (s, c) = qe[2].sin_cos();
        SVector::from([qe[0], qe[1], qe[3] * c, qe[3] * s])
    }

    /// `E = [[cos theta, -v sin theta], [sin theta, v cos theta]]`, `Gamma = 0`.
    fn decoupling<T: Real>(&self, qe: &SVector<T, 4>) -> (SMatrix<T, 2, 2>, SVector<T, 2>) {
        let (s, c) = qe[2].sin_cos();
        let v = qe[3];
        (SMatrix::<T, 2, 2>::new(c, -v * s, s, v * c), SVector::zeros())
    }

    fn physical_input<T: Real>(&self, qe: &SVector<T, 4>, ue: &SVector<T, 2>) -> SVector<T, 2> {
        SVector::from([qe[3], ue[1]])
    }

    fn singularity_margin<T: Real>(&self, qe: &SVector<T, 4>) -> T {
        qe[3]
    }

    /// The flat output is the position.
    fn position_of_eta<T: Real>(&self, eta: &SVector<T, 4>) -> SVector<T, 2> {
        SVector::<T, 2>::new(eta[0], eta[1])
    }

    fn flat_output_is_position(&self) -> bool {
        true
    }

    /// The margin is `v`, input 0.
    fn margin_input(&self) -> Option<usize> {
        Some(0)
    }

    fn angle_components(&self) -> &'static [usize] {
        &[2]
    }
}
