//! `Scenario`: a validated scenario and its Problem 1, loaded as the `flatsense` command reads
//! its first argument; `plan` and `evaluate` are the library calls of `flatsense plan` and
//! `flatsense evaluate`.

use crate::arguments;
use crate::arrays::{Table, matrix, vector};
use crate::errors::{argument_error, detached, problem_error, scenario_error, value_error};
use crate::evaluation::evaluation_dict;
use crate::experiment::{ExperimentArguments, PyResults, run_experiment};
use crate::plan::PyPlan;
use crate::trajectory::{sample, samples_dict};
use flatsense::problem::FINE_REFINEMENT;
use flatsense::scenario::{RobotConfig, Scenario};
use flatsense::timing::TimingLaw;
use flatsense::{AnyProblem, InitialGuess};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::BTreeMap;
use std::sync::Arc;

/// A scenario (robot, sensor, prior, bounds, spline, timing law, horizon and the settings of
/// the solver and the experiment) with its Problem 1 built: load one with `Scenario.load` or
/// `Scenario.from_toml`. Its fields are read-only; `to_toml()` gives the fully resolved TOML.
#[pyclass(frozen, module = "flatsense", name = "Scenario")]
pub struct PyScenario {
    /// the validated scenario
    scenario: Scenario,
    /// its Problem 1, shared with the plans made from it
    problem: Arc<AnyProblem>,
}

impl PyScenario {
    /// The scenario `scenario` with its problem built (the second half of the command's `load`).
    fn build(scenario: Scenario) -> PyResult<Self> {
        let problem = AnyProblem::from_scenario(&scenario).map_err(|e| problem_error(&e))?;
        Ok(Self { scenario, problem: Arc::new(problem) })
    }

    /// The `name: [lower, upper]` bounds as a dict of `(lower, upper)` tuples.
    fn bounds_dict<'py>(py: Python<'py>, bounds: &BTreeMap<String, [f64; 2]>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (name, [lower, upper]) in bounds {
            dict.set_item(name, (*lower, *upper))?;
        }
        Ok(dict)
    }
}

#[pymethods]
impl PyScenario {
    /// Loads a scenario: a built-in name (`unicycle`, `quadrotor`, `car`, `unicycle-bearing`,
    /// `quadrotor-position`; see `BUILTIN_NAMES`) or the path of a TOML file, as the first
    /// argument of the `flatsense` command. Raises `FileNotFoundError` when the file does not
    /// exist and `ValueError` when the scenario is not valid (the message names the field).
    #[staticmethod]
    fn load(py: Python<'_>, name_or_path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let name = arguments::name_or_path(name_or_path, "name_or_path")?;
        let scenario = detached(py, || Scenario::load(&name))?.map_err(|e| scenario_error(&e))?;
        Self::build(scenario)
    }

    /// Parses and validates a scenario from TOML text (the format of `scenarios/*.toml`,
    /// docs/scenario-format.md). Raises `ValueError` naming the field when it is not valid.
    #[staticmethod]
    fn from_toml(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = arguments::string(text, "text")?;
        let scenario = Scenario::from_toml_str(&text).map_err(|e| scenario_error(&e))?;
        Self::build(scenario)
    }

    /// The fully resolved scenario as TOML, every default written out (`flatsense scenario show`).
    fn to_toml(&self) -> String {
        self.scenario.to_toml_string()
    }

    /// The scenario's free-text name.
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// The robot model: `unicycle`, `planar_quadrotor` or `car` (`robot.kind`).
    #[getter]
    fn robot_kind(&self) -> &'static str {
        self.scenario.robot.kind()
    }

    /// The robot's physical parameters (SI units): `{}` for the unicycle, `mass` (kg),
    /// `inertia` (kg m^2) and `gravity` (m/s^2) for the quadrotor, `wheelbase` (m) for the car.
    #[getter]
    fn robot_parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        match self.scenario.robot {
            RobotConfig::Unicycle => {}
            RobotConfig::PlanarQuadrotor { mass, inertia, gravity } => {
                dict.set_item("mass", mass)?;
                dict.set_item("inertia", inertia)?;
                dict.set_item("gravity", gravity)?;
            }
            RobotConfig::Car { wheelbase } => dict.set_item("wheelbase", wheelbase)?,
        }
        Ok(dict)
    }

    /// What the sensor measures: `range`, `bearing` or `position` (`sensor.kind`).
    #[getter]
    fn sensor_kind(&self) -> &'static str {
        self.scenario.sensor.kind.name()
    }

    /// The markers `(x, y)`, m: a `float64` array of shape `(p, 2)` (`(0, 2)` for a position
    /// sensor).
    #[getter]
    fn markers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let markers = &self.scenario.sensor.markers;
        matrix(py, &Table::from_fn(markers.len(), 2, |i, j| markers[i][j]))
    }

    /// The noise covariance `R` of one sample, `(p, p)` (m^2 for ranges and positions, rad^2
    /// for bearings).
    #[getter]
    fn noise_covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = self.scenario.sensor.measurements();
        let r = self.scenario.sensor.noise_covariance.to_matrix(p);
        matrix(py, &Table::from_fn(p, p, |i, j| r[(i, j)]))
    }

    /// Names of the state components `q`, in order (e.g. `["x", "y", "theta"]`).
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        self.scenario.robot.state_names().to_vec()
    }

    /// Names of the input components `u`, in order (e.g. `["v", "omega"]`).
    #[getter]
    fn input_names(&self) -> Vec<&'static str> {
        self.scenario.robot.input_names().to_vec()
    }

    /// Names of the extended states absent from `q`, which follow `q` in `q_e`.
    #[getter]
    fn extended_names(&self) -> Vec<&'static str> {
        self.scenario.robot.extended_names().to_vec()
    }

    /// The common relative degree `r` of the flat outputs after extension.
    #[getter]
    fn relative_degree(&self) -> usize {
        self.scenario.robot.relative_degree()
    }

    /// The nominal initial state `q0`: a `float64` array of shape `(n,)` (`estimation.initial_state`).
    #[getter]
    fn initial_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.scenario.estimation.initial_state)
    }

    /// The prior covariance `P0` of the initial state, `(n, n)` (`estimation.initial_covariance`).
    #[getter]
    fn initial_covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p0 = self.scenario.initial_covariance();
        matrix(py, &Table::from_fn(p0.nrows(), p0.ncols(), |i, j| p0[(i, j)]))
    }

    /// The state bounds `{name: (lower, upper)}` (`bounds.state`; a component not listed is
    /// unbounded).
    #[getter]
    fn state_bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        Self::bounds_dict(py, &self.scenario.bounds.state)
    }

    /// The input bounds `{name: (lower, upper)}` (`bounds.input`).
    #[getter]
    fn input_bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        Self::bounds_dict(py, &self.scenario.bounds.input)
    }

    /// The distance kept from the flatness singularity (`bounds.singularity_margin`: `v_min`
    /// in m/s, or `f_min` in N for the quadrotor).
    #[getter]
    fn singularity_margin(&self) -> f64 {
        self.scenario.bounds.singularity_margin
    }

    /// The number `L` of B-spline control points (`spline.control_points`).
    #[getter]
    fn spline_control_points(&self) -> usize {
        self.scenario.spline.control_points
    }

    /// The B-spline degree `alpha` (`spline.degree`).
    #[getter]
    fn spline_degree(&self) -> usize {
        self.scenario.spline.degree
    }

    /// The timing law: `constant_speed` or `uniform` (`timing.law`).
    #[getter]
    fn timing_law(&self) -> &'static str {
        match self.scenario.timing {
            TimingLaw::ConstantSpeed { .. } => "constant_speed",
            TimingLaw::Uniform => "uniform",
        }
    }

    /// The speed of the constant-speed law, m/s (`timing.speed`; `None` under the uniform law).
    #[getter]
    fn timing_speed(&self) -> Option<f64> {
        match self.scenario.timing {
            TimingLaw::ConstantSpeed { speed } => Some(speed),
            TimingLaw::Uniform => None,
        }
    }

    /// The horizon `T`, s (`horizon.duration`).
    #[getter]
    fn horizon_duration(&self) -> f64 {
        self.scenario.horizon.duration
    }

    /// The sampling step `dT`, s (`horizon.step`).
    #[getter]
    fn horizon_step(&self) -> f64 {
        self.scenario.horizon.step
    }

    /// The number of steps `N = T / dT`; the trajectory has `2N + 1` half-step samples.
    #[getter]
    fn horizon_steps(&self) -> usize {
        self.scenario.steps()
    }

    /// The exponent `mu` of the mu-norm objective (`information.mu`).
    #[getter]
    fn mu(&self) -> f64 {
        self.scenario.information.mu
    }

    /// The number of paths of the experiment (`experiment.paths`, else the robot's default).
    #[getter]
    fn experiment_paths(&self) -> usize {
        self.scenario.paths()
    }

    /// Estimator runs per path (`experiment.runs`).
    #[getter]
    fn experiment_runs(&self) -> usize {
        self.scenario.experiment.runs
    }

    /// The master seed of every random draw (`experiment.seed`); the default seed of `plan`.
    #[getter]
    fn experiment_seed(&self) -> u64 {
        self.scenario.experiment.seed
    }

    /// The methods the experiment compares (`experiment.methods`).
    #[getter]
    fn experiment_methods(&self) -> Vec<String> {
        self.scenario.experiment.methods.clone()
    }

    /// The estimators run over every path (`experiment.estimators`; `None` means the letter's
    /// two, `["ekf", "flat_ekf"]`).
    #[getter]
    fn experiment_estimators(&self) -> Option<Vec<String>> {
        self.scenario.experiment.estimators.clone()
    }

    /// Solves Problem 1 for `method` (`as`, `as-fl`, `as-fl-brunovsky`, `as-fl-corrected`):
    /// maximises the mu-norm of its Gramian from a random feasible path drawn with `seed`
    /// (default: `experiment_seed`; path index 0), or from `initial_guess`, all `L` control
    /// points as an `(L, 2)` array. The same solve as `flatsense plan <scenario> --method m
    /// [--seed S | --initial-guess plan.json]`: the same numbers, bit for bit. The GIL is
    /// released while it runs. Raises `ValueError` naming the argument (`method`, `seed`,
    /// `initial_guess`) when one is not valid or no random feasible path is found.
    #[pyo3(signature = (method = None, seed = None, initial_guess = None))]
    #[pyo3(text_signature = "(self, method='as-fl', seed=None, initial_guess=None)")]
    fn plan(
        &self,
        py: Python<'_>,
        method: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        initial_guess: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyPlan> {
        let method = method.map_or(Ok(flatsense::Method::AsFl), arguments::method)?;
        let seed = seed.filter(|s| !s.is_none()).map(arguments::seed).transpose()?;
        let points = initial_guess
            .filter(|g| !g.is_none())
            .map(|g| arguments::control_points(g, "initial_guess"))
            .transpose()?;
        let guess = match (&points, seed) {
            (Some(_), Some(_)) => {
                let message = "seed: cannot be used with initial_guess (a plan starts from a seeded random path \
                               or from given control points)";
                return Err(PyValueError::new_err(message));
            }
            (Some(points), None) => InitialGuess::Points(points),
            (None, seed) => InitialGuess::Random { seed: seed.unwrap_or(self.scenario.experiment.seed), index: 0 },
        };
        let problem = &self.problem;
        let outcome = detached(py, || problem.plan(method, guess))?;
        // a random start that cannot be drawn names its own field (`random.max_attempts`)
        let outcome = outcome.map_err(|e| match points {
            Some(_) => argument_error("initial_guess", &e),
            None => value_error(&e),
        })?;
        Ok(PyPlan::new(outcome, Arc::clone(&self.problem)))
    }

    /// Evaluates the path with control points `control_points` (all `L`, an `(L, 2)` array):
    /// every method's Gramian `G_c(-inf, t_f)` as an `(n, n)` array with its `lambda_min` and
    /// mu-norm, feasibility, the largest constraint violation and the path's geometry; the
    /// content of `flatsense evaluate --json`, NaN where it has `null`, with the constraints
    /// checked on a grid `check_grid` times finer than the half-step samples too
    /// (`max_violation_fine`, `worst_constraint_fine`). Raises `ValueError` naming
    /// `control_points` when they do not fit the scenario or cannot be sampled, and naming
    /// `check_grid` when it is not a positive integer or the grid would have more than 1e6
    /// samples.
    #[pyo3(signature = (control_points, check_grid = None))]
    #[pyo3(text_signature = "(self, control_points, check_grid=10)")]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        control_points: &Bound<'py, PyAny>,
        check_grid: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let points = arguments::control_points(control_points, "control_points")?;
        let grid = match check_grid {
            None => FINE_REFINEMENT,
            Some(value) => arguments::positive_integer(value, "check_grid")?,
        };
        let problem = &self.problem;
        let evaluation = detached(py, || problem.evaluate_on_grid(&points, grid))?;
        let evaluation = evaluation.map_err(|e| match &e {
            flatsense::Error::Invalid { field, .. } if field == "check_grid" => value_error(&e),
            _ => argument_error("control_points", &e),
        })?;
        evaluation_dict(py, &evaluation)
    }

    /// The path with control points `control_points` (all `L`, an `(L, 2)` array) at the
    /// `2N + 1` half-step samples: the dict of `Plan.trajectory()`.
    fn trajectory<'py>(&self, py: Python<'py>, control_points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let points = arguments::control_points(control_points, "control_points")?;
        let problem = &self.problem;
        let samples = detached(py, || sample(problem, &points))?;
        samples_dict(py, &samples.map_err(|e| argument_error("control_points", &e))?)
    }

    /// Runs the Monte-Carlo study of `flatsense experiment <scenario>` with the same defaults
    /// and checks (every argument left `None` takes the scenario's value) and returns its
    /// `Results`: the content of `results.json` and `results.csv`. `methods` and `estimators`
    /// are lists of names; `truth` is `on_plan` or `perturbed`, `control` `open_loop` or
    /// `tracking`; `online=True` adds the online variant of every plan (`replan_every` steps;
    /// needs `control="tracking"`); `shard=(i, n)` computes only the `i`-th of `n` shares of the
    /// paths (write each with `Results.write` and combine them with `flatsense.merge`);
    /// `threads` worker threads (default: every core; the results do not depend on it). The GIL
    /// is released while it runs. Raises `ValueError` with the command's message.
    #[pyo3(signature = (**options))]
    #[pyo3(text_signature = "(self, paths=None, runs=None, seed=None, methods=None, estimators=None, truth=None, \
                             control=None, online=False, replan_every=None, threads=None, shard=None)")]
    fn experiment(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<PyResults> {
        let given = ExperimentArguments::from_options(options)?;
        run_experiment(py, &self.scenario, &self.problem, given)
    }

    fn __repr__(&self) -> String {
        let s = &self.scenario;
        format!(
            "Scenario(name={:?}, robot_kind='{}', sensor_kind='{}', spline_control_points={}, spline_degree={}, \
             horizon_duration={:?}, horizon_step={:?})",
            s.name,
            s.robot.kind(),
            s.sensor.kind.name(),
            s.spline.control_points,
            s.spline.degree,
            s.horizon.duration,
            s.horizon.step
        )
    }
}
