//! A float that may be NaN (a metric that could not be computed) in serialised results: `null`,
//! read back as NaN. Infinities are written as `null` too (JSON has neither).

use serde::{Deserialize, Deserializer, Serializer};

/// Writes a finite value as a number, any other as `null`.
pub fn serialize<S: Serializer>(value: &f64, s: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() { s.serialize_f64(*value) } else { s.serialize_none() }
}

/// Reads a number, or `null` as NaN.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
