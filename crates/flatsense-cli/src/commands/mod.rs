//! One module per subcommand.

pub mod evaluate;
pub mod experiment;
pub mod online;
pub mod plan;
pub mod scenario;

use anyhow::{Context, Result};
use flatsense::AnyProblem;
use flatsense::scenario::Scenario;

/// Loads and validates a scenario (built-in name or TOML path) and builds its Problem 1.
pub fn load(scenario: &str) -> Result<(Scenario, AnyProblem)> {
    let s = Scenario::load(scenario).with_context(|| format!("scenario `{scenario}`"))?;
    let p = AnyProblem::from_scenario(&s).with_context(|| format!("scenario `{scenario}`"))?;
    Ok((s, p))
}

/// A number for tables: fixed or scientific by magnitude, `n/a` when not finite.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        "n/a".to_string()
    } else if x != 0.0 && (x.abs() >= 1e5 || x.abs() < 1e-3) {
        format!("{x:.4e}")
    } else {
        format!("{x:.4}")
    }
}
