//! Every Jacobian the models derive by automatic differentiation, against central finite
//! differences at seeded random non-singular points (docs/design.md section 3), and the extended
//! dynamics and decoupling `xi^(r) = Gamma + E u_e` against the physical dynamics.

use crate::common::{
    QUADROTOR_PATH, UNICYCLE_PATH, car_eta, car_extended, central_jacobian, points, quadrotor_eta, quadrotor_extended,
    quadrotor_problem, rng, unicycle_eta, unicycle_extended, unicycle_problem, uniform,
};
use flatsense::horizon::Horizon;
use flatsense::linalg::wrap_angle;
use flatsense::model::{Car, FlatSystem, PlanarQuadrotor, Unicycle};
use flatsense::sensor::{Sensor, pose_information};
use flatsense::spline::BSpline;
use flatsense::timing::TimingLaw;
use flatsense::trajectory::{Sampler, Trajectory};
use nalgebra::{SMatrix, SVector};
use rand_chacha::ChaCha8Rng;

/// Relative step of the central differences (truncation ~1e-12, rounding ~1e-10).
const H: f64 = 1e-6;
/// Agreement required between AD and central differences, relative to the largest entry.
const TOL: f64 = 1e-7;

/// `|ad - fd| <= TOL max(1, max |fd|)` entrywise.
fn assert_matches<const R: usize, const C: usize>(ad: &SMatrix<f64, R, C>, fd: &SMatrix<f64, R, C>, what: &str) {
    let scale = fd.amax().max(1.0);
    assert!((ad - fd).amax() <= TOL * scale, "{what}: AD\n{ad}differs from central differences\n{fd}");
}

/// The physical extended dynamics of the shipped robots, written from docs/design.md section 3 and
/// independent of the flatness maps: `q' = f(q, u(q_e, u_e))`, then the integrator chain of the
/// extension (unicycle `v' = a`; quadrotor `f' = f'`, `(f')' = f''`).
fn unicycle_physical(qe: &SVector<f64, 4>, ue: &SVector<f64, 2>) -> SVector<f64, 4> {
    let m = Unicycle;
    let q = SVector::from([qe[0], qe[1], qe[2]]);
    let qd = m.dynamics(&q, &m.physical_input(qe, ue));
    SVector::from([qd[0], qd[1], qd[2], ue[0]])
}

fn quadrotor_physical(qe: &SVector<f64, 8>, ue: &SVector<f64, 2>) -> SVector<f64, 8> {
    let m = PlanarQuadrotor::default();
    let q = qe.fixed_rows::<6>(0).into_owned();
    let qd = m.dynamics(&q, &m.physical_input(qe, ue));
    SVector::from([qd[0], qd[1], qd[2], qd[3], qd[4], qd[5], qe[7], ue[0]])
}

fn car_physical(qe: &SVector<f64, 6>, ue: &SVector<f64, 2>) -> SVector<f64, 6> {
    let m = Car::default();
    let q = qe.fixed_rows::<4>(0).into_owned();
    let qd = m.dynamics(&q, &m.physical_input(qe, ue));
    SVector::from([qd[0], qd[1], qd[2], qd[3], qe[5], ue[0]])
}

/// All pointwise checks for one robot at 100 random points.
fn check_model<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    r: &mut ChaCha8Rng,
    eta_of: fn(&mut ChaCha8Rng) -> SVector<f64, NE>,
    extended_of: fn(&mut ChaCha8Rng) -> SVector<f64, NE>,
    physical: fn(&SVector<f64, NE>, &SVector<f64, K>) -> SVector<f64, NE>,
) where
    M: FlatSystem<N, K, NE>,
{
    for _ in 0..100 {
        // A = df/dq
        let qe = extended_of(r);
        let ue = SVector::<f64, K>::from_fn(|_, _| uniform(r, -2.0, 2.0));
        let q = qe.fixed_rows::<N>(0).into_owned();
        let u = model.physical_input(&qe, &ue);
        let fd = central_jacobian(|q| model.dynamics(q, &u), &q, H);
        assert_matches(&model.dynamics_jacobian(&q, &u), &fd, "dynamics_jacobian");

        // J_eta = d q_e / d eta, its inverse d eta / d q_e, and J_eta J_eta^-1 = I both ways
        let eta = eta_of(r);
        let j = model.eta_jacobian(&eta);
        assert_matches(&j, &central_jacobian(|e| model.eta_to_extended(e), &eta, H), "eta_jacobian");
        let qe_of_eta = model.eta_to_extended(&eta);
        let d = model.eta_jacobian_inverse(&qe_of_eta);
        let fd = central_jacobian(|x| model.extended_to_eta(x), &qe_of_eta, H);
        assert_matches(&d, &fd, "eta_jacobian_inverse");
        let identity = SMatrix::<f64, NE, NE>::identity();
        assert!((j * d - identity).amax() < 1e-10, "J_eta J_eta^-1 =\n{}", j * d);
        assert!((d * j - identity).amax() < 1e-10, "J_eta^-1 J_eta =\n{}", d * j);
        // the inverse at an arbitrary extended state, too
        let d = model.eta_jacobian_inverse(&qe);
        assert_matches(&d, &central_jacobian(|x| model.extended_to_eta(x), &qe, H), "eta_jacobian_inverse");
        let j = model.eta_jacobian(&model.extended_to_eta(&qe));
        assert!((j * d - identity).amax() < 1e-10, "J_eta J_eta^-1 =\n{}", j * d);

        // Z = d u_e / d eta at fixed flat input v
        let v = SVector::<f64, K>::from_fn(|_, _| uniform(r, -2.0, 2.0));
        let input = |e: &SVector<f64, NE>| model.extended_input(&model.eta_to_extended(e), &v).expect("regular");
        assert_matches(&model.input_sensitivity(&eta, &v), &central_jacobian(input, &eta, H), "input_sensitivity");

        // the extended dynamics are the physical ones
        let ed = model.extended_dynamics(&qe, &ue);
        let pd = physical(&qe, &ue);
        assert!((ed - pd).amax() <= 1e-11 * pd.amax().max(1.0), "extended_dynamics {ed} != physical {pd}");

        // d/dt F_eta(q_e) along the physical dynamics = (eta shifted by one block, Gamma + E u_e)
        let step = 1e-6;
        let eta_dot =
            (model.extended_to_eta(&(qe + pd * step)) - model.extended_to_eta(&(qe - pd * step))) / (2.0 * step);
        let eta_here = model.extended_to_eta(&qe);
        let (e, gamma) = model.decoupling(&qe);
        let v = gamma + e * ue;
        let scale = eta_dot.amax().max(1.0);
        for i in 0..NE - K {
            assert!((eta_dot[i] - eta_here[i + K]).abs() <= TOL * scale, "d eta_{i}/dt {eta_dot} vs eta {eta_here}");
        }
        for i in 0..K {
            let got = eta_dot[NE - K + i];
            assert!((got - v[i]).abs() <= TOL * scale, "xi^(r)_{i} = {got} but Gamma + E u_e = {}", v[i]);
        }
    }
}

#[test]
fn unicycle_jacobians_match_finite_differences() {
    check_model(&Unicycle, &mut rng(21), unicycle_eta, unicycle_extended, unicycle_physical);
}

#[test]
fn car_jacobians_match_finite_differences() {
    check_model(&Car::default(), &mut rng(25), car_eta, car_extended, car_physical);
}

#[test]
fn quadrotor_jacobians_match_finite_differences() {
    check_model(&PlanarQuadrotor::default(), &mut rng(22), quadrotor_eta, quadrotor_extended, quadrotor_physical);
}

#[test]
fn unicycle_decoupling_is_the_derived_one() {
    // docs/design.md section 3: E = [[cos, -v sin], [sin, v cos]], Gamma = 0
    let qe = SVector::from([1.0, 2.0, 0.7, 1.3]);
    let (e, gamma) = Unicycle.decoupling(&qe);
    let (s, c) = 0.7f64.sin_cos();
    let expected = SMatrix::<f64, 2, 2>::new(c, -1.3 * s, s, 1.3 * c);
    assert!((e - expected).amax() < 1e-15 && gamma.amax() == 0.0);
}

#[test]
fn range_gradients_match_finite_differences() {
    let problem = unicycle_problem();
    let sensor = &problem.info.sensor;
    let mut r = rng(23);
    let mut checked = 0;
    while checked < 200 {
        let p = SVector::from([uniform(&mut r, -1.0, 16.0), uniform(&mut r, -1.0, 16.0), 0.0]);
        if sensor.clearance(&p) < 0.05 {
            continue;
        }
        checked += 1;
        let mut h = SMatrix::<f64, 2, 2>::zeros();
        for i in 0..sensor.len() {
            let g = sensor.gradient(i, &p);
            let fd = central_jacobian(|p| SVector::from([sensor.measurement(i, p)]), &p, H).transpose();
            assert!((g - fd).amax() < TOL, "range {i} gradient {g} vs {fd}");
            // a range gradient is the unit vector from the marker, blind to the heading
            let m = SVector::from(sensor.markers()[i]);
            let position = SVector::from([p[0], p[1]]);
            assert!((g.fixed_rows::<2>(0) - (position - m).normalize()).amax() < 1e-14 && g[2] == 0.0);
            h.set_row(i, &g.fixed_rows::<2>(0).transpose());
        }
        let r_inv = sensor.noise().covariance().to_matrix().try_inverse().expect("R is regular");
        let w = SMatrix::<f64, 2, 2>::from_fn(|a, b| r_inv[(a, b)] / problem.horizon.step);
        let expected = h.transpose() * w * h;
        let got = pose_information(sensor, &SVector::from([p[0], p[1]])).expect("clear of the markers");
        assert!((got - expected).amax() <= 1e-12 * expected.amax(), "H^T W H: {got} vs {expected}");
    }
    // on a marker the Jacobian is undefined: no information, never a NaN
    assert!(pose_information(sensor, &SVector::from([0.0, 5.0])).is_none());
}

/// Central differences in time of the sampled `q_e(eta(t))` against `extended_dynamics`, on a
/// fine grid, away from the knots (where `q_e'` may jump).
fn check_along_path<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    spline: &BSpline,
    law: TimingLaw,
    path: &[SVector<f64, K>],
) where
    M: FlatSystem<N, K, NE>,
{
    let horizon = Horizon::new(10.0, 0.002);
    let mut traj = Trajectory::new();
    Sampler::new(spline.clone(), law, horizon, NE / K).sample(model, path, &mut traj).expect("regular");
    let h = horizon.time(1);
    let knots = spline.interior_knots();
    let mut checked = 0;
    for j in (1..traj.last()).step_by(37) {
        let (lo, hi) = (traj.jets.s[j - 1], traj.jets.s[j + 1]);
        if knots.iter().any(|k| (lo..=hi).contains(k)) {
            continue;
        }
        checked += 1;
        let mut fd = (traj.extended_state[j + 1] - traj.extended_state[j - 1]) / (2.0 * h);
        for &c in model.angle_components() {
            fd[c] = wrap_angle(traj.extended_state[j + 1][c] - traj.extended_state[j - 1][c]) / (2.0 * h);
        }
        let ed = model.extended_dynamics(&traj.extended_state[j], &traj.extended_input[j]);
        assert!(
            (ed - fd).amax() <= 1e-5 * fd.amax().max(1.0),
            "{} at t = {}: extended_dynamics {ed} vs d q_e / dt {fd}",
            model.name(),
            horizon.time(j)
        );
    }
    assert!(checked > 200, "only {checked} samples checked");
}

#[test]
fn extended_dynamics_is_the_time_derivative_along_a_path() {
    let unicycle = unicycle_problem();
    check_along_path(&unicycle.model, &unicycle.spline, unicycle.law, &points(&UNICYCLE_PATH));
    let quadrotor = quadrotor_problem();
    check_along_path(&quadrotor.model, &quadrotor.spline, quadrotor.law, &points(&QUADROTOR_PATH));
}

#[test]
#[should_panic(expected = "extended_dynamics")]
fn a_sign_error_in_the_decoupling_matrix_is_caught() {
    // the unicycle with `+v sin theta` in the first row of E: the checks above must reject it
    let wrong = crate::robots_and_sensors::UnicycleVariant { sign_error: true, ..Default::default() };
    check_model(&wrong, &mut rng(24), unicycle_eta, unicycle_extended, unicycle_physical);
}
