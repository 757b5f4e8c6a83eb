//! Everything `flatsense evaluate` reports about a path: every method's Gramian and spectrum,
//! the largest constraint violation (the start mismatch included) and the path's geometry.

use super::{BetweenSamples, FEASIBILITY_TOLERANCE, FINE_REFINEMENT, Problem};
use crate::error::Error;
use crate::gramian::Method;
use crate::model::FlatSystem;
use crate::objective::spectrum;
use crate::sensor::Sensor;
use crate::timing::TimingLaw;
use crate::trajectory::Trajectory;
use std::collections::BTreeMap;

/// One method's Gramian and its spectrum, or why they could not be computed along the path.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodEvaluation {
    /// `G_c(-inf, t_f)` of `q`, row-major (empty when `error` is set)
    pub gramian: Vec<Vec<f64>>,
    /// `lambda_min(G)` (NaN when `error` is set)
    pub lambda_min: f64,
    /// `||G||_mu` (NaN when `error` is set)
    pub mu_norm: f64,
    /// why the Gramian or its spectrum could not be computed (a path that does not start at
    /// `q0`, a path through a marker, a Gramian that is not positive definite)
    pub error: Option<String>,
}

impl MethodEvaluation {
    /// `g`'s entries and spectrum, or the error.
    fn of<const N: usize>(g: Result<nalgebra::SMatrix<f64, N, N>, Error>, mu: f64) -> Self {
        let spectrum = g.and_then(|g| Ok((g, spectrum(&g, mu)?)));
        match spectrum {
            Ok((g, s)) => {
                let gramian = (0..N).map(|i| (0..N).map(|j| g[(i, j)]).collect()).collect();
                Self { gramian, lambda_min: s.lambda_min, mu_norm: s.mu_norm, error: None }
            }
            Err(e) => Self { gramian: Vec::new(), lambda_min: f64::NAN, mu_norm: f64::NAN, error: Some(e.to_string()) },
        }
    }
}

/// Everything `flatsense evaluate` reports about a path.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// per method
    pub methods: BTreeMap<Method, MethodEvaluation>,
    /// `max_violation <= FEASIBILITY_TOLERANCE`
    pub feasible: bool,
    /// largest constraint violation over the samples (constraint units, >= 0), including the
    /// mismatch between the plan's initial state and `q0`
    pub max_violation: f64,
    /// which constraint is most violated (empty when none is)
    pub worst_constraint: String,
    /// length of the path travelled in `[0, T]`, m
    pub path_length: f64,
    /// planned `q(t0)`
    pub initial_state: Vec<f64>,
    /// planned `q(t_f)`
    pub final_state: Vec<f64>,
    /// sampled positions at `t_0..t_N`, m
    pub positions: Vec<[f64; 2]>,
    /// how many times finer than the half-step samples the grid of `between_samples` is
    pub check_grid: usize,
    /// the constraints on that grid ([`Problem::check_between_samples`]), or why it could not be
    /// sampled (a flatness singularity between the samples: a violation too)
    pub between_samples: Result<BetweenSamples, String>,
}

impl<M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize> Problem<M, N, K, NE, S> {
    /// Evaluates every method's Gramian and the constraints along the path with control points
    /// `points` (letter Problem 1 at a given point). `Err` only when the control points do not
    /// fit the problem; a Gramian that cannot be computed along the path is reported as its
    /// method's error, beside the constraints, and a path that cannot be sampled at all (a
    /// flatness singularity, a curve that stops) as every method's error, infeasible, its
    /// `worst_constraint` the reason and its states empty.
    pub fn evaluate(&self, points: &[Vec<f64>]) -> Result<Evaluation, Error> {
        self.evaluate_on_grid(points, FINE_REFINEMENT)
    }

    /// [`Self::evaluate`], with the constraints checked on a grid `check_grid` times finer than
    /// the half-step samples too ([`Problem::check_between_samples`]). `Err` naming `check_grid`
    /// when that grid is 0 or has more than [`super::MAX_CHECK_SAMPLES`] samples.
    pub fn evaluate_on_grid(&self, points: &[Vec<f64>], check_grid: usize) -> Result<Evaluation, Error> {
        self.check_grid_size(check_grid)?;
        let rows = points;
        let points = self.control_points(rows)?;
        let between_samples = self.check_between_samples(rows, check_grid).map_err(|e| e.to_string());
        let mut sampler = self.sampler();
        let mut traj = Trajectory::new();
        if let Err(error) = sampler.sample(&self.model, &points, &mut traj) {
            // a curve the timing law cannot follow (it stops, or meets a flatness singularity):
            // every method fails on it, and no constraint holds
            let methods = Method::ALL
                .into_iter()
                .map(|m| (m, MethodEvaluation::of::<N>(Err(Error::from(error.clone())), self.mu)))
                .collect();
            return Ok(Evaluation {
                methods,
                feasible: false,
                max_violation: f64::INFINITY,
                worst_constraint: error.to_string(),
                path_length: f64::NAN,
                initial_state: Vec::new(),
                final_state: Vec::new(),
                positions: Vec::new(),
                check_grid,
                between_samples,
            });
        }
        let mut methods = BTreeMap::new();
        for method in Method::ALL {
            methods.insert(method, MethodEvaluation::of(self.gramian(method, &traj).map_err(Error::from), self.mu));
        }
        let mut g = Vec::new();
        self.constraints(&traj, &mut g);
        let kinds = self.constraint_kinds();
        let (mut max_violation, mut worst_constraint) = (0.0, String::new());
        for (value, (kind, sample)) in g.iter().zip(&kinds) {
            if *value > max_violation {
                max_violation = *value;
                worst_constraint = self.constraint_label(*kind, *sample);
            }
        }
        let mismatch = self.initial_mismatch(&traj);
        if mismatch > max_violation {
            max_violation = mismatch;
            worst_constraint = "initial state differs from estimation.initial_state".to_string();
        }
        let path_length = match self.law {
            TimingLaw::ConstantSpeed { speed } => speed * self.horizon.duration,
            TimingLaw::Uniform => traj.jets.curve_length,
        };
        Ok(Evaluation {
            methods,
            feasible: max_violation <= FEASIBILITY_TOLERANCE,
            max_violation,
            worst_constraint,
            path_length,
            initial_state: traj.state[0].iter().copied().collect(),
            final_state: traj.state[traj.last()].iter().copied().collect(),
            positions: traj.positions(),
            check_grid,
            between_samples,
        })
    }
}
