//! The flat-system trait: a model supplies only its maps, every Jacobian is derived by
//! automatic differentiation.

use crate::Real;
use crate::linalg;
use crate::real::jacobian;
use crate::tangent::Tangent;
use nalgebra::{SMatrix, SVector};

/// A differentially flat system `q' = f(q, u)` with `k` flat outputs of common relative degree
/// `r` after dynamic extension (letter Sec. III-A, docs/design.md section 3).
///
/// Dimensions are const parameters: `N` = state dimension `n`, `K` = number of flat outputs
/// (= number of inputs), `NE = K r` = extended state dimension. Conventions:
/// - the extended state `q_e` holds the state `q` in its first `N` components;
/// - the Brunovsky state is the flat jet `eta = (xi, xi', ..., xi^(r-1))` stacked in blocks of
///   `K`, and `v = xi^(r) = Gamma(q_e) + E(q_e) u_e`;
/// - the model declares which state components are its planar position and, where it has one,
///   its heading ([`FlatSystem::position_components`], [`FlatSystem::heading_component`]): what
///   a sensor sees; which are angles ([`FlatSystem::angle_components`]); and the expression that
///   vanishes on the flatness singularity ([`FlatSystem::singularity_margin`]).
///
/// A [`crate::Problem`] checks the declaration against the maps when it is built
/// ([`crate::model::check_model`]): the numbers of names and units, the indices, and that
/// `F_eta` and `F_eta^-1` invert each other and reproduce the dynamics at generic points.
///
/// Implement the maps generically over [`Real`] so that dual numbers flow through them;
/// the provided methods derive `A = df/dq`, `J_eta = d q_e / d eta`, its inverse and
/// `Z = d u_e / d eta` by automatic differentiation.
///
/// # Example: a double integrator in the plane
/// ```
/// use flatsense::{Real, model::FlatSystem};
/// use nalgebra::{SMatrix, SVector};
///
/// /// q = (x, y, x', y'), u = acceleration, flat output (x, y), r = 2, no extension needed.
/// #[derive(Clone)]
/// struct DoubleIntegrator;
///
/// impl FlatSystem<4, 2, 4> for DoubleIntegrator {
///     fn name(&self) -> &'static str { "double_integrator" }
///     fn state_names(&self) -> &'static [&'static str] { &["x", "y", "vx", "vy"] }
///     fn input_names(&self) -> &'static [&'static str] { &["ax", "ay"] }
///     fn extended_names(&self) -> &'static [&'static str] { &[] }
///     fn state_units(&self) -> &'static [&'static str] { &["m", "m", "m/s", "m/s"] }
///     fn input_units(&self) -> &'static [&'static str] { &["m/s^2", "m/s^2"] }
///     fn extended_units(&self) -> &'static [&'static str] { &[] }
///     fn position_components(&self) -> [usize; 2] { [0, 1] }
///     fn dynamics<T: Real>(&self, q: &SVector<T, 4>, u: &SVector<T, 2>) -> SVector<T, 4> {
///         SVector::from([q[2], q[3], u[0], u[1]])
///     }
///     fn eta_to_extended<T: Real>(&self, eta: &SVector<T, 4>) -> SVector<T, 4> { *eta }
///     fn extended_to_eta<T: Real>(&self, qe: &SVector<T, 4>) -> SVector<T, 4> { *qe }
///     fn decoupling<T: Real>(&self, _qe: &SVector<T, 4>) -> (SMatrix<T, 2, 2>, SVector<T, 2>) {
///         (SMatrix::identity(), SVector::zeros())
///     }
///     fn physical_input<T: Real>(&self, _qe: &SVector<T, 4>, ue: &SVector<T, 2>) -> SVector<T, 2> { *ue }
///     fn singularity_margin<T: Real>(&self, _qe: &SVector<T, 4>) -> T { T::cst(1.0) }
/// }
///
/// let m = DoubleIntegrator;
/// let q = SVector::from([1.0, 2.0, 0.5, -0.5]);
/// let a = m.dynamics_jacobian(&q, &SVector::from([0.1, 0.2]));
/// assert_eq!(a[(0, 2)], 1.0);
/// // the flatness maps are each other's inverse: J_eta J_eta^-1 = I
/// let j = m.eta_jacobian(&q);
/// assert!((j - SMatrix::<f64, 4, 4>::identity()).norm() < 1e-15);
/// ```
pub trait FlatSystem<const N: usize, const K: usize, const NE: usize>: Clone + Send + Sync {
    /// A short name (`unicycle`).
    fn name(&self) -> &'static str;

    /// Names of the `N` state components, in order (the keys of `bounds.state`).
    fn state_names(&self) -> &'static [&'static str];

    /// Names of the `K` input components, in order (the keys of `bounds.input`).
    fn input_names(&self) -> &'static [&'static str];

    /// Names of the `NE - N` extended states absent from `q`, which follow `q` in `q_e`.
    fn extended_names(&self) -> &'static [&'static str];

    /// Units of the `N` state components (`"m"`, `"rad"`, `"m/s"`, ...).
    fn state_units(&self) -> &'static [&'static str];

    /// Units of the `K` input components.
    fn input_units(&self) -> &'static [&'static str];

    /// Units of the `NE - N` extended states absent from `q`.
    fn extended_units(&self) -> &'static [&'static str];

    /// The state components that are the planar position `(x, y)` a sensor sees.
    fn position_components(&self) -> [usize; 2];

    /// The state component that is the heading (the angle of the robot's frame, what a bearing
    /// sensor measures from), if the robot has one.
    fn heading_component(&self) -> Option<usize> {
        None
    }

    /// The dynamics `q' = f(q, u)` (letter eq. 1).
    fn dynamics<T: Real>(&self, q: &SVector<T, N>, u: &SVector<T, K>) -> SVector<T, N>;

    /// The inverse flatness change of coordinates `q_e = F_eta^-1(eta)`.
    fn eta_to_extended<T: Real>(&self, eta: &SVector<T, NE>) -> SVector<T, NE>;

    /// The flatness change of coordinates `eta = F_eta(q_e)`.
    fn extended_to_eta<T: Real>(&self, qe: &SVector<T, NE>) -> SVector<T, NE>;

    /// The decoupling matrix and drift, `(E(q_e), Gamma(q_e))` with `xi^(r) = Gamma + E u_e`.
    fn decoupling<T: Real>(&self, qe: &SVector<T, NE>) -> (SMatrix<T, K, K>, SVector<T, K>);

    /// The physical input `u` applied when the extended system receives `u_e` in state `q_e`.
    fn physical_input<T: Real>(&self, qe: &SVector<T, NE>, ue: &SVector<T, K>) -> SVector<T, K>;

    /// A scalar that vanishes on the flatness singularity (unicycle: `v`; quadrotor: `f`), in the
    /// unit of the scenario's `bounds.singularity_margin`.
    fn singularity_margin<T: Real>(&self, qe: &SVector<T, NE>) -> T;

    /// The sensed planar position (the [`FlatSystem::position_components`] of
    /// `F_eta^-1(eta)`) as a function of `eta`. Override it when it is cheaper than the whole
    /// inverse map (the flat output is often the position itself): the Brunovsky Gramians
    /// differentiate it at every sample.
    fn position_of_eta<T: Real>(&self, eta: &SVector<T, NE>) -> SVector<T, 2> {
        let qe = self.eta_to_extended(eta);
        let [x, y] = self.position_components();
        SVector::<T, 2>::new(qe[x], qe[y])
    }

    /// The sensed pose `(x, y, heading)` as a function of `eta` (heading 0 for a robot without
    /// one).
    fn pose_of_eta<T: Real>(&self, eta: &SVector<T, NE>) -> SVector<T, 3> {
        let p = self.position_of_eta(eta);
        let heading = match self.heading_component() {
            Some(h) => self.eta_to_extended(eta)[h],
            None => T::cst(0.0),
        };
        SVector::<T, 3>::new(p[0], p[1], heading)
    }

    /// The sensed pose `(x, y, heading)` of the state `q` (heading 0 for a robot without one).
    fn pose_of_state<T: Real>(&self, q: &SVector<T, N>) -> SVector<T, 3> {
        let [x, y] = self.position_components();
        let heading = self.heading_component().map_or(T::cst(0.0), |h| q[h]);
        SVector::<T, 3>::new(q[x], q[y], heading)
    }

    /// Whether the sensed position is the flat output itself (`position_of_eta(eta)` returns
    /// `eta[0..2]`, bit for bit): then a gradient pass that needs only the positions reads them
    /// from the jets' values (both shipped robots; checked in the integration test `flat_roundtrip`).
    fn flat_output_is_position(&self) -> bool {
        false
    }

    /// Indices of state components that are angles (wrapped when errors are measured).
    fn angle_components(&self) -> &'static [usize] {
        &[]
    }

    /// The physical input whose value [`Self::singularity_margin`] is, if it is one (unicycle `v`,
    /// quadrotor `f`): the solver then treats the margin and that input's bounds as one
    /// constrained quantity (`solver.constraint_rows = "blocks"`). Only the solver's efficiency
    /// depends on it.
    fn margin_input(&self) -> Option<usize> {
        None
    }

    /// The relative degree `r = NE / K`.
    fn relative_degree(&self) -> usize {
        NE / K
    }

    /// The extended input `u_e = E^-1 (v - Gamma)` realising the flat input `v` in `q_e`
    /// (`None` on the singularity).
    fn extended_input<T: Real>(&self, qe: &SVector<T, NE>, v: &SVector<T, K>) -> Option<SVector<T, K>> {
        let (e, gamma) = self.decoupling(qe);
        linalg::solve(&e, &(v - gamma))
    }

    /// `A = df/dq` at `(q, u)`, by automatic differentiation.
    fn dynamics_jacobian<T: Real>(&self, q: &SVector<T, N>, u: &SVector<T, K>) -> SMatrix<T, N, N> {
        let u = u.map(Tangent::from_re);
        jacobian(|q| self.dynamics(q, &u), q)
    }

    /// `J_eta = d q_e / d eta` at `eta` (letter eq. 11), by automatic differentiation.
    fn eta_jacobian<T: Real>(&self, eta: &SVector<T, NE>) -> SMatrix<T, NE, NE> {
        jacobian(|e| self.eta_to_extended(e), eta)
    }

    /// `J_eta^-1 = d eta / d q_e` at `q_e`, by automatic differentiation of `F_eta`.
    fn eta_jacobian_inverse<T: Real>(&self, qe: &SVector<T, NE>) -> SMatrix<T, NE, NE> {
        jacobian(|q| self.extended_to_eta(q), qe)
    }

    /// The extended dynamics `q_e' = J_eta (A_b eta + B_b (E u_e + Gamma))`, derived from the maps.
    fn extended_dynamics<T: Real>(&self, qe: &SVector<T, NE>, ue: &SVector<T, K>) -> SVector<T, NE> {
        let eta = self.extended_to_eta(qe);
        let (e, gamma) = self.decoupling(qe);
        let v = e * ue + gamma;
        let mut eta_dot = SVector::<T, NE>::zeros();
        for i in 0..NE - K {
            eta_dot[i] = eta[i + K];
        }
        for i in 0..K {
            eta_dot[NE - K + i] = v[i];
        }
        self.eta_jacobian(&eta) * eta_dot
    }

    /// `Z = d u_e / d eta` at fixed flat input `v` (letter eq. 16), by automatic differentiation.
    /// Rows of zeros on the singularity.
    fn input_sensitivity<T: Real>(&self, eta: &SVector<T, NE>, v: &SVector<T, K>) -> SMatrix<T, K, NE> {
        let v = v.map(Tangent::from_re);
        jacobian(
            |e| {
                let qe = self.eta_to_extended(e);
                self.extended_input(&qe, &v).unwrap_or_else(SVector::zeros)
            },
            eta,
        )
    }
}
