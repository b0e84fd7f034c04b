//! Bindings of the rotation-vector functions not used by `Rotation`: `rotvec_op` runs
//! `kinemath::rotvec::op_batch` (`kinemath.vec.rodrigues`).

use crate::binary;
use kinemath::rotvec;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

/// Rodrigues' formula for each `(axis, angle)` and vector; the axis and angle are
/// packed as `(..., 4)` (`[kx, ky, kz, angle]`).
#[pyfunction]
fn rotvec_rodrigues<'py>(py: Python<'py>, axis_angle: Arr<'py>, v: Arr<'py>) -> Out<'py> {
    binary(py, (&axis_angle, "axis", &[4]), (&v, "v", &[3]), &[3], rotvec::rodrigues_batch)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(m: rotvec_rodrigues)
}
