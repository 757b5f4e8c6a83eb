//! The warm start of a replan: the current plan's remainder re-fitted by least squares onto the
//! shorter horizon's spline, anchored at the estimate.

use crate::error::Error;
use crate::model::FlatSystem;
use crate::plan::Decision;
use crate::plan::decision::Pinning;
use crate::problem::Problem;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::{DMatrix, SVector};

/// The decision vector of the current plan's remaining part on `replan`: the flat outputs of
/// `current` and their time derivatives up to `r - 1` (its Brunovsky states) from sample
/// `2 local` to its end, fitted by least squares (the `d`-th derivative weighted by the knot
/// span to the `d`, so that every order counts in metres) with the pinned control points of
/// `replan` (from the estimate) fixed; the free points are clamped to the decision
/// bounds (and, where the flat output is the position, into the state box). Under the
/// constant-speed law only `P_1` is pinned in the fit and `P_2` is projected
/// on the heading ray.
pub(crate) fn warm_start<M, S, const N: usize, const K: usize, const NE: usize>(
    replan: &Problem<M, N, K, NE, S>,
    decision: &Decision<K>,
    current: &Trajectory<f64, N, K, NE>,
    local: usize,
) -> Result<Vec<f64>, Error>
where
    M: FlatSystem<N, K, NE>,
    S: Sensor,
{
    let order = NE / K; // derivatives 0..r-1 of the flat output: the Brunovsky state
    let span = replan.horizon.duration / (replan.spline.count() - replan.spline.degree()) as f64;
    let samples: Vec<usize> = (2 * local..current.len()).collect();
    let mut pinned = Vec::new();
    decision.pinned_points(replan, &[] as &[f64], &mut pinned);
    let ray = matches!(decision.pinning, Pinning::ScaledRay { .. });
    if ray {
        pinned.truncate(1);
    }
    let (count, fixed) = (replan.spline.count(), pinned.len());
    let free = count - fixed;
    let last = (samples.len() - 1).max(1) as f64;
    let duration = replan.horizon.duration;
    let mut ws = replan.spline.workspace(order);
    let rows = samples.len() * order;
    let mut basis = DMatrix::<f64>::zeros(rows, free);
    let mut rhs = DMatrix::<f64>::zeros(rows, K);
    for (row, &j) in samples.iter().enumerate() {
        replan.spline.basis(row as f64 / last, order, &mut ws);
        let eta = current.eta(j);
        for d in 0..order {
            // d-th time derivative, weighted by span^d so that every order counts in metres
            let (scale, weight) = (duration.powi(d as i32), span.powi(d as i32));
            let mut target = SVector::<f64, K>::from_fn(|k, _| eta[d * K + k]);
            for (i, p) in pinned.iter().enumerate() {
                target -= p * (ws.derivative(d, i) / scale);
            }
            let r = row * order + d;
            for c in 0..free {
                basis[(r, c)] = ws.derivative(d, fixed + c) / scale * weight;
            }
            for k in 0..K {
                rhs[(r, k)] = target[k] * weight;
            }
        }
    }
    let fitted = basis.svd(true, true).solve(&rhs, 1e-12).map_err(|e| Error::Invalid {
        field: "warm start".to_string(),
        message: format!("the least-squares fit failed: {e}"),
    })?;
    let mut points = pinned.clone();
    points.extend((0..free).map(|c| SVector::<f64, K>::from_fn(|d, _| fitted[(c, d)])));
    // a B-spline lies in the hull of its control points: free points inside the position box
    // keep the refitted curve inside it where the plan ran along its edge
    if replan.model.flat_output_is_position() {
        let components = replan.model.position_components();
        for p in points.iter_mut().skip(fixed.max(1)) {
            for (d, c) in components.iter().enumerate().take(K) {
                if let Some(&(_, lo, hi)) = replan.state_bounds.iter().find(|b| b.0 == *c) {
                    p[d] = p[d].clamp(lo, hi);
                }
            }
        }
    }
    if let Pinning::ScaledRay { start, direction, .. } = &decision.pinning {
        let along = (points[1] - start).dot(direction).max(1e-3);
        points[1] = start + direction * along;
    }
    let mut x = decision.from_control_points(replan, &points)?;
    for ((v, lo), hi) in x.iter_mut().zip(&decision.lower).zip(&decision.upper) {
        *v = v.clamp(*lo, *hi);
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::test_paths::{quadrotor_example, unicycle_example};
    use crate::linalg::spd_inverse;
    use crate::online::replan::{ReplanStart, block_diagonal, extension_covariance, replan_problem};

    /// Replans from the plan's own state at step `i` and returns the largest distance between the
    /// warm start's sampled positions and the plan's over the rest of the horizon, and the
    /// warm start's initial mismatch.
    fn refit_error<M, const N: usize, const NE: usize>(
        problem: &Problem<M, N, 2, NE>,
        traj: &Trajectory<f64, N, 2, NE>,
        i: usize,
    ) -> (f64, f64)
    where
        M: FlatSystem<N, 2, NE>,
    {
        let p0 = spd_inverse(&problem.info.prior).unwrap();
        let extras = extension_covariance::<N, NE>(&problem.info.extended_prior).unwrap();
        let extension: Vec<f64> = traj.extended_state[2 * i].iter().skip(N).copied().collect();
        let start = ReplanStart {
            remaining_steps: problem.horizon.steps - i,
            q_hat: traj.state[2 * i],
            extension: &extension,
            covariance: p0,
            extended_covariance: block_diagonal::<N, NE>(&p0, &extras),
            max_seconds: 1.0,
            ftol_rel: 1e-4,
            constraint_tolerance: 1e-6,
            max_evaluations: 50,
        };
        let replan = replan_problem(problem, &start).expect("a replan problem");
        assert_eq!(
            (replan.solver.ftol_rel, replan.solver.constraint_tolerance),
            (1e-4, 1e-6),
            "the replan's tolerances"
        );
        assert_eq!(replan.horizon.steps, problem.horizon.steps - i);
        let decision = Decision::new(&replan);
        let x = warm_start(&replan, &decision, traj, i).expect("a warm start");
        let mut points = Vec::new();
        decision.control_points(&replan, &x, &mut points);
        let mut refit = Trajectory::new();
        replan.sampler().sample(&replan.model, &points, &mut refit).expect("the warm start samples");
        let (old, new) = (traj.positions(), refit.positions());
        let error = new.iter().zip(&old[i..]).map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1])).fold(0.0, f64::max);
        (error, replan.initial_mismatch(&refit))
    }

    #[test]
    fn a_replan_from_the_plan_itself_warm_starts_on_the_plan() {
        let (problem, traj) = unicycle_example();
        for i in [10, 40, 80] {
            let (error, mismatch) = refit_error(&problem, &traj, i);
            println!("step {i}: the warm start is {error:.2e} m off the plan, its start {mismatch:.1e}");
            assert!(error < 0.08 && mismatch < 1e-9, "unicycle step {i}: {error} m off the plan, start {mismatch}");
        }
        let (problem, traj) = quadrotor_example();
        for i in [10, 40, 80] {
            let (error, mismatch) = refit_error(&problem, &traj, i);
            println!("step {i}: the warm start is {error:.2e} m off the plan, its start {mismatch:.1e}");
            assert!(error < 0.08 && mismatch < 1e-9, "quadrotor step {i}: {error} m off the plan, start {mismatch}");
        }
    }
}
