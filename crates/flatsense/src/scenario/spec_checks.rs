//! `ProblemSpec::check`: the checks of Problem 1's specification against the model's declaration,
//! the same for a scenario file and for a [`ProblemSpec`] built in code. Each error names the
//! field in the scenario file's dotted form (`spline.degree`) and its value.

use super::checks::{
    Check, at_least_one, check_box, check_positive_definite, check_symmetric, dimension, finite, finite_all, invalid,
    positive,
};
use crate::model::Declaration;
use crate::problem::ProblemSpec;
use crate::timing::TimingLaw;

/// Relative tolerance within which `horizon.duration / horizon.step` must be an integer.
const DIVISION_TOLERANCE: f64 = 1e-9;

/// Most sampling steps a horizon may have: a guard against absurd allocations downstream.
const MAX_STEPS: f64 = 1e6;

/// Smallest `information.mu` accepted: below it the mu-norm's factor `n^(-1/mu)` underflows for
/// the state sizes of the models (`14^(-1/0.01) = 1e-115`, `14^(-1/0.002)` is 0).
const MIN_MU: f64 = 0.01;

/// Most control points accepted (a spline of millions would only exhaust memory).
pub const MAX_CONTROL_POINTS: usize = 1000;

/// Highest spline degree accepted (jets are computed up to order 7).
const MAX_DEGREE: usize = 12;

impl ProblemSpec {
    /// Checks every field against `model` and returns the first problem found, naming the field
    /// and its value. After `Ok`, every number is finite, the bounds name components of the model
    /// and are ordered, `q0` lies inside them, `P0` is `n x n` symmetric positive definite, the
    /// spline suits the relative degree, `dT` divides `T`, and every setting is positive.
    pub(crate) fn check(&self, model: &Declaration) -> Check {
        self.check_finite()?;
        self.check_bounds(model)?;
        self.check_start(model)?;
        self.check_prior(model)?;
        self.check_spline(model)?;
        self.check_timing(model)?;
        self.check_horizon()?;
        self.check_settings()
    }

    /// No NaN or infinity anywhere.
    fn check_finite(&self) -> Check {
        finite_all("estimation.initial_state", &self.initial_state)?;
        for (i, row) in self.initial_covariance.row_iter().enumerate() {
            finite_all(&format!("estimation.initial_covariance[{i}]"), &row.iter().copied().collect::<Vec<_>>())?;
        }
        finite_all("estimation.extended_prior_variance", &self.extended_prior_variances)?;
        for (table, bounds) in [("state", &self.state_bounds), ("input", &self.input_bounds)] {
            for (name, bound) in bounds {
                finite_all(&format!("bounds.{table}.{name}"), bound)?;
            }
        }
        if let TimingLaw::ConstantSpeed { speed } = self.timing {
            finite("timing.speed", speed)?;
        }
        let solver = &self.solver;
        let scalars = [
            ("bounds.singularity_margin", self.singularity_margin),
            ("horizon.duration", self.duration),
            ("horizon.step", self.step),
            ("information.mu", self.mu),
            ("solver.ftol_rel", solver.ftol_rel),
            ("solver.xtol_rel", solver.xtol_rel),
            ("solver.max_seconds", solver.max_seconds),
            ("solver.constraint_tolerance", solver.constraint_tolerance),
            ("random.step", self.random.step),
        ];
        scalars.iter().try_for_each(|&(field, value)| finite(field, value))
    }

    /// Bounds name real components, are ordered, and the singularity margin is positive.
    fn check_bounds(&self, model: &Declaration) -> Check {
        check_box("bounds.state", &self.state_bounds, (model.state_names, "state"), model.name)?;
        check_box("bounds.input", &self.input_bounds, (model.input_names, "input"), model.name)?;
        positive("bounds.singularity_margin", self.singularity_margin)
    }

    /// `q0` has one entry per state component, each inside its bound.
    fn check_start(&self, model: &Declaration) -> Check {
        let names = model.state_names;
        let q0 = &self.initial_state;
        if q0.len() != names.len() {
            return Err(dimension("estimation.initial_state", names.len(), q0.len(), &state_reason(model)));
        }
        for (name, &[lower, upper]) in &self.state_bounds {
            let Some(index) = names.iter().position(|known| known == name) else {
                continue;
            };
            let value = q0[index];
            if value < lower || value > upper {
                let message = format!("= {value} ({name}) is outside bounds.state.{name} = [{lower}, {upper}]");
                return Err(invalid(format!("estimation.initial_state[{index}]"), message));
            }
        }
        Ok(())
    }

    /// `P0` is an `n x n` covariance; the extended prior variances are positive, one per extra
    /// state.
    fn check_prior(&self, model: &Declaration) -> Check {
        let field = "estimation.initial_covariance";
        let (n, p0) = (model.state_names.len(), &self.initial_covariance);
        if p0.nrows() != n {
            return Err(dimension(field, n, p0.nrows(), &state_reason(model)));
        }
        if p0.ncols() != n {
            return Err(dimension(&format!("{field}[0]"), n, p0.ncols(), &state_reason(model)));
        }
        let rows: Vec<Vec<f64>> = p0.row_iter().map(|row| row.iter().copied().collect()).collect();
        check_symmetric(field, &rows)?;
        check_positive_definite(field, p0.clone())?;
        let field = "estimation.extended_prior_variance";
        let (extras, variances) = (model.extended_names, &self.extended_prior_variances);
        if variances.len() != extras.len() {
            let reason = format!("one per extended state absent from q: {}", extras.join(", "));
            return Err(dimension(field, extras.len(), variances.len(), &reason));
        }
        let mut entries = variances.iter().enumerate();
        entries.try_for_each(|(i, &variance)| positive(&format!("{field}[{i}]"), variance))
    }

    /// The degree suits the control points and the relative degree.
    fn check_spline(&self, model: &Declaration) -> Check {
        let (degree, points) = (self.spline_degree, self.control_points);
        let (r, kind) = (model.relative_degree, model.name);
        if degree == 0 {
            return Err(invalid("spline.degree", "= 0 must be at least 1"));
        }
        if degree >= points {
            let message = format!("= {degree} must be smaller than spline.control_points = {points}");
            return Err(invalid("spline.degree", message));
        }
        if points > MAX_CONTROL_POINTS {
            let message = format!("= {points} is more than the {MAX_CONTROL_POINTS} supported");
            return Err(invalid("spline.control_points", message));
        }
        if degree > MAX_DEGREE {
            let message = format!("= {degree} is more than the {MAX_DEGREE} supported");
            return Err(invalid("spline.degree", message));
        }
        if degree < r {
            let message = format!(
                "= {degree} must be at least the relative degree {r} of the {kind}: \
                 the inputs need derivatives of the flat output up to order {r}"
            );
            return Err(invalid("spline.degree", message));
        }
        if points < r + 2 {
            let message = format!(
                "= {points} must be at least {} (relative degree {r} + 2): the start pins {r} \
                 control points and at least two must stay free",
                r + 2
            );
            return Err(invalid("spline.control_points", message));
        }
        Ok(())
    }

    /// The constant-speed law has a positive speed and a robot of relative degree 2.
    fn check_timing(&self, model: &Declaration) -> Check {
        let TimingLaw::ConstantSpeed { speed } = self.timing else {
            return Ok(());
        };
        positive("timing.speed", speed)?;
        let (r, kind) = (model.relative_degree, model.name);
        if r != 2 {
            let message = format!("= constant_speed requires a robot of relative degree 2; {kind} has {r}");
            return Err(invalid("timing.law", message));
        }
        Ok(())
    }

    /// T and dT are positive, dT divides T, and the number of steps is sensible.
    fn check_horizon(&self) -> Check {
        let (duration, step) = (self.duration, self.step);
        positive("horizon.duration", duration)?;
        positive("horizon.step", step)?;
        if step > duration {
            let message = format!("= {step} exceeds horizon.duration = {duration}");
            return Err(invalid("horizon.step", message));
        }
        let ratio = duration / step;
        if (ratio - ratio.round()).abs() > DIVISION_TOLERANCE * ratio {
            let message = format!("= {step} does not divide horizon.duration = {duration}");
            return Err(invalid("horizon.step", message));
        }
        if ratio > MAX_STEPS {
            let message = format!(
                "= {step} gives {ratio:e} steps over horizon.duration = {duration}, \
                 more than {MAX_STEPS:e}"
            );
            return Err(invalid("horizon.step", message));
        }
        super::check_plan_memory(ratio.round() as usize, 1, "horizon.step")
    }

    /// Objective, solver and random-path settings are positive.
    fn check_settings(&self) -> Check {
        let solver = &self.solver;
        positive("information.mu", self.mu)?;
        if self.mu < MIN_MU {
            let message = format!(
                "= {:e} is below {MIN_MU}: the mu-norm, at least n^(-1/mu) lambda_min, underflows to 0 there",
                self.mu
            );
            return Err(invalid("information.mu", message));
        }
        positive("solver.ftol_rel", solver.ftol_rel)?;
        positive("solver.xtol_rel", solver.xtol_rel)?;
        positive("solver.constraint_tolerance", solver.constraint_tolerance)?;
        positive("solver.max_seconds", solver.max_seconds)?;
        if let Some(limit) = solver.max_evaluations {
            at_least_one("solver.max_evaluations", limit)?;
        }
        if let Some(limit) = solver.max_iterations {
            at_least_one("solver.max_iterations", limit)?;
            if solver.max_evaluations.is_some() {
                let message = format!("= {limit} is the former name of solver.max_evaluations: give one of them");
                return Err(invalid("solver.max_iterations", message));
            }
        }
        at_least_one("solver.block_samples", solver.block_samples)?;
        if let Some(samples) = solver.state_block_samples {
            at_least_one("solver.state_block_samples", samples)?;
        }
        positive("random.step", self.random.step)?;
        at_least_one("random.max_attempts", self.random.max_attempts)
    }
}

/// Why the state's length: one entry per named component.
fn state_reason(model: &Declaration) -> String {
    format!("one per component of the {} state {}", model.name, model.state_names.join(", "))
}
