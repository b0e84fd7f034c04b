//! Bindings of `kinemath::rigid`: the `rigid_*` functions.
//!
//! Layouts (all float64, C-contiguous, `...` any leading shape): rigid transforms
//! `(..., 7)` `[qx, qy, qz, qw, tx, ty, tz]` (`x -> R x + t`), homogeneous matrices
//! `(..., 4, 4)`, exponential coordinates `(..., 6)` `[rotvec, v]`, dual quaternions
//! `(..., 8)` `[real, dual]`, vectors `(..., 3)`, quaternions `(..., 4)`,
//! interpolation parameters `t` of shape `(...)`. Operands broadcast numpy-style
//! over their leading shapes ([`crate::broadcast_call`]).

use crate::{binary, ternary, unary, Flag};
use kinemath::rigid;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

kernel_fn!(
    /// `a * b` for transforms `(..., 7)` (applies `b` first).
    rigid_compose(a: [7], b: [7]) -> [7], rigid::compose_batch
);

kernel_fn!(
    /// Inverse transforms `(..., 7)`.
    rigid_inv(tf: [7]) -> [7], rigid::inv_batch
);

kernel_fn!(
    /// `R x + t` (or `R^T (x - t)` with `inverse`) for transforms `(..., 7)` and
    /// vectors `(..., 3)`.
    #[pyo3(signature = (tf, vectors, inverse=Flag(false)))]
    rigid_apply(tf: [7], vectors: [3]; inverse: Flag) -> [3],
    move |a, b, o| rigid::apply_batch(a, b, o, inverse.0)
);

kernel_fn!(
    /// `R x + t` (or `R^T (x - t)` with `inverse`) for homogeneous matrices
    /// `(..., 4, 4)` used as they are and vectors `(..., 3)`.
    #[pyo3(signature = (matrix, vectors, inverse=Flag(false)))]
    rigid_apply_matrix(matrix: [4, 4], vectors: [3]; inverse: Flag) -> [3],
    move |a, b, o| rigid::apply_matrix_batch(a, b, o, inverse.0)
);

kernel_fn!(
    /// Transforms `(..., 7)` to homogeneous matrices `(..., 4, 4)`.
    rigid_to_matrix(tf: [7]) -> [4, 4], rigid::to_matrix_batch
);

/// Homogeneous matrices `(..., 4, 4)` to transforms `(..., 7)`. With `normalize`
/// the last row must be `[0, 0, 0, 1]` within `tol` and the rotation block is
/// orthogonalised if needed ([`rigid::from_matrix`]); without, the block is taken
/// as a rotation as it is and the last row is not looked at
/// ([`rigid::from_matrix_unnormalized`]).
#[pyfunction]
#[pyo3(signature = (matrix, tol=1e-12, normalize=Flag(true)))]
fn rigid_from_matrix<'py>(
    py: Python<'py>,
    matrix: Arr<'py>,
    tol: f64,
    normalize: Flag,
) -> Out<'py> {
    let normalize = normalize.0;
    unary(py, &matrix, "matrix", &[4, 4], &[7], |i, o| {
        if normalize {
            rigid::from_matrix_batch(i, o, tol)
        } else {
            rigid::from_matrix_unnormalized_batch(i, o)
        }
    })
}

/// Translations `(..., 3)` and unit quaternions `(..., 4)` to transforms `(..., 7)`.
#[pyfunction]
fn rigid_from_components<'py>(py: Python<'py>, translation: Arr<'py>, quat: Arr<'py>) -> Out<'py> {
    binary(
        py,
        (&translation, "translation", &[3]),
        (&quat, "quat", &[4]),
        &[7],
        rigid::from_components_batch,
    )
}

kernel_fn!(
    /// The rotation parts of transforms `(..., 7)` as quaternions `(..., 4)`, with the
    /// sign scipy's `Rotation.from_matrix` gives ([`rigid::matrix_sign_quat`]).
    rigid_rotation(tf: [7]) -> [4], rigid::rotation_batch
);

kernel_fn!(
    /// Transforms `(..., 7)` to exponential coordinates `(..., 6)`.
    rigid_to_exp_coords(tf: [7]) -> [6], rigid::to_exp_coords_batch
);

kernel_fn!(
    /// Exponential coordinates `(..., 6)` to transforms `(..., 7)`.
    rigid_from_exp_coords(exp_coords: [6]) -> [7], rigid::from_exp_coords_batch
);

kernel_fn!(
    /// Transforms `(..., 7)` to unit dual quaternions `(..., 8)`.
    #[pyo3(signature = (tf, scalar_first=Flag(false)))]
    rigid_to_dual_quat(tf: [7]; scalar_first: Flag) -> [8],
    move |i, o| rigid::to_dual_quat_batch(i, o, scalar_first.0)
);

kernel_fn!(
    /// Dual quaternions `(..., 8)` (normalised first) to transforms `(..., 7)`.
    #[pyo3(signature = (dual_quat, scalar_first=Flag(false)))]
    rigid_from_dual_quat(dual_quat: [8]; scalar_first: Flag) -> [7],
    move |i, o| rigid::from_dual_quat_batch(i, o, scalar_first.0)
);

kernel_fn!(
    /// Normalised dual quaternions `(..., 8)` (scipy's `normalize_dual_quaternion`).
    #[pyo3(signature = (dual_quat, scalar_first=Flag(false)))]
    rigid_normalize_dual_quat(dual_quat: [8]; scalar_first: Flag) -> [8],
    move |i, o| rigid::normalize_dual_quat_batch(i, o, scalar_first.0)
);

kernel_fn!(
    /// `T^n` for transforms `(..., 7)`.
    rigid_pow(tf: [7]; n: f64) -> [7], move |i, o| rigid::pow_batch(i, o, n)
);

/// Screw linear interpolation `a (a^-1 b)^t` of transforms `(..., 7)`, `t (...)`.
#[pyfunction]
fn rigid_sclerp<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    ternary(py, (&a, "a", &[7]), (&b, "b", &[7]), (&t, "t", &[]), &[7], rigid::sclerp_batch)
}

/// Translation lerp + rotation slerp of transforms `(..., 7)`, `t (...)`.
#[pyfunction]
fn rigid_decoupled_lerp<'py>(py: Python<'py>, a: Arr<'py>, b: Arr<'py>, t: Arr<'py>) -> Out<'py> {
    ternary(py, (&a, "a", &[7]), (&b, "b", &[7]), (&t, "t", &[]), &[7], rigid::decoupled_lerp_batch)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(
        m:
        rigid_compose, rigid_inv, rigid_apply, rigid_apply_matrix, rigid_to_matrix,
        rigid_from_matrix, rigid_from_components, rigid_rotation, rigid_to_exp_coords,
        rigid_from_exp_coords, rigid_to_dual_quat, rigid_from_dual_quat,
        rigid_normalize_dual_quat, rigid_pow, rigid_sclerp, rigid_decoupled_lerp
    )
}
