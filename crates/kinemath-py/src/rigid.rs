//! Bindings of `kinemath::rigid`: the `rigid_*` functions.
//!
//! Layouts (all float64, C-contiguous, `...` any leading shape): rigid transforms
//! `(..., 7)` `[qx, qy, qz, qw, tx, ty, tz]` (`x -> R x + t`), homogeneous matrices
//! `(..., 4, 4)`, exponential coordinates `(..., 6)` `[rotvec, v]`, dual quaternions
//! `(..., 8)` `[real, dual]`, vectors `(..., 3)`, quaternions `(..., 4)`,
//! interpolation parameters `t` of shape `(...)`. Operands broadcast numpy-style
//! over their leading shapes ([`crate::broadcast_call`]).

use crate::skeleton::parents_slice;
use crate::{group_means, leading, unary, Flag};
use kinemath::rigid;
use numpy::{PyArrayDyn, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::exceptions::PyValueError;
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

kernel_fn!(
    /// Translations `(..., 3)` and unit quaternions `(..., 4)` to transforms `(..., 7)`.
    rigid_from_components(translation: [3], quat: [4]) -> [7], rigid::from_components_batch
);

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

kernel_fn!(
    /// Screw linear interpolation `a (a^-1 b)^t` of transforms `(..., 7)`, `t (...)`.
    rigid_sclerp(a: [7], b: [7], t: []) -> [7], rigid::sclerp_batch
);

kernel_fn!(
    /// Translation lerp + rotation slerp of transforms `(..., 7)`, `t (...)`.
    rigid_decoupled_lerp(a: [7], b: [7], t: []) -> [7], rigid::decoupled_lerp_batch
);

/// Global frames `(..., J, 7)` of local ones along the tree `parents (J,)`
/// (topological, `-1` for roots; [`rigid::chain_batch`]).
#[pyfunction]
fn rigid_chain<'py>(
    py: Python<'py>,
    parents: PyReadonlyArray1<'py, i64>,
    local: Arr<'py>,
) -> Out<'py> {
    let par = parents_slice(&parents)?;
    match leading(&local, "local", &[7])?.last() {
        None => Err(PyValueError::new_err(
            "`local` must hold at least one transform along its last axis",
        )),
        Some(&j) if j != par.len() => {
            Err(PyValueError::new_err(format!("Expected {j} parents, got {}.", par.len())))
        }
        Some(_) => unary(py, &local, "local", &[7], &[7], |i, o| rigid::chain_batch(par, i, o)),
    }
}

/// Means of transforms `(G, K, 7)` over `K` ([`rigid::mean_batch`]); `weights` is
/// `(G, K)` or None.
#[pyfunction]
#[pyo3(signature = (tf, weights=None))]
fn rigid_mean<'py>(py: Python<'py>, tf: Arr<'py>, weights: Option<Arr<'py>>) -> Out<'py> {
    group_means(py, &tf, "tf", 7, weights.as_ref(), rigid::mean_batch)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(
        m:
        rigid_compose, rigid_inv, rigid_apply, rigid_apply_matrix, rigid_to_matrix,
        rigid_from_matrix, rigid_from_components, rigid_rotation, rigid_to_exp_coords,
        rigid_from_exp_coords, rigid_to_dual_quat, rigid_from_dual_quat,
        rigid_normalize_dual_quat, rigid_pow, rigid_sclerp, rigid_decoupled_lerp, rigid_chain,
        rigid_mean
    )
}
