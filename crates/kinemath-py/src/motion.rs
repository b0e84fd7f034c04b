//! Bindings for interpolation, rigid transforms, BVH and forward kinematics.

use pyo3::prelude::*;

pub(crate) fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
