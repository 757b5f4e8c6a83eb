//! numpy arrays out: every array returned is a new `float64` array that Python owns.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

/// A row-major table of `rows x cols` numbers.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// number of rows
    pub rows: usize,
    /// number of columns
    pub cols: usize,
    /// the entries, row by row
    pub data: Vec<f64>,
}

impl Table {
    /// An empty table of `cols` columns, room for `rows` rows.
    pub fn with_capacity(rows: usize, cols: usize) -> Self {
        Self { rows: 0, cols, data: Vec::with_capacity(rows * cols) }
    }

    /// Appends a row of `cols` entries.
    pub fn push(&mut self, row: impl IntoIterator<Item = f64>) {
        self.data.extend(row);
        self.rows += 1;
    }

    /// The `rows x cols` table of the entries `entry(i, j)`.
    pub fn from_fn(rows: usize, cols: usize, entry: impl Fn(usize, usize) -> f64) -> Self {
        Self {
            rows,
            cols,
            data: (0..rows).flat_map(|i| (0..cols).map(move |j| (i, j))).map(|(i, j)| entry(i, j)).collect(),
        }
    }

    /// The table of `rows`, each of `cols` entries (the rows of a validated plan or Gramian).
    pub fn of_rows(rows: &[Vec<f64>], cols: usize) -> Self {
        let mut table = Self::with_capacity(rows.len(), cols);
        for row in rows {
            table.push(row.iter().copied());
        }
        table
    }
}

/// A 1-D `float64` array of `values`.
pub fn vector<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// A 2-D `float64` array of shape `(rows, cols)`.
pub fn matrix<'py>(py: Python<'py>, table: &Table) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_slice(py, &table.data).reshape([table.rows, table.cols])
}

/// A 2-D `float64` array of `rows`, each of `cols` entries.
pub fn matrix_of_rows<'py>(py: Python<'py>, rows: &[Vec<f64>], cols: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    matrix(py, &Table::of_rows(rows, cols))
}
