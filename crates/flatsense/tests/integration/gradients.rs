//! Exact gradients against finite differences: the gradient of `||G||_mu` of every method, and of
//! every constraint, through dual control points against Richardson-extrapolated central
//! differences of the `f64` pipeline, for both robots (docs/design.md section 8).

use crate::common::{QUADROTOR_PATH, UNICYCLE_PATH, points, quadrotor_problem};
use crate::common::{
    car_problem, quadrotor_position_problem, random_start, unicycle_bearing_problem, unicycle_problem,
};
use flatsense::Real;
use flatsense::gramian::Method;
use flatsense::model::FlatSystem;
use flatsense::objective::{spectrum, spectrum_with_gradient};
use flatsense::problem::Problem;
use flatsense::real::{Grad, unit};
use flatsense::trajectory::Trajectory;
use nalgebra::SVector;

/// For one robot: the gradient of `||G||_mu` through `Grad<W>` control points (every
/// coordinate of every control point seeded, `W = K L`) against finite differences of the `f64`
/// pipeline, for every method; and the gradient of every constraint.
///
/// The differences are central with steps `h` and `h / 2`, Richardson-extrapolated (error
/// `O(h^4)`): the quadrotor's Gramian has `lambda_max / lambda_min ~ 3e7`, so rounding puts noise
/// `~ eps lambda_max / h` on differences of its mu-norm and `h` cannot be small.
fn check_gradients<M, const N: usize, const K: usize, const NE: usize, const W: usize>(
    problem: &Problem<M, N, K, NE>,
    path: &[SVector<f64, K>],
    h: f64,
) where
    M: FlatSystem<N, K, NE>,
{
    assert_eq!(W, K * path.len());
    let seeded: Vec<SVector<Grad<W>, K>> =
        path.iter().enumerate().map(|(i, p)| SVector::from_fn(|d, _| unit::<W>(p[d], K * i + d))).collect();
    let mut sampler = problem.sampler();
    let mut traj = Trajectory::<Grad<W>, N, K, NE>::new();
    sampler.sample(&problem.model, &seeded, &mut traj).expect("regular");
    let mut plain = Trajectory::<f64, N, K, NE>::new();
    let mut evaluate = |p: &[SVector<f64, K>], method: Option<Method>, out: &mut Vec<f64>| {
        sampler.sample(&problem.model, p, &mut plain).expect("regular");
        match method {
            Some(m) => {
                let g = problem.gramian(m, &plain).expect("regular");
                out.clear();
                out.push(spectrum(&g, problem.mu).expect("positive definite").mu_norm);
            }
            None => problem.constraints(&plain, out),
        }
    };
    // (f(x + step e_w) - f(x - step e_w)) / (2 step) of every output
    let mut central = |w: usize, step: f64, method: Option<Method>| -> Vec<f64> {
        let (mut plus, mut minus) = (Vec::new(), Vec::new());
        let mut p = path.to_vec();
        p[w / K][w % K] += step;
        evaluate(&p, method, &mut plus);
        p[w / K][w % K] -= 2.0 * step;
        evaluate(&p, method, &mut minus);
        plus.iter().zip(&minus).map(|(a, b)| (a - b) / (2.0 * step)).collect()
    };
    let mut differences = |method: Option<Method>| -> Vec<SVector<f64, W>> {
        let mut columns: Vec<SVector<f64, W>> = Vec::new();
        for w in 0..W {
            let (coarse, fine) = (central(w, h, method), central(w, 0.5 * h, method));
            columns.resize(coarse.len(), SVector::zeros());
            for (c, (a, b)) in columns.iter_mut().zip(coarse.iter().zip(&fine)) {
                c[w] = (4.0 * b - a) / 3.0;
            }
        }
        columns
    };
    for method in Method::ALL {
        let g = problem.gramian(method, &traj).expect("regular");
        let (s, grad) = spectrum_with_gradient(&g, problem.mu).expect("positive definite");
        let fd = differences(Some(method))[0];
        let value = spectrum(&g.map(|x| x.value()), problem.mu).expect("positive definite").mu_norm;
        assert!((s.mu_norm - value).abs() <= 1e-14 * value);
        let scale = fd.amax();
        assert!(scale > 1e-3, "{method}: the objective does not depend on the control points");
        println!(
            "{} {:<16} max |AD - FD| / max |FD| = {:.1e}",
            problem.model.name(),
            method.name(),
            (grad - fd).amax() / scale
        );
        assert!(
            (grad - fd).amax() <= 1e-5 * scale,
            "{} {method}: gradient\n{grad}differs from central differences\n{fd}",
            problem.model.name()
        );
    }
    let mut duals = Vec::new();
    problem.constraints(&traj, &mut duals);
    let fd = differences(None);
    assert_eq!(duals.len(), fd.len());
    let kinds = problem.constraint_kinds();
    let mut worst: f64 = 0.0;
    for (i, (c, f)) in duals.iter().zip(&fd).enumerate() {
        let ad = flatsense::real::derivative_of(c);
        worst = worst.max((ad - f).amax() / (1e-2 + f.amax()));
        assert!(
            (ad - f).amax() <= 1e-7 + 1e-5 * f.amax(),
            "{}: gradient of constraint {i} ({}) is\n{ad}central differences give\n{f}",
            problem.model.name(),
            problem.constraint_label(kinds[i].0, kinds[i].1)
        );
    }
    println!("{} {} constraints, max |AD - FD| / (0.01 + max |FD|) = {worst:.1e}", problem.model.name(), fd.len());
}

#[test]
fn objective_and_constraint_gradients_match_finite_differences() {
    check_gradients::<_, 3, 2, 4, 12>(&unicycle_problem(), &points(&UNICYCLE_PATH), 1e-4);
    check_gradients::<_, 6, 2, 8, 16>(&quadrotor_problem(), &points(&QUADROTOR_PATH), 1e-2);
}

#[test]
fn car_and_other_sensors_gradients_match_finite_differences() {
    let car = car_problem();
    check_gradients::<_, 4, 2, 6, 14>(&car, &random_start(&car, 0), 1e-3);
    check_gradients::<_, 3, 2, 4, 12>(&unicycle_bearing_problem(), &points(&UNICYCLE_PATH), 1e-4);
    check_gradients::<_, 6, 2, 8, 16>(&quadrotor_position_problem(), &points(&QUADROTOR_PATH), 1e-2);
}
