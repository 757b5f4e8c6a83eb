//! The planar quadrotor, letter Case B.

use super::FlatSystem;
use crate::Real;
use nalgebra::{SMatrix, SVector};

/// Planar quadrotor `q = (x, y, x', y', theta, omega)`, `u = (f, tau)`:
/// `x'' = -(f/m) sin theta`, `y'' = (f/m) cos theta - g`, `theta' = omega`, `omega' = tau / J`.
/// Flat output `(x, y)`, `r = 4`; `q_e = (q, f, f')`, `u_e = (f'', tau)`. Singular at `f = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarQuadrotor {
    /// mass `m`, kg
    pub mass: f64,
    /// moment of inertia `J`, kg m^2
    pub inertia: f64,
    /// gravity `g`, m/s^2
    pub gravity: f64,
}

impl Default for PlanarQuadrotor {
    /// docs/design.md section 3: `m = 0.5 kg`, `J = 0.01 kg m^2`, `g = 9.81 m/s^2`.
    fn default() -> Self {
        Self { mass: 0.5, inertia: 0.01, gravity: 9.81 }
    }
}

impl FlatSystem<6, 2, 8> for PlanarQuadrotor {
    fn name(&self) -> &'static str {
        "planar_quadrotor"
    }

    fn state_names(&self) -> &'static [&'static str] {
        &["x", "y", "vx", "vy", "theta", "omega"]
    }

    fn input_names(&self) -> &'static [&'static str] {
        &["thrust", "torque"]
    }

    fn extended_names(&self) -> &'static [&'static str] {
        &["thrust", "thrust_rate"]
    }

    fn state_units(&self) -> &'static [&'static str] {
        &["m", "m", "m/s", "m/s", "rad", "rad/s"]
    }

    fn input_units(&self) -> &'static [&'static str] {
        &["N", "N m"]
    }

    fn extended_units(&self) -> &'static [&'static str] {
        &["N", "N/s"]
    }

    fn position_components(&self) -> [usize; 2] {
        [0, 1]
    }

    /// The body's pitch angle `theta` (the camera is fixed to the body).
    fn heading_component(&self) -> Option<usize> {
        Some(4)
    }

    fn dynamics<T: Real>(&self, q: &SVector<T, 6>, u: &SVector<T, 2>) -> SVector<T, 6> {
        let (s, c) = q[4].sin_cos();
        // products with plain numbers (`x * 2.0`, not `x * T::cst(2.0)`) skip the product rule's
        // zero term in dual arithmetic
        let a = u[0] * (1.0 / self.mass);
        SVector::from([q[2], q[3], -a * s, a * c - self.gravity, q[5], u[1] * (1.0 / self.inertia)])
    }

    /// `theta = atan2(-x'', y'' + g)`, `f = m sqrt(x''^2 + (y''+g)^2)`, `omega = theta'`,
    /// `f' = m (x'' x''' + (y''+g) y''') / sqrt(...)`.
    fn eta_to_extended<T: Real>(&self, eta: &SVector<T, 8>) -> SVector<T, 8> {
        let (ax, ay) = (eta[4], eta[5] + self.gravity);
        let (jx, jy) = (eta[6], eta[7]);
        let n2 = ax * ax + ay * ay;
        let n = n2.sqrt();
        let theta = (-ax).atan2(ay);
        let omega = (ax * jy - ay * jx) / n2;
        let f = n * self.mass;
        let fd = (ax * jx + ay * jy) * self.mass / n;
        SVector::from([eta[0], eta[1], eta[2], eta[3], theta, omega, f, fd])
    }

    fn extended_to_eta<T: Real>(&self, qe: &SVector<T, 8>) -> SVector<T, 8> {
        let (s, c) = qe[4].sin_cos();
        let inv_m = 1.0 / self.mass;
        let (omega, f, fd) = (qe[5], qe[6], qe[7]);
        SVector::from([
            qe[0],
            qe[1],
            qe[2],
            qe[3],
            -f * inv_m * s,
            f * inv_m * c - self.gravity,
            (-fd * s - f * omega * c) * inv_m,
            (fd * c - f * omega * s) * inv_m,
        ])
    }

    /// `xi'''' = Gamma + E (f'', tau)` with
    /// `E = [[-sin/m, -f cos/(m J)], [cos/m, -f sin/(m J)]]`,
    /// `Gamma = (-2 f' omega cos + f omega^2 sin, -2 f' omega sin - f omega^2 cos) / m`.
    fn decoupling<T: Real>(&self, qe: &SVector<T, 8>) -> (SMatrix<T, 2, 2>, SVector<T, 2>) {
        let (s, c) = qe[4].sin_cos();
        let inv_m = 1.0 / self.mass;
        let inv_mj = 1.0 / (self.mass * self.inertia);
        let (omega, f, fd) = (qe[5], qe[6], qe[7]);
        let e = SMatrix::<T, 2, 2>::new(-s * inv_m, -f * c * inv_mj, c * inv_m, -f * s * inv_mj);
        let gamma = SVector::from([
            (fd * -2.0 * omega * c + f * omega * omega * s) * inv_m,
            (fd * -2.0 * omega * s - f * omega * omega * c) * inv_m,
        ]);
        (e, gamma)
    }

    /// `u_e = E^-1 (v - Gamma)` in closed form: with the snap `v` rotated into the body frame,
    /// `f'' = m (cos v_1 - sin v_0) + f omega^2` and `tau = -J (m (cos v_0 + sin v_1) +
    /// 2 f' omega) / f` (`None` at `f = 0`); the same as solving with `E` and `Gamma` (round-trip
    /// test) at a fraction of the dual-number operations.
    fn extended_input<T: Real>(&self, qe: &SVector<T, 8>, v: &SVector<T, 2>) -> Option<SVector<T, 2>> {
        let (s, c) = qe[4].sin_cos();
        let (omega, f, fd) = (qe[5], qe[6], qe[7]);
        let f_value = f.value();
        if !f_value.is_finite() || f_value.abs() < 1e-300 {
            return None;
        }
        // the snap rotated into the body frame: c v1 - s v0 = (f'' - f omega^2) / m and
        // c v0 + s v1 = -(2 f' omega + f omega') / m (differentiate the acceleration
        // (-f s, f c) / m - g e_y twice)
        let fdd = (c * v[1] - s * v[0]) * self.mass + f * omega * omega;
        let tau = -((c * v[0] + s * v[1]) * self.mass + fd * omega * 2.0) * self.inertia / f;
        Some(SVector::from([fdd, tau]))
    }

    fn physical_input<T: Real>(&self, qe: &SVector<T, 8>, ue: &SVector<T, 2>) -> SVector<T, 2> {
        SVector::from([qe[6], ue[1]])
    }

    fn singularity_margin<T: Real>(&self, qe: &SVector<T, 8>) -> T {
        qe[6]
    }

    /// The flat output is the position.
    fn position_of_eta<T: Real>(&self, eta: &SVector<T, 8>) -> SVector<T, 2> {
        SVector::<T, 2>::new(eta[0], eta[1])
    }

    fn flat_output_is_position(&self) -> bool {
        true
    }

    /// The margin is `f`, input 0.
    fn margin_input(&self) -> Option<usize> {
        Some(0)
    }

    fn angle_components(&self) -> &'static [usize] {
        &[4]
    }
}
