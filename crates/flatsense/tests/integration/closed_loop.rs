//! Closed-loop execution (docs/design.md section 7): a truth that starts off the plan
//! (`q0 + N(0, P0)`, the estimate from `q0`) driven back to it by the flat tracking law on each
//! filter's estimate. Over the seeded runs of `ekf_consistency.rs` (common random numbers), in
//! the regime where the linearisations hold (`P0`, `R` x 0.01), the filters that predict with the
//! applied input stay consistent (average NEES at `t_f` inside the two-sided 99 % interval), and
//! the law shrinks the final position error to the plan against the open-loop drift.
//!
//! | tracking, perturbed, x 0.01, M = 200 | unicycle NEES | `|p - p_plan|`, m | quadrotor NEES | `|p - p_plan|`, m |
//! |--------------------------------------|---------------|-------------------|----------------|-------------------|
//! | 99 % interval                        | [2.57, 3.46]  |                   | [5.39, 6.65]   |                   |
//! | open-loop drift                      |               | 0.189             |                | 14.46             |
//! | ekf                                  | 3.05          | 0.0090            | 5.97           | 0.0443            |
//! | flat_ekf                             | 4.40          | 0.0146            | 7.27           | 0.0683            |
//! | flat_ekf_linearized                  | 2.97          | 0.0122            | 5.84           | 0.0638            |
//! | flat_ekf_applied                     | 4.27          | 0.0145            | 12.64          | 0.0694            |
//! | ukf                                  | 3.05          | 0.0090            | 5.98           | 0.0442            |
//!
//! The letter's `flat_ekf`, which diverges open-loop on a perturbed truth (NEES 13.3 and 4.4e4,
//! `ekf_consistency.rs`), comes back to within 1.5x of `n` once the law keeps the truth near
//! the plan it relies on.

use crate::ekf_consistency::{LINEAR_REGIME, RUNS, chi_square_interval, quadrotor, scale_noise, unicycle};
use flatsense::estimate::{EstimatorKind, TrackingLaw, execute_from, final_metrics, run_tracking};
use flatsense::model::FlatSystem;
use flatsense::problem::Problem;
use flatsense::trajectory::Trajectory;
use nalgebra::SVector;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Per estimator ([`EstimatorKind::ALL`] order) the average NEES at `t_f` and the mean final
/// tracking error `|p(t_f) - p_plan(t_f)|`, and the open-loop mean drift of the same starts.
struct ClosedLoop {
    nees: [f64; 5],
    tracking: [f64; 5],
    open_loop: f64,
}

fn position_error<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    traj: &Trajectory<f64, N, K, NE>,
    q: &SVector<f64, N>,
) -> f64 {
    (model.pose_of_state(q) - model.pose_of_state(&traj.state[traj.last()])).fixed_rows::<2>(0).norm()
}

fn closed_loop<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    (mut problem, traj): (Problem<M, N, K, NE>, Trajectory<f64, N, K, NE>),
) -> ClosedLoop {
    scale_noise(&mut problem, LINEAR_REGIME);
    let law = TrackingLaw::from_poles(&TrackingLaw::default_poles(problem.model.relative_degree())).unwrap();
    let setup = crate::common::filter_setup(&problem);
    let l0 = problem.info.prior.try_inverse().unwrap().cholesky().unwrap().l();
    let (mut nees, mut tracking, mut open_loop) = ([0.0; 5], [0.0; 5], 0.0);
    for run in 0..RUNS {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + run as u64);
        let drawn = problem.initial_state + l0 * SVector::<f64, N>::from_fn(|_, _| rng.sample(StandardNormal));
        let drift = execute_from(&problem.model, &traj, &drawn);
        open_loop += position_error(&problem.model, &traj, drift.last().unwrap());
        for (i, kind) in EstimatorKind::ALL.into_iter().enumerate() {
            let (q0, mut noise) = (problem.initial_state, rng.clone());
            let run_result = run_tracking(kind, &setup, &traj, &law, &drawn, &q0, &mut noise)
                .unwrap_or_else(|e| panic!("{kind} run {run}: {e}"));
            let truth_final = run_result.truth.last().unwrap();
            let metrics = final_metrics(&problem.model, truth_final, &run_result.filter).expect("finite metrics");
            nees[i] += metrics.nees_final;
            tracking[i] += position_error(&problem.model, &traj, truth_final);
        }
    }
    let mean = |s: f64| s / RUNS as f64;
    ClosedLoop { nees: nees.map(mean), tracking: tracking.map(mean), open_loop: mean(open_loop) }
}

#[test]
fn a_perturbed_truth_is_tracked_back_and_the_applied_input_filters_stay_consistent() {
    for (name, result, n) in [("unicycle", closed_loop(unicycle()), 3), ("quadrotor", closed_loop(quadrotor()), 6)] {
        let (lo, hi) = chi_square_interval(n);
        let ClosedLoop { nees, tracking, open_loop } = result;
        println!(
            "{name}: tracking, perturbed, P0, R x {LINEAR_REGIME}: NEES {nees:.3?} ({:?}); 99% interval \
             [{lo:.3}, {hi:.3}]; |p(t_f) - p_plan(t_f)| {tracking:.4?} against {open_loop:.4} open-loop",
            EstimatorKind::NAMES
        );
        for (kind, value) in EstimatorKind::ALL.iter().zip(nees) {
            if matches!(kind, EstimatorKind::Ekf | EstimatorKind::FlatEkfLinearized | EstimatorKind::Ukf) {
                assert!(value > lo && value < hi, "{name} {kind}: NEES {value} outside [{lo}, {hi}]");
            }
        }
        for (kind, error) in EstimatorKind::ALL.iter().zip(tracking) {
            assert!(error < 0.5 * open_loop, "{name} {kind}: tracking error {error} against {open_loop} open-loop");
        }
    }
}
