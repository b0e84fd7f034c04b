//! Bindings for interpolation, rigid transforms, BVH and forward kinematics.
//!
//! Layouts (all float64, C-contiguous, `...` any leading shape):
//! * quaternions `(..., 4)` `[x, y, z, w]`; vectors `(..., 3)`; matrices `(..., 3, 3)`;
//! * rigid transforms `(..., 7)` `[qx, qy, qz, qw, tx, ty, tz]` (`x -> R x + t`),
//!   homogeneous matrices `(..., 4, 4)`, exponential coordinates `(..., 6)`
//!   `[rotvec, v]`, dual quaternions `(..., 8)` `[real, dual]`;
//! * interpolation parameters `t` of shape `(...)`.
//!
//! Operands broadcast numpy-style over a leading shape: each one either has the
//! common leading shape or holds a single element.

use crate::{
    binary, leading, new_array, py_shape, run, slice, to_py_err, unary, with_trailing, Flag,
    ShapeMismatch,
};
use kinemath::interpolation as interp;
use kinemath::rigid;
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

/// numpy's broadcast of leading shapes that are each either `common` or a single
/// element (what the kernels can pair), or None.
fn broadcast_leading(shapes: &[&[usize]]) -> Option<Vec<usize>> {
    let mut common: Option<&[usize]> = None;
    for &s in shapes {
        if s.iter().product::<usize>() != 1 {
            match common {
                None => common = Some(s),
                Some(c) if c == s => {}
                Some(_) => return None,
            }
        }
    }
    // numpy's rule over all shapes (the single ones only contribute ones).
    let n = shapes.iter().map(|s| s.len()).max().unwrap_or(0);
    let mut out = vec![1; n];
    for s in shapes {
        for (k, &d) in s.iter().enumerate() {
            let o = &mut out[n - s.len() + k];
            if *o == 1 {
                *o = d;
            } else if d != 1 && d != *o {
                return None;
            }
        }
    }
    Some(out)
}

/// Applies a broadcasting kernel of three operands `(..., *ta)`, `(..., *tb)`,
/// `(..., *tc)`: every operand has the common leading shape or one element
/// (otherwise `ShapeMismatch`, like [`crate::binary`]).
#[allow(clippy::too_many_arguments)]
fn ternary<'py, F>(
    py: Python<'py>,
    a: &Arr<'py>,
    b: &Arr<'py>,
    c: &Arr<'py>,
    names: (&str, &str, &str),
    ta: &[usize],
    tb: &[usize],
    tc: &[usize],
    tout: &[usize],
    kernel: F,
) -> Out<'py>
where
    F: FnOnce(&[f64], &[f64], &[f64], &mut [f64]) -> kinemath::Result<()> + Send,
{
    let (la, lb, lc) = (
        leading(a, names.0, ta)?,
        leading(b, names.1, tb)?,
        leading(c, names.2, tc)?,
    );
    let lead = broadcast_leading(&[&la, &lb, &lc]).ok_or_else(|| {
        ShapeMismatch::new_err(format!(
            "Cannot broadcast `{}` of leading shape {}, `{}` of leading shape {} and `{}` of leading shape {} together.",
            names.0,
            py_shape(&la),
            names.1,
            py_shape(&lb),
            names.2,
            py_shape(&lc)
        ))
    })?;
    let (sa, sb, sc) = (slice(a, names.0)?, slice(b, names.1)?, slice(c, names.2)?);
    let out = new_array(py, &with_trailing(&lead, tout));
    {
        let mut guard = out.readwrite();
        let o = guard.as_slice_mut().expect("fresh array is contiguous");
        let n = o.len();
        run(py, n, || kernel(sa, sb, sc, o)).map_err(to_py_err)?;
    }
    Ok(out)
}

/// [`ternary`] for the quaternion interpolations: `p, q (..., 4)`, `t (...)`, out `(..., 4)`.
fn quat_pair<'py, F>(
    py: Python<'py>,
    p: &Arr<'py>,
    q: &Arr<'py>,
    t: &Arr<'py>,
    kernel: F,
) -> Out<'py>
where
    F: FnOnce(&[f64], &[f64], &[f64], &mut [f64]) -> kinemath::Result<()> + Send,
{
    ternary(py, p, q, t, ("p", "q", "t"), &[4], &[4], &[], &[4], kernel)
}

/// The length of a 1-D `times` array, with a clear error otherwise.
fn times_len(times: &Arr<'_>, name: &str) -> PyResult<usize> {
    match times.shape() {
        [n] => Ok(*n),
        s => Err(PyValueError::new_err(format!(
            "Expected `{name}` to be 1-dimensional, got shape {}.",
            py_shape(s)
        ))),
    }
}

/// Checks keyframes `times (N,)` and `quat (N, 4)`; returns N (at least 2).
fn keyframes_len(times: &Arr<'_>, quat: &Arr<'_>) -> PyResult<usize> {
    let n = times_len(times, "times")?;
    let lq = leading(quat, "quat", &[4])?;
    if lq.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "Expected `quat` to have shape (N, 4), got {}.",
            py_shape(quat.shape())
        )));
    }
    if lq[0] != n {
        return Err(PyValueError::new_err(format!(
            "Expected number of rotations to be equal to number of timestamps given, got {} rotations and {n} timestamps.",
            lq[0]
        )));
    }
    if n < 2 {
        return Err(PyValueError::new_err(format!(
            "At least 2 keyframes are required, got {n}."
        )));
    }
    Ok(n)
}

/// Marks a private array read-only before handing it to Python.
fn freeze(a: &Bound<'_, PyArrayDyn<f64>>) -> PyResult<()> {
    a.getattr("flags")?.setattr("writeable", false)
}

// ------------------------------------------------------------- interpolation

/// `(1 - t) a + t b` for vectors `a, b (..., 3)` and `t (...)`.
#[pyfunction]
fn lerp<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    ternary(
        py,
        &a,
        &b,
        &t,
        ("a", "b", "t"),
        &[3],
        &[3],
        &[],
        &[3],
        interp::lerp_batch,
    )
}

/// Raw 4-vector lerp of quaternions `(..., 4)`.
#[pyfunction]
fn quat_lerp<'py>(py: Python<'py>, p: Arr<'py>, q: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    quat_pair(py, &p, &q, &t, interp::quat_lerp_batch)
}

/// Normalised lerp of unit quaternions.
#[pyfunction]
#[pyo3(signature = (p, q, t, shortest=Flag(true)))]
fn nlerp<'py>(py: Python<'py>, p: Arr<'py>, q: Arr<'py>, t: Arr<'py>, shortest: Flag) -> Out<'py> {
    let shortest = shortest.0;
    quat_pair(py, &p, &q, &t, |a, b, c, o| {
        interp::nlerp_batch(a, b, c, o, shortest)
    })
}

/// Spherical linear interpolation of unit quaternions.
#[pyfunction]
#[pyo3(signature = (p, q, t, shortest=Flag(true)))]
fn slerp<'py>(py: Python<'py>, p: Arr<'py>, q: Arr<'py>, t: Arr<'py>, shortest: Flag) -> Out<'py> {
    let shortest = shortest.0;
    quat_pair(py, &p, &q, &t, |a, b, c, o| {
        interp::slerp_batch(a, b, c, o, shortest)
    })
}

/// Lerp of rotation vectors, mapped back to quaternions.
#[pyfunction]
fn rotvec_lerp<'py>(py: Python<'py>, p: Arr<'py>, q: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    quat_pair(py, &p, &q, &t, interp::rotvec_lerp_batch)
}

/// `p exp(t log(p* q))` (scipy's Slerp construction).
#[pyfunction]
fn rotvec_offset<'py>(py: Python<'py>, p: Arr<'py>, q: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    quat_pair(py, &p, &q, &t, interp::rotvec_offset_batch)
}

/// Entry-wise lerp of matrices `(..., 3, 3)`.
#[pyfunction]
fn matrix_lerp<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    ternary(
        py,
        &a,
        &b,
        &t,
        ("a", "b", "t"),
        &[3, 3],
        &[3, 3],
        &[],
        &[3, 3],
        interp::matrix_lerp_batch,
    )
}

/// Angles of `q_i* q_{i+1}` over `dt` for quaternions `(N, 4)`; returns `(N - 1,)`.
#[pyfunction]
fn angular_speed<'py>(py: Python<'py>, quat: Arr<'py>, dt: f64) -> Out<'py> {
    let lead = leading(&quat, "quat", &[4])?;
    if lead.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "Expected `quat` to have shape (N, 4), got {}.",
            py_shape(quat.shape())
        )));
    }
    let q = slice(&quat, "quat")?;
    let out = new_array(py, &[lead[0].saturating_sub(1)]);
    {
        let mut guard = out.readwrite();
        let o = guard.as_slice_mut().expect("fresh array is contiguous");
        run(py, q.len(), || interp::angular_speed(q, dt, o)).map_err(to_py_err)?;
    }
    Ok(out)
}

/// scipy-`Slerp` evaluation without a table: keyframes `times (N,)`, `quat (N, 4)`,
/// queries `t (...)`; returns `(..., 4)`.
#[pyfunction]
fn slerp_keyframes<'py>(py: Python<'py>, times: Arr<'py>, quat: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    keyframes_len(&times, &quat)?;
    let (ts, qs) = (slice(&times, "times")?, slice(&quat, "quat")?);
    unary(py, &t, "times", &[], &[4], |i, o| {
        interp::slerp_keyframes(ts, qs, i, o)
    })
}

/// scipy's `Slerp` as a table: `SlerpTable(times (N,), quat (N, 4))`, called with
/// query times `(...)` to give quaternions `(..., 4)`. Holds one read-only numpy
/// array `table (N, 8)` of keyframe records `[qx, qy, qz, qw, rx, ry, rz, t]`:
/// `quat = table[:, :4]`, `rotvecs = table[:-1, 4:7]` (scipy's `Slerp.rotvecs`),
/// `times = table[:, 7]`. The input arrays are not referenced afterwards.
#[pyclass(frozen, module = "kinemath._core", name = "SlerpTable")]
struct PySlerpTable {
    table: Py<PyArrayDyn<f64>>,
    bins: Vec<u32>,
}

#[pymethods]
impl PySlerpTable {
    #[new]
    fn new(py: Python<'_>, times: Arr<'_>, quat: Arr<'_>) -> PyResult<Self> {
        let n = keyframes_len(&times, &quat)?;
        let (ts, qs) = (slice(&times, "times")?, slice(&quat, "quat")?);
        let table = new_array(py, &[n, interp::SLERP_RECORD]);
        let bins = {
            let mut g = table.readwrite();
            let o = g.as_slice_mut().expect("fresh array is contiguous");
            run(py, n, || {
                interp::slerp_table_build(ts, qs, o)?;
                Ok(interp::slerp_table_index(o))
            })
            .map_err(to_py_err)?
        };
        freeze(&table)?;
        Ok(PySlerpTable {
            table: table.unbind(),
            bins,
        })
    }

    /// Interpolated quaternions `(..., 4)` at query times `(...)` within the
    /// keyframe range (an error otherwise).
    fn __call__<'py>(&self, py: Python<'py>, times: Arr<'py>) -> Out<'py> {
        let tb = self.table.bind(py).readonly();
        let rs = slice(&tb, "table")?;
        unary(py, &times, "times", &[], &[4], |i, o| {
            interp::slerp_table_eval(rs, &self.bins, i, o)
        })
    }

    /// The keyframe records `(N, 8)`: `[qx, qy, qz, qw, rx, ry, rz, t]` (read-only).
    #[getter]
    fn table<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        self.table.bind(py).clone()
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.table.bind(py).shape()[0]
    }

    /// Pickles as `SlerpTable(times, quat)` of the keyframes (new arrays); building
    /// from them gives the same table, bit for bit.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Out2<'py>, Out2<'py>))> {
        let py = slf.py();
        let tb = slf.get().table.bind(py).readonly();
        let rs = slice(&tb, "table")?;
        let n = rs.len() / interp::SLERP_RECORD;
        let (times, quat) = (new_array(py, &[n]), new_array(py, &[n, 4]));
        {
            let (mut gt, mut gq) = (times.readwrite(), quat.readwrite());
            let (ot, oq) = (
                gt.as_slice_mut().expect("fresh"),
                gq.as_slice_mut().expect("fresh"),
            );
            for (i, rec) in rs.chunks_exact(interp::SLERP_RECORD).enumerate() {
                ot[i] = rec[7];
                oq[4 * i..4 * i + 4].copy_from_slice(&rec[..4]);
            }
        }
        Ok((slf.get_type().into_any(), (times, quat)))
    }
}

type Out2<'py> = Bound<'py, PyArrayDyn<f64>>;

/// A new float64 array of `shape` holding `data`.
fn array_from<'py>(py: Python<'py>, shape: &[usize], data: &[f64]) -> Out2<'py> {
    let a = new_array(py, shape);
    a.readwrite()
        .as_slice_mut()
        .expect("fresh")
        .copy_from_slice(data);
    a
}

/// scipy's `RotationSpline`: `RotationSplineTable(times (N,), quat (N, 4))`, called
/// with query times `(...)` and `order` 0, 1 or 2 to give quaternions `(..., 4)`,
/// angular rates or angular accelerations `(..., 3)`.
#[pyclass(frozen, module = "kinemath._core", name = "RotationSplineTable")]
struct PyRotationSplineTable {
    inner: interp::RotationSplineTable,
}

#[pymethods]
impl PyRotationSplineTable {
    #[new]
    fn new(py: Python<'_>, times: Arr<'_>, quat: Arr<'_>) -> PyResult<Self> {
        let n = keyframes_len(&times, &quat)?;
        let (ts, qs) = (slice(&times, "times")?, slice(&quat, "quat")?);
        let inner =
            run(py, 64 * n, || interp::RotationSplineTable::new(ts, qs)).map_err(to_py_err)?;
        Ok(PyRotationSplineTable { inner })
    }

    #[pyo3(signature = (times, order=0))]
    fn __call__<'py>(&self, py: Python<'py>, times: Arr<'py>, order: i64) -> Out<'py> {
        let width = match order {
            0 => 4,
            1 | 2 => 3,
            _ => return Err(PyValueError::new_err("`order` must be 0, 1 or 2.")),
        };
        let table = &self.inner;
        unary(py, &times, "times", &[], &[width], |i, o| {
            table.eval(i, order as usize, o)
        })
    }

    /// The keyframe times `(N,)` (a copy).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let ts = self.inner.times();
        array_from(py, &[ts.len()], ts)
    }

    /// The keyframe quaternions `(N, 4)` as given (a copy).
    #[getter]
    fn quats<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let qs = self.inner.quats();
        array_from(py, &[qs.len(), 4], qs.as_flattened())
    }

    /// The cubic coefficients `(N - 1, 3, 3)`: per segment `[c0, c1, c2]` with the
    /// rotation vector `((c0 s + c1) s + c2) s` at `s = t - times[i]` (a copy).
    #[getter]
    fn coefficients<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let c = self.inner.coefficients();
        array_from(py, &[c.len(), 3, 3], c.as_flattened().as_flattened())
    }

    fn __len__(&self) -> usize {
        self.inner.times().len()
    }

    /// Pickles as `RotationSplineTable(times, quat)` of the keyframes; the fit is
    /// deterministic, so the rebuilt table is the same, bit for bit.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> (Bound<'py, PyAny>, (Out2<'py>, Out2<'py>)) {
        let py = slf.py();
        let me = slf.get();
        (slf.get_type().into_any(), (me.times(py), me.quats(py)))
    }
}

// ------------------------------------------------------------ rigid transforms

/// `a * b` for transforms `(..., 7)` (applies `b` first).
#[pyfunction]
fn tf_compose<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>) -> Out<'py> {
    binary(
        py,
        &a,
        &b,
        ("a", "b"),
        &[7],
        &[7],
        &[7],
        rigid::compose_batch,
    )
}

/// Inverse transforms `(..., 7)`.
#[pyfunction]
fn tf_inv<'py>(py: Python<'py>, tf: Arr<'py>) -> Out<'py> {
    unary(py, &tf, "tf", &[7], &[7], rigid::inverse_batch)
}

/// `R x + t` (or `R^T (x - t)` with `inverse`) for transforms `(..., 7)` and
/// vectors `(..., 3)`.
#[pyfunction]
#[pyo3(signature = (tf, vectors, inverse=Flag(false)))]
fn tf_apply<'py>(py: Python<'py>, tf: Arr<'py>, vectors: Arr<'py>, inverse: Flag) -> Out<'py> {
    let inverse = inverse.0;
    binary(
        py,
        &tf,
        &vectors,
        ("tf", "vectors"),
        &[7],
        &[3],
        &[3],
        |a, b, o| rigid::apply_batch(a, b, o, inverse),
    )
}

/// Transforms `(..., 7)` to homogeneous matrices `(..., 4, 4)`.
#[pyfunction]
fn tf_to_matrix<'py>(py: Python<'py>, tf: Arr<'py>) -> Out<'py> {
    unary(py, &tf, "tf", &[7], &[4, 4], rigid::to_matrix_batch)
}

/// Homogeneous matrices `(..., 4, 4)` to transforms `(..., 7)`; the last row must
/// be `[0, 0, 0, 1]` within `tol`; the rotation block is orthogonalised if needed.
#[pyfunction]
#[pyo3(signature = (matrix, tol=1e-12))]
fn tf_from_matrix<'py>(py: Python<'py>, matrix: Arr<'py>, tol: f64) -> Out<'py> {
    unary(py, &matrix, "matrix", &[4, 4], &[7], |i, o| {
        rigid::from_matrix_batch(i, o, tol)
    })
}

/// Translations `(..., 3)` and unit quaternions `(..., 4)` to transforms `(..., 7)`.
#[pyfunction]
fn tf_from_components<'py>(py: Python<'py>, translation: Arr<'py>, quat: Arr<'py>) -> Out<'py> {
    binary(
        py,
        &translation,
        &quat,
        ("translation", "quat"),
        &[3],
        &[4],
        &[7],
        rigid::from_components_batch,
    )
}

/// The rotation parts of transforms `(..., 7)` as quaternions `(..., 4)`, with the
/// sign scipy's `Rotation.from_matrix` gives ([`rigid::matrix_sign_quat`]).
#[pyfunction]
fn tf_rotation_quat<'py>(py: Python<'py>, tf: Arr<'py>) -> Out<'py> {
    unary(py, &tf, "tf", &[7], &[4], rigid::rotation_quat_batch)
}

/// Transforms `(..., 7)` to exponential coordinates `(..., 6)`.
#[pyfunction]
fn tf_to_exp_coords<'py>(py: Python<'py>, tf: Arr<'py>) -> Out<'py> {
    unary(py, &tf, "tf", &[7], &[6], rigid::to_exp_coords_batch)
}

/// Exponential coordinates `(..., 6)` to transforms `(..., 7)`.
#[pyfunction]
fn tf_from_exp_coords<'py>(py: Python<'py>, exp_coords: Arr<'py>) -> Out<'py> {
    unary(
        py,
        &exp_coords,
        "exp_coords",
        &[6],
        &[7],
        rigid::from_exp_coords_batch,
    )
}

/// Transforms `(..., 7)` to unit dual quaternions `(..., 8)`.
#[pyfunction]
#[pyo3(signature = (tf, scalar_first=Flag(false)))]
fn tf_to_dual_quat<'py>(py: Python<'py>, tf: Arr<'py>, scalar_first: Flag) -> Out<'py> {
    let scalar_first = scalar_first.0;
    unary(py, &tf, "tf", &[7], &[8], |i, o| {
        rigid::to_dual_quat_batch(i, o, scalar_first)
    })
}

/// Dual quaternions `(..., 8)` (normalised first) to transforms `(..., 7)`.
#[pyfunction]
#[pyo3(signature = (dual_quat, scalar_first=Flag(false)))]
fn tf_from_dual_quat<'py>(py: Python<'py>, dual_quat: Arr<'py>, scalar_first: Flag) -> Out<'py> {
    let scalar_first = scalar_first.0;
    unary(py, &dual_quat, "dual_quat", &[8], &[7], |i, o| {
        rigid::from_dual_quat_batch(i, o, scalar_first)
    })
}

/// Normalised dual quaternions `(..., 8)` (scipy's `normalize_dual_quaternion`).
#[pyfunction]
#[pyo3(signature = (dual_quat, scalar_first=Flag(false)))]
fn tf_normalize_dual_quat<'py>(
    py: Python<'py>,
    dual_quat: Arr<'py>,
    scalar_first: Flag,
) -> Out<'py> {
    let scalar_first = scalar_first.0;
    unary(py, &dual_quat, "dual_quat", &[8], &[8], |i, o| {
        rigid::normalize_dual_quat_batch(i, o, scalar_first)
    })
}

/// `T^n` for transforms `(..., 7)`.
#[pyfunction]
fn tf_pow<'py>(py: Python<'py>, tf: Arr<'py>, n: f64) -> Out<'py> {
    unary(py, &tf, "tf", &[7], &[7], |i, o| rigid::pow_batch(i, o, n))
}

/// Screw linear interpolation `a (a^-1 b)^t` of transforms `(..., 7)`, `t (...)`.
#[pyfunction]
fn tf_sclerp<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    ternary(
        py,
        &a,
        &b,
        &t,
        ("a", "b", "t"),
        &[7],
        &[7],
        &[],
        &[7],
        rigid::sclerp_batch,
    )
}

/// Translation lerp + rotation slerp of transforms `(..., 7)`, `t (...)`.
#[pyfunction]
fn tf_interp_decoupled<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    ternary(
        py,
        &a,
        &b,
        &t,
        ("a", "b", "t"),
        &[7],
        &[7],
        &[],
        &[7],
        rigid::interpolate_decoupled_batch,
    )
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SLERP_RECORD", interp::SLERP_RECORD)?;
    m.add_function(wrap_pyfunction!(lerp, m)?)?;
    m.add_function(wrap_pyfunction!(quat_lerp, m)?)?;
    m.add_function(wrap_pyfunction!(nlerp, m)?)?;
    m.add_function(wrap_pyfunction!(slerp, m)?)?;
    m.add_function(wrap_pyfunction!(rotvec_lerp, m)?)?;
    m.add_function(wrap_pyfunction!(rotvec_offset, m)?)?;
    m.add_function(wrap_pyfunction!(matrix_lerp, m)?)?;
    m.add_function(wrap_pyfunction!(angular_speed, m)?)?;
    m.add_function(wrap_pyfunction!(slerp_keyframes, m)?)?;
    m.add_class::<PySlerpTable>()?;
    m.add_class::<PyRotationSplineTable>()?;
    m.add_function(wrap_pyfunction!(tf_compose, m)?)?;
    m.add_function(wrap_pyfunction!(tf_inv, m)?)?;
    m.add_function(wrap_pyfunction!(tf_apply, m)?)?;
    m.add_function(wrap_pyfunction!(tf_to_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(tf_from_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(tf_from_components, m)?)?;
    m.add_function(wrap_pyfunction!(tf_rotation_quat, m)?)?;
    m.add_function(wrap_pyfunction!(tf_to_exp_coords, m)?)?;
    m.add_function(wrap_pyfunction!(tf_from_exp_coords, m)?)?;
    m.add_function(wrap_pyfunction!(tf_to_dual_quat, m)?)?;
    m.add_function(wrap_pyfunction!(tf_from_dual_quat, m)?)?;
    m.add_function(wrap_pyfunction!(tf_normalize_dual_quat, m)?)?;
    m.add_function(wrap_pyfunction!(tf_pow, m)?)?;
    m.add_function(wrap_pyfunction!(tf_sclerp, m)?)?;
    m.add_function(wrap_pyfunction!(tf_interp_decoupled, m)?)?;
    Ok(())
}
