//! Bindings of the general quaternion algebra (`kinemath.quat`): `quaternion_op` runs
//! `kinemath::quaternion::op_batch`. Quaternions here are `[x, y, z, w]`; the Python
//! layer reorders for `scalar_first`.

use kinemath::quaternion as kq;
use pyo3::prelude::*;

kernel_fn!(quaternion_mul(p: [4], q: [4]) -> [4], kq::mul_batch);

kernel_fn!(quaternion_dot(p: [4], q: [4]) -> [], kq::dot_batch);

kernel_fn!(quaternion_conj(q: [4]) -> [4], kq::conj_batch);

kernel_fn!(quaternion_inv(q: [4]) -> [4], kq::inv_batch);

kernel_fn!(quaternion_norm(q: [4]) -> [], kq::norm_batch);

kernel_fn!(quaternion_normalize(q: [4]) -> [4], kq::normalize_batch);

kernel_fn!(quaternion_exp(q: [4]) -> [4], kq::exp_batch);

kernel_fn!(quaternion_log(q: [4]) -> [4], kq::log_batch);

kernel_fn!(
    /// `q^t`; `t` is shaped like the leading shape of `q` (or a single number).
    quaternion_pow(q: [4], t: []) -> [4], kq::pow_batch
);

kernel_fn!(
    /// `q v q^-1`: the rotation of `v` by `q / |q|` (zero quaternions are an error).
    quaternion_rotate(q: [4], v: [3]) -> [3], kq::rotate_batch
);

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(
        m:
        quaternion_mul, quaternion_dot, quaternion_conj, quaternion_inv,
        quaternion_norm, quaternion_normalize, quaternion_exp, quaternion_log,
        quaternion_pow, quaternion_rotate
    )
}
