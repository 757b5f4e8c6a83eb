//! The plan file format: `{"control_points": [[x, y], ...], ...}` (other keys are ignored).

use anyhow::{Context, Result};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
struct PlanFile {
    control_points: Vec<Vec<f64>>,
}

/// Reads the control points of a plan file.
pub fn read_control_points(path: &Path) -> Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read plan file {}", path.display()))?;
    parse_control_points(&text).with_context(|| format!("invalid plan file {}", path.display()))
}

/// Parses the control points of a plan (JSON text).
pub fn parse_control_points(text: &str) -> Result<Vec<Vec<f64>>> {
    let plan: PlanFile = serde_json::from_str(text).context("expected {\"control_points\": [[x, y], ...]}")?;
    Ok(plan.control_points)
}
