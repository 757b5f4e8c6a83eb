//! Unit tests of the flat filters: the prior at the start, each prediction against its
//! definition, the update against finite differences, the singularity.

use super::*;
use crate::model::{PlanarQuadrotor, Unicycle};
use crate::sensor::{NoiseCovariance, RangeSensor};
use approx::assert_relative_eq;
use nalgebra::DMatrix;

fn quadrotor_start() -> (PlanarQuadrotor, SVector<f64, 8>, SMatrix<f64, 8, 8>) {
    let qe = SVector::from([9.8, 1.3, 0.2, -0.1, 0.15, -0.2, 5.2, 0.3]);
    let variances = [0.1, 0.1, 0.01, 0.01, 0.01, 0.01, 0.01, 0.02];
    (PlanarQuadrotor::default(), qe, SMatrix::from_diagonal(&SVector::from(variances)))
}

/// `exp(A_b dT)` of the quadrotor's Brunovsky chain, by nalgebra's matrix exponential.
fn quadrotor_transition(dt: f64) -> SMatrix<f64, 8, 8> {
    let mut ab = SMatrix::<f64, 8, 8>::zeros();
    for i in 0..6 {
        ab[(i, i + 2)] = 1.0;
    }
    (ab * dt).exp()
}

/// A step with the constant extended input `ue` and the planned Brunovsky states `planned`.
fn step<'a>(ue: &'a SVector<f64, 2>, planned: [SVector<f64, 8>; 2], dt: f64) -> FlatStep<'a, 2, 8> {
    FlatStep { extended_inputs: [ue, ue, ue], planned_eta: planned, tracking_offset: SVector::zeros(), dt }
}

#[test]
fn at_the_start_eq_11_returns_the_prior() {
    let (model, qe, p) = quadrotor_start();
    let filter = FlatEkf::<6, 2, 8>::new(&model, FlatPropagation::Planned, &qe, &p).expect("regular start");
    assert_relative_eq!(*filter.extended_estimate(), qe, epsilon = 1e-12);
    assert_relative_eq!(filter.extended_covariance(), p, epsilon = 1e-12);
    assert_relative_eq!(filter.q_hat(), qe.fixed_rows::<6>(0).into_owned(), epsilon = 1e-12);
    assert_relative_eq!(filter.covariance(), p.fixed_view::<6, 6>(0, 0).into_owned(), epsilon = 1e-12);
    assert_relative_eq!(filter.information().unwrap() * filter.covariance(), SMatrix::identity(), epsilon = 1e-10);
}

#[test]
fn the_letters_filter_moves_by_the_plan_and_the_brunovsky_transition() {
    let (model, qe, p) = quadrotor_start();
    let mut filter = FlatEkf::<6, 2, 8>::new(&model, FlatPropagation::Planned, &qe, &p).unwrap();
    let (eta, p_eta) = (*filter.eta_hat(), *filter.eta_covariance());
    let dt = 0.1;
    let phi = quadrotor_transition(dt);
    // a plan that starts 0.01 off the estimate in every component and ends elsewhere
    let start = eta.map(|x| x + 0.01);
    let end = phi * start + SVector::from_fn(|i, _| 0.02 * i as f64);
    let ue = SVector::from([f64::NAN, f64::NAN]);
    filter.predict(&model, &step(&ue, [start, end], dt)).expect("the applied input is not read");
    assert_relative_eq!(*filter.eta_hat(), end + phi * (eta - start), epsilon = 1e-12);
    assert_relative_eq!(*filter.eta_covariance(), phi * p_eta * phi.transpose(), epsilon = 1e-12);
    // on the plan, the estimate stays on it
    let mut on_plan = FlatEkf::<6, 2, 8>::new(&model, FlatPropagation::Planned, &qe, &p).unwrap();
    on_plan.predict(&model, &step(&ue, [eta, end], dt)).unwrap();
    assert_relative_eq!(*on_plan.eta_hat(), end, epsilon = 1e-12);
}

#[test]
fn the_applied_filter_follows_the_extended_dynamics_and_the_brunovsky_transition() {
    let (model, qe, p) = quadrotor_start();
    let mut filter = FlatEkf::<6, 2, 8>::new(&model, FlatPropagation::Applied, &qe, &p).unwrap();
    let p_eta = *filter.eta_covariance();
    let ue = SVector::from([0.4, 0.05]);
    let dt = 0.01;
    let nan = SVector::from_element(f64::NAN);
    filter.predict(&model, &step(&ue, [nan, nan], dt)).expect("the plan is not read");
    // reference: the extended dynamics q_e' = J_eta (A_b eta + B_b v) by 200 RK4 substeps
    let mut reference = qe;
    let h = dt / 200.0;
    for _ in 0..200 {
        let k1 = model.extended_dynamics(&reference, &ue);
        let k2 = model.extended_dynamics(&(reference + k1 * (h / 2.0)), &ue);
        let k3 = model.extended_dynamics(&(reference + k2 * (h / 2.0)), &ue);
        let k4 = model.extended_dynamics(&(reference + k3 * h), &ue);
        reference += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
    }
    // RK4 local error O(dT^5): ~1e-10 here (3e-7 at dT = 0.05)
    assert_relative_eq!(*filter.extended_estimate(), reference, epsilon = 1e-9);
    let phi = quadrotor_transition(dt);
    assert_relative_eq!(*filter.eta_covariance(), phi * p_eta * phi.transpose(), epsilon = 1e-12);
    assert_eq!(filter.step(), 1);
}

#[test]
fn the_linearized_filter_propagates_by_the_jacobian_of_its_mean() {
    let (model, qe, p) = quadrotor_start();
    let ue = SVector::from([0.4, 0.05]);
    let dt = 0.1;
    let nan = SVector::from_element(f64::NAN);
    let mean_from = |eta0: &SVector<f64, 8>| {
        let mut f = FlatEkf::<6, 2, 8>::new(&model, FlatPropagation::Applied, &model.eta_to_extended(eta0), &p)
            .expect("regular");
        f.eta_hat = *eta0;
        f.applied_mean(&model, &step(&ue, [nan, nan], dt)).expect("regular")
    };
    let mut filter = FlatEkf::<6, 2, 8>::new(&model, FlatPropagation::Linearized, &qe, &p).unwrap();
    let (eta, p_eta) = (*filter.eta_hat(), *filter.eta_covariance());
    filter.predict(&model, &step(&ue, [nan, nan], dt)).unwrap();
    assert_relative_eq!(*filter.eta_hat(), mean_from(&eta), epsilon = 1e-12);
    let mut f = SMatrix::<f64, 8, 8>::zeros();
    for j in 0..8 {
        let mut d = SVector::<f64, 8>::zeros();
        d[j] = 1e-6;
        f.set_column(j, &((mean_from(&(eta + d)) - mean_from(&(eta - d))) / 2e-6));
    }
    let expected = f * p_eta * f.transpose();
    assert_relative_eq!(*filter.eta_covariance(), expected, epsilon = 1e-6, max_relative = 1e-6);
    // it differs from the transition of the applied filter by the term B_b dV/d eta
    let phi = quadrotor_transition(dt);
    assert!((filter.eta_covariance() - phi * p_eta * phi.transpose()).norm() > 1e-3);
}

#[test]
fn update_is_the_kalman_update_with_h_eta_by_finite_differences() {
    let (model, qe, p) = quadrotor_start();
    let sensor = RangeSensor::new(vec![[0.0, 0.0], [0.0, 5.0]], NoiseCovariance::Diagonal(vec![0.1; 2]), 0.1).unwrap();
    let mut filter = FlatEkf::<6, 2, 8>::new(&model, FlatPropagation::Planned, &qe, &p).unwrap();
    let (eta, p_eta) = (*filter.eta_hat(), *filter.eta_covariance());
    let z = DVector::from_vec(vec![10.1, 9.3]);
    filter.update(&model, &sensor, &z).unwrap();
    let measure = |eta: &SVector<f64, 8>| {
        let qe = model.eta_to_extended(eta);
        sensor.measure(&SVector::from([qe[0], qe[1], qe[4]]))
    };
    let mut h = DMatrix::<f64>::zeros(2, 8);
    for j in 0..8 {
        let mut d = SVector::<f64, 8>::zeros();
        d[j] = 1e-6;
        h.set_column(j, &((measure(&(eta + d)) - measure(&(eta - d))) / 2e-6));
    }
    let pd = DMatrix::from_fn(8, 8, |i, j| p_eta[(i, j)]);
    let s = &h * &pd * h.transpose() + sensor.noise().covariance().to_matrix();
    let gain = &pd * h.transpose() * s.try_inverse().unwrap();
    let expected_eta = DVector::from_column_slice(eta.as_slice()) + &gain * (z - measure(&eta));
    let expected_p = (DMatrix::identity(8, 8) - &gain * &h) * pd;
    for i in 0..8 {
        assert_relative_eq!(filter.eta_hat()[i], expected_eta[i], epsilon = 1e-8);
        for j in 0..8 {
            assert_relative_eq!(filter.eta_covariance()[(i, j)], expected_p[(i, j)], epsilon = 1e-8);
        }
    }
}

#[test]
fn the_flatness_singularity_is_an_error() {
    let p = SMatrix::<f64, 4, 4>::identity() * 0.01;
    let at_rest = SVector::from([5.0, 5.0, 0.3, 0.0]);
    for propagation in [FlatPropagation::Planned, FlatPropagation::Linearized, FlatPropagation::Applied] {
        assert!(matches!(
            FlatEkf::<3, 2, 4>::new(&Unicycle, propagation, &at_rest, &p),
            Err(EstimateError::SingularDecoupling { step: 0, .. })
        ));
    }
    let (model, mut qe, p8) = quadrotor_start();
    qe[6] = 0.0;
    assert!(matches!(
        FlatEkf::<6, 2, 8>::new(&model, FlatPropagation::Planned, &qe, &p8),
        Err(EstimateError::SingularDecoupling { step: 0, .. })
    ));
    // a non-finite input is reported, not propagated
    let start = SVector::from([5.0, 5.0, 0.3, 1.0]);
    let mut filter = FlatEkf::<3, 2, 4>::new(&Unicycle, FlatPropagation::Linearized, &start, &p).unwrap();
    let nan = SVector::from([f64::NAN, 0.0]);
    let planned = [SVector::zeros(); 2];
    let step = FlatStep {
        extended_inputs: [&nan, &nan, &nan],
        planned_eta: planned,
        tracking_offset: SVector::zeros(),
        dt: 0.1,
    };
    assert_eq!(
        filter.predict(&Unicycle, &step),
        Err(EstimateError::NonFinite {
            filter: EstimatorKind::FlatEkfLinearized,
            quantity: "flat input v_hat",
            step: 0
        })
    );
}
