//! The identities of docs/design.md section 8 that the Constructibility Gramians must hold: the
//! information ODE of the Brunovsky system against the closed-form quadrature (letter eq. 9), the
//! AS Gramian against a discrete information filter (letter Remark 1), the exact Gramians of the
//! extended state in `q_e` and `eta` coordinates, the mu-norm bound, how far the AS-FL variants
//! are from AS on random feasible paths (the gradients are in `gradients.rs`). One file: the
//! identities share their sampling and information helpers, and each reads best beside the
//! others.
//!
//! Run with `cargo test -p flatsense --release --test integration gramian_identities -- --nocapture` to see
//! the printed errors and the table.

use crate::common::{
    QUADROTOR_PATH, UNICYCLE_PATH, points, quadrotor_problem, relative_difference, rk4_step, rng, rows, sci,
};
use crate::common::{
    car_problem, eigenvalues, quadrotor_position_problem, random_start, unicycle_bearing_problem, unicycle_problem,
    uniform,
};
use flatsense::gramian::reference::{brunovsky_quadrature, eta_exact_gramian, extended_gramian};
use flatsense::gramian::sensitivity::as_gramian;
use flatsense::gramian::{Information, Method, OdeGrid, dense_pattern, integrate_information};
use flatsense::gramian::{as_fl_gramian, dynamics_pattern};
use flatsense::horizon::Horizon;
use flatsense::model::FlatSystem;
use flatsense::objective::spectrum;
use flatsense::problem::Problem;
use flatsense::sensor::Sensor;
use flatsense::spline::BSpline;
use flatsense::trajectory::{Sampler, Trajectory};
use nalgebra::{Const, DMatrix, SMatrix, SVector, SymmetricEigen};
use num_dual::{DualVec, jacobian};

/// The problem's sensor and priors, with the Gramian weight `W = (R dT)^-1` of sampling time `dt`.
fn information_for<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    dt: f64,
) -> Information<N, NE>
where
    M: FlatSystem<N, K, NE>,
{
    let sensor = problem.info.sensor.with_step(dt).expect("valid sensor");
    Information { sensor, ..problem.info.clone() }
}

/// The trajectory of `path` on `spline` with the problem's timing law over `T = 10 s` in steps `dt`.
fn sample<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    spline: &BSpline,
    dt: f64,
    path: &[SVector<f64, K>],
) -> Trajectory<f64, N, K, NE>
where
    M: FlatSystem<N, K, NE>,
{
    let mut traj = Trajectory::new();
    Sampler::new(spline.clone(), problem.law, Horizon::new(10.0, dt), NE / K)
        .sample(&problem.model, path, &mut traj)
        .expect("the path is regular");
    traj
}

/// `A_b` of the Brunovsky chain: `eta_i' = eta_{i+K}`.
fn brunovsky_a<const K: usize, const NE: usize>() -> SMatrix<f64, NE, NE> {
    let mut a = SMatrix::zeros();
    for i in 0..NE - K {
        a[(i, i + K)] = 1.0;
    }
    a
}

/// The measurement Jacobian `H = dh/dpose` (p x 3) of the sensor at the pose of state `q`.
fn pose_jacobian<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE>,
    q: &SVector<f64, N>,
) -> DMatrix<f64>
where
    M: FlatSystem<N, K, NE>,
{
    let pose = model.pose_of_state(q);
    DMatrix::from_fn(info.sensor.len(), 3, |i, c| info.sensor.gradient(i, &pose)[c])
}

/// `W = (R dT)^-1` of `info`'s sensor sampled every `dt`.
fn weight<const N: usize, const NE: usize>(info: &Information<N, NE>, dt: f64) -> DMatrix<f64> {
    info.sensor.noise().covariance().to_matrix().try_inverse().expect("R is regular") / dt
}

/// `H_eta^T W H_eta` at sample `j`, `H_eta = H d pose / d eta` (the pose map's Jacobian by
/// num-dual), for any sensor and robot.
fn eta_measurement<M, const N: usize, const K: usize, const NE: usize>(
    model: &M,
    info: &Information<N, NE>,
    traj: &Trajectory<f64, N, K, NE>,
    j: usize,
) -> SMatrix<f64, NE, NE>
where
    M: FlatSystem<N, K, NE>,
{
    let h = pose_jacobian(model, info, &traj.state[j]);
    let pose_map = jacobian(|e| model.pose_of_eta(&e), &traj.eta(j)).1;
    let h_eta = h * DMatrix::from_fn(3, NE, |a, b| pose_map[(a, b)]);
    let m = h_eta.transpose() * weight(info, traj.horizon.step) * h_eta;
    SMatrix::from_fn(|a, b| m[(a, b)])
}

const STEPS: [f64; 4] = [0.1, 0.05, 0.025, 0.0125];

/// RK4 of `G' = -A_b^T G - G A_b + H_eta^T W H_eta` from zero equals the Simpson
/// quadrature of eq. (9); from the prior `J_eta(t0)^T P_qe0^-1 J_eta(t0)` it equals the quadrature
/// plus `exp(A_b delta)^T prior exp(A_b delta)` (nalgebra's matrix exponential). Also checks the
/// assembly of the three AS-FL variants of eq. (21) from these parts.
fn check_brunovsky_integrator<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    path: &[SVector<f64, K>],
) -> [f64; 4]
where
    M: FlatSystem<N, K, NE>,
{
    let ab = brunovsky_a::<K, NE>();
    STEPS.map(|dt| {
        let info = information_for(problem, dt);
        let traj = sample(problem, &problem.spline, dt, path);
        let steps = traj.horizon.steps;
        let quadrature = brunovsky_quadrature(&problem.model, &info, &traj).expect("regular");
        let pattern = dense_pattern(NE);
        let grid = OdeGrid { steps, h: dt, pattern: &pattern, jumps: &[] };
        let from_zero = integrate_information(SMatrix::zeros(), &grid, |j, _| {
            (ab, eta_measurement(&problem.model, &info, &traj, j))
        });
        let j0 = problem.model.eta_jacobian(&traj.eta(0));
        let prior = j0.transpose() * info.extended_prior * j0;
        let from_prior =
            integrate_information(prior, &grid, |j, _| (ab, eta_measurement(&problem.model, &info, &traj, j)));
        let delta = -traj.horizon.time(traj.last());
        // exp(A_b delta) by its series, finite since A_b is nilpotent
        let (mut phi, mut term) = (SMatrix::<f64, NE, NE>::identity(), SMatrix::<f64, NE, NE>::identity());
        for k in 1..NE {
            term = term * ab * (delta / k as f64);
            phi += term;
        }
        let expected = phi.transpose() * prior * phi + quadrature;
        let error = relative_difference(&from_zero, &quadrature).max(relative_difference(&from_prior, &expected));

        // eq. (21) assembled here: Phi = exp(A_b delta) + c Y Z, Y = sum_j A_b^j delta^(j+1)/(j+1)! B_b
        let mut bb = SMatrix::<f64, NE, K>::zeros();
        for d in 0..K {
            bb[(NE - K + d, d)] = 1.0;
        }
        let mut series = SMatrix::<f64, NE, NE>::zeros();
        let (mut power, mut coefficient) = (SMatrix::<f64, NE, NE>::identity(), delta);
        for j in 0..NE / K {
            series += power * coefficient;
            power *= ab;
            coefficient *= delta / (j + 2) as f64;
        }
        let y = series * bb;
        let last = traj.last();
        let z = problem.model.input_sensitivity(&traj.eta(last), &traj.flat_input(last));
        let e = problem.model.decoupling(&traj.extended_state[last]).0;
        let d = problem.model.eta_jacobian_inverse(&traj.extended_state[last]);
        for (method, gain) in
            [(Method::AsFlBrunovsky, SMatrix::zeros()), (Method::AsFl, y * z), (Method::AsFlCorrected, -(y * e * z))]
        {
            let phi = phi + gain;
            let g_eta = phi.transpose() * prior * phi + quadrature;
            let expected = (d.transpose() * g_eta * d).fixed_view::<N, N>(0, 0).into_owned();
            let got = as_fl_gramian(&problem.model, &info, &traj, method).expect("an AS-FL method").expect("regular");
            let r = relative_difference(&got, &expected);
            assert!(r < 1e-12, "{} {method} at dT = {dt}: differs from eq. (21) by {r:.3e}", problem.model.name());
        }
        error
    })
}

#[test]
fn brunovsky_information_ode_equals_the_closed_form_quadrature() {
    let car = car_problem();
    let cases = [
        ("unicycle", check_brunovsky_integrator(&unicycle_problem(), &points(&UNICYCLE_PATH))),
        ("quadrotor", check_brunovsky_integrator(&quadrotor_problem(), &points(&QUADROTOR_PATH))),
        ("car", check_brunovsky_integrator(&car, &random_start(&car, 0))),
        ("unicycle-bearing", check_brunovsky_integrator(&unicycle_bearing_problem(), &points(&UNICYCLE_PATH))),
        ("quadrotor-position", check_brunovsky_integrator(&quadrotor_position_problem(), &points(&QUADROTOR_PATH))),
    ];
    println!("RK4 of the Brunovsky information ODE vs eq. (9) + propagated prior, ||.||_F relative");
    println!("  dT                 = {STEPS:?}");
    for (name, e) in &cases {
        println!("  {name:<18} = {}", sci(e));
    }
    for (name, e) in cases {
        assert!(e[0] < 1e-6, "{name}: {}", sci(&e));
        for w in e.windows(2) {
            // fourth order, unless already at rounding level
            assert!(w[1] < 1e-13 || w[0] / w[1] > 8.0, "{name}: {}", sci(&e));
        }
    }
}

/// `Y_0 = P0^-1`, `Y_{k+1} = F_k^-T Y_k F_k^-1 + H_{k+1}^T R^-1 H_{k+1}` with `F_k` the
/// Jacobian (num-dual) of the RK4 step of the dynamics under the planned inputs, measurements at
/// `t_1..t_N`; relative distance to the AS Gramian at each `dT`.
fn information_filter_errors<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    path: &[SVector<f64, K>],
) -> [f64; 4]
where
    M: FlatSystem<N, K, NE>,
{
    STEPS.map(|dt| {
        let info = information_for(problem, dt);
        let traj = sample(problem, &problem.spline, dt, path);
        let g = as_gramian(&problem.model, &info, &dynamics_pattern(&problem.model), &traj).expect("regular");
        let r_inv = weight(&info, 1.0);
        let [x, y] = problem.model.position_components();
        let heading = problem.model.heading_component();
        let mut y_info = info.prior;
        for k in 0..traj.horizon.steps {
            let u = [0, 1, 2].map(|i| traj.input[2 * k + i].map(DualVec::<f64, Const<N>>::from_re));
            let f = jacobian(|q| rk4_step(&problem.model, &q, [&u[0], &u[1], &u[2]], dt), &traj.state[2 * k]).1;
            let f_inv = f.try_inverse().expect("an RK4 step is regular");
            // H = H_pose in the pose's columns of q
            let h_pose = pose_jacobian(&problem.model, &info, &traj.state[2 * k + 2]);
            let h = DMatrix::from_fn(info.sensor.len(), N, |i, c| {
                if c == x {
                    h_pose[(i, 0)]
                } else if c == y {
                    h_pose[(i, 1)]
                } else if Some(c) == heading {
                    h_pose[(i, 2)]
                } else {
                    0.0
                }
            });
            let update = h.transpose() * &r_inv * h;
            y_info = f_inv.transpose() * y_info * f_inv + SMatrix::<f64, N, N>::from_fn(|a, b| update[(a, b)]);
        }
        relative_difference(&y_info, &g)
    })
}

#[test]
fn as_gramian_is_the_limit_of_the_discrete_information_filter() {
    let car = car_problem();
    let cases = [
        ("unicycle", information_filter_errors(&unicycle_problem(), &points(&UNICYCLE_PATH))),
        ("quadrotor", information_filter_errors(&quadrotor_problem(), &points(&QUADROTOR_PATH))),
        ("car", information_filter_errors(&car, &random_start(&car, 0))),
        ("unicycle-bearing", information_filter_errors(&unicycle_bearing_problem(), &points(&UNICYCLE_PATH))),
        ("quadrotor-position", information_filter_errors(&quadrotor_position_problem(), &points(&QUADROTOR_PATH))),
    ];
    println!("discrete information filter (no process noise) vs AS Gramian, ||.||_F relative");
    println!("  dT                 = {STEPS:?}");
    for (name, e) in &cases {
        println!("  {name:<18} = {}", sci(e));
    }
    for (name, e) in cases {
        assert!(e[0] < 0.1, "{name}: {}", sci(&e));
        for w in e.windows(2) {
            let ratio = w[0] / w[1];
            assert!((1.6..2.6).contains(&ratio), "{name}: not first order: {}", sci(&e));
        }
    }
}

#[test]
fn extended_gramian_leading_block_is_the_as_gramian() {
    fn check<M, const N: usize, const K: usize, const NE: usize>(
        problem: &Problem<M, N, K, NE>,
        path: &[SVector<f64, K>],
    ) where
        M: FlatSystem<N, K, NE>,
    {
        for dt in [0.1, 0.025] {
            let info = information_for(problem, dt);
            let traj = sample(problem, &problem.spline, dt, path);
            let g = as_gramian(&problem.model, &info, &dynamics_pattern(&problem.model), &traj).expect("regular");
            let ge = extended_gramian(&problem.model, &info, &traj).expect("regular");
            let r = relative_difference(&ge.fixed_view::<N, N>(0, 0).into_owned(), &g);
            assert!(r < 1e-9, "{} at dT = {dt}: leading block differs by {r:.3e}", problem.model.name());
            // the whole matrix is symmetric positive definite
            assert!((ge - ge.transpose()).amax() <= 1e-12 * ge.amax());
            assert!(eigenvalues(&ge)[0] > 0.0);
        }
    }
    check(&unicycle_problem(), &points(&UNICYCLE_PATH));
    check(&quadrotor_problem(), &points(&QUADROTOR_PATH));
    let car = car_problem();
    check(&car, &random_start(&car, 0));
    check(&unicycle_bearing_problem(), &points(&UNICYCLE_PATH));
    check(&quadrotor_position_problem(), &points(&QUADROTOR_PATH));
}

/// `eta_exact_gramian` against `extended_gramian` at dT = 0.1, 0.05, 0.025, 0.0125 on
/// `spline`.
fn eta_exact_errors<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    spline: &BSpline,
    path: &[SVector<f64, K>],
) -> [f64; 4]
where
    M: FlatSystem<N, K, NE>,
{
    STEPS.map(|dt| {
        let info = information_for(problem, dt);
        let traj = sample(problem, spline, dt, path);
        let ge = extended_gramian(&problem.model, &info, &traj).expect("regular");
        let g_eta = eta_exact_gramian(&problem.model, &info, &traj).expect("regular");
        relative_difference(&g_eta, &ge)
    })
}

/// On knot-free curves (one polynomial piece, analytic inputs) the two exact Gramians agree up to
/// RK4's error, which shrinks at fourth order. On the shipped splines the matrix of the `eta`
/// system, `A_b + B_b dv/d eta|u_e`, depends on `u_e`, which jumps at the knots (unicycle
/// `omega`, quadrotor `tau`): the difference then shrinks at first order only.
#[test]
fn eta_exact_gramian_equals_extended_gramian_up_to_the_integrator() {
    let unicycle = unicycle_problem();
    let quadrotor = quadrotor_problem();
    let car = car_problem();
    let (uni_path, quad_path, car_path) = (points(&UNICYCLE_PATH), points(&QUADROTOR_PATH), random_start(&car, 0));
    let bearing = unicycle_bearing_problem();
    let smooth = [
        ("unicycle, Bezier degree 5", eta_exact_errors(&unicycle, &BSpline::new(5, 6).unwrap(), &uni_path)),
        ("quadrotor, Bezier degree 7", eta_exact_errors(&quadrotor, &BSpline::new(7, 8).unwrap(), &quad_path)),
        ("car, Bezier degree 6", eta_exact_errors(&car, &BSpline::new(6, 7).unwrap(), &car_path)),
        ("bearing, Bezier degree 5", eta_exact_errors(&bearing, &BSpline::new(5, 6).unwrap(), &uni_path)),
    ];
    let shipped = [
        ("unicycle, shipped spline", eta_exact_errors(&unicycle, &unicycle.spline, &uni_path)),
        ("quadrotor, shipped spline", eta_exact_errors(&quadrotor, &quadrotor.spline, &quad_path)),
        ("car, shipped spline", eta_exact_errors(&car, &car.spline, &car_path)),
    ];
    println!("eta_exact_gramian vs extended_gramian, ||.||_F relative, dT = {STEPS:?}");
    for (name, e) in smooth.iter().chain(&shipped) {
        println!("  {name:<27} {}", sci(e));
    }
    for (name, e) in smooth {
        // the car's curvature and steering rate vary fastest: the same order, a larger constant
        assert!(e[0] < 1e-4 && e[3] < 1e-7, "{name}: {}", sci(&e));
        for w in e.windows(2) {
            assert!(w[1] < 1e-13 || w[0] / w[1] > 8.0, "{name}: not fourth order: {}", sci(&e));
        }
    }
    for (name, e) in shipped {
        assert!(e[0] < 5e-3 && e[3] < e[0] / 4.0, "{name}: {}", sci(&e));
    }
}

/// For every method along one path: `||G||_mu <= lambda_min`, the bound
/// `||G||_mu >= n^(-1/mu) lambda_min`, growth towards `lambda_min` with `mu`, and the plain formula
/// `(sum lambda_i^-mu)^(-1/mu)` at `mu = 10`.
fn check_mu_norm<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    path: &[SVector<f64, K>],
) where
    M: FlatSystem<N, K, NE>,
{
    let traj = sample(problem, &problem.spline, problem.horizon.step, path);
    for method in Method::ALL {
        let g = problem.gramian(method, &traj).expect("regular");
        let eigenvalues = eigenvalues(&g);
        let lambda_min = eigenvalues[0];
        assert!(lambda_min > 0.0);
        let plain = eigenvalues.iter().map(|l| l.powf(-10.0)).sum::<f64>().powf(-0.1);
        let mut previous = 0.0;
        for mu in [10.0, 100.0, 1000.0] {
            let s = spectrum(&g, mu).expect("positive definite");
            assert!((s.lambda_min - lambda_min).abs() <= 1e-12 * lambda_min);
            assert!(s.mu_norm <= lambda_min * (1.0 + 1e-14), "{method}, mu = {mu}: {} > {lambda_min}", s.mu_norm);
            assert!(s.mu_norm >= lambda_min * (N as f64).powf(-1.0 / mu) * (1.0 - 1e-14));
            // non-decreasing in mu (equal to lambda_min in f64 once the other eigenvalues' terms
            // fall below rounding)
            assert!(s.mu_norm >= previous, "{method}: the mu-norm decreases with mu");
            previous = s.mu_norm;
            if mu == 10.0 {
                assert!((s.mu_norm - plain).abs() <= 1e-12 * plain, "{method}: {} vs {plain}", s.mu_norm);
            }
        }
        // ln(n) / mu bounds the relative gap at mu = 1000
        assert!((lambda_min - previous) / lambda_min <= (N as f64).ln() / 1000.0);
    }
}

#[test]
fn mu_norm_is_a_lower_bound_that_tends_to_lambda_min() {
    check_mu_norm(&unicycle_problem(), &points(&UNICYCLE_PATH));
    check_mu_norm(&quadrotor_problem(), &points(&QUADROTOR_PATH));
    let car = car_problem();
    check_mu_norm(&car, &random_start(&car, 0));
    check_mu_norm(&unicycle_bearing_problem(), &points(&UNICYCLE_PATH));
}

/// Seeded feasible perturbations of a hand-made path: `free(i)` says which control points move
/// (and how), `count` paths, feasible per [`Problem::evaluate`].
fn random_paths<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    base: &[SVector<f64, K>],
    seed: u64,
    count: usize,
    perturb: impl Fn(&mut rand_chacha::ChaCha8Rng, &[SVector<f64, K>]) -> Vec<SVector<f64, K>>,
) -> Vec<(Vec<Vec<f64>>, flatsense::problem::Evaluation)>
where
    M: FlatSystem<N, K, NE>,
{
    let mut r = rng(seed);
    let mut out = Vec::new();
    for _ in 0..20_000 {
        if out.len() == count {
            break;
        }
        let path = perturb(&mut r, base);
        if let Ok(e) = problem.evaluate(&rows(&path))
            && e.feasible
        {
            out.push((rows(&path), e));
        }
    }
    assert_eq!(out.len(), count, "too few feasible random paths");
    out
}

/// `evaluation`'s path evaluated again by `problem` (another sensor on the same robot).
fn reevaluate<M, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE>,
    path: &[Vec<f64>],
) -> flatsense::problem::Evaluation
where
    M: FlatSystem<N, K, NE>,
{
    let e = problem.evaluate(path).expect("the path evaluates");
    assert!(e.feasible, "the range scenario's feasible path is feasible here too");
    e
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) }
}

/// The relative difference of `lambda_min` of each AS-FL variant to AS over 20 seeded random
/// feasible paths per robot (the figures docs/verification.md quotes): every Gramian finite,
/// symmetric and positive definite; the medians, minima and maxima as measured (to 5e-3, the
/// paths being seeded); on the unicycle every variant's median within 1 % of AS, on the
/// quadrotor every variant overestimating the information in median by more than 25 %; the same
/// paths seen by bearings (unicycle: every variant underestimating by more than 15 %) and by a
/// position sensor (quadrotor: overestimating by more than 100 %).
#[test]
fn as_fl_variants_against_as_on_random_paths() {
    let unicycle = unicycle_problem();
    let uni = random_paths(&unicycle, &points(&UNICYCLE_PATH), 61, 20, |r, base| {
        // P1 fixed; P2 on the heading ray (-1, 0) at a random distance; P3..P6 perturbed
        let mut p = base.to_vec();
        p[1] = p[0] + SVector::from([-uniform(r, 0.5, 3.0), 0.0]);
        for q in &mut p[2..] {
            *q += SVector::from([uniform(r, -1.5, 1.5), uniform(r, -1.5, 1.5)]);
        }
        p
    });
    let quadrotor = quadrotor_problem();
    let quad = random_paths(&quadrotor, &points(&QUADROTOR_PATH), 62, 20, |r, base| {
        // P1..P4 fixed (start at rest, hover thrust); P5..P8 perturbed
        let mut p = base.to_vec();
        for q in &mut p[4..] {
            *q += SVector::from([uniform(r, -1.0, 1.0), uniform(r, -1.0, 1.0)]);
        }
        p
    });
    // the same paths measured by the other sensors: bearings from the unicycle, the position of
    // the quadrotor (the constraints are those of the range scenarios, so the paths are feasible)
    let bearing_problem = unicycle_bearing_problem();
    let bearing: Vec<_> = uni.iter().map(|(path, _)| reevaluate(&bearing_problem, path)).collect();
    let position_problem = quadrotor_position_problem();
    let position: Vec<_> = quad.iter().map(|(path, _)| reevaluate(&position_problem, path)).collect();
    let (uni, quad): (Vec<_>, Vec<_>) =
        (uni.into_iter().map(|(_, e)| e).collect(), quad.into_iter().map(|(_, e)| e).collect());
    // (case, method, median, min, max) of (lambda_min(method) - lambda_min(as)) / lambda_min(as)
    let measured = [
        ("unicycle", Method::AsFl, 0.0029, -0.1904, 0.2258),
        ("unicycle", Method::AsFlBrunovsky, -0.0010, -0.2324, 0.2259),
        ("unicycle", Method::AsFlCorrected, -0.0016, -0.2533, 0.2243),
        ("quadrotor", Method::AsFl, 0.3498, -0.0798, 0.6237),
        ("quadrotor", Method::AsFlBrunovsky, 0.2956, -0.1900, 0.7025),
        ("quadrotor", Method::AsFlCorrected, 0.4667, 0.1929, 0.8756),
        ("unicycle-bearing", Method::AsFl, -0.1982, -0.3295, 0.6626),
        ("unicycle-bearing", Method::AsFlBrunovsky, -0.2393, -0.4945, 0.0311),
        ("unicycle-bearing", Method::AsFlCorrected, -0.2005, -0.5802, 0.6236),
        ("quadrotor-position", Method::AsFl, 1.5714, -0.0970, 1.7809),
        ("quadrotor-position", Method::AsFlBrunovsky, 1.4728, -0.0060, 1.8485),
        ("quadrotor-position", Method::AsFlCorrected, 1.5716, 1.3387, 1.7817),
    ];
    println!("(lambda_min(method) - lambda_min(as)) / lambda_min(as) over 20 random feasible paths");
    println!("  {:<18} {:<16} {:>10} {:>10} {:>10}", "case", "method", "median", "min", "max");
    let cases =
        [("unicycle", &uni), ("quadrotor", &quad), ("unicycle-bearing", &bearing), ("quadrotor-position", &position)];
    for (case, paths) in cases {
        for e in paths.iter() {
            for (method, m) in &e.methods {
                let n = m.gramian.len();
                let g = DMatrix::from_fn(n, n, |i, j| m.gramian[i][j]);
                assert!(g.iter().all(|x| x.is_finite()), "{case} {method}: non-finite Gramian");
                assert!((&g - g.transpose()).amax() <= 1e-12 * g.amax(), "{case} {method}: not symmetric");
                let lambda_min = SymmetricEigen::new(g).eigenvalues.min();
                assert!(lambda_min > 0.0 && (lambda_min - m.lambda_min).abs() <= 1e-10 * lambda_min);
                assert!(m.mu_norm.is_finite() && m.mu_norm > 0.0 && m.mu_norm <= m.lambda_min * (1.0 + 1e-14));
            }
        }
        let mut reference: Vec<f64> = paths.iter().map(|e| e.methods[&Method::As].lambda_min).collect();
        println!("  {case:<18} {:<16} {:>10.4} (median lambda_min, absolute)", "as", median(&mut reference));
        for &(_, method, median_then, min_then, max_then) in measured.iter().filter(|m| m.0 == case) {
            let mut rel: Vec<f64> = paths
                .iter()
                .map(|e| {
                    let a = e.methods[&Method::As].lambda_min;
                    (e.methods[&method].lambda_min - a) / a
                })
                .collect();
            let (lo, hi) = rel.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(*x), h.max(*x)));
            let med = median(&mut rel);
            println!("  {case:<18} {:<16} {med:>10.4} {lo:>10.4} {hi:>10.4}", method.name());
            for (what, found, then) in [("median", med, median_then), ("min", lo, min_then), ("max", hi, max_then)] {
                assert!((found - then).abs() <= 5e-3, "{case} {method}: {what} {found:.4}, measured {then:.4}");
            }
            match case {
                "unicycle" => assert!(med.abs() < 0.01, "{case} {method}: median {med:.4}"),
                "quadrotor" => assert!(med > 0.25, "{case} {method}: median {med:.4}"),
                // bearings: eq. (21) underestimates; a linear measurement of the flat output does
                // not make it closer: it overestimates more than with ranges
                "unicycle-bearing" => assert!(med < -0.15, "{case} {method}: median {med:.4}"),
                _ => assert!(med > 1.0, "{case} {method}: median {med:.4}"),
            }
        }
    }
}
