//! Unit tests of the tracking law: the gains against the pole polynomial, the plan's inputs on
//! the plan, the flat filter's offset against quadrature, and a displaced robot brought back.

use super::*;
use crate::estimate::test_paths::{quadrotor_example, unicycle_example};
use crate::estimate::{FilterSetup, execute_from, state_error};
use crate::problem::Problem;
use approx::assert_relative_eq;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn the_gains_are_the_coefficients_of_the_pole_polynomial() {
    // (s + 1)(s + 2) = s^2 + 3 s + 2
    let law = TrackingLaw::from_poles(&[-1.0, -2.0]).unwrap();
    assert_eq!(law.gains(), &[2.0, 3.0]);
    // (s + 1)^2 (s + 2)^2 = s^4 + 6 s^3 + 13 s^2 + 12 s + 4
    let law = TrackingLaw::from_poles(&TrackingLaw::default_poles(4)).unwrap();
    assert_eq!(law.poles(), &[-1.0, -1.0, -2.0, -2.0]);
    assert_eq!(law.gains(), &[4.0, 12.0, 13.0, 6.0]);
    assert_eq!(TrackingLaw::default_poles(2), vec![-1.0, -2.0]);
    assert_eq!(TrackingLaw::default_poles(3), vec![-1.0, -1.0, -2.0]);
    // the closed loop's eigenvalues are the poles
    let a = law.closed_loop::<8>(2);
    let mut eigenvalues: Vec<f64> = a.complex_eigenvalues().iter().map(|z| z.re).collect();
    eigenvalues.sort_by(f64::total_cmp);
    for (found, expected) in eigenvalues.iter().zip([-2.0, -2.0, -2.0, -2.0, -1.0, -1.0, -1.0, -1.0]) {
        assert!((found - expected).abs() < 1e-4, "{eigenvalues:?}");
    }
}

#[test]
fn poles_that_do_not_make_the_error_decay_are_refused() {
    assert_eq!(TrackingLaw::from_poles(&[-1.0, 0.0]), Err(TrackingError::Unstable { index: 1, value: 0.0 }));
    assert_eq!(TrackingLaw::from_poles(&[2.0, -1.0]), Err(TrackingError::Unstable { index: 0, value: 2.0 }));
    assert!(matches!(TrackingLaw::from_poles(&[f64::NAN]), Err(TrackingError::Unstable { index: 0, .. })));
    assert_eq!(TrackingLaw::from_poles(&[]), Err(TrackingError::Count { count: 0, degree: 1 }));
    let law = TrackingLaw::from_poles(&[-1.0, -2.0, -3.0]).unwrap();
    assert_eq!(law.check_degree(2), Err(TrackingError::Count { count: 3, degree: 2 }));
    assert_eq!(TrackingError::Unstable { index: 1, value: 0.5 }.to_string(), "pole 1 = 0.5 is not strictly negative");
}

/// On the plan (the estimate equal to the planned state at every `t_i`) the law applies the
/// plan's inputs and adds nothing to the flat filter's mean.
fn on_the_plan_the_law_applies_the_planned_inputs<M, const N: usize, const NE: usize>(
    problem: &Problem<M, N, 2, NE>,
    traj: &Trajectory<f64, N, 2, NE>,
) where
    M: FlatSystem<N, 2, NE>,
{
    let degree = problem.model.relative_degree();
    let law = TrackingLaw::from_poles(&TrackingLaw::default_poles(degree)).unwrap();
    let mut controller = Controller::new(&law, traj);
    for i in 0..traj.horizon.steps {
        let q_plan = traj.state[2 * i];
        let applied = controller.step(&problem.model, traj, i, &q_plan, EstimatorKind::Ekf).expect("regular");
        let planned = AppliedStep::planned(traj, i);
        for stage in 0..3 {
            let scale = 1.0 + planned.inputs[stage].norm() + planned.extended_inputs[stage].norm();
            assert_relative_eq!(applied.inputs[stage], planned.inputs[stage], epsilon = 1e-9 * scale);
            assert_relative_eq!(applied.extended_inputs[stage], planned.extended_inputs[stage], epsilon = 1e-9 * scale);
        }
        assert!(applied.tracking_offset.norm() < 1e-9, "step {i}: {}", applied.tracking_offset);
    }
}

#[test]
fn on_the_plan_the_law_applies_the_planned_inputs_of_both_robots() {
    let (problem, traj) = unicycle_example();
    on_the_plan_the_law_applies_the_planned_inputs(&problem, &traj);
    let (problem, traj) = quadrotor_example();
    on_the_plan_the_law_applies_the_planned_inputs(&problem, &traj);
}

#[test]
fn the_offset_is_the_tracking_input_through_the_brunovsky_model() {
    // o = int_0^dT exp(A_b (dT - s)) B_b w(s) ds with w(s) = -K exp(A_cl s) d0, by Simpson
    let law = TrackingLaw::from_poles(&[-1.0, -1.5, -2.0, -3.0]).unwrap();
    let (dt, d0) = (0.4, SVector::<f64, 8>::from([0.3, -0.2, 0.1, 0.05, -0.4, 0.2, 0.7, -0.1]));
    let (a_cl, mut a_b) = (law.closed_loop::<8>(2), SMatrix::<f64, 8, 8>::zeros());
    for i in 0..6 {
        a_b[(i, i + 2)] = 1.0;
    }
    let bk = a_b - a_cl; // B_b K
    let n = 2000;
    let h = dt / n as f64;
    let mut integral = SVector::<f64, 8>::zeros();
    for i in 0..=n {
        let s = i as f64 * h;
        let weight = if i == 0 || i == n { 1.0 } else { [2.0, 4.0][i % 2] };
        integral -= (a_b * (dt - s)).exp() * bk * (a_cl * s).exp() * d0 * (weight * h / 3.0);
    }
    let offset = (exp(&a_cl, dt) - brunovsky_exp::<8>(2, dt)) * d0;
    assert_relative_eq!(offset, integral, epsilon = 1e-12);
}

/// The final position error `|p(t_f) - p_plan(t_f)|` of `truth`.
fn tracking_error<M, const N: usize, const NE: usize>(
    model: &M,
    traj: &Trajectory<f64, N, 2, NE>,
    truth: &[SVector<f64, N>],
) -> f64
where
    M: FlatSystem<N, 2, NE>,
{
    let (p, plan) = (model.pose_of_state(truth.last().unwrap()), model.pose_of_state(&traj.state[traj.last()]));
    (p - plan).fixed_rows::<2>(0).norm()
}

#[test]
fn the_law_brings_a_displaced_unicycle_back_with_every_estimator() {
    let (problem, traj) = unicycle_example();
    let info = &problem.info;
    let setup = FilterSetup::from_information(&problem.model, &info.sensor, &info.prior, &info.extended_prior).unwrap();
    let law = TrackingLaw::from_poles(&[-1.0, -2.0]).unwrap();
    let start = traj.state[0] + SVector::from([0.3, -0.25, 0.08]);
    let open_loop = tracking_error(&problem.model, &traj, &execute_from(&problem.model, &traj, &start));
    assert!(open_loop > 0.3, "the open-loop truth drifts: {open_loop}");
    for kind in EstimatorKind::ALL {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let run = run_tracking(kind, &setup, &traj, &law, &start, &start, &mut rng).expect("a closed-loop run");
        let closed = tracking_error(&problem.model, &traj, &run.truth);
        assert!(closed < 0.25 * open_loop, "{kind}: closed loop {closed} against open loop {open_loop}");
        let e = state_error(&problem.model, run.truth.last().unwrap(), &run.filter.q_hat());
        assert!(e.norm() < 0.5, "{kind}: final estimation error {e}");
    }
}

#[test]
fn a_law_for_another_relative_degree_is_an_error() {
    let (problem, traj) = unicycle_example();
    let info = &problem.info;
    let setup = FilterSetup::from_information(&problem.model, &info.sensor, &info.prior, &info.extended_prior).unwrap();
    let law = TrackingLaw::from_poles(&[-1.0, -1.0, -2.0, -2.0]).unwrap();
    let q0 = traj.state[0];
    let error = run_tracking(EstimatorKind::Ekf, &setup, &traj, &law, &q0, &q0, &mut ChaCha8Rng::seed_from_u64(1));
    assert_eq!(error.unwrap_err(), EstimateError::Tracking(TrackingError::Count { count: 4, degree: 2 }));
}
