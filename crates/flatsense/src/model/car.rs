//! The kinematic car with steering (the bicycle model), written only through the crate's public
//! API ([`FlatSystem`], [`Real`], nalgebra): what a user crate would write for a robot of its own.

use crate::{FlatSystem, Real};
use nalgebra::{SMatrix, SVector};

/// Kinematic car `q = (x, y, theta, phi)`, `u = (v, phi_dot)`, rear-axle midpoint `(x, y)`:
/// `x' = v cos theta`, `y' = v sin theta`, `theta' = v tan(phi) / l`, `phi' = phi_dot`, wheelbase
/// `l`. Flat output `(x, y)`, relative degree `r = 3` after the extension
/// `q_e = (x, y, theta, phi, v, a)`, `u_e = (a', phi_dot)` with `v' = a`;
/// `eta = (x, y, x', y', x'', y'')`. Singular at `v = 0`.
///
/// With `c = cos theta`, `s = sin theta`, `k = tan(phi) / l` (the curvature):
/// `xi' = v (c, s)`, `xi'' = a (c, s) + v^2 k (-s, c)` and
/// `xi''' = E (a', phi_dot) + Gamma`, `E = [(c, s), v^2 sec^2(phi) / l (-s, c)]` (columns),
/// `Gamma = 3 a v k (-s, c) - v^3 k^2 (c, s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Car {
    /// wheelbase `l`, m
    pub wheelbase: f64,
}

impl Default for Car {
    /// A small car-like robot: `l = 0.5 m`.
    fn default() -> Self {
        Self { wheelbase: 0.5 }
    }
}

impl FlatSystem<4, 2, 6> for Car {
    fn name(&self) -> &'static str {
        "car"
    }

    fn state_names(&self) -> &'static [&'static str] {
        &["x", "y", "theta", "phi"]
    }

    fn input_names(&self) -> &'static [&'static str] {
        &["v", "phi_dot"]
    }

    fn extended_names(&self) -> &'static [&'static str] {
        &["v", "a"]
    }

    fn state_units(&self) -> &'static [&'static str] {
        &["m", "m", "rad", "rad"]
    }

    fn input_units(&self) -> &'static [&'static str] {
        &["m/s", "rad/s"]
    }

    fn extended_units(&self) -> &'static [&'static str] {
        &["m/s", "m/s^2"]
    }

    fn position_components(&self) -> [usize; 2] {
        [0, 1]
    }

    fn heading_component(&self) -> Option<usize> {
        Some(2)
    }

    fn dynamics<T: Real>(&self, q: &SVector<T, 4>, u: &SVector<T, 2>) -> SVector<T, 4> {
        let (s, c) = q[2].sin_cos();
        SVector::from([u[0] * c, u[0] * s, u[0] * q[3].tan() * (1.0 / self.wheelbase), u[1]])
    }

    /// `theta = atan2(y', x')`, `v = |xi'|`, `a = xi' . xi'' / v`,
    /// `phi = atan(l (x' y'' - y' x'') / v^3)`.
    fn eta_to_extended<T: Real>(&self, eta: &SVector<T, 6>) -> SVector<T, 6> {
        let (xd, yd, xdd, ydd) = (eta[2], eta[3], eta[4], eta[5]);
        let v = (xd * xd + yd * yd).sqrt();
        let theta = yd.atan2(xd);
        let a = (xd * xdd + yd * ydd) / v;
        let phi = ((xd * ydd - yd * xdd) * self.wheelbase / (v * v * v)).atan();
        SVector::from([eta[0], eta[1], theta, phi, v, a])
    }

    fn extended_to_eta<T: Real>(&self, qe: &SVector<T, 6>) -> SVector<T, 6> {
        let (s, c) = qe[2].sin_cos();
        let (v, a) = (qe[4], qe[5]);
        let turn = v * v * qe[3].tan() * (1.0 / self.wheelbase);
        SVector::from([qe[0], qe[1], v * c, v * s, a * c - turn * s, a * s + turn * c])
    }

    fn decoupling<T: Real>(&self, qe: &SVector<T, 6>) -> (SMatrix<T, 2, 2>, SVector<T, 2>) {
        let (s, c) = qe[2].sin_cos();
        let (phi, v, a) = (qe[3], qe[4], qe[5]);
        let k = phi.tan() * (1.0 / self.wheelbase);
        let secant2 = T::cst(1.0) / (phi.cos() * phi.cos());
        let steer = v * v * secant2 * (1.0 / self.wheelbase);
        let e = SMatrix::<T, 2, 2>::new(c, -steer * s, s, steer * c);
        let sideways = a * v * k * 3.0;
        let inward = v * v * v * k * k;
        (e, SVector::from([-sideways * s - inward * c, sideways * c - inward * s]))
    }

    fn physical_input<T: Real>(&self, qe: &SVector<T, 6>, ue: &SVector<T, 2>) -> SVector<T, 2> {
        SVector::from([qe[4], ue[1]])
    }

    fn singularity_margin<T: Real>(&self, qe: &SVector<T, 6>) -> T {
        qe[4]
    }

    /// The flat output is the position.
    fn position_of_eta<T: Real>(&self, eta: &SVector<T, 6>) -> SVector<T, 2> {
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
        &[2, 3]
    }
}
