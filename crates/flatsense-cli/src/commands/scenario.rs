//! `flatsense scenario show|check`.

use super::load;
use anyhow::Result;

/// Prints the fully resolved scenario.
pub fn show(scenario: &str) -> Result<()> {
    let (s, _) = load(scenario)?;
    crate::outln!("{}", s.resolved().to_toml_string().trim_end());
    Ok(())
}

/// Validates a scenario and says so.
pub fn check(scenario: &str) -> Result<()> {
    let (s, _) = load(scenario)?;
    crate::outln!(
        "{scenario}: valid ({} robot, {} control points, {} steps of {} s)",
        s.robot.kind(),
        s.spline.control_points,
        s.steps(),
        s.horizon.step
    );
    Ok(())
}
