//! Bindings of the vector helpers (`kinemath.vec`): `vector_op` runs
//! `kinemath::vector::op_batch`.

use kinemath::vector;
use pyo3::prelude::*;

kernel_fn!(
    /// The skew matrices `[a]x`, `(..., 3)` to `(..., 3, 3)`.
    vector_skew(a: [3]) -> [3, 3], vector::skew_batch
);

kernel_fn!(
    /// The inverse of `vector_skew`, `(..., 3, 3)` to `(..., 3)`.
    vector_vee(m: [3, 3]) -> [3], vector::vee_batch
);

kernel_fn!(
    /// Minimal rotations taking `a` to `b` (broadcasting), as quaternions.
    vector_rotation_between(a: [3], b: [3]) -> [4], vector::rotation_between_batch
);

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(m: vector_skew, vector_vee, vector_rotation_between)
}
