//! Random feasible paths, seeded: the letter's random baseline and the initial guesses.
//!
//! Distribution (rejection sampling): under the uniform law the extended initial states are drawn
//! first — one that is an input (unicycle `v`, quadrotor `thrust`) uniformly within that input's
//! bounds, any other (quadrotor `thrust_rate`) set to 0. The free control points follow a Gaussian
//! random walk from the last pinned control point, `P_{k+1} = P_k + random.step * N(0, I)`, clamped
//! to the decision box (under the constant-speed law this is the shape curve, which is then scaled
//! to length `speed T`, see [`super::decision`]). A draw is accepted when every constraint of
//! Problem 1 holds (`g <= 1e-9`) at the samples and between them
//! ([`Problem::locate_between_samples`]) and the path can be evaluated (no marker on the path);
//! otherwise it is drawn again, up to `random.max_attempts`.

use super::decision::{Decision, Pinning, extra_bounds};
use crate::error::Error;
use crate::model::FlatSystem;
use crate::problem::Problem;
use crate::problem::RandomConfig;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use nalgebra::SVector;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// The RNG of path `index` under master seed `seed` (independent of the thread that draws it).
pub fn path_rng(seed: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng
}

/// Draws one decision vector (not checked for feasibility).
pub fn draw<M, S: Sensor, R, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    decision: &Decision<K>,
    settings: &RandomConfig,
    rng: &mut R,
) -> Vec<f64>
where
    M: FlatSystem<N, K, NE>,
    R: Rng,
{
    let mut x = Vec::with_capacity(decision.len());
    match &decision.pinning {
        Pinning::ScaledRay { .. } => {}
        Pinning::Jet { extras, .. } => {
            let (lo, hi) = extra_bounds(problem);
            for i in 0..*extras {
                let is_input = problem.model.input_names().contains(&problem.model.extended_names()[i]);
                x.push(if is_input && hi[i] > lo[i] {
                    rng.random_range(lo[i]..hi[i])
                } else {
                    0.0_f64.clamp(lo[i], hi[i])
                });
            }
        }
    }
    let mut points = Vec::new();
    decision.pinned_points(problem, &x, &mut points);
    let mut last: SVector<f64, K> = points[decision.pinned() - 1];
    for _ in decision.pinned()..decision.count {
        let mut next = last;
        for d in 0..K {
            let i = x.len();
            let z: f64 = rng.sample(StandardNormal);
            next[d] = (last[d] + settings.step * z).clamp(decision.lower[i], decision.upper[i]);
            x.push(next[d]);
        }
        last = next;
    }
    x
}

/// Draws decision vectors until one is strictly feasible (every `g <= 0`); `Err` after
/// `settings.max_attempts` draws.
pub fn random_feasible<M, S: Sensor, R, const N: usize, const K: usize, const NE: usize>(
    problem: &Problem<M, N, K, NE, S>,
    decision: &Decision<K>,
    settings: &RandomConfig,
    rng: &mut R,
) -> Result<Vec<f64>, Error>
where
    M: FlatSystem<N, K, NE>,
    R: Rng,
{
    let mut sampler = problem.sampler();
    // most draws break a bound early on (the unicycle: half of them within the first 15 % of
    // the horizon): a draw is first screened on the first third of the horizon, whose samples
    // are those of the full one, so the draws accepted are exactly those of the full check
    let full_steps = sampler.horizon().steps;
    let mut screen = sampler.prefix(full_steps / 3);
    let mut traj = Trajectory::<f64, N, K, NE>::new();
    let mut fine = problem.fine_grid();
    let mut points = Vec::new();
    let mut g = Vec::new();
    let feasible = |traj: &Trajectory<f64, N, K, NE>, g: &mut Vec<f64>| {
        problem.constraints(traj, g);
        g.iter().all(|v| *v <= 1e-9)
            && traj.state.iter().all(|q| problem.info.sensor.clearance(&problem.model.pose_of_state(q)) > 1e-6)
    };
    for _ in 0..settings.max_attempts {
        let x = draw(problem, decision, settings, rng);
        decision.control_points(problem, &x, &mut points);
        if screen.horizon().steps < full_steps
            && (screen.sample(&problem.model, &points, &mut traj).is_err() || !feasible(&traj, &mut g))
        {
            continue;
        }
        if sampler.sample(&problem.model, &points, &mut traj).is_ok()
            && feasible(&traj, &mut g)
            && problem.locate_between_samples(&mut fine, &points).is_ok_and(|found| found.max_violation <= 1e-9)
        {
            return Ok(x);
        }
    }
    Err(Error::Invalid {
        field: "random.max_attempts".into(),
        message: format!(
            "= {}: no feasible random path was found (widen the bounds or change random.step = {})",
            settings.max_attempts, settings.step
        ),
    })
}
