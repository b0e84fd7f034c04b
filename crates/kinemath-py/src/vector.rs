//! Bindings of the vector helpers (`kinemath.vec`): `vector_op` runs
//! `kinemath::vector::op_batch`.

use crate::{binary, unary};
use kinemath::vector;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

/// The skew matrices `[a]x`, `(..., 3)` to `(..., 3, 3)`.
#[pyfunction]
fn vector_skew<'py>(py: Python<'py>, a: Arr<'py>) -> Out<'py> {
    unary(py, &a, "a", &[3], &[3, 3], vector::skew_batch)
}

/// The inverse of `vector_skew`, `(..., 3, 3)` to `(..., 3)`.
#[pyfunction]
fn vector_vee<'py>(py: Python<'py>, m: Arr<'py>) -> Out<'py> {
    unary(py, &m, "m", &[3, 3], &[3], vector::vee_batch)
}

/// Minimal rotations taking `a` to `b` (broadcasting), as quaternions.
#[pyfunction]
fn vector_rotation_between<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>) -> Out<'py> {
    binary(py, (&a, "a", &[3]), (&b, "b", &[3]), &[4], vector::rotation_between_batch)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(vector_skew, m)?)?;
    m.add_function(wrap_pyfunction!(vector_vee, m)?)?;
    m.add_function(wrap_pyfunction!(vector_rotation_between, m)?)?;
    Ok(())
}
