//! Bindings of `kinemath::interpolation`: `interpolation_*` functions and the
//! keyframe tables `SlerpTable`, `RotationSplineTable`.
//!
//! Layouts (all float64, C-contiguous, `...` any leading shape): quaternions
//! `(..., 4)` `[x, y, z, w]`, vectors `(..., 3)`, matrices `(..., 3, 3)`,
//! interpolation parameters `t` of shape `(...)`. Operands broadcast numpy-style
//! over their leading shapes ([`crate::broadcast_call`]).

use crate::{count, filled_array, new_array, py_shape, run, slice, to_py_err, unary, Flag};
use kinemath::interpolation as interp;
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PySlice;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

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

/// Keyframes `times (N,)` and `quat (M, 4)`: `N` and the two arrays' data, after
/// checking their shapes. The core checks the rest ([`interp::SlerpTable::new`]:
/// `M == N`, `N >= 2`, the times) with scipy's messages.
fn keyframes<'a>(times: &'a Arr<'_>, quat: &'a Arr<'_>) -> PyResult<(usize, &'a [f64], &'a [f64])> {
    let n = times_len(times, "times")?;
    count(quat, "quat", "N", &[4])?;
    Ok((n, slice(times, "times")?, slice(quat, "quat")?))
}

/// A new `(n, SLERP_RECORD)` float64 array whose rows start on 64-byte boundaries
/// (a view into an array one cache line longer), so that each 64-byte record is
/// one cache line: a random query reads one line of the table, not two (measured
/// about 10% faster for 1M random queries over 1M keyframes).
fn aligned_records(py: Python<'_>, n: usize) -> PyResult<Bound<'_, PyArrayDyn<f64>>> {
    const PER_LINE: usize = 64 / std::mem::size_of::<f64>();
    let len = n * interp::SLERP_RECORD;
    let whole = new_array(py, &[len + PER_LINE]);
    let misaligned = (whole.data() as usize % 64) / std::mem::size_of::<f64>();
    let k = (PER_LINE - misaligned) % PER_LINE;
    let rows = PySlice::new(py, k as isize, (k + len) as isize, 1);
    let view = whole.get_item(rows)?.call_method1("reshape", ((n, interp::SLERP_RECORD),))?;
    Ok(view.cast_into::<PyArrayDyn<f64>>()?)
}

/// Marks a private array read-only before handing it to Python.
fn freeze(a: &Bound<'_, PyArrayDyn<f64>>) -> PyResult<()> {
    a.getattr("flags")?.setattr("writeable", false)
}

// ------------------------------------------------------------- interpolation

kernel_fn!(
    /// `(1 - t) a + t b` for vectors `a, b (..., 3)` and `t (...)`.
    interpolation_lerp(a: [3], b: [3], t: []) -> [3], interp::lerp_batch
);

kernel_fn!(
    /// Raw 4-vector lerp of quaternions `p, q (..., 4)` at `t (...)`.
    interpolation_quat_lerp(p: [4], q: [4], t: []) -> [4], interp::quat_lerp_batch
);

kernel_fn!(
    /// Normalised lerp of unit quaternions (the short way with `shortest`).
    #[pyo3(signature = (p, q, t, shortest=Flag(true)))]
    interpolation_nlerp(p: [4], q: [4], t: []; shortest: Flag) -> [4],
    move |a, b, c, o| interp::nlerp_batch(a, b, c, o, shortest.0)
);

kernel_fn!(
    /// Spherical linear interpolation of unit quaternions (the short way with `shortest`).
    #[pyo3(signature = (p, q, t, shortest=Flag(true)))]
    interpolation_slerp(p: [4], q: [4], t: []; shortest: Flag) -> [4],
    move |a, b, c, o| interp::slerp_batch(a, b, c, o, shortest.0)
);

kernel_fn!(
    /// Lerp of rotation vectors, mapped back to quaternions.
    interpolation_rotvec_lerp(p: [4], q: [4], t: []) -> [4], interp::rotvec_lerp_batch
);

kernel_fn!(
    /// `p exp(t log(p* q))` (scipy's Slerp construction).
    interpolation_rotvec_offset(p: [4], q: [4], t: []) -> [4], interp::rotvec_offset_batch
);

kernel_fn!(
    /// Entry-wise lerp of matrices `(..., 3, 3)`.
    interpolation_matrix_lerp(a: [3, 3], b: [3, 3], t: []) -> [3, 3], interp::matrix_lerp_batch
);

/// Angles of `q_i* q_{i+1}` over `dt` for quaternions `(N, 4)`; returns `(N - 1,)`.
#[pyfunction]
fn interpolation_angular_speed<'py>(py: Python<'py>, quat: Arr<'py>, dt: f64) -> Out<'py> {
    let n = count(&quat, "quat", "N", &[4])?;
    let q = slice(&quat, "quat")?;
    let out = new_array(py, &[n.saturating_sub(1)]);
    {
        let mut guard = out.readwrite();
        let o = guard.as_slice_mut().expect("fresh array is contiguous");
        run(py, n, || interp::angular_speed(q, dt, o)).map_err(to_py_err)?;
    }
    Ok(out)
}

/// scipy-`Slerp` evaluation without a table: keyframes `times (N,)`, `quat (N, 4)`,
/// queries `t (...)`; returns `(..., 4)`.
#[pyfunction]
fn interpolation_slerp_keyframes<'py>(
    py: Python<'py>,
    times: Arr<'py>,
    quat: Arr<'py>,
    t: Arr<'py>,
) -> Out<'py> {
    let (_, ts, qs) = keyframes(&times, &quat)?;
    unary(py, &t, "times", &[], &[4], |i, o| interp::slerp_keyframes(ts, qs, i, o))
}

/// scipy's `Slerp` as a table: `SlerpTable(times (N,), quat (N, 4))`, called with
/// query times `(...)` to give quaternions `(..., 4)`. Holds one read-only numpy
/// array `table (N, 8)` of keyframe records `[qx, qy, qz, qw, sx, sy, sz, t]`
/// ([`interp::SLERP_RECORD`]: `s` is the rate of the segment's rotation vector, or
/// the rotation vector itself where `has_rates` is false): `quat = table[:, :4]`,
/// `times = table[:, 7]`, its rows on 64-byte boundaries ([`aligned_records`]); a
/// compact copy of the times for the search, and the bucket index. `rotvecs()`
/// gives scipy's `Slerp.rotvecs`. The input arrays are not referenced afterwards.
#[pyclass(frozen, module = "kinemath._core", name = "SlerpTable")]
struct PySlerpTable {
    table: Py<PyArrayDyn<f64>>,
    /// The keyframe times (`table[:, 7]`), which the search reads.
    times: Vec<f64>,
    bins: Vec<u32>,
    rates: bool,
}

#[pymethods]
impl PySlerpTable {
    #[new]
    fn new(py: Python<'_>, times: Arr<'_>, quat: Arr<'_>) -> PyResult<Self> {
        let (n, ts, qs) = keyframes(&times, &quat)?;
        let table = aligned_records(py, n)?;
        let (bins, rates) = {
            let mut g = table.readwrite();
            let o = g.as_slice_mut().expect("fresh array is contiguous");
            run(py, n, || interp::slerp_table_build(ts, qs, o)).map_err(to_py_err)?
        };
        freeze(&table)?;
        Ok(PySlerpTable { table: table.unbind(), times: ts.to_vec(), bins, rates })
    }

    /// Interpolated quaternions `(..., 4)` at query times `(...)` within the
    /// keyframe range (an error otherwise).
    fn __call__<'py>(&self, py: Python<'py>, times: Arr<'py>) -> Out<'py> {
        let tb = self.table.bind(py).readonly();
        let rs = slice(&tb, "table")?;
        unary(py, &times, "times", &[], &[4], |i, o| {
            interp::slerp_table_eval(rs, &self.times, &self.bins, self.rates, i, o)
        })
    }

    /// The keyframe records `(N, 8)`: `[qx, qy, qz, qw, sx, sy, sz, t]` (read-only).
    #[getter]
    fn table<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        self.table.bind(py).clone()
    }

    /// Whether the records hold rates `s = r / (t_{i+1} - t_i)` (every keyframe gap
    /// between 2^-960 and 2^960) rather than the rotation vectors `r`.
    #[getter]
    fn has_rates(&self) -> bool {
        self.rates
    }

    /// scipy's `Slerp.rotvecs` `(N - 1, 3)`: the rotation vector of `q_i* q_{i+1}`
    /// per segment (a new array).
    fn rotvecs<'py>(&self, py: Python<'py>) -> PyResult<Out2<'py>> {
        let tb = self.table.bind(py).readonly();
        let rs = slice(&tb, "table")?;
        let n = rs.len() / interp::SLERP_RECORD;
        let out = new_array(py, &[n - 1, 3]);
        {
            let mut g = out.readwrite();
            let o = g.as_slice_mut().expect("fresh");
            interp::slerp_table_rotvecs(rs, o).map_err(to_py_err)?;
        }
        Ok(out)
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
            let (ot, oq) = (gt.as_slice_mut().expect("fresh"), gq.as_slice_mut().expect("fresh"));
            for (i, rec) in rs.chunks_exact(interp::SLERP_RECORD).enumerate() {
                ot[i] = rec[7];
                oq[4 * i..4 * i + 4].copy_from_slice(&rec[..4]);
            }
        }
        Ok((slf.get_type().into_any(), (times, quat)))
    }
}

type Out2<'py> = Bound<'py, PyArrayDyn<f64>>;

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
        let (n, ts, qs) = keyframes(&times, &quat)?;
        let inner = run(py, n, || interp::RotationSplineTable::new(ts, qs)).map_err(to_py_err)?;
        Ok(PyRotationSplineTable { inner })
    }

    #[pyo3(signature = (times, order=0))]
    fn __call__<'py>(&self, py: Python<'py>, times: Arr<'py>, order: i64) -> Out<'py> {
        let order = interp::SplineOrder::from_index(order).map_err(to_py_err)?;
        let table = &self.inner;
        unary(py, &times, "times", &[], &[order.width()], |i, o| table.eval(i, order, o))
    }

    /// The keyframe times `(N,)` (a copy).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let ts = self.inner.times();
        filled_array(py, &[ts.len()], ts)
    }

    /// The keyframe quaternions `(N, 4)` as given (a copy).
    #[getter]
    fn quats<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let qs = self.inner.quats();
        filled_array(py, &[qs.len(), 4], qs.as_flattened())
    }

    /// The cubic coefficients `(N - 1, 3, 3)`: per segment `[c0, c1, c2]` with the
    /// rotation vector `((c0 s + c1) s + c2) s` at `s = t - times[i]` (a copy).
    #[getter]
    fn coefficients<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let c = self.inner.coefficients();
        filled_array(py, &[c.len(), 3, 3], c.as_flattened().as_flattened())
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

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SLERP_RECORD", interp::SLERP_RECORD)?;
    m.add_class::<PySlerpTable>()?;
    m.add_class::<PyRotationSplineTable>()?;
    register!(
        m: interpolation_lerp, interpolation_quat_lerp, interpolation_nlerp, interpolation_slerp,
        interpolation_rotvec_lerp, interpolation_rotvec_offset, interpolation_matrix_lerp,
        interpolation_angular_speed, interpolation_slerp_keyframes
    )
}
