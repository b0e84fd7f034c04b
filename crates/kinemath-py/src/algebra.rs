//! Bindings of the general quaternion algebra (`kinemath.quat`) and the vector
//! helpers (`kinemath.vec`). Quaternions here are `[x, y, z, w]`; the Python layer
//! reorders for `scalar_first`.

use crate::{binary, unary};
use kinemath::batch::{map, map2, map_scalar, try_map};
use kinemath::{quaternion as q, rotvec, vector, Error};
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

#[pyfunction]
fn qmul<'py>(py: Python<'py>, p: Arr<'py>, r: Arr<'py>) -> Out<'py> {
    binary(py, &p, &r, ("p", "q"), &[4], &[4], &[4], |a, b, o| {
        map2::<4, 4, 4, _>(a, b, o, |x, y| q::mul(x, y))
    })
}

#[pyfunction]
fn qdot<'py>(py: Python<'py>, p: Arr<'py>, r: Arr<'py>) -> Out<'py> {
    binary(py, &p, &r, ("p", "q"), &[4], &[4], &[], |a, b, o| {
        map2::<4, 4, 1, _>(a, b, o, |x, y| [q::dot(x, y)])
    })
}

#[pyfunction]
fn qconj<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], |i, o| {
        map::<4, 4, _>(i, o, q::conj)
    })
}

#[pyfunction]
fn qinv<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], |i, o| {
        try_map::<4, 4, _>(i, o, q::reciprocal)
    })
}

#[pyfunction]
fn qnorm<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[], |i, o| {
        map_scalar::<4, _>(i, o, q::norm)
    })
}

#[pyfunction]
fn qnormalize<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], |i, o| {
        try_map::<4, 4, _>(i, o, q::normalize)
    })
}

#[pyfunction]
fn qexp<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], |i, o| map::<4, 4, _>(i, o, q::exp))
}

#[pyfunction]
fn qlog<'py>(py: Python<'py>, x: Arr<'py>) -> Out<'py> {
    unary(py, &x, "q", &[4], &[4], |i, o| {
        try_map::<4, 4, _>(i, o, q::log)
    })
}

#[pyfunction]
fn qpow<'py>(py: Python<'py>, x: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    binary(py, &x, &t, ("q", "t"), &[4], &[], &[4], |a, b, o| {
        // try_map2 is not needed elsewhere: check for zeros first, then map.
        if let Some(i) = a.chunks_exact(4).position(|c| c.iter().all(|&v| v == 0.0)) {
            return Err(Error::ZeroNormQuaternion { index: i });
        }
        map2::<4, 1, 4, _>(a, b, o, |x, t| q::pow(x, t[0]).unwrap_or([f64::NAN; 4]))
    })
}

/// `q v q^-1`: the rotation of `v` by `q / |q|` (zero quaternions are an error).
#[pyfunction]
fn qrotate<'py>(py: Python<'py>, x: Arr<'py>, v: Arr<'py>) -> Out<'py> {
    binary(py, &x, &v, ("q", "v"), &[4], &[3], &[3], |a, b, o| {
        if let Some(i) = a.chunks_exact(4).position(|c| c.iter().all(|&v| v == 0.0)) {
            return Err(Error::ZeroNormQuaternion { index: i });
        }
        map2::<4, 3, 3, _>(a, b, o, |x, v| {
            let n2 = q::norm_squared(x);
            let s = q::sandwich(x, v);
            [s[0] / n2, s[1] / n2, s[2] / n2]
        })
    })
}

/// Minimal rotations taking `a` to `b` (broadcasting), as quaternions.
#[pyfunction]
fn rotation_between<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>) -> Out<'py> {
    binary(py, &a, &b, ("a", "b"), &[3], &[3], &[4], |x, y, o| {
        // The broadcast count is the output's (0 when either operand is empty).
        let (nx, ny) = (x.len() / 3, y.len() / 3);
        for i in 0..o.len() / 4 {
            let (ia, ib) = (if nx == 1 { 0 } else { i }, if ny == 1 { 0 } else { i });
            let va = [x[3 * ia], x[3 * ia + 1], x[3 * ia + 2]];
            let vb = [y[3 * ib], y[3 * ib + 1], y[3 * ib + 2]];
            let r = vector::rotation_between(&va, &vb).map_err(|e| match e {
                Error::ZeroNorm { what, .. } => Error::ZeroNorm { what, index: i },
                e => e,
            })?;
            o[4 * i..4 * i + 4].copy_from_slice(&r);
        }
        Ok(())
    })
}

/// Rodrigues' formula for each `(axis, angle)` and vector (angles shaped like the
/// leading shape, passed as `(..., 1)`).
#[pyfunction]
fn rodrigues<'py>(py: Python<'py>, axis_angle: Arr<'py>, v: Arr<'py>) -> Out<'py> {
    binary(
        py,
        &axis_angle,
        &v,
        ("axis", "v"),
        &[4],
        &[3],
        &[3],
        |a, b, o| {
            if let Some(i) = a
                .chunks_exact(4)
                .position(|c| c[..3].iter().all(|&v| v == 0.0))
            {
                return Err(Error::ZeroNorm {
                    what: "axis",
                    index: i,
                });
            }
            map2::<4, 3, 3, _>(a, b, o, |aa, v| {
                rotvec::rodrigues(&[aa[0], aa[1], aa[2]], aa[3], v).unwrap_or([f64::NAN; 3])
            })
        },
    )
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(qmul, m)?)?;
    m.add_function(wrap_pyfunction!(qdot, m)?)?;
    m.add_function(wrap_pyfunction!(qconj, m)?)?;
    m.add_function(wrap_pyfunction!(qinv, m)?)?;
    m.add_function(wrap_pyfunction!(qnorm, m)?)?;
    m.add_function(wrap_pyfunction!(qnormalize, m)?)?;
    m.add_function(wrap_pyfunction!(qexp, m)?)?;
    m.add_function(wrap_pyfunction!(qlog, m)?)?;
    m.add_function(wrap_pyfunction!(qpow, m)?)?;
    m.add_function(wrap_pyfunction!(qrotate, m)?)?;
    m.add_function(wrap_pyfunction!(rotation_between, m)?)?;
    m.add_function(wrap_pyfunction!(rodrigues, m)?)?;
    Ok(())
}
