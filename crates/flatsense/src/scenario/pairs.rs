//! Arrays of two numbers read exactly: serde reads `[f64; 2]` from the first two entries of a TOML
//! array and ignores the rest, so `markers = [[0, 0, 1]]` or `x = [0, 15, -99]` would lose their
//! extra entries silently. These readers take the whole array and refuse any other length, naming
//! the field.

use serde::Deserialize;
use serde::de::{Deserializer, Error};
use std::collections::BTreeMap;

/// `sensor.markers = [[x, y], ...]`: a list of points, each exactly two numbers.
pub(super) fn markers<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<[f64; 2]>, D::Error> {
    let lists = Vec::<Vec<f64>>::deserialize(deserializer)?;
    let point = |(i, list): (usize, &Vec<f64>)| {
        pair(list).map_err(|n| D::Error::custom(length(&format!("sensor.markers[{i}]"), n, "[x, y]")))
    };
    lists.iter().enumerate().map(point).collect()
}

/// `[bounds.state]`: `name = [lower, upper]` per component, each exactly two numbers.
pub(super) fn state_bounds<'de, D: Deserializer<'de>>(deserializer: D) -> Result<BTreeMap<String, [f64; 2]>, D::Error> {
    bounds(deserializer, "bounds.state")
}

/// `[bounds.input]`: `name = [lower, upper]` per component, each exactly two numbers.
pub(super) fn input_bounds<'de, D: Deserializer<'de>>(deserializer: D) -> Result<BTreeMap<String, [f64; 2]>, D::Error> {
    bounds(deserializer, "bounds.input")
}

fn bounds<'de, D: Deserializer<'de>>(deserializer: D, table: &str) -> Result<BTreeMap<String, [f64; 2]>, D::Error> {
    let lists = BTreeMap::<String, Vec<f64>>::deserialize(deserializer)?;
    let bound = |(name, list): (String, Vec<f64>)| {
        let field = format!("{table}.{name}");
        let pair = pair(&list).map_err(|n| D::Error::custom(length(&field, n, "[lower, upper]")))?;
        Ok((name, pair))
    };
    lists.into_iter().map(bound).collect()
}

/// The two entries of `list`, or its length.
fn pair(list: &[f64]) -> Result<[f64; 2], usize> {
    match list {
        [a, b] => Ok([*a, *b]),
        other => Err(other.len()),
    }
}

/// The message for an array of `found` entries where two numbers (`expected`) were due.
fn length(field: &str, found: usize, expected: &str) -> String {
    let entries = if found == 1 { "entry" } else { "entries" };
    format!("{field} has {found} {entries}, expected 2: {expected}")
}
