//! The states and inputs of a path at the half-step samples `t = j dT / 2`, `j = 0..2N`
//! (`Trajectory`: the even samples are the measurement times, the odd ones the RK4 and Simpson
//! midpoints), as the dict of `Plan.trajectory()` and `Scenario.trajectory()`.

use crate::arrays::{Table, matrix, vector};
use flatsense::model::FlatSystem;
use flatsense::trajectory::Trajectory;
use flatsense::{AnyProblem, Error, Problem, with_problem};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A sampled path, each quantity one row per half-step sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// the sample times, s
    pub t: Vec<f64>,
    /// the state `q`
    pub q: Table,
    /// the physical input `u` (right limits on a spline knot)
    pub u: Table,
    /// the Brunovsky state `eta = (xi, xi', ..., xi^(r-1))` (letter eq. 7)
    pub eta: Table,
    /// the flat input `v = xi^(r)` (right limits on a spline knot)
    pub v: Table,
}

/// Samples the path with control points `points` (all `L`) of `problem`'s robot.
pub fn sample(problem: &AnyProblem, points: &[Vec<f64>]) -> Result<Samples, Error> {
    with_problem!(problem, |p| sample_problem(p, points))
}

fn sample_problem<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    points: &[Vec<f64>],
) -> Result<Samples, Error>
where
    M: FlatSystem<N, K, NE>,
{
    let points = problem.control_points(points)?;
    let mut traj = Trajectory::<f64, N, K, NE>::new();
    problem.sampler().sample(&problem.model, &points, &mut traj)?;
    let n = traj.len();
    let mut samples = Samples {
        t: (0..n).map(|j| traj.horizon.time(j)).collect(),
        q: Table::with_capacity(n, N),
        u: Table::with_capacity(n, K),
        eta: Table::with_capacity(n, NE),
        v: Table::with_capacity(n, K),
    };
    for j in 0..n {
        samples.q.push(traj.state[j].iter().copied());
        samples.u.push(traj.input[j].iter().copied());
        samples.eta.push(traj.eta(j).iter().copied());
        samples.v.push(traj.flat_input(j).iter().copied());
    }
    Ok(samples)
}

/// The dict `{"t": (S,), "q": (S, n), "u": (S, m), "eta": (S, r k), "v": (S, k)}` of `float64`
/// arrays, `S = 2N + 1` samples.
pub fn samples_dict<'py>(py: Python<'py>, samples: &Samples) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("t", vector(py, &samples.t))?;
    dict.set_item("q", matrix(py, &samples.q)?)?;
    dict.set_item("u", matrix(py, &samples.u)?)?;
    dict.set_item("eta", matrix(py, &samples.eta)?)?;
    dict.set_item("v", matrix(py, &samples.v)?)?;
    Ok(dict)
}
