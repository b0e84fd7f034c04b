//! Bindings of the general quaternion algebra (`kinemath.quat`): `quaternion_op` runs
//! `kinemath::quaternion::op_batch`. Quaternions here are `[x, y, z, w]`; the Python
//! layer reorders for `scalar_first`.

use crate::{binary, unary};
use kinemath::quaternion as kq;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

#[pyfunction]
fn quaternion_mul<'py>(py: Python<'py>, p: Arr<'py>, q: Arr<'py>) -> Out<'py> {
    binary(py, (&p, "p", &[4]), (&q, "q", &[4]), &[4], kq::mul_batch)
}

#[pyfunction]
fn quaternion_dot<'py>(py: Python<'py>, p: Arr<'py>, q: Arr<'py>) -> Out<'py> {
    binary(py, (&p, "p", &[4]), (&q, "q", &[4]), &[], kq::dot_batch)
}

#[pyfunction]
fn quaternion_conj<'py>(py: Python<'py>, q: Arr<'py>) -> Out<'py> {
    unary(py, &q, "q", &[4], &[4], kq::conj_batch)
}

#[pyfunction]
fn quaternion_inv<'py>(py: Python<'py>, q: Arr<'py>) -> Out<'py> {
    unary(py, &q, "q", &[4], &[4], kq::inv_batch)
}

#[pyfunction]
fn quaternion_norm<'py>(py: Python<'py>, q: Arr<'py>) -> Out<'py> {
    unary(py, &q, "q", &[4], &[], kq::norm_batch)
}

#[pyfunction]
fn quaternion_normalize<'py>(py: Python<'py>, q: Arr<'py>) -> Out<'py> {
    unary(py, &q, "q", &[4], &[4], kq::normalize_batch)
}

#[pyfunction]
fn quaternion_exp<'py>(py: Python<'py>, q: Arr<'py>) -> Out<'py> {
    unary(py, &q, "q", &[4], &[4], kq::exp_batch)
}

#[pyfunction]
fn quaternion_log<'py>(py: Python<'py>, q: Arr<'py>) -> Out<'py> {
    unary(py, &q, "q", &[4], &[4], kq::log_batch)
}

/// `q^t`; `t` is shaped like the leading shape of `q` (or a single number).
#[pyfunction]
fn quaternion_pow<'py>(py: Python<'py>, q: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    binary(py, (&q, "q", &[4]), (&t, "t", &[]), &[4], kq::pow_batch)
}

/// `q v q^-1`: the rotation of `v` by `q / |q|` (zero quaternions are an error).
#[pyfunction]
fn quaternion_rotate<'py>(py: Python<'py>, q: Arr<'py>, v: Arr<'py>) -> Out<'py> {
    binary(py, (&q, "q", &[4]), (&v, "v", &[3]), &[3], kq::rotate_batch)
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
