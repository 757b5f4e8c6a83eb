//! The objective's gradient along a trajectory sampled in dual numbers, and the partial passes
//! (docs/design.md section 6: exact gradients, never finite differences).

use super::Problem;
use crate::error::Error;
use crate::gramian::brunovsky::as_fl_gramian_gradient;
use crate::gramian::sensitivity::as_gramian_gradient;
use crate::gramian::{CoefficientSensitivities, Method};
use crate::model::FlatSystem;
use crate::objective::{Spectrum, spectrum_with_gradient};
use crate::real::Grad;
use crate::sensor::Sensor;
use crate::timing::TimingLaw;
use crate::trajectory::{PartialTrajectory, Trajectory};
use nalgebra::SVector;

impl<M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize> Problem<M, N, K, NE, S> {
    /// Whether [`Self::partial_objective_gradient`] serves `method`: the `as-fl*` Gramians of a
    /// model whose position is its flat output read only the positions and the end points.
    pub(crate) fn reads_positions_only(&self, method: Method) -> bool {
        method != Method::As && self.position_linear && self.model.flat_output_is_position()
    }

    /// Whether a gradient pass that differentiates a few constraint rows may sample the states at
    /// some samples only (from an `f64` pass's values): for [`Self::reads_positions_only`] under
    /// the uniform law, where the `f64` and dual passes give the same values bit for bit (the
    /// constant-speed law's dual arc length, a linear form in the control points, rounds
    /// differently from the `f64` one).
    pub(crate) fn partial_passes(&self, method: Method) -> bool {
        self.reads_positions_only(method) && self.law == TimingLaw::Uniform
    }

    /// [`Self::objective_gradient`] from a partial trajectory holding the states at its first and
    /// last samples, for the methods of [`Self::reads_positions_only`] (the same numbers); `None`
    /// for the others.
    pub(crate) fn partial_objective_gradient<const W: usize>(
        &self,
        method: Method,
        traj: &PartialTrajectory<Grad<W>, N, K, NE>,
        work: &mut CoefficientSensitivities<N>,
    ) -> Option<Result<(Spectrum, SVector<f64, W>), Error>> {
        self.reads_positions_only(method)
            .then(|| as_fl_gramian_gradient(&self.model, &self.info, traj, method, self.mu, &mut work.measurement))
    }

    /// `||G||_mu` of `method` along a trajectory sampled in dual numbers, with its gradient along
    /// the trajectory's `W` directions: by the adjoint of the information ODE for `as`
    /// (`as_gramian_gradient`); for `as-fl*`, eq. (21) in reverse with its end-point matrices
    /// in forward mode (`as_fl_gramian_gradient`) when the position is linear in `eta`, else
    /// forward mode throughout.
    pub fn objective_gradient<const W: usize>(
        &self,
        method: Method,
        traj: &Trajectory<Grad<W>, N, K, NE>,
        work: &mut CoefficientSensitivities<N>,
    ) -> Result<(Spectrum, SVector<f64, W>), Error> {
        match method {
            Method::As => {
                as_gramian_gradient(&self.model, &self.info, &self.pattern, &self.curvature, traj, self.mu, work)
            }
            _ if self.position_linear => {
                as_fl_gramian_gradient(&self.model, &self.info, traj, method, self.mu, &mut work.measurement)
            }
            _ => Ok(spectrum_with_gradient(&self.gramian(method, traj)?, self.mu)?),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::AnyProblem;
    use crate::scenario::Scenario;
    use crate::with_problem;

    #[test]
    fn the_shipped_models_take_the_reverse_paths() {
        // both built-in models have a position linear in eta and a dynamics Jacobian whose varying
        // entries are known; the curvature pattern names them
        for name in ["unicycle", "quadrotor"] {
            let scenario = Scenario::load(name).unwrap();
            let problem = AnyProblem::from_scenario(&scenario).unwrap();
            with_problem!(&problem, |p| {
                assert!(p.position_linear, "{name}");
                assert!(!p.curvature.is_empty(), "{name}");
            });
        }
    }
}
