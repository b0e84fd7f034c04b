//! Bindings of the rotation-vector functions not used by `Rotation`: `rotvec_op` runs
//! `kinemath::rotvec::op_batch` (`kinemath.vec.rodrigues`).

use crate::broadcast_call;
use kinemath::rotvec;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

/// Rodrigues' formula for each `(axis, angle)` and vector; the axis and angle are
/// packed as `(..., 4)` (`[kx, ky, kz, angle]`).
#[pyfunction]
fn rotvec_rodrigues<'py>(py: Python<'py>, axis_angle: Arr<'py>, v: Arr<'py>) -> Out<'py> {
    let kernel = |[k, x]: [&[f64]; 2], o: &mut [f64]| rotvec::rodrigues_batch(k, x, o);
    broadcast_call(py, [&axis_angle, &v], ["axis", "v"], [&[4], &[3]], &[3], kernel)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(m: rotvec_rodrigues)
}
