//! `Scenario.experiment`, `Results` and `merge`: the Monte-Carlo study of `flatsense experiment`,
//! computed, merged and written by the command's own code (`flatsense_cli`'s `Study`), so that
//! `Results` holds what `results.json` and `results.csv` hold.

use crate::arguments;
use crate::errors::detached;
use flatsense::AnyProblem;
use flatsense::scenario::Scenario;
use flatsense_cli::commands::experiment::results_csv::Cell;
use flatsense_cli::commands::experiment::shard::Shard;
use flatsense_cli::commands::experiment::{Args, Study, settings, threads};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// The command's error as a `ValueError`: its message and causes on one line.
fn error(e: &anyhow::Error) -> PyErr {
    PyValueError::new_err(format!("{e:#}"))
}

/// What `Scenario.experiment` was given, as the command's flags.
pub struct ExperimentArguments {
    pub paths: Option<usize>,
    pub runs: Option<usize>,
    pub seed: Option<u64>,
    pub methods: Option<Vec<String>>,
    pub estimators: Option<Vec<String>>,
    pub truth: Option<String>,
    pub control: Option<String>,
    pub online: bool,
    pub replan_every: Option<usize>,
    pub threads: Option<usize>,
    pub shard: Option<(usize, usize)>,
}

/// The keyword arguments of `Scenario.experiment`.
const OPTIONS: [&str; 11] = [
    "paths",
    "runs",
    "seed",
    "methods",
    "estimators",
    "truth",
    "control",
    "online",
    "replan_every",
    "threads",
    "shard",
];

impl ExperimentArguments {
    /// The keyword arguments of `Scenario.experiment`, each checked (`None` = the scenario's).
    pub fn from_options(options: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut given = ExperimentArguments {
            paths: None,
            runs: None,
            seed: None,
            methods: None,
            estimators: None,
            truth: None,
            control: None,
            online: false,
            replan_every: None,
            threads: None,
            shard: None,
        };
        let Some(options) = options else { return Ok(given) };
        for (key, value) in options.iter() {
            let key: String = key.extract()?;
            if value.is_none() && OPTIONS.contains(&key.as_str()) {
                continue;
            }
            match key.as_str() {
                "paths" => given.paths = Some(arguments::count(&value, "paths")?),
                "runs" => given.runs = Some(arguments::count(&value, "runs")?),
                "seed" => given.seed = Some(arguments::seed(&value)?),
                "methods" => given.methods = Some(arguments::names(&value, "methods")?),
                "estimators" => given.estimators = Some(arguments::names(&value, "estimators")?),
                "truth" => given.truth = Some(arguments::string(&value, "truth")?),
                "control" => given.control = Some(arguments::string(&value, "control")?),
                "online" => given.online = arguments::flag(&value, "online")?,
                "replan_every" => given.replan_every = Some(arguments::count(&value, "replan_every")?),
                "threads" => given.threads = Some(arguments::count(&value, "threads")?),
                "shard" => {
                    let (i, n) = value.extract::<(usize, usize)>().map_err(|_| {
                        PyValueError::new_err(format!(
                            "shard: expected a pair (i, n) of positive integers, got {value}"
                        ))
                    })?;
                    given.shard = Some((i, n));
                }
                other => {
                    let known = OPTIONS.join(", ");
                    return Err(PyValueError::new_err(format!("{other}: not an argument of experiment ({known})")));
                }
            }
        }
        Ok(given)
    }
}

/// Runs the experiment of `scenario` (the GIL released), checked as `flatsense experiment` checks
/// its flags, with the same messages.
pub fn run_experiment(
    py: Python<'_>,
    scenario: &Scenario,
    problem: &AnyProblem,
    given: ExperimentArguments,
) -> PyResult<PyResults> {
    let args = Args {
        scenario: scenario.name.clone(),
        paths: given.paths,
        seed: given.seed,
        runs: given.runs,
        methods: given.methods,
        estimators: given.estimators,
        truth: given.truth,
        control: given.control,
        online: given.online,
        replan_every: given.replan_every,
        shard: given.shard.map(|(i, n)| format!("{i}/{n}")),
        threads: given.threads,
        out: None,
        force: false,
    };
    let settings = settings(scenario, &args).map_err(|e| error(&e))?;
    let shard =
        args.shard.as_deref().map(|text| Shard::parse(text, settings.paths)).transpose().map_err(|e| error(&e))?;
    let threads = threads(&args).map_err(|e| error(&e))?;
    let field = if args.threads.is_some() { "threads" } else { "horizon.step" };
    flatsense::scenario::check_plan_memory(scenario.steps(), threads.min(settings.paths), field)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let (scenario, problem) = (scenario.clone(), problem.clone());
    let study = detached(py, move || Study::compute(scenario, problem, settings, shard, threads, &|| {}))?
        .map_err(|e| error(&e))?;
    Ok(PyResults { study })
}

/// Merges the shards in `dirs` (the folders of `experiment(..., shard=(i, n))` written with
/// `Results.write`, or of `flatsense experiment --shard i/n`) and writes the run's folder at
/// `out`, as `flatsense merge OUT DIR...` does; returns the merged results.
#[pyfunction]
#[pyo3(signature = (out, dirs, force = false))]
pub fn merge(py: Python<'_>, out: &Bound<'_, PyAny>, dirs: &Bound<'_, PyAny>, force: bool) -> PyResult<PyResults> {
    let (out, dirs) = (arguments::folder(out, "out")?, arguments::folders(dirs, "dirs")?);
    let study = detached(py, move || -> anyhow::Result<Study> {
        let study = Study::merge(&dirs)?;
        study.write_folder("out", &out, false, force)?;
        Ok(study)
    })?
    .map_err(|e| error(&e))?;
    Ok(PyResults { study })
}

/// The results of an experiment (or of one shard of it): the content of its `results.json`
/// (`summary`, `comparisons`, `paths`, ...) and of its `results.csv` (`to_records()`).
#[pyclass(frozen, module = "flatsense", name = "Results")]
pub struct PyResults {
    study: Study,
}

impl PyResults {
    /// One key of `results.json`, as Python objects (through `json.loads`).
    fn key<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let value = self.study.results_json();
        let text = serde_json::to_string(&value[key]).map_err(|e| PyValueError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }
}

#[pymethods]
impl PyResults {
    /// `results.json`'s `summary`: per method, per metric key, `{"mean", "std", "count"}`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.key(py, "summary")
    }

    /// `results.json`'s `comparisons`: `[{"a", "b", "metric", "estimator",
    /// "improvement_percent", "p_value"}]`.
    #[getter]
    fn comparisons<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.key(py, "comparisons")
    }

    /// `results.json`'s `paths`: per path its index, error and methods with their metrics.
    #[getter]
    fn paths<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.key(py, "paths")
    }

    /// `results.json`'s `correlations` (Spearman's rho of each Gramian against each filter).
    #[getter]
    fn correlations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.key(py, "correlations")
    }

    /// `results.json`'s `online` (the replan latency of the online variants), or `None`.
    #[getter]
    fn online<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.key(py, "online")
    }

    /// `(i, n)` for a shard's results, else `None`.
    #[getter]
    fn shard(&self) -> Option<(usize, usize)> {
        self.study.shard.map(|s| (s.index, s.count))
    }

    /// Wall time of the computation, s (a merge: the shards' sum).
    #[getter]
    fn wall_seconds(&self) -> f64 {
        self.study.wall
    }

    /// The whole `results.json` as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text =
            serde_json::to_string(&self.study.results_json()).map_err(|e| PyValueError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// The rows of `results.csv` as flat dicts (one per path and method; `None` where the file
    /// has an empty cell), which `pandas.DataFrame(results.to_records())` takes as they are.
    fn to_records<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for row in self.study.records() {
            let dict = PyDict::new(py);
            for (column, cell) in row {
                match cell {
                    Cell::Number(v) => dict.set_item(column, v)?,
                    Cell::Count(n) => dict.set_item(column, n)?,
                    Cell::Flag(b) => dict.set_item(column, b)?,
                    Cell::Text(t) => dict.set_item(column, t)?,
                }
            }
            list.append(dict)?;
        }
        Ok(list)
    }

    /// Writes the run's folder at `out` (`results.json`, `results.csv`, `summary.md`, the figures,
    /// `report.html`; a shard's also `shard.json`), as `flatsense experiment --out` does: refused
    /// when it holds another run unless `force`. Returns the folder's path.
    #[pyo3(signature = (out, force = false))]
    fn write(&self, py: Python<'_>, out: PathBuf, force: bool) -> PyResult<PathBuf> {
        let study = &self.study;
        detached(py, move || study.write_folder("out", &out, false, force))?.map_err(|e| error(&e))
    }

    fn __repr__(&self) -> String {
        let s = &self.study;
        let share = s.shard.map_or(String::new(), |sh| format!(", shard {}", sh.label()));
        format!(
            "Results({}: {} of {} paths x {} runs, methods {}{share})",
            s.scenario.name,
            s.results.len(),
            s.settings.paths,
            s.settings.runs,
            s.settings.methods.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
        )
    }
}
