//! Python bindings of flatsense: the extension module `flatsense._flatsense`, which the
//! pure-Python package `flatsense` (`python/flatsense/__init__.py`) re-exports.
//!
//! A `Scenario` is loaded the way the `flatsense` command reads its first argument, and its
//! `plan` and `evaluate` run the library calls of `flatsense plan` and `flatsense evaluate`,
//! so that the numbers agree with the command's `--json` output bit for bit (docs/python.md).
//!
//! - `scenario`: the `Scenario` class (loading, TOML, the main fields, plan, evaluate, trajectory);
//! - `plan`: the `Plan` class, the outcome of `Scenario.plan`;
//! - `evaluation`: the dict of `Scenario.evaluate`;
//! - `experiment`: `Scenario.experiment`, the `Results` class and `merge` (the command's code);
//! - `trajectory`: the states and inputs of a path at the half-step samples;
//! - `arguments`: Python arguments in (names, seeds, control points), checked;
//! - `arrays`: numpy arrays out;
//! - `errors`: library errors and panics as Python exceptions.

mod arguments;
mod arrays;
mod errors;
mod evaluation;
mod experiment;
mod plan;
mod scenario;
mod trajectory;

use flatsense::Method;
use flatsense::scenario::BUILTIN_NAMES;
use pyo3::prelude::*;

/// The extension module: the classes, the built-in scenario names and the method names.
#[pymodule]
fn _flatsense(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<plan::PyPlan>()?;
    m.add_class::<experiment::PyResults>()?;
    m.add_function(wrap_pyfunction!(experiment::merge, m)?)?;
    m.add_function(wrap_pyfunction!(errors::_panic_inside, m)?)?;
    m.add("BUILTIN_NAMES", BUILTIN_NAMES.to_vec())?;
    m.add("METHODS", Method::ALL.map(Method::name).to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
