//! The plan file format: `{"control_points": [[x, y], ...], ...}` (other keys are ignored).

use anyhow::{Context, Result, anyhow};
use flatsense::scenario::{ScenarioError, read_input_file};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
struct PlanFile {
    control_points: Vec<Vec<f64>>,
}

/// Reads the control points of a plan file (size-capped and with a time limit on FIFOs and
/// devices, see [`read_input_file`]).
pub fn read_control_points(path: &Path) -> Result<Vec<Vec<f64>>> {
    let text = read_input_file(path, "plan file").map_err(|error| match error {
        // The library's I/O error says "scenario file"; this one is a plan file.
        ScenarioError::Io { path, message } => anyhow!("cannot read plan file {path}: {message}"),
        other => anyhow!(other),
    })?;
    parse_control_points(&text).with_context(|| format!("invalid plan file {}", path.display()))
}

/// Parses the control points of a plan (JSON text).
pub fn parse_control_points(text: &str) -> Result<Vec<Vec<f64>>> {
    let plan: PlanFile = serde_json::from_str(text).context("expected {\"control_points\": [[x, y], ...]}")?;
    Ok(plan.control_points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_points_read_back_bit_for_bit() {
        // shortest reprs that serde_json's default float parser misses by one ulp
        let points = vec![vec![5.548224189559939e-13, 10.499999999999973], vec![-0.5952492716133198, 1e-300]];
        let text = serde_json::to_string(&serde_json::json!({ "control_points": points })).unwrap();
        let bits = |p: &[Vec<f64>]| p.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&parse_control_points(&text).unwrap()), bits(&points));
    }
}
