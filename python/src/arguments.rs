//! Python arguments in: strings, method names, seeds and control points, each checked here or
//! by the library, with a `ValueError` that names the argument.

use crate::errors::argument_error;
use flatsense::Method;
use flatsense::scenario::MAX_CONTROL_POINTS;
use numpy::{PyArray2, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};
use std::path::PathBuf;

/// The name of `value`'s type, for messages.
fn type_name(value: &Bound<'_, PyAny>) -> String {
    value.get_type().name().map_or_else(|_| "an unknown type".to_string(), |name| name.to_string())
}

/// A `str` argument.
pub fn string(value: &Bound<'_, PyAny>, argument: &str) -> PyResult<String> {
    value.extract::<String>().map_err(|_| {
        PyValueError::new_err(match value.is_instance_of::<PyString>() {
            // a str that has no UTF-8 form: a lone surrogate
            true => format!("{argument}: the str is not valid Unicode text (it holds a lone surrogate)"),
            false => format!("{argument}: expected a str, got {}", type_name(value)),
        })
    })
}

/// A folder (`str` or `os.PathLike`).
pub fn folder(value: &Bound<'_, PyAny>, argument: &str) -> PyResult<PathBuf> {
    value.extract::<PathBuf>().map_err(|_| {
        PyValueError::new_err(format!("{argument}: expected a folder (str or os.PathLike), got {}", type_name(value)))
    })
}

/// A list of folders: any iterable of `str` or `os.PathLike` but a single one.
pub fn folders(value: &Bound<'_, PyAny>, argument: &str) -> PyResult<Vec<PathBuf>> {
    let expected = || format!("{argument}: expected a list of folders (str or os.PathLike), got {}", type_name(value));
    if value.is_instance_of::<PyString>() || value.extract::<PathBuf>().is_ok() {
        return Err(PyValueError::new_err(format!("{}: one folder, not a list", expected())));
    }
    let items = value.try_iter().map_err(|_| PyValueError::new_err(expected()))?;
    items
        .enumerate()
        .map(|(i, item)| folder(&item.map_err(|_| PyValueError::new_err(expected()))?, &format!("{argument}[{i}]")))
        .collect()
}

/// A built-in scenario name or a path (`str` or `os.PathLike`), as UTF-8 text.
pub fn name_or_path(value: &Bound<'_, PyAny>, argument: &str) -> PyResult<String> {
    let expected = || format!("{argument}: expected a built-in scenario name or a path, got {}", type_name(value));
    let path = value.extract::<PathBuf>().map_err(|_| PyValueError::new_err(expected()))?;
    path.to_str()
        .map(str::to_string)
        .ok_or_else(|| PyValueError::new_err(format!("{argument}: the path {} is not UTF-8", path.display())))
}

/// A method name (`as`, `as-fl`, `as-fl-brunovsky`, `as-fl-corrected`).
pub fn method(value: &Bound<'_, PyAny>) -> PyResult<Method> {
    string(value, "method")?.parse::<Method>().map_err(|error| argument_error("method", &error))
}

/// A seed: an integer in `0..2**64` (a Python `int` or a numpy integer, not a `bool`).
pub fn seed(value: &Bound<'_, PyAny>) -> PyResult<u64> {
    let not_an_integer = || PyValueError::new_err(format!("seed: expected an integer, got {}", type_name(value)));
    if value.is_instance_of::<PyBool>() {
        return Err(not_an_integer());
    }
    if let Ok(seed) = value.extract::<u64>() {
        return Ok(seed);
    }
    // an integer out of range, or no integer at all
    match value.extract::<i128>() {
        Ok(n) => Err(PyValueError::new_err(format!("seed = {n} must be an integer in 0..2**64"))),
        Err(_) if value.call_method0("__index__").is_ok() => {
            Err(PyValueError::new_err(format!("seed = {value} must be an integer in 0..2**64")))
        }
        Err(_) => Err(not_an_integer()),
    }
}

/// A count: a non-negative integer (a Python `int` or a numpy integer, not a `bool`).
pub fn count(value: &Bound<'_, PyAny>, argument: &str) -> PyResult<usize> {
    let expected = || PyValueError::new_err(format!("{argument}: expected a non-negative integer, got {value}"));
    if value.is_instance_of::<PyBool>() {
        return Err(expected());
    }
    value.extract::<usize>().map_err(|_| expected())
}

/// A positive integer (a Python `int` or a numpy integer, not a `bool`).
pub fn positive_integer(value: &Bound<'_, PyAny>, argument: &str) -> PyResult<usize> {
    match count(value, argument) {
        Ok(0) | Err(_) => Err(PyValueError::new_err(format!("{argument}: expected a positive integer, got {value}"))),
        Ok(n) => Ok(n),
    }
}

/// A `bool` argument.
pub fn flag(value: &Bound<'_, PyAny>, argument: &str) -> PyResult<bool> {
    value
        .cast::<PyBool>()
        .map(|b| b.is_true())
        .map_err(|_| PyValueError::new_err(format!("{argument}: expected True or False, got {}", type_name(value))))
}

/// A list of names: a sequence of `str` (a lone `str` is one name).
pub fn names(value: &Bound<'_, PyAny>, argument: &str) -> PyResult<Vec<String>> {
    if let Ok(one) = value.extract::<String>() {
        return Ok(vec![one]);
    }
    value
        .extract::<Vec<String>>()
        .map_err(|_| PyValueError::new_err(format!("{argument}: expected a list of names, got {}", type_name(value))))
}

/// All `L` control points, from an array-like of shape `(L, k)` of real numbers (`float64`, or
/// another float or integer dtype, converted; a shape beyond [`MAX_CONTROL_POINTS`] is refused
/// before anything is copied). The count, the width and the values are the
/// library's to check (`Problem::control_points`), with the messages `flatsense` prints.
pub fn control_points(value: &Bound<'_, PyAny>, argument: &str) -> PyResult<Vec<Vec<f64>>> {
    let py = value.py();
    let expected = format!("{argument}: expected an array of shape (L, 2) of real numbers");
    let (array, given_an_array) = match value.cast::<PyUntypedArray>() {
        Ok(array) => (array.clone(), true),
        Err(_) => {
            let converted = py
                .import("numpy")?
                .call_method1("asarray", (value,))
                .map_err(|error| PyValueError::new_err(format!("{expected} ({error})")))?;
            (converted.cast_into::<PyUntypedArray>().map_err(|_| PyValueError::new_err(expected.clone()))?, false)
        }
    };
    if array.ndim() == 0 && !given_an_array {
        return Err(PyValueError::new_err(format!("{expected}, got {}", type_name(value))));
    }
    if array.ndim() != 2 {
        return Err(PyValueError::new_err(format!("{expected}, got shape {}", shape(array.shape()))));
    }
    // before any copy: a broadcast view of a few bytes may claim gigabytes
    if array.shape().iter().any(|&n| n > MAX_CONTROL_POINTS) {
        return Err(PyValueError::new_err(format!(
            "{expected}, got shape {}: no spline has more than {MAX_CONTROL_POINTS} control points",
            shape(array.shape())
        )));
    }
    let dtype = array.dtype();
    // numpy's kinds: f float, i signed, u unsigned integer; b bool, c complex, U/S text, O object
    if !matches!(dtype.kind(), b'f' | b'i' | b'u') {
        return Err(PyValueError::new_err(format!("{expected}, got entries of dtype {dtype}")));
    }
    let floats = array.call_method1("astype", ("float64",))?;
    let floats = floats.cast::<PyArray2<f64>>().map_err(|_| PyValueError::new_err(expected.clone()))?;
    let view = floats.try_readonly().map_err(|error| PyValueError::new_err(format!("{argument}: {error}")))?;
    Ok(view.as_array().rows().into_iter().map(|row| row.to_vec()).collect())
}

/// A shape as Python writes it: `(6,)`, `(6, 3)`.
fn shape(dims: &[usize]) -> String {
    match dims {
        [d] => format!("({d},)"),
        _ => format!("({})", dims.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    }
}
