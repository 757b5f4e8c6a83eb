//! Execution of plans on the true system and consistency of the estimators (docs/design.md sections 7
//! and 8).
//!
//! Consistency is measured by the average normalised estimation error squared at `t_f`,
//! `NEES = e^T P^-1 e` with `e` the (angle-wrapped) error of `q`, over `M = 200` seeded Monte Carlo
//! runs (`q_hat0 ~ N(q0, P0)`, fresh range noise, common random numbers for every filter). For a
//! consistent filter `M * NEES ~ chi^2(n M)`; the test asserts the two-sided 99% interval (statrs'
//! chi-square quantiles) where a filter must be consistent, and documented looser bounds where it
//! is not, for a reason measured here:
//!
//! | average NEES at t_f, M = 200       | unicycle (n = 3) | quadrotor (n = 6) |
//! |------------------------------------|------------------|-------------------|
//! | 99% interval                       | [2.57, 3.46]     | [5.39, 6.65]      |
//! | ekf, scenario P0 and R             | 3.64             | 6.87              |
//! | ekf, P0 and R x 0.01               | 2.92             | 5.96              |
//! | flat_ekf, scenario P0 and R        | 3.01             | 5.90              |
//! | flat_ekf, P0 and R x 0.01          | 3.07             | 5.66              |
//! | flat_ekf_linearized, scenario      | 2.94             | 8.42              |
//! | flat_ekf_linearized, x 0.01        | 2.93             | 5.63              |
//! | flat_ekf_applied, scenario         | 4.18             | 19.97             |
//! | flat_ekf_applied, x 0.01           | 4.14             | 10.05             |
//! | ukf, scenario P0 and R             | 3.32             | 6.16              |
//! | ukf, P0 and R x 0.01               | 2.92             | 5.96              |
//!
//! - The `ekf` is consistent where its linearisation holds (small `P0` and `R`); at the scenarios'
//!   noise levels the nonlinearity of the dynamics and ranges makes it mildly overconfident. The
//!   `ukf`, which carries the second-order terms, stays inside the interval at the scenarios' noise.
//! - On these paths the truth follows the plan, which the letter's `flat_ekf` relies on: its error
//!   dynamics is then exactly `exp(A_b dT)`, and it is consistent at both noise levels.
//! - `flat_ekf_linearized` propagates the covariance by the Jacobian of its own RK4 step at the
//!   applied input: consistent where the linearisation holds; on the quadrotor at the scenario's
//!   noise the flatness map's nonlinearity makes it overconfident.
//! - `flat_ekf_applied` stays overconfident in the linear regime: its covariance is propagated by
//!   `exp(A_b dT)`, as if the flat input were exogenous, while `v_hat = E(q_e) u_e + Gamma(q_e)`
//!   depends on `eta` at fixed `u_e`: the inconsistency comes from the prediction, not from the
//!   mapping back to `q` by letter eq. (11).

use crate::common::{QUADROTOR_GENTLE_PATH, UNICYCLE_PATH};
use flatsense::AnyProblem;
use flatsense::estimate::{
    EstimateError, EstimatorKind, TruthProtocol, execute, execute_from, measurements, run_estimator,
};
use flatsense::horizon::Horizon;
use flatsense::model::{FlatSystem, PlanarQuadrotor, Unicycle};
use flatsense::problem::Problem;
use flatsense::scenario::Scenario;
use flatsense::sensor::{NoiseCovariance, RangeSensor, Sensor};
use flatsense::spline::BSpline;
use flatsense::trajectory::{Sampler, Trajectory};
use nalgebra::{DMatrix, DVector, SVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Monte Carlo runs per NEES average.
pub(crate) const RUNS: usize = 200;
/// Factor on `P0` and `R` that puts the filters in the regime where their linearisations hold.
pub(crate) const LINEAR_REGIME: f64 = 0.01;

fn vectors(path: &[[f64; 2]]) -> Vec<SVector<f64, 2>> {
    path.iter().map(|p| SVector::from(*p)).collect()
}

/// Samples `points` with the problem's spline basis and timing law over a horizon with step `dt`.
fn sample_with<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    spline: BSpline,
    points: &[SVector<f64, K>],
    dt: f64,
) -> Trajectory<f64, N, K, NE> {
    let horizon = Horizon::new(problem.horizon.duration, dt);
    let mut traj = Trajectory::new();
    Sampler::new(spline, problem.law, horizon, NE / K).sample(&problem.model, points, &mut traj).expect("path samples");
    traj
}

fn feasible_problem(name: &str, path: &[[f64; 2]]) -> AnyProblem {
    let problem = AnyProblem::from_scenario(&Scenario::load(name).expect("built-in scenario")).expect("problem");
    let points: Vec<Vec<f64>> = path.iter().map(|p| p.to_vec()).collect();
    let evaluation = problem.evaluate(&points).expect("path evaluates");
    assert!(
        evaluation.feasible,
        "{name} path infeasible: {} ({:e})",
        evaluation.worst_constraint, evaluation.max_violation
    );
    problem
}

pub(crate) fn unicycle() -> (Problem<Unicycle, 3, 2, 4>, Trajectory<f64, 3, 2, 4>) {
    let AnyProblem::Unicycle(problem) = feasible_problem("unicycle", &UNICYCLE_PATH) else { panic!("unicycle") };
    let traj = sample_with(&problem, problem.spline.clone(), &vectors(&UNICYCLE_PATH), problem.horizon.step);
    (problem, traj)
}

pub(crate) fn quadrotor() -> (Problem<PlanarQuadrotor, 6, 2, 8>, Trajectory<f64, 6, 2, 8>) {
    let AnyProblem::PlanarQuadrotor(problem) = feasible_problem("quadrotor", &QUADROTOR_GENTLE_PATH) else {
        panic!("quadrotor")
    };
    let traj = sample_with(&problem, problem.spline.clone(), &vectors(&QUADROTOR_GENTLE_PATH), problem.horizon.step);
    (problem, traj)
}

/// Scales `P0`, the extended prior variances and `R` by `factor`.
pub(crate) fn scale_noise<M, const N: usize, const K: usize, const NE: usize>(
    problem: &mut Problem<M, N, K, NE>,
    factor: f64,
) {
    problem.info.prior /= factor;
    problem.info.extended_prior /= factor;
    let r = problem.info.sensor.noise().covariance().to_matrix() * factor;
    let markers = problem.info.sensor.markers().to_vec();
    let sensor = RangeSensor::new(markers, NoiseCovariance::Full(r), problem.horizon.step).expect("scaled sensor");
    problem.info.sensor = sensor.into();
}

/// Largest `|q(t_i) - q_plan(t_i)|` of the executed plan (all components).
fn execution_error<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    traj: &Trajectory<f64, N, K, NE>,
) -> f64 {
    let truth = execute(model, traj);
    assert_eq!(truth.len(), traj.horizon.steps + 1);
    truth.iter().enumerate().map(|(i, q)| (q - traj.state[2 * i]).amax()).fold(0.0, f64::max)
}

/// Average NEES at `t_f` of every estimator (in [`EstimatorKind::ALL`] order) over [`RUNS`]
/// seeded runs of `protocol`: on the plan (truth from `q0`, estimate from `q0 + N(0, P0)`) or
/// perturbed (truth from `q0 + N(0, P0)`, leaving the plan; estimate from `q0`). A run that fails
/// counts as an infinite NEES.
fn average_nees<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    traj: &Trajectory<f64, N, K, NE>,
    protocol: TruthProtocol,
) -> [f64; 5] {
    let on_plan = execute(&problem.model, traj);
    let setup = crate::common::filter_setup(problem);
    let p0 = problem.info.prior.try_inverse().expect("P0^-1 is regular");
    let l0 = p0.cholesky().expect("P0 is SPD").l();
    let mut sums = [0.0; 5];
    for run in 0..RUNS {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + run as u64);
        let drawn = problem.initial_state + l0 * SVector::<f64, N>::from_fn(|_, _| rng.sample(StandardNormal));
        let (truth, q_hat0) = match protocol {
            TruthProtocol::OnPlan => (on_plan.clone(), drawn),
            TruthProtocol::Perturbed => (execute_from(&problem.model, traj, &drawn), problem.initial_state),
        };
        // on the plan the truth starts at the plan's q(t0) (q0, its heading possibly 2 pi apart)
        let start = match protocol {
            TruthProtocol::OnPlan => traj.state[0],
            TruthProtocol::Perturbed => drawn,
        };
        assert!((truth[0] - start).amax() < 1e-9, "the truth starts where the protocol says");
        let z = measurements(&problem.model, &problem.info.sensor, &truth, &mut rng);
        for (sum, kind) in sums.iter_mut().zip(EstimatorKind::ALL) {
            let result = run_estimator(kind, &setup, traj, &truth, &z, &q_hat0);
            let result = result.unwrap_or_else(|e| panic!("{kind} run {run}: {e}"));
            assert!(result.rms_final.is_finite() && result.lambda_min_info > 0.0);
            *sum += result.nees_final;
        }
    }
    sums.map(|s| s / RUNS as f64)
}

/// Two-sided 99% interval of the average NEES of a consistent filter: `chi^2(n M)` quantiles / M.
pub(crate) fn chi_square_interval(n: usize) -> (f64, f64) {
    let chi = ChiSquared::new((n * RUNS) as f64).expect("positive degrees of freedom");
    (chi.inverse_cdf(0.005) / RUNS as f64, chi.inverse_cdf(0.995) / RUNS as f64)
}

/// Upper bounds (in units of `n`) on the average NEES of each estimator at the scenario's noise,
/// as measured in the module doc.
struct Bounds {
    ekf: f64,
    flat: f64,
    linearized: f64,
    applied: f64,
    ukf: f64,
}

/// Asserts the NEES table of the module doc for one robot.
fn check_consistency<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    mut problem: Problem<M, N, K, NE>,
    traj: &Trajectory<f64, N, K, NE>,
    bounds: Bounds,
) {
    let (lo, hi) = chi_square_interval(N);
    let n = N as f64;
    let name = problem.model.name();
    let nees = average_nees(&problem, traj, TruthProtocol::OnPlan);
    let kinds = EstimatorKind::NAMES;
    println!("{name}: scenario noise: NEES {nees:.3?} ({kinds:?}); 99% interval [{lo:.3}, {hi:.3}]");
    let limits = [bounds.ekf, bounds.flat, bounds.linearized, bounds.applied, bounds.ukf];
    for ((kind, value), bound) in EstimatorKind::ALL.iter().zip(nees).zip(limits) {
        assert!(value > lo && value < bound * n, "{name} {kind} NEES {value} outside ({lo}, {bound} n)");
    }
    scale_noise(&mut problem, LINEAR_REGIME);
    let nees = average_nees(&problem, traj, TruthProtocol::OnPlan);
    println!("{name}: P0, R x {LINEAR_REGIME}: NEES {nees:.3?}");
    // where the linearisations hold, every filter but the applied one is consistent
    for (kind, value) in EstimatorKind::ALL.iter().zip(nees).filter(|(k, _)| **k != EstimatorKind::FlatEkfApplied) {
        assert!(value > lo && value < hi, "{name} {kind} NEES {value} outside the 99% interval [{lo}, {hi}]");
    }
    let applied = nees[3];
    assert!(
        applied > hi && applied < bounds.applied * n,
        "{name} flat_ekf_applied NEES {applied} no longer overconfident in the linear regime (or beyond \
         {} n): if it became consistent, tighten this test to [{lo}, {hi}] and update the module doc",
        bounds.applied
    );
}

#[test]
fn unicycle_estimators_consistency() {
    let (problem, traj) = unicycle();
    check_consistency(problem, &traj, Bounds { ekf: 1.3, flat: 1.2, linearized: 1.2, applied: 1.6, ukf: 1.2 });
}

#[test]
fn quadrotor_estimators_consistency() {
    let (problem, traj) = quadrotor();
    check_consistency(problem, &traj, Bounds { ekf: 1.3, flat: 1.2, linearized: 1.5, applied: 3.6, ukf: 1.2 });
}

#[test]
fn execution_reproduces_a_smooth_plan_to_rk4_accuracy() {
    // single-segment splines: the inputs are smooth, RK4 is fourth order
    let (problem, _) = unicycle();
    let points = vectors(&[[14.0, 1.0], [8.0, 1.0], [4.0, 8.0]]);
    let spline = BSpline::new(2, 3).unwrap();
    let coarse = execution_error(&problem.model, &sample_with(&problem, spline.clone(), &points, 0.1));
    let fine = execution_error(&problem.model, &sample_with(&problem, spline, &points, 0.05));
    assert!(coarse < 1e-8 && coarse / fine > 12.0, "unicycle: {coarse:e} at dT = 0.1, {fine:e} at 0.05");
    let (problem, _) = quadrotor();
    let points = vectors(&[[10.0, 1.0], [10.0, 1.0], [10.0, 1.0], [10.0, 1.0], [7.0, 4.0]]);
    let spline = BSpline::new(4, 5).unwrap();
    let coarse = execution_error(&problem.model, &sample_with(&problem, spline.clone(), &points, 0.1));
    let fine = execution_error(&problem.model, &sample_with(&problem, spline, &points, 0.05));
    assert!(coarse < 1e-8 && coarse / fine > 12.0, "quadrotor: {coarse:e} at dT = 0.1, {fine:e} at 0.05");
}

#[test]
fn execution_of_the_example_paths_handles_the_knots() {
    // The highest flat derivative of a B-spline jumps at its interior knots (unicycle: omega;
    // quadrotor: torque). Under the uniform law the quadrotor's knots fall on samples, and the
    // trajectory's left limits make the step ending there use the input of the piece it lies in:
    // RK4 stays fourth order. Under the constant-speed law the unicycle's knots fall inside steps,
    // whose O(dT) local error leaves mm at dT = 0.1.
    let (problem, traj) = unicycle();
    let error = execution_error(&problem.model, &traj);
    assert!(error < 1e-2, "unicycle execution error {error:e}");
    let (problem, traj) = quadrotor();
    assert!(!traj.left_limits.is_empty(), "the quadrotor's knots lie on samples");
    let coarse = execution_error(&problem.model, &traj);
    let half = sample_with(&problem, problem.spline.clone(), &vectors(&QUADROTOR_GENTLE_PATH), 0.05);
    let fine = execution_error(&problem.model, &half);
    let ratio = coarse / fine;
    assert!(coarse < 1e-7 && ratio > 8.0, "quadrotor: {coarse:e} at dT = 0.1, ratio {ratio}");
}

#[test]
fn measurement_noise_is_seeded_and_has_covariance_r() {
    let r = DMatrix::from_row_slice(2, 2, &[0.1, 0.04, 0.04, 0.2]);
    let sensor = RangeSensor::new(vec![[0.0, 0.0], [0.0, 5.0]], NoiseCovariance::Full(r.clone()), 0.1).unwrap();
    let truth = vec![SVector::from([3.0, 4.0, 0.0]); 20001];
    let z = measurements(&Unicycle, &sensor, &truth, &mut ChaCha8Rng::seed_from_u64(3));
    assert_eq!(z, measurements(&Unicycle, &sensor, &truth, &mut ChaCha8Rng::seed_from_u64(3)));
    assert_eq!(z.len(), truth.len() - 1);
    let h = sensor.measure(&SVector::from([3.0, 4.0, 0.0]));
    let mut covariance = DMatrix::<f64>::zeros(2, 2);
    for zi in &z {
        let w = zi - &h;
        covariance += &w * w.transpose();
    }
    covariance /= z.len() as f64;
    // standard error of a sample covariance entry of 20000 draws: < 2.5e-3
    assert!((covariance - r).amax() < 1e-2);
}

#[test]
fn broken_run_inputs_are_errors_not_nans() {
    let (problem, traj) = unicycle();
    let setup = crate::common::filter_setup(&problem);
    let truth = execute(&problem.model, &traj);
    let mut z = measurements(&problem.model, &problem.info.sensor, &truth, &mut ChaCha8Rng::seed_from_u64(5));
    let q0 = problem.initial_state;
    for kind in EstimatorKind::ALL {
        let short = run_estimator(kind, &setup, &traj, &truth, &z[1..], &q0);
        assert_eq!(short, Err(EstimateError::Dimension { what: "measurements", expected: 100, found: 99 }));
        let truncated = run_estimator(kind, &setup, &traj, &truth[1..], &z, &q0);
        assert!(matches!(truncated, Err(EstimateError::Dimension { what: "true states", .. })));
    }
    z[40] = DVector::from_vec(vec![f64::NAN, 3.0]);
    for kind in EstimatorKind::ALL {
        let error = run_estimator(kind, &setup, &traj, &truth, &z, &q0).expect_err("a NaN range must fail");
        assert!(matches!(error, EstimateError::NonFinite { step: 41, .. }), "{kind}: {error}");
    }
}

#[test]
fn started_on_the_truth_without_noise_every_filter_stays_on_it() {
    // the truth follows the plan, the measurements are exact: each filter's estimate stays within
    // the execution's integration error of the truth (mm at the unicycle's knots), the ukf's
    // within the second-order bias of its sigma points spread by P0 (1.6 cm measured)
    let (problem, traj) = unicycle();
    let setup = crate::common::filter_setup(&problem);
    let truth = execute(&problem.model, &traj);
    let z: Vec<DVector<f64>> =
        truth.iter().skip(1).map(|q| problem.info.sensor.measure(&problem.model.pose_of_state(q))).collect();
    for kind in EstimatorKind::ALL {
        let run = run_estimator(kind, &setup, &traj, &truth, &z, &problem.initial_state).expect("a run");
        println!("{kind}: final error {:?}", run.final_error);
        let tolerance = if kind == EstimatorKind::Ukf { 5e-2 } else { 1e-2 };
        assert!(run.final_error.amax() < tolerance, "{kind}: final error {:?}", run.final_error);
    }
}

#[test]
fn perturbed_truth_consistency() {
    // where the linearisations hold, the filters that model the applied input stay consistent
    // when the truth leaves the plan; the letter's flat_ekf, which follows the plan, does not
    for (name, nees, n) in
        [("unicycle", perturbed_nees_of(unicycle()), 3), ("quadrotor", perturbed_nees_of(quadrotor()), 6)]
    {
        let (lo, hi) = chi_square_interval(n);
        println!("{name}: perturbed, P0, R x {LINEAR_REGIME}: NEES {nees:.3?}; 99% interval [{lo:.3}, {hi:.3}]");
        for (kind, value) in EstimatorKind::ALL.iter().zip(nees) {
            let consistent = matches!(kind, EstimatorKind::Ekf | EstimatorKind::FlatEkfLinearized | EstimatorKind::Ukf);
            if consistent {
                assert!(value > lo && value < hi, "{name} {kind}: NEES {value} outside [{lo}, {hi}]");
            }
        }
        let letter = nees[1];
        assert!(letter > PERTURBED_LETTER_FACTOR * hi, "{name} flat_ekf: NEES {letter} not far above {hi}");
    }
}

/// The perturbed NEES of a robot's example path in the linear regime.
fn perturbed_nees_of<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(
    (mut problem, traj): (Problem<M, N, K, NE>, Trajectory<f64, N, K, NE>),
) -> [f64; 5] {
    scale_noise(&mut problem, LINEAR_REGIME);
    average_nees(&problem, &traj, TruthProtocol::Perturbed)
}

/// How far above the interval the letter's flat_ekf ends on a truth that leaves the plan.
const PERTURBED_LETTER_FACTOR: f64 = 2.0;
