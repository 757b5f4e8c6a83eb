//! The decision vector of Problem 1: state coherency (constraint 1) is eliminated by pinning the
//! first control points to the initial state (docs/design.md section 4).
//!
//! - `uniform` timing: the extended states absent from `q` at `t0` (unicycle `v`; quadrotor `f`,
//!   `f'`) are free scalars; `eta(t0) = F_eta(q0, extras)` fixes `xi^(j)(t0)`, `j < r`, hence
//!   `gamma^(j)(0) = T^j xi^(j)(t0)`, which fixes `P_1..P_r` (lower-triangular in the clamped basis).
//! - `constant_speed` timing (relative degree 2): `P_1` is the start and `P_2` lies on the ray of the
//!   initial velocity `u`. The law traverses `speed T` metres of the curve in `T`; whatever lies
//!   beyond is never reached, and control points there have no influence on anything (zero
//!   gradients: the stall that IPOPT-based scripts crawl through). flatsense *reparametrises*: the
//!   decision variables are the free points of a *shape* curve with `P_2 = P_1 + D u`
//!   (`D = speed T / (L - 1)`), and the planned curve is the shape scaled about `P_1` to length
//!   exactly `speed T`: `P_i = P_1 + (speed T / ell_shape) (P_i^shape - P_1)`. Every control point
//!   then shapes the traversed path, the length constraint holds by construction, and the scale
//!   (the distance `d` of `P_2`) follows from the shape.
//!
//! A problem whose extended initial states are known ([`Problem::initial_extension`]: a replan
//! from a moving robot) pins them too: no free scalars under the uniform law.
//!
//! The remaining control points `P_{r+1}..P_L` are free. The decision vector is
//! `(extras, P_{r+1}, ..., P_L)` (uniform) or `(P_3^shape, ..., P_L^shape)` (constant speed).

use crate::Real;
use crate::error::Error;
use crate::model::FlatSystem;
use crate::problem::Problem;
use crate::sensor::Sensor;
use crate::spline::BSpline;
use crate::timing::{TimingLaw, curve_length};
use nalgebra::SVector;

/// How the decision vector maps to control points.
#[derive(Debug, Clone, PartialEq)]
pub enum Pinning<const K: usize> {
    /// `uniform`: free extended initial states; `basis[j][i] = B_i^(j)(0)`, `i, j < r`.
    Jet {
        /// number of free extended states
        extras: usize,
        /// relative degree `r` (number of pinned control points)
        pinned: usize,
        /// `B_i^(j)(0) / T^j`, lower-triangular, `r x r`
        basis: Vec<Vec<f64>>,
    },
    /// `constant_speed`: the shape curve with `P_2 = P_1 + D u`, scaled to `length`.
    ScaledRay {
        /// the start position `P_1`
        start: SVector<f64, K>,
        /// the unit direction `u` of the initial velocity
        direction: SVector<f64, K>,
        /// `D`, the distance of the shape's second control point, m
        spacing: f64,
        /// `speed T`, the length of the planned curve, m
        length: f64,
        /// the spline basis (for the shape's length)
        spline: BSpline,
    },
}

/// The decision vector of one [`Problem`].
#[derive(Debug, Clone, PartialEq)]
pub struct Decision<const K: usize> {
    /// the pinning scheme
    pub pinning: Pinning<K>,
    /// number of control points `L`
    pub count: usize,
    /// lower bounds of the decision variables
    pub lower: Vec<f64>,
    /// upper bounds of the decision variables
    pub upper: Vec<f64>,
}

fn basis_at_zero(spline: &BSpline, r: usize, duration: f64) -> Vec<Vec<f64>> {
    let mut ws = spline.workspace(r);
    spline.basis(0.0, r, &mut ws);
    (0..r).map(|j| (0..r).map(|i| ws.derivative(j, i) / duration.powi(j as i32)).collect()).collect()
}

impl<const K: usize> Decision<K> {
    /// The decision vector of `problem` (bounds: extras from the matching input bounds, free
    /// control points in the state box widened by half its size on each side).
    pub fn new<M, S: Sensor, const N: usize, const NE: usize>(problem: &Problem<M, N, K, NE, S>) -> Self
    where
        M: FlatSystem<N, K, NE>,
    {
        let r = NE / K;
        let count = problem.spline.count();
        let (pinning, pinned, mut lower, mut upper) = match problem.law {
            TimingLaw::Uniform => {
                let basis = basis_at_zero(&problem.spline, r, problem.horizon.duration);
                let (lo, hi) = match problem.initial_extension {
                    Some(_) => (Vec::new(), Vec::new()),
                    None => extra_bounds(problem),
                };
                (Pinning::Jet { extras: lo.len(), pinned: r, basis }, r, lo, hi)
            }
            TimingLaw::ConstantSpeed { speed } => {
                let eta = initial_eta(problem, &vec![speed; NE - N]);
                let start = SVector::<f64, K>::from_fn(|d, _| eta[d]);
                let velocity = SVector::<f64, K>::from_fn(|d, _| eta[K + d]);
                let direction = velocity / velocity.norm();
                let length = speed * problem.horizon.duration;
                let spacing = length / (count - 1) as f64;
                let spline = problem.spline.clone();
                (Pinning::ScaledRay { start, direction, spacing, length, spline }, 2, Vec::new(), Vec::new())
            }
        };
        let (lo, hi) = position_box(problem);
        for _ in pinned..count {
            for d in 0..K {
                lower.push(lo[d]);
                upper.push(hi[d]);
            }
        }
        Self { pinning, count, lower, upper }
    }

    /// Number of decision variables.
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    /// Never: a problem keeps at least two free control points.
    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    /// Number of leading scalars before the free control points.
    pub fn scalars(&self) -> usize {
        match &self.pinning {
            Pinning::Jet { extras, .. } => *extras,
            Pinning::ScaledRay { .. } => 0,
        }
    }

    /// Number of pinned control points.
    pub fn pinned(&self) -> usize {
        match &self.pinning {
            Pinning::Jet { pinned, .. } => *pinned,
            Pinning::ScaledRay { .. } => 2,
        }
    }

    /// The pinned control points (of the shape, unscaled, under the constant-speed law) for the
    /// leading scalars `scalars` of a decision vector.
    pub fn pinned_points<M, S: Sensor, T, const N: usize, const NE: usize>(
        &self,
        problem: &Problem<M, N, K, NE, S>,
        scalars: &[T],
        out: &mut Vec<SVector<T, K>>,
    ) where
        M: FlatSystem<N, K, NE>,
        T: Real,
    {
        out.clear();
        match &self.pinning {
            Pinning::Jet { basis, pinned, .. } => {
                let eta = initial_eta(problem, scalars);
                for j in 0..*pinned {
                    let mut p = SVector::<T, K>::from_fn(|d, _| eta[j * K + d]);
                    for (i, q) in out.iter().enumerate() {
                        p -= *q * T::cst(basis[j][i]);
                    }
                    out.push(p * T::cst(1.0 / basis[j][j]));
                }
            }
            Pinning::ScaledRay { start, direction, spacing, .. } => {
                let p1 = start.map(T::cst);
                out.push(p1);
                out.push(p1 + direction.map(|u| T::cst(u * spacing)));
            }
        }
    }

    /// All `L` control points for decision vector `x` (in any scalar).
    pub fn control_points<M, S: Sensor, T, const N: usize, const NE: usize>(
        &self,
        problem: &Problem<M, N, K, NE, S>,
        x: &[T],
        out: &mut Vec<SVector<T, K>>,
    ) where
        M: FlatSystem<N, K, NE>,
        T: Real,
    {
        let scalars = self.scalars();
        self.pinned_points(problem, &x[..scalars], out);
        for chunk in x[scalars..].chunks(K) {
            out.push(SVector::<T, K>::from_fn(|d, _| chunk[d]));
        }
        if let Pinning::ScaledRay { start, length, spline, .. } = &self.pinning {
            let shape = curve_length(spline, out);
            let scale = T::cst(*length) / shape;
            let p1 = start.map(T::cst);
            for p in out.iter_mut().skip(1) {
                *p = p1 + (*p - p1) * scale;
            }
        }
    }

    /// The decision vector of a plan's `L` control points, or an error naming the control point
    /// that disagrees with the scenario's start. Under the constant-speed law the plan's curve is
    /// taken as the shape, so a plan longer or shorter than `speed T` comes back scaled to it.
    pub fn from_control_points<M, S: Sensor, const N: usize, const NE: usize>(
        &self,
        problem: &Problem<M, N, K, NE, S>,
        points: &[SVector<f64, K>],
    ) -> Result<Vec<f64>, Error>
    where
        M: FlatSystem<N, K, NE>,
    {
        let mut x = Vec::with_capacity(self.len());
        match &self.pinning {
            Pinning::ScaledRay { start, direction, spacing, .. } => {
                let offset = points[1] - start;
                let d = offset.norm();
                let along = offset.dot(direction);
                if !(d > 0.0 && along >= d * (1.0 - 1e-9)) {
                    return Err(disagreement(
                        1,
                        &points[1],
                        &(start + direction * d.max(1.0)),
                        "lie on the initial heading ray",
                    ));
                }
                for p in &points[2..] {
                    x.extend((start + (p - start) * (spacing / d)).iter().copied());
                }
            }
            Pinning::Jet { basis, pinned, extras } => {
                // eta(t0) from the pinned points, then the extras from F_eta^-1
                let mut eta = SVector::<f64, NE>::zeros();
                for j in 0..*pinned {
                    let mut g = SVector::<f64, K>::zeros();
                    for (i, p) in points.iter().take(j + 1).enumerate() {
                        g += p * basis[j][i];
                    }
                    for d in 0..K {
                        eta[j * K + d] = g[d];
                    }
                }
                let qe = problem.model.eta_to_extended(&eta);
                x.extend((0..*extras).map(|i| qe[N + i]));
                for p in &points[self.pinned()..] {
                    x.extend(p.iter().copied());
                }
            }
        }
        // the start must be reproduced
        let mut rebuilt = Vec::new();
        self.control_points(problem, &x, &mut rebuilt);
        let checked = match self.pinning {
            Pinning::Jet { pinned, .. } => pinned,
            Pinning::ScaledRay { .. } => 1,
        };
        for (i, (a, b)) in rebuilt.iter().zip(points).enumerate().take(checked) {
            let gap = (a - b).norm();
            let tolerance = 1e-6 * (1.0 + b.norm());
            if !(gap.is_finite() && tolerance.is_finite()) || gap > tolerance {
                return Err(disagreement(i, b, a, "agree with the scenario's initial state"));
            }
        }
        Ok(x)
    }
}

fn disagreement<const K: usize>(i: usize, found: &SVector<f64, K>, expected: &SVector<f64, K>, what: &str) -> Error {
    Error::Invalid {
        field: format!("control_points[{i}]"),
        message: format!("= {:?} must {what} (expected about {:?})", found.as_slice(), expected.as_slice()),
    }
}

/// `eta(t0) = F_eta(q0, extras)`: the Brunovsky state at the start for given values of the
/// extended states absent from `q` (the problem's known ones when `extras` is empty).
fn initial_eta<M, S: Sensor, T, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    extras: &[T],
) -> SVector<T, NE>
where
    M: FlatSystem<N, K, NE>,
    T: Real,
{
    let mut qe = SVector::<T, NE>::zeros();
    for i in 0..N {
        qe[i] = T::cst(problem.initial_state[i]);
    }
    match (&problem.initial_extension, extras.is_empty()) {
        (Some(known), true) => {
            for (i, e) in known.iter().enumerate().take(NE - N) {
                qe[N + i] = T::cst(*e);
            }
        }
        _ => {
            for (i, e) in extras.iter().enumerate().take(NE - N) {
                qe[N + i] = *e;
            }
        }
    }
    problem.model.extended_to_eta(&qe)
}

/// Bounds of the free extended initial states: an input's bounds when the extended state is
/// that input (unicycle `v`, quadrotor `thrust`), raised to the singularity margin for the
/// singular one (the extended state that is [`FlatSystem::margin_input`]); `[-10, 10]` (unit/s)
/// otherwise (quadrotor `thrust_rate`, car `a`).
pub(crate) fn extra_bounds<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
) -> (Vec<f64>, Vec<f64>)
where
    M: FlatSystem<N, K, NE>,
{
    let (model, mut lo, mut hi) = (&problem.model, Vec::new(), Vec::new());
    // the extended state that is the margin's input (unicycle and car v, quadrotor thrust)
    let singular = model
        .margin_input()
        .and_then(|c| model.input_names().get(c))
        .and_then(|input| model.extended_names().iter().position(|name| name == input));
    for (i, name) in model.extended_names().iter().enumerate() {
        let bound = problem
            .model
            .input_names()
            .iter()
            .position(|n| n == name)
            .and_then(|c| problem.input_bounds.iter().find(|b| b.0 == c));
        let (l, h) = match bound {
            Some(&(_, l, h)) => (l, h),
            None if Some(i) == singular => (problem.singularity_margin, 100.0 * problem.singularity_margin.max(1.0)),
            None => (-10.0, 10.0),
        };
        let l = if Some(i) == singular { l.max(problem.singularity_margin) } else { l };
        lo.push(l);
        hi.push(h.max(l));
    }
    (lo, hi)
}

/// The box for free control points: the state bounds of `(x, y)` widened by half their size on
/// each side (`+-100 m` around the start where a coordinate is unbounded).
fn position_box<M, S: Sensor, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
) -> (SVector<f64, K>, SVector<f64, K>)
where
    M: FlatSystem<N, K, NE>,
{
    let mut lo = SVector::<f64, K>::zeros();
    let mut hi = SVector::<f64, K>::zeros();
    // flat output d is state component c: a position component when the flat output is the
    // position (else the component of the same index, a rough scale)
    let position = problem.model.position_components();
    for d in 0..K {
        let c = match position.get(d) {
            Some(&c) if problem.model.flat_output_is_position() => c,
            _ => d.min(N - 1),
        };
        let start = problem.initial_state[c];
        match problem.state_bounds.iter().find(|b| b.0 == c) {
            Some(&(_, l, h)) => {
                let w = 0.5 * (h - l);
                lo[d] = l - w;
                hi[d] = h + w;
            }
            None => {
                lo[d] = start - 100.0;
                hi[d] = start + 100.0;
            }
        }
    }
    (lo, hi)
}
