//! A robot and a sensor defined outside the crate, planned and estimated through the same public
//! API as the built-in ones.
//!
//! The robot is a planar double integrator (a hovering drone commanded in acceleration):
//! `q = (x, y, vx, vy)`, `u = (ax, ay)`, flat output `(x, y)` with relative degree 2, no dynamic
//! extension and no singularity. The sensor is a camera on top of a mast at each of two
//! markers, measuring the depression angle to the robot, `atan(h / distance)`: a measurement of
//! the position alone, nonlinear, and blind on the mast's axis.
//!
//! The program builds Problem 1 with `Problem::new`, plans with `as` and `as-fl` from a seeded
//! random start, executes each plan open loop, runs the EKF over noisy measurements and prints
//! `lambda_min` of the Gramian and the final RMS error.
//!
//! `cargo run --release -p flatsense --example custom_flat_system`

use flatsense::estimate::{EstimatorKind, FilterSetup, execute, measurements, run_estimator};
use flatsense::problem::{RandomConfig, SolverConfig};
use flatsense::sensor::{Noise, NoiseCovariance, SensorError};
use flatsense::timing::TimingLaw;
use flatsense::trajectory::Trajectory;
use flatsense::{FlatSystem, InitialGuess, Method, Problem, ProblemSpec, Real, Sensor};
use nalgebra::{DMatrix, SMatrix, SVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// `x'' = ax`, `y'' = ay`: the flat output is the position, `eta = q`.
#[derive(Debug, Clone)]
struct DoubleIntegrator;

impl FlatSystem<4, 2, 4> for DoubleIntegrator {
    fn name(&self) -> &'static str {
        "double_integrator"
    }
    fn state_names(&self) -> &'static [&'static str] {
        &["x", "y", "vx", "vy"]
    }
    fn input_names(&self) -> &'static [&'static str] {
        &["ax", "ay"]
    }
    fn extended_names(&self) -> &'static [&'static str] {
        &[]
    }
    fn state_units(&self) -> &'static [&'static str] {
        &["m", "m", "m/s", "m/s"]
    }
    fn input_units(&self) -> &'static [&'static str] {
        &["m/s^2", "m/s^2"]
    }
    fn extended_units(&self) -> &'static [&'static str] {
        &[]
    }
    fn position_components(&self) -> [usize; 2] {
        [0, 1]
    }
    fn dynamics<T: Real>(&self, q: &SVector<T, 4>, u: &SVector<T, 2>) -> SVector<T, 4> {
        SVector::from([q[2], q[3], u[0], u[1]])
    }
    fn eta_to_extended<T: Real>(&self, eta: &SVector<T, 4>) -> SVector<T, 4> {
        *eta
    }
    fn extended_to_eta<T: Real>(&self, qe: &SVector<T, 4>) -> SVector<T, 4> {
        *qe
    }
    fn decoupling<T: Real>(&self, _qe: &SVector<T, 4>) -> (SMatrix<T, 2, 2>, SVector<T, 2>) {
        (SMatrix::identity(), SVector::zeros())
    }
    fn physical_input<T: Real>(&self, _qe: &SVector<T, 4>, ue: &SVector<T, 2>) -> SVector<T, 2> {
        *ue
    }
    /// Never singular.
    fn singularity_margin<T: Real>(&self, _qe: &SVector<T, 4>) -> T {
        T::cst(1.0)
    }
    fn position_of_eta<T: Real>(&self, eta: &SVector<T, 4>) -> SVector<T, 2> {
        SVector::from([eta[0], eta[1]])
    }
    fn flat_output_is_position(&self) -> bool {
        true
    }
}

/// Depression angles from mast-top cameras at `(x_i, y_i, height)`, rad.
#[derive(Debug, Clone)]
struct MastCameras {
    masts: Vec<[f64; 2]>,
    height: f64,
    noise: Noise,
}

impl MastCameras {
    fn new(masts: Vec<[f64; 2]>, height: f64, variance: f64, dt: f64) -> Result<Self, SensorError> {
        let noise = Noise::new(NoiseCovariance::Diagonal(vec![variance; masts.len()]), dt, masts.len())?;
        Ok(Self { masts, height, noise })
    }
}

impl Sensor for MastCameras {
    fn name(&self) -> &'static str {
        "mast_cameras"
    }
    /// `atan(h / d)`, `d` the horizontal distance to mast `i` (its gradient by automatic
    /// differentiation, as the trait provides).
    fn measurement<T: Real>(&self, i: usize, pose: &SVector<T, 3>) -> T {
        let [mx, my] = self.masts[i];
        let (dx, dy) = (pose[0] - mx, pose[1] - my);
        (T::cst(self.height) / (dx * dx + dy * dy).sqrt()).atan()
    }
    fn noise(&self) -> &Noise {
        &self.noise
    }
    /// Straight below a camera the angle is not differentiable.
    fn clearance(&self, pose: &SVector<f64, 3>) -> f64 {
        self.masts.iter().map(|m| (pose[0] - m[0]).hypot(pose[1] - m[1])).fold(f64::INFINITY, f64::min)
    }
}

fn main() -> Result<(), flatsense::Error> {
    let dt = 0.1;
    // two 3 m masts; an angle noise of 0.02 rad (about 1 degree)
    let sensor = MastCameras::new(vec![[0.0, 0.0], [0.0, 5.0]], 3.0, 4e-4, dt)?;
    let bounds = |entries: &[(&str, [f64; 2])]| -> BTreeMap<String, [f64; 2]> {
        entries.iter().map(|(name, bound)| (name.to_string(), *bound)).collect()
    };
    let spec = ProblemSpec {
        initial_state: vec![10.0, 1.0, 0.0, 0.0],
        initial_covariance: DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![0.1, 0.1, 0.01, 0.01])),
        extended_prior_variances: vec![],
        state_bounds: bounds(&[("x", [0.0, 15.0]), ("y", [0.0, 15.0])]),
        input_bounds: bounds(&[("ax", [-1.0, 1.0]), ("ay", [-1.0, 1.0])]),
        singularity_margin: 0.5,
        spline_degree: 3,
        control_points: 7,
        timing: TimingLaw::Uniform,
        duration: 10.0,
        step: dt,
        mu: 10.0,
        solver: SolverConfig::default(),
        random: RandomConfig::default(),
    };
    let problem = Problem::new(DoubleIntegrator, sensor, spec)?;
    let setup = FilterSetup::from_information(
        &problem.model,
        &problem.info.sensor,
        &problem.info.prior,
        &problem.info.extended_prior,
    )
    .expect("the priors are positive definite");
    for method in [Method::As, Method::AsFl] {
        let plan = flatsense::plan::plan(&problem, method, InitialGuess::Random { seed: 1, index: 0 })?;
        let mut traj = Trajectory::new();
        let points = problem.control_points(&plan.control_points)?;
        problem.sampler().sample(&problem.model, &points, &mut traj)?;
        let truth = execute(&problem.model, &traj);
        let z = measurements(&problem.model, &problem.info.sensor, &truth, &mut ChaCha8Rng::seed_from_u64(7));
        let run = run_estimator(EstimatorKind::Ekf, &setup, &traj, &truth, &z, &problem.initial_state)
            .expect("the EKF runs along a feasible plan");
        println!(
            "{method}: {} after {} evaluations, lambda_min(G) = {:.2} (exact {:.2}), EKF RMS(e_f) = {:.4}, \
             lambda_min(P^-1(t_f)) = {:.1}",
            plan.status, plan.evaluations, plan.lambda_min, plan.lambda_min_as, run.rms_final, run.lambda_min_info
        );
        assert!(plan.lambda_min_as.is_finite() && run.rms_final.is_finite());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    /// `cargo test` runs the example (`test = true` in Cargo.toml).
    #[test]
    fn the_example_plans_and_estimates() {
        super::main().expect("the example runs");
    }
}
