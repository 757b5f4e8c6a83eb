//! The measurement noise of a sensor: the per-sample covariance `R`, the continuous-time weight
//! `W = (R dT)^-1` of the Gramians (letter Remark 1) and the whitening a filter's update uses.
//!
//! A diagonal `R` stays diagonal: its factors are computed entry by entry (by the same
//! arithmetic as the dense factorisation of a diagonal matrix, so the numbers agree bit for bit)
//! and stored as such, so a sensor with thousands of measurements costs `O(p)`, not `O(p^2)`.

use super::SensorError;
use nalgebra::{DMatrix, DVector};

/// A per-sample measurement covariance `R` (p x p, squared unit of the measurements).
#[derive(Debug, Clone, PartialEq)]
pub enum NoiseCovariance {
    /// `R = diag(variances)`.
    Diagonal(Vec<f64>),
    /// A full symmetric positive definite `R`.
    Full(DMatrix<f64>),
}

impl NoiseCovariance {
    /// The number of measurements `p`.
    pub fn len(&self) -> usize {
        match self {
            Self::Diagonal(d) => d.len(),
            Self::Full(m) => m.nrows(),
        }
    }

    /// Whether `R` is empty (a sensor without measurements).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `R` as a dense matrix.
    pub fn to_matrix(&self) -> DMatrix<f64> {
        match self {
            Self::Diagonal(d) => DMatrix::from_diagonal(&DVector::from_column_slice(d)),
            Self::Full(m) => m.clone(),
        }
    }
}

/// The factors of `R` the Gramians, the filters and the measurement draws read, each stored by
/// its non-zero entries in the order the dense loops visit them.
#[derive(Debug, Clone, PartialEq)]
pub struct Noise {
    covariance: NoiseCovariance,
    /// column `c` of `L` (lower triangular, `L L^T = W`): the `(row, value)` pairs, rows ascending
    weight_columns: Vec<Vec<(usize, f64)>>,
    /// row `i` of `C = sqrt(dT) L^T` (upper triangular, `C^T C = R^-1`): `(column, value)`
    whitening_rows: Vec<Vec<(usize, f64)>>,
    /// row `i` of the Cholesky factor `F` of `R` (`F F^T = R`): `(column, value)`, for draws
    draw_rows: Vec<Vec<(usize, f64)>>,
}

/// `(R^-1 / dT, chol(R^-1 / dT), chol(R))` of a dense `R`; the errors name the failure.
fn dense_factors(r: &DMatrix<f64>, dt: f64) -> Result<(DMatrix<f64>, DMatrix<f64>), SensorError> {
    let cholesky = r.clone().cholesky().ok_or(SensorError::NotPositiveDefinite)?;
    let draw = cholesky.l();
    let weight = cholesky.inverse() / dt;
    if weight.iter().any(|w| !w.is_finite()) {
        return Err(SensorError::Overflow);
    }
    let factor = weight.cholesky().ok_or(SensorError::NotPositiveDefinite)?.l();
    Ok((factor, draw))
}

fn nonzero_columns(m: &DMatrix<f64>) -> Vec<Vec<(usize, f64)>> {
    (0..m.ncols()).map(|c| (0..m.nrows()).filter(|&a| m[(a, c)] != 0.0).map(|a| (a, m[(a, c)])).collect()).collect()
}

fn nonzero_rows(m: &DMatrix<f64>) -> Vec<Vec<(usize, f64)>> {
    (0..m.nrows()).map(|i| (0..m.ncols()).filter(|&j| m[(i, j)] != 0.0).map(|j| (j, m[(i, j)])).collect()).collect()
}

impl Noise {
    /// The noise of a sensor sampled every `dt` seconds with per-sample covariance `covariance`;
    /// `expected` is the sensor's number of measurements.
    pub fn new(covariance: NoiseCovariance, dt: f64, expected: usize) -> Result<Self, SensorError> {
        if covariance.len() != expected {
            let (rows, cols) = match &covariance {
                NoiseCovariance::Diagonal(d) => (d.len(), d.len()),
                NoiseCovariance::Full(m) => (m.nrows(), m.ncols()),
            };
            return Err(SensorError::Dimension { expected, rows, cols });
        }
        let sqrt_dt = dt.sqrt();
        let (weight_columns, whitening_rows, draw_rows) = match &covariance {
            NoiseCovariance::Diagonal(variances) => {
                let mut columns = Vec::with_capacity(variances.len());
                let mut draws = Vec::with_capacity(variances.len());
                for (i, &v) in variances.iter().enumerate() {
                    if v.is_nan() || v <= 0.0 {
                        return Err(SensorError::NotPositiveDefinite);
                    }
                    // the 1 x 1 dense factorisation: the diagonal entries of the p x p one
                    let (factor, draw) = dense_factors(&DMatrix::from_element(1, 1, v), dt)?;
                    columns.push(vec![(i, factor[(0, 0)])]);
                    draws.push(vec![(i, draw[(0, 0)])]);
                }
                let rows = columns.iter().map(|c| c.iter().map(|&(i, l)| (i, l * sqrt_dt)).collect()).collect();
                (columns, rows, draws)
            }
            NoiseCovariance::Full(r) => {
                if r.nrows() != r.ncols() {
                    return Err(SensorError::Dimension { expected, rows: r.nrows(), cols: r.ncols() });
                }
                if (r - r.transpose()).amax() > 1e-12 * r.amax() {
                    return Err(SensorError::NotPositiveDefinite);
                }
                let (factor, draw) = dense_factors(r, dt)?;
                let whitening = factor.transpose() * sqrt_dt;
                (nonzero_columns(&factor), nonzero_rows(&whitening), nonzero_rows(&draw))
            }
        };
        let finite = |parts: &[Vec<(usize, f64)>]| parts.iter().flatten().all(|(_, x)| x.is_finite());
        if !finite(&weight_columns) || !finite(&whitening_rows) {
            return Err(SensorError::Overflow);
        }
        Ok(Self { covariance, weight_columns, whitening_rows, draw_rows })
    }

    /// The per-sample covariance `R`.
    pub fn covariance(&self) -> &NoiseCovariance {
        &self.covariance
    }

    /// The number of measurements `p`.
    pub fn len(&self) -> usize {
        self.covariance.len()
    }

    /// Whether the sensor has no measurements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Column `c` of `L` (`L L^T = W = (R dT)^-1`, lower triangular) by its non-zero `(row,
    /// value)` entries, rows ascending: `H^T W H = sum_c w_c w_c^T`, `w_c = sum_a L_ac grad h_a`.
    pub fn weight_column(&self, c: usize) -> &[(usize, f64)] {
        &self.weight_columns[c]
    }

    /// Row `i` of the whitening `C` (upper triangular, `C^T C = R^-1`) by its non-zero `(column,
    /// value)` entries: the measurements `C z` have unit covariance, so a filter can take them one
    /// at a time.
    pub fn whitening_row(&self, i: usize) -> &[(usize, f64)] {
        &self.whitening_rows[i]
    }

    /// A draw of the noise, `F n` for `F F^T = R` and standard normal `n` (one entry per
    /// measurement).
    pub fn correlate(&self, standard: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(
            self.len(),
            self.draw_rows.iter().map(|row| row.iter().fold(0.0, |sum, &(j, f)| sum + f * standard[j])),
        )
    }
}
