//! Bindings of the general quaternion algebra (`kinemath.quat`): `quaternion_op` runs
//! `kinemath::quaternion::op_batch`. Quaternions here are `[x, y, z, w]`; the Python
//! layer reorders for `scalar_first`.

use crate::{binary, unary};
use kinemath::quaternion as q;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

#[pyfunction]
fn quaternion_mul<'py>(py: Python<'py>, p: Arr<'py>, r: Arr<'py>) -> Out<'py> {
    binary(py, &p, &r, ("p", "q"), &[4], &[4], &[4], q::mul_batch)
}

#[pyfunction]
fn quaternion_dot<'py>(py: Python<'py>, p: Arr<'py>, r: Arr<'py>) -> Out<'py> {
    binary(py, &p, &r, ("p", "q"), &[4], &[4], &[], q::dot_batch)
}

#[pyfunction]
fn quaternion_conj<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], q::conj_batch)
}

#[pyfunction]
fn quaternion_inv<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], q::inv_batch)
}

#[pyfunction]
fn quaternion_norm<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[], q::norm_batch)
}

#[pyfunction]
fn quaternion_normalize<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], q::normalize_batch)
}

#[pyfunction]
fn quaternion_exp<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], q::exp_batch)
}

#[pyfunction]
fn quaternion_log<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], q::log_batch)
}

/// `q^t`; `t` is shaped like the leading shape of `q` (or a single number).
#[pyfunction]
fn quaternion_pow<'py>(py: Python<'py>, x: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    binary(py, &x, &t, ("q", "t"), &[4], &[], &[4], q::pow_batch)
}

/// `q v q^-1`: the rotation of `v` by `q / |q|` (zero quaternions are an error).
#[pyfunction]
fn quaternion_rotate<'py>(py: Python<'py>, x: Arr<'py>, v: Arr<'py>) -> Out<'py> {
    binary(py, &x, &v, ("q", "v"), &[4], &[3], &[3], q::rotate_batch)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(quaternion_mul, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_dot, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_conj, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_inv, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_norm, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_normalize, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_exp, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_log, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_pow, m)?)?;
    m.add_function(wrap_pyfunction!(quaternion_rotate, m)?)?;
    Ok(())
}
