//! JSON helpers: matrices as lists of rows, every float at full (round-trip) precision.

use nalgebra::{Dim, Matrix, RawStorage};
use serde_json::Value;

/// A matrix as a list of its rows.
pub fn rows<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Value {
    Value::Array((0..m.nrows()).map(|i| Value::from((0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>())).collect())
}

/// A finite float, or `null` for ±inf (e.g. the limits of a continuous joint).
pub fn float_or_null(v: f64) -> Value {
    if v.is_finite() { Value::from(v) } else { Value::Null }
}
