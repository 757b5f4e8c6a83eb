//! The checks `Scenario::validate` is built from: finite numbers, positive values, ordered bounds
//! on named components, covariances of the right shape that are symmetric positive definite;
//! each error names the field in TOML dotted form and its value.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, SymmetricEigen};

use super::{Covariance, ScenarioError};

/// The outcome of one check.
pub(super) type Check = Result<(), ScenarioError>;

/// Relative tolerance within which a covariance matrix counts as symmetric.
const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// A `[lower, upper]` table names only components in `names` (of the robot `kind`) and is ordered.
pub(super) fn check_box(
    table: &str,
    bounds: &BTreeMap<String, [f64; 2]>,
    (names, what): (&[&str], &str),
    kind: &str,
) -> Check {
    for (name, &[lower, upper]) in bounds {
        let field = format!("{table}.{name}");
        if !names.contains(&name.as_str()) {
            let message = format!("is not a component of the {kind} {what} (valid: {})", names.join(", "));
            return Err(invalid(field, message));
        }
        if lower > upper {
            let message = format!("= [{lower}, {upper}] has its lower bound above its upper bound");
            return Err(invalid(field, message));
        }
    }
    Ok(())
}

/// A `dim x dim` symmetric positive definite covariance; `reason` says why `dim`.
pub(super) fn check_covariance(field: &str, covariance: &Covariance, dim: usize, reason: &str) -> Check {
    match covariance {
        Covariance::Diagonal { diagonal } => {
            let field = format!("{field}.diagonal");
            if diagonal.len() != dim {
                return Err(dimension(&field, dim, diagonal.len(), reason));
            }
            let mut entries = diagonal.iter().enumerate();
            entries.try_for_each(|(i, &variance)| positive(&format!("{field}[{i}]"), variance))
        }
        Covariance::Full(rows) => {
            if rows.len() != dim {
                return Err(dimension(field, dim, rows.len(), reason));
            }
            for (i, row) in rows.iter().enumerate() {
                if row.len() != dim {
                    return Err(dimension(&format!("{field}[{i}]"), dim, row.len(), reason));
                }
            }
            for (i, row) in rows.iter().enumerate() {
                positive(&format!("{field}[{i}][{i}]"), row[i])?;
            }
            check_symmetric(field, rows)?;
            check_positive_definite(field, covariance.to_matrix(dim))
        }
    }
}

/// Every entry below the diagonal equals its mirror image to a relative tolerance.
pub(super) fn check_symmetric(field: &str, rows: &[Vec<f64>]) -> Check {
    for (i, row) in rows.iter().enumerate() {
        for (j, &lower) in row.iter().enumerate().take(i) {
            let Some(&upper) = rows.get(j).and_then(|mirror| mirror.get(i)) else {
                continue;
            };
            if (lower - upper).abs() > SYMMETRY_TOLERANCE * lower.abs().max(upper.abs()) {
                let message = format!(
                    "= {lower} differs from {field}[{j}][{i}] = {upper}: \
                     the matrix must be symmetric"
                );
                return Err(invalid(format!("{field}[{i}][{j}]"), message));
            }
        }
    }
    Ok(())
}

/// A Cholesky factor exists; otherwise the error reports the smallest eigenvalue.
pub(super) fn check_positive_definite(field: &str, matrix: DMatrix<f64>) -> Check {
    if matrix.clone().cholesky().is_some() {
        return Ok(());
    }
    let eigen = SymmetricEigen::try_new(matrix, f64::EPSILON, 1000);
    let smallest_eigenvalue = eigen.map_or(f64::NAN, |eigen| eigen.eigenvalues.min());
    Err(ScenarioError::NotPositiveDefinite { field: field.to_owned(), smallest_eigenvalue })
}

/// Every entry of a covariance is finite.
pub(super) fn finite_covariance(field: &str, covariance: &Covariance) -> Check {
    match covariance {
        Covariance::Diagonal { diagonal } => finite_all(&format!("{field}.diagonal"), diagonal),
        Covariance::Full(rows) => {
            let mut rows = rows.iter().enumerate();
            rows.try_for_each(|(i, row)| finite_all(&format!("{field}[{i}]"), row))
        }
    }
}

/// Every entry of `values` is finite; the error names the entry `field[i]`.
pub(super) fn finite_all(field: &str, values: &[f64]) -> Check {
    match values.iter().position(|value| !value.is_finite()) {
        Some(i) => finite(&format!("{field}[{i}]"), values[i]),
        None => Ok(()),
    }
}

/// `value` is neither NaN nor infinite.
pub(super) fn finite(field: &str, value: f64) -> Check {
    if value.is_finite() {
        return Ok(());
    }
    Err(ScenarioError::NotFinite { field: field.to_owned(), value })
}

/// `value > 0`.
pub(super) fn positive(field: &str, value: f64) -> Check {
    if value > 0.0 {
        return Ok(());
    }
    Err(invalid(field, format!("= {value} must be positive")))
}

/// `value >= 1`.
pub(super) fn at_least_one(field: &str, value: usize) -> Check {
    if value >= 1 {
        return Ok(());
    }
    Err(invalid(field, format!("= {value} must be at least 1")))
}

/// An `Invalid` error.
pub(super) fn invalid(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid { field: field.into(), message: message.into() }
}

/// A `DimensionMismatch` error.
pub(super) fn dimension(field: &str, expected: usize, found: usize, reason: &str) -> ScenarioError {
    ScenarioError::DimensionMismatch { field: field.to_owned(), expected, found, reason: reason.to_owned() }
}

/// A point written `(x, y)`.
pub(super) fn point([x, y]: [f64; 2]) -> String {
    format!("({x}, {y})")
}

/// Euclidean distance between two points (m).
pub(super) fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
