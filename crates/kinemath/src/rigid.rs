//! Rigid transforms (rotation + translation) acting as `x -> R x + t` on column
//! vectors (active, right-handed), stored as a unit quaternion and a translation.
//!
//! **Batch layout.** A transform is 7 numbers `[qx, qy, qz, qw, tx, ty, tz]`
//! (quaternion scalar last, then the translation), so `n` transforms are a flat
//! buffer of `7n` numbers (a C-ordered numpy `(..., 7)` array). Homogeneous
//! matrices are 16 numbers, row-major `(4, 4)`; exponential coordinates are 6
//! numbers `[rotvec, v]`; dual quaternions are 8 numbers `[real, dual]`, each part
//! `[x, y, z, w]` (or `[w, x, y, z]` with `scalar_first`).
//!
//! The composition `T1 * T2` applies `T2` first: `(T1 T2) x = T1 (T2 x)`, i.e.
//! `(q1 q2, t1 + R1 t2)`, matching 4x4 matrix products.
//!
//! The SE(3) exponential and logarithm use the SO(3) Jacobians of [`crate::so3`];
//! [`decoupled_lerp`] uses [`crate::interpolation`] (which does not depend on this
//! module).

use crate::batch::{arr, check_len, check_out, for_pieces, inline_map, map, map2, map3, try_map};
use crate::error::{Error, Result};
use crate::interpolation;
use crate::quaternion::{self, IDENTITY};
use crate::so3::{left_jacobian_apply, left_jacobian_inv_apply};
use crate::{rotation, rotvec, vector, Quat, Vec3};

/// A row-major 4x4 matrix.
pub type Mat4 = [[f64; 4]; 4];

/// A rigid transform `x -> R(rotation) x + translation`; `rotation` is a unit
/// quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    pub rotation: Quat,
    pub translation: Vec3,
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Transform = Transform { rotation: IDENTITY, translation: [0.0; 3] };

    /// From the 7-number batch layout `[qx, qy, qz, qw, tx, ty, tz]`.
    #[must_use]
    #[inline(always)]
    pub fn from_array(a: &[f64; 7]) -> Self {
        Transform { rotation: [a[0], a[1], a[2], a[3]], translation: [a[4], a[5], a[6]] }
    }

    /// To the 7-number batch layout; `from_array(&t.to_array()) == t`.
    #[must_use]
    #[inline(always)]
    pub fn to_array(&self) -> [f64; 7] {
        let (q, t) = (self.rotation, self.translation);
        [q[0], q[1], q[2], q[3], t[0], t[1], t[2]]
    }
}

// ------------------------------------------------------------- per transform

/// `T1 * T2 = (normalize(q1 q2), t1 + R1 t2)`: applies `T2` first, so
/// `apply(compose(a, b), x) == apply(a, apply(b, x))`. Associative to rounding; the
/// product quaternion is renormalised ([`quaternion::mul_normalized`]) so long
/// chains do not drift.
///
/// # Examples
///
/// ```
/// use kinemath::rigid::{apply, compose, Transform};
/// let h = std::f64::consts::FRAC_1_SQRT_2;
/// // a quarter turn about z, then a shift along x
/// let turn = Transform { rotation: [0.0, 0.0, h, h], translation: [0.0; 3] };
/// let shift = Transform { rotation: [0.0, 0.0, 0.0, 1.0], translation: [1.0, 0.0, 0.0] };
/// let p = apply(&compose(&shift, &turn), &[1.0, 0.0, 0.0]);
/// assert!((p[0] - 1.0).abs() < 1e-15 && (p[1] - 1.0).abs() < 1e-15 && p[2].abs() < 1e-15);
/// ```
#[must_use]
#[inline(always)]
pub fn compose(a: &Transform, b: &Transform) -> Transform {
    let rt = quaternion::rotate(&a.rotation, &b.translation);
    Transform {
        rotation: quaternion::mul_normalized(&a.rotation, &b.rotation),
        translation: vector::add(&a.translation, &rt),
    }
}

/// `T^-1 = (q*, -R^T t)`; `compose(a, inv(a))` is the identity to rounding.
#[must_use]
#[inline(always)]
pub fn inv(a: &Transform) -> Transform {
    let t = quaternion::rotate_inverse(&a.rotation, &a.translation);
    Transform { rotation: quaternion::conj(&a.rotation), translation: [-t[0], -t[1], -t[2]] }
}

/// `T x = R x + t`.
#[must_use]
#[inline(always)]
pub fn apply(a: &Transform, x: &Vec3) -> Vec3 {
    vector::add(&quaternion::rotate(&a.rotation, x), &a.translation)
}

/// `T^-1 x = R^T (x - t)`; `apply_inverse(a, apply(a, x)) == x` to rounding.
#[must_use]
#[inline(always)]
pub fn apply_inverse(a: &Transform, x: &Vec3) -> Vec3 {
    quaternion::rotate_inverse(&a.rotation, &vector::sub(x, &a.translation))
}

/// `R x + t` (or `R^T (x - t)` with `inverse`) straight from a homogeneous matrix
/// `[[R, t], [0, 0, 0, 1]]` whose rotation block is used as it is (scipy's
/// `RigidTransform(matrix, normalize=False, copy=False)` applies the caller's
/// matrix): no orthogonalisation, the last row not looked at. Equals [`apply`] (or
/// [`apply_inverse`]) of [`from_matrix`] to rounding when `R` is a rotation.
#[must_use]
#[inline(always)]
pub fn apply_matrix(m: &Mat4, x: &Vec3, inverse: bool) -> Vec3 {
    if inverse {
        let d = [x[0] - m[0][3], x[1] - m[1][3], x[2] - m[2][3]];
        std::array::from_fn(|i| m[0][i] * d[0] + m[1][i] * d[1] + m[2][i] * d[2])
    } else {
        std::array::from_fn(|i| m[i][0] * x[0] + m[i][1] * x[1] + m[i][2] * x[2] + m[i][3])
    }
}

/// The homogeneous matrix `[[R, t], [0, 0, 0, 1]]`; `to_matrix(compose(a, b)) ==
/// to_matrix(a) to_matrix(b)` to rounding.
#[must_use]
#[inline(always)]
pub fn to_matrix(a: &Transform) -> Mat4 {
    let r = quaternion::to_matrix(&a.rotation);
    let t = a.translation;
    [
        [r[0][0], r[0][1], r[0][2], t[0]],
        [r[1][0], r[1][1], r[1][2], t[1]],
        [r[2][0], r[2][1], r[2][2], t[2]],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

fn last_row_ok(m: &Mat4, tol: f64) -> bool {
    // Written so that NaN fails.
    m[3][0].abs() <= tol
        && m[3][1].abs() <= tol
        && m[3][2].abs() <= tol
        && (m[3][3] - 1.0).abs() <= tol
}

/// The transform of a homogeneous matrix: `from_matrix(&to_matrix(a), 0.0) == a`
/// up to the quaternion sign. The last row must be `[0, 0, 0, 1]` within `tol`
/// (entry-wise absolute; `tol = 0` demands it exactly, as scipy does), else an
/// error ([`Error::NotRigid`], at index 0: batch kernels set the element's index).
/// The rotation block goes through [`rotation::from_matrix`]: `det <= 0` is
/// an error and a non-orthogonal block is replaced by its nearest rotation.
#[inline]
pub fn from_matrix(m: &Mat4, tol: f64) -> Result<Transform> {
    if !last_row_ok(m, tol) {
        return Err(Error::NotRigid { index: 0, tol, last_row: m[3] });
    }
    let r = [[m[0][0], m[0][1], m[0][2]], [m[1][0], m[1][1], m[1][2]], [m[2][0], m[2][1], m[2][2]]];
    let q = rotation::from_matrix(&r, false)?;
    Ok(Transform { rotation: q, translation: [m[0][3], m[1][3], m[2][3]] })
}

/// The transform of a homogeneous matrix whose rotation block is taken as a rotation
/// as it is (scipy's `RigidTransform(matrix, normalize=False)`): the quaternion of
/// the block by [`rotation::from_matrix`] with `assume_valid` (no determinant check,
/// no orthogonalisation; a non-finite entry gives NaN) and the translation column.
/// The last row is not looked at: the Python layer checks it with scipy's message.
#[must_use]
#[inline]
pub fn from_matrix_unnormalized(m: &Mat4) -> Transform {
    let r = [[m[0][0], m[0][1], m[0][2]], [m[1][0], m[1][1], m[1][2]], [m[2][0], m[2][1], m[2][2]]];
    // `assume_valid` skips every check, so this is never an error.
    let q = rotation::from_matrix(&r, true).unwrap_or([f64::NAN; 4]);
    Transform { rotation: q, translation: [m[0][3], m[1][3], m[2][3]] }
}

/// The SE(3) exponential of exponential coordinates `e = [r, v]` (scipy's
/// `RigidTransform.from_exp_coords`): rotation `exp([r]x)` (the rotation vector
/// `r`) and translation `J_l(r) v` ([`left_jacobian_apply`]). At `r = 0` it is the
/// pure translation by `v`; exact to rounding for tiny `|r|` (series).
#[must_use]
#[inline(always)]
pub fn from_exp_coords(e: &[f64; 6]) -> Transform {
    let r = [e[0], e[1], e[2]];
    Transform {
        rotation: rotvec::to_quat(&r),
        translation: left_jacobian_apply(&r, &[e[3], e[4], e[5]]),
    }
}

/// The SE(3) logarithm (scipy's `as_exp_coords`): `[r, J_l(r)^-1 t]` with `r` the
/// rotation vector of angle in `[0, pi]`. Inverts [`from_exp_coords`] for angles
/// below pi (`from_exp_coords(&to_exp_coords(a)) == a` to rounding, also at angle
/// 0 and tiny angles). At exactly pi the sign of `r` follows
/// [`rotvec::from_quat`]; the translation part stays finite (`k_cot(pi) = 1/pi^2`).
#[must_use]
#[inline(always)]
pub fn to_exp_coords(a: &Transform) -> [f64; 6] {
    let r = rotvec::from_quat(&a.rotation);
    let v = left_jacobian_inv_apply(&r, &a.translation);
    [r[0], r[1], r[2], v[0], v[1], v[2]]
}

/// The representative of `+-q` that scipy's `Rotation.from_matrix` returns for
/// `to_matrix(q)` (Shepperd's method as scipy implements it): of the decision values
/// `[m00, m11, m22, trace]` of the matrix the first maximum (numpy's `argmax` order)
/// selects a component (`x`, `y`, `z` or `w`), and that component is non-negative.
/// In quaternion terms this is the component of largest magnitude, ties going to
/// `x` before `y` before `z` before `w`; the decision values are formed from `q`
/// exactly as [`quaternion::to_matrix`] forms the diagonal, so ties that are exact
/// in the matrix (angle pi about a diagonal axis, angle pi/2 about a coordinate
/// axis) are broken as scipy breaks them. Identity: `w > 0`.
#[must_use]
#[inline(always)]
pub fn matrix_sign_quat(q: &Quat) -> Quat {
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    let (x2, y2, z2, w2) = (x * x, y * y, z * z, w * w);
    let d = [x2 - y2 - z2 + w2, -x2 + y2 - z2 + w2, -x2 - y2 + z2 + w2];
    let tr = d[0] + d[1] + d[2];
    let mut k = 0;
    for (i, &di) in d.iter().enumerate().skip(1) {
        if di > d[k] {
            k = i;
        }
    }
    let k = if tr > d[k] { 3 } else { k };
    if q[k] < 0.0 {
        quaternion::scale(q, -1.0)
    } else {
        *q
    }
}

/// The unit dual quaternion `real + eps dual` with `real = q` and
/// `dual = (t, 0) q / 2` (scipy's `as_dual_quat`), as `[real, dual]`, each part
/// `[x, y, z, w]`. `from_dual_quat(&to_dual_quat(a)) == a` to rounding. Of the pair
/// `+-(real, dual)` (the same transform) it returns scipy's: `real` is
/// [`matrix_sign_quat`] of the stored quaternion.
#[must_use]
#[inline(always)]
pub fn to_dual_quat(a: &Transform) -> [f64; 8] {
    let q = matrix_sign_quat(&a.rotation);
    let t = a.translation;
    let d = quaternion::mul(&[t[0], t[1], t[2], 0.0], &q);
    [q[0], q[1], q[2], q[3], 0.5 * d[0], 0.5 * d[1], 0.5 * d[2], 0.5 * d[3]]
}

/// Normalises a dual quaternion `[real, dual]` (scipy's
/// `normalize_dual_quaternion`): divides both parts by `|real|` (a zero real part
/// becomes the identity), then removes from `dual` its component along `real`, so
/// that the result has dual norm `1 + 0 eps`. Idempotent to rounding.
#[must_use]
#[inline(always)]
pub fn normalize_dual_quat(dq: &[f64; 8]) -> [f64; 8] {
    let mut r = [dq[0], dq[1], dq[2], dq[3]];
    let mut d = [dq[4], dq[5], dq[6], dq[7]];
    let mut n = quaternion::norm(&r);
    if n == 0.0 {
        r = IDENTITY;
        n = 1.0;
    }
    r = quaternion::scale(&r, 1.0 / n);
    d = quaternion::scale(&d, 1.0 / n);
    let k = quaternion::dot(&r, &d);
    d = quaternion::sub(&d, &quaternion::scale(&r, k));
    [r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]]
}

/// The transform of a dual quaternion `[real, dual]` (scipy's `from_dual_quat`):
/// after [`normalize_dual_quat`], rotation `real` and translation the vector part
/// of `2 dual real*`. Any input is accepted (zero real part: identity rotation).
#[must_use]
#[inline(always)]
pub fn from_dual_quat(dq: &[f64; 8]) -> Transform {
    let n = normalize_dual_quat(dq);
    let r = [n[0], n[1], n[2], n[3]];
    let d = [n[4], n[5], n[6], n[7]];
    // The real part is unit already; scipy renormalises it once more.
    let r = quaternion::scale(&r, 1.0 / quaternion::norm_squared(&r).sqrt());
    let t = quaternion::mul(&d, &quaternion::conj(&r));
    Transform { rotation: r, translation: [2.0 * t[0], 2.0 * t[1], 2.0 * t[2]] }
}

/// `T^n` as scipy's `RigidTransform.__pow__`: the identity for `n = 0`, `T` for
/// `n = 1`, [`inv`] for `n = -1` (all exact), otherwise
/// `from_exp_coords(n * to_exp_coords(T))` (the screw motion scaled by `n`, taking
/// the rotation angle in `[0, pi]`).
#[must_use]
#[inline]
pub fn pow(a: &Transform, n: f64) -> Transform {
    if n == 0.0 {
        Transform::IDENTITY
    } else if n == 1.0 {
        *a
    } else if n == -1.0 {
        inv(a)
    } else {
        let e = to_exp_coords(a);
        from_exp_coords(&e.map(|x| x * n))
    }
}

/// Screw linear interpolation `ScLERP(a, b, t) = a (a^-1 b)^t`, with the power
/// taken through exponential coordinates as in [`pow`] (equivalently the dual
/// quaternion power): constant linear and angular velocity along one screw axis,
/// shortest rotation. `t = 0` gives `a` and `t = 1` gives `b` exactly. The rotation
/// part equals `slerp(qa, qb, t)`.
#[must_use]
#[inline]
pub fn sclerp(a: &Transform, b: &Transform, t: f64) -> Transform {
    if t == 0.0 {
        return *a;
    }
    if t == 1.0 {
        return *b;
    }
    let rel = compose(&inv(a), b);
    let e = to_exp_coords(&rel);
    compose(a, &from_exp_coords(&e.map(|x| x * t)))
}

/// Decoupled interpolation: translation by [`interpolation::lerp`] and rotation
/// by shortest-path [`interpolation::slerp`], independently. Exact endpoints. The
/// path of a point is not a screw motion (unlike [`sclerp`]) unless the rotation
/// axis passes through the origin.
#[must_use]
#[inline]
pub fn decoupled_lerp(a: &Transform, b: &Transform, t: f64) -> Transform {
    Transform {
        rotation: interpolation::slerp(&a.rotation, &b.rotation, t, true),
        translation: interpolation::lerp(&a.translation, &b.translation, t),
    }
}

// ------------------------------------------------------------------ batch kernels

#[inline(always)]
fn tf(a: &[f64; 7]) -> Transform {
    Transform::from_array(a)
}

#[inline(always)]
fn swap_scalar(dq: &[f64; 8], to_first: bool) -> [f64; 8] {
    let d = dq;
    if to_first {
        [d[3], d[0], d[1], d[2], d[7], d[4], d[5], d[6]]
    } else {
        [d[1], d[2], d[3], d[0], d[5], d[6], d[7], d[4]]
    }
}

/// [`compose`] over `(7n, 7n)` buffers with broadcasting of a single transform.
pub fn compose_batch(a: &[f64], b: &[f64], out: &mut [f64]) -> Result<()> {
    map2::<7, 7, 7, _>(
        a,
        b,
        out,
        #[inline(always)]
        |x, y| compose(&tf(x), &tf(y)).to_array(),
    )
}

/// [`inv`] of every transform.
pub fn inv_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<7, 7, _>(
        input,
        out,
        #[inline(always)]
        |x| inv(&tf(x)).to_array(),
    )
}

/// [`apply`] (or [`apply_inverse`]) of transforms (7 each) to vectors (3 each), with
/// broadcasting of a single transform or a single vector.
pub fn apply_batch(a: &[f64], v: &[f64], out: &mut [f64], inverse: bool) -> Result<()> {
    if inverse {
        map2::<7, 3, 3, _>(
            a,
            v,
            out,
            #[inline(always)]
            |x, y| apply_inverse(&tf(x), y),
        )
    } else {
        map2::<7, 3, 3, _>(
            a,
            v,
            out,
            #[inline(always)]
            |x, y| apply(&tf(x), y),
        )
    }
}

/// [`apply_matrix`] of row-major 4x4 matrices (16 numbers each) to vectors (3 each),
/// with broadcasting of a single matrix or a single vector.
pub fn apply_matrix_batch(m: &[f64], v: &[f64], out: &mut [f64], inverse: bool) -> Result<()> {
    map2::<16, 3, 3, _>(
        m,
        v,
        out,
        #[inline(always)]
        move |x, y| apply_matrix(&mat4(x), y, inverse),
    )
}

/// Transforms to row-major 4x4 matrices (16 numbers each).
pub fn to_matrix_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<7, 16, _>(input, out, |x| {
        let m = to_matrix(&tf(x));
        let mut o = [0.0; 16];
        for i in 0..4 {
            o[4 * i..4 * i + 4].copy_from_slice(&m[i]);
        }
        o
    })
}

#[inline(always)]
fn mat4(m: &[f64; 16]) -> Mat4 {
    [
        [m[0], m[1], m[2], m[3]],
        [m[4], m[5], m[6], m[7]],
        [m[8], m[9], m[10], m[11]],
        [m[12], m[13], m[14], m[15]],
    ]
}

/// Row-major 4x4 matrices to transforms by [`from_matrix`]; the error names the
/// index of the first matrix with a bad last row or a non-positive determinant.
pub fn from_matrix_batch(input: &[f64], out: &mut [f64], tol: f64) -> Result<()> {
    try_map::<16, 7, _>(input, out, |m| from_matrix(&mat4(m), tol).map(|t| t.to_array()))
}

/// Row-major 4x4 matrices to transforms by [`from_matrix_unnormalized`].
pub fn from_matrix_unnormalized_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<16, 7, _>(input, out, |m| from_matrix_unnormalized(&mat4(m)).to_array())
}

/// Translations (3 each) and unit quaternions (4 each) to transforms, with
/// broadcasting of a single operand. The quaternions are copied as given.
pub fn from_components_batch(translation: &[f64], quat: &[f64], out: &mut [f64]) -> Result<()> {
    map2::<3, 4, 7, _>(translation, quat, out, |t, q| [q[0], q[1], q[2], q[3], t[0], t[1], t[2]])
}

/// The rotation parts of transforms (7 numbers each) as quaternions (4 each) with
/// scipy's sign ([`matrix_sign_quat`]).
pub fn rotation_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<7, 4, _>(input, out, |x| matrix_sign_quat(&[x[0], x[1], x[2], x[3]]))
}

/// [`to_exp_coords`] of every transform (6 numbers each).
pub fn to_exp_coords_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<7, 6, _>(input, out, |x| to_exp_coords(&tf(x)))
}

/// [`from_exp_coords`] of every 6-vector.
pub fn from_exp_coords_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<6, 7, _>(input, out, |e| from_exp_coords(e).to_array())
}

/// [`to_dual_quat`] of every transform; with `scalar_first` both parts are
/// `[w, x, y, z]`.
pub fn to_dual_quat_batch(input: &[f64], out: &mut [f64], scalar_first: bool) -> Result<()> {
    if scalar_first {
        map::<7, 8, _>(input, out, |x| swap_scalar(&to_dual_quat(&tf(x)), true))
    } else {
        map::<7, 8, _>(input, out, |x| to_dual_quat(&tf(x)))
    }
}

/// [`from_dual_quat`] of every dual quaternion (8 numbers, parts scalar-first with
/// `scalar_first`).
pub fn from_dual_quat_batch(input: &[f64], out: &mut [f64], scalar_first: bool) -> Result<()> {
    if scalar_first {
        map::<8, 7, _>(input, out, |d| from_dual_quat(&swap_scalar(d, false)).to_array())
    } else {
        map::<8, 7, _>(input, out, |d| from_dual_quat(d).to_array())
    }
}

/// [`normalize_dual_quat`] of every dual quaternion, keeping the component order.
pub fn normalize_dual_quat_batch(input: &[f64], out: &mut [f64], scalar_first: bool) -> Result<()> {
    if scalar_first {
        map::<8, 8, _>(
            input,
            out,
            #[inline(always)]
            |d| swap_scalar(&normalize_dual_quat(&swap_scalar(d, false)), true),
        )
    } else {
        inline_map!(map::<8, 8>(input, out, normalize_dual_quat))
    }
}

/// [`pow`] of every transform.
pub fn pow_batch(input: &[f64], out: &mut [f64], n: f64) -> Result<()> {
    map::<7, 7, _>(input, out, |x| pow(&tf(x), n).to_array())
}

/// [`sclerp`] with broadcasting of `a`, `b` (7 numbers each) and `t` (one number
/// each): every operand holds one element or `n`.
pub fn sclerp_batch(a: &[f64], b: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map3::<7, 7, 1, 7, _>(a, b, t, out, |x, y, s| sclerp(&tf(x), &tf(y), s[0]).to_array())
}

/// [`decoupled_lerp`] with broadcasting as in [`sclerp_batch`].
pub fn decoupled_lerp_batch(a: &[f64], b: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map3::<7, 7, 1, 7, _>(a, b, t, out, |x, y, s| decoupled_lerp(&tf(x), &tf(y), s[0]).to_array())
}

/// Global frames along a tree of transforms: `out_j = compose(out_p, local_j)` with
/// `p = parents[j]`, a root's (`-1`) frame its local one, over runs of
/// `J = parents.len()` transforms (`local` is `F * J * 7`), in parallel over runs.
/// Each product is [`compose`] (renormalised), so a chain of `J` links drifts from
/// the exact product by a few ulps per link, not more.
///
/// # Errors
/// [`Error::InvalidArgument`] for parents out of topological order
/// ([`crate::skeleton::check_parents`]); [`Error::Length`] when `local` is not a
/// whole number of runs, [`Error::OutputLength`] for an output of another length.
pub fn chain_batch(parents: &[i64], local: &[f64], out: &mut [f64]) -> Result<()> {
    crate::skeleton::check_parents(parents)?;
    let width = 7 * parents.len();
    if width == 0 {
        // no joints: only empty runs (of which there may be any number)
        return match local.len() {
            0 => check_out(out, 0),
            len => Err(Error::Length { what: "local", len, width }),
        };
    }
    let runs = check_len("local", local.len(), width)?;
    check_out(out, runs * width)?;
    for_pieces(out, width, |first, o| {
        let l = &local[first * width..first * width + o.len()];
        for (lr, or) in l.chunks_exact(width).zip(o.chunks_exact_mut(width)) {
            for (j, &p) in parents.iter().enumerate() {
                let lj = tf(arr(&lr[7 * j..7 * j + 7]));
                let g = match usize::try_from(p) {
                    Ok(p) => compose(&tf(arr(&or[7 * p..7 * p + 7])), &lj),
                    Err(_) => lj,
                };
                or[7 * j..7 * j + 7].copy_from_slice(&g.to_array());
            }
        }
    });
    Ok(())
}

/// Adds `x` to the compensated sum `(s, c)` (Neumaier's variant of Kahan's
/// summation: the rounding error of each addition is kept in `c`).
#[inline(always)]
fn sum_into(s: &mut f64, c: &mut f64, x: f64) {
    let t = *s + x;
    *c += if s.abs() >= x.abs() { (*s - t) + x } else { (x - t) + *s };
    *s = t;
}

/// The weighted mean of rigid transforms given as a flat 7-number buffer: the
/// chordal mean of the rotations ([`rotation::mean`]: invariant under `q -> -q`) and
/// the mean `sum_i w_i t_i / sum_i w_i` of the translations (unit weights without
/// `weights`), summed with compensation so the error stays near one rounding for
/// any count. Weights are non-negative (the caller checks); weights summing to zero
/// give a NaN translation (`kinemath.RigidTransform.mean` raises scipy's
/// ZeroDivisionError first). NaN in the input gives NaN.
///
/// # Errors
/// [`Error::InvalidArgument`] for an empty set (scipy's message); [`Error::Length`]
/// for a buffer that is not whole transforms, [`Error::Shape`] for weights of
/// another count.
pub fn mean(tfs: &[f64], weights: Option<&[f64]>) -> Result<Transform> {
    let n = check_len("transforms", tfs.len(), 7)?;
    if n == 0 {
        return Err(Error::InvalidArgument("Mean of an empty transform set is undefined.".into()));
    }
    if let Some(w) = weights.filter(|w| w.len() != n) {
        return Err(Error::Shape {
            what: "weights",
            expected: format!("({n},)"),
            got: format!("({},)", w.len()),
        });
    }
    let quats: Vec<f64> = tfs.chunks_exact(7).flat_map(|t| t[..4].iter().copied()).collect();
    let rotation = rotation::mean(&quats, weights)?;
    let (mut t, mut tc, mut w, mut wc) = ([0.0; 3], [0.0; 3], 0.0, 0.0);
    for (i, x) in tfs.chunks_exact(7).enumerate() {
        let wi = weights.map_or(1.0, |w| w[i]);
        sum_into(&mut w, &mut wc, wi);
        for c in 0..3 {
            sum_into(&mut t[c], &mut tc[c], wi * x[4 + c]);
        }
    }
    let total = w + wc;
    Ok(Transform { rotation, translation: std::array::from_fn(|c| (t[c] + tc[c]) / total) })
}

/// [`mean`] over `groups` consecutive runs of `k` transforms each (`tfs` is
/// `groups * k * 7`, `weights` has one entry per transform, `out` is `groups * 7`),
/// in parallel over groups.
///
/// # Errors
/// Those of [`mean`] (`k == 0` is an empty set), [`Error::OutputLength`].
pub fn mean_batch(tfs: &[f64], weights: Option<&[f64]>, k: usize, out: &mut [f64]) -> Result<()> {
    rotation::group_means::<7, 7>("transforms", tfs, weights, k, out, |x, w| {
        mean(x, w).map(|t| t.to_array())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::support::close;
    use proptest::prelude::*;

    fn same_tf(a: &Transform, b: &Transform, tol: f64) -> bool {
        quaternion::dot(&a.rotation, &b.rotation).abs() >= 1.0 - tol
            && close(&a.translation, &b.translation, tol)
    }

    fn mk(r: Vec3, t: Vec3) -> Transform {
        Transform { rotation: rotvec::to_quat(&r), translation: t }
    }

    fn mat4_mul(a: &Mat4, b: &Mat4) -> Mat4 {
        let mut c = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    }

    fn arb_tf() -> impl Strategy<Value = Transform> {
        (prop::array::uniform3(-3.0..3.0f64), prop::array::uniform3(-10.0..10.0f64))
            .prop_map(|(r, t)| mk(r, t))
    }

    #[test]
    fn hand_derived_compose_apply_inverse() {
        // Rz(90) with t = (1, 0, 0), then x = (1, 0, 0) -> (0, 1, 0) + (1, 0, 0).
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let a = Transform { rotation: [0.0, 0.0, s, s], translation: [1.0, 0.0, 0.0] };
        assert!(close(&apply(&a, &[1.0, 0.0, 0.0]), &[1.0, 1.0, 0.0], 1e-15));
        // a * a: Rz(180), t = t + R t = (1, 1, 0).
        let aa = compose(&a, &a);
        assert!(close(&aa.rotation, &[0.0, 0.0, 1.0, 0.0], 1e-15));
        assert!(close(&aa.translation, &[1.0, 1.0, 0.0], 1e-15));
        // a^-1 = (Rz(-90), -R^T t) = (.., (0, 1, 0)).
        let ai = inv(&a);
        assert!(close(&ai.translation, &[0.0, 1.0, 0.0], 1e-15));
        assert!(close(&apply_inverse(&a, &[1.0, 1.0, 0.0]), &[1.0, 0.0, 0.0], 1e-15));
    }

    #[test]
    fn matrix_roundtrip_and_last_row_check() {
        let a = mk([0.3, -0.2, 0.5], [1.0, 2.0, 3.0]);
        let m = to_matrix(&a);
        assert!(same_tf(&from_matrix(&m, 0.0).unwrap(), &a, 1e-15));
        let mut bad = m;
        bad[3][0] = 1e-13;
        assert!(from_matrix(&bad, 1e-12).is_ok());
        assert!(from_matrix(&bad, 0.0).is_err());
        bad[3][0] = 1e-9;
        let mut buf: Vec<f64> = Vec::new();
        for k in 0..3 {
            let mm = if k == 2 { bad } else { m };
            buf.extend(mm.iter().flatten());
        }
        let mut out = vec![0.0; 21];
        match from_matrix_batch(&buf, &mut out, 1e-12) {
            Err(e @ Error::NotRigid { index: 2, .. }) => {
                assert!(e.to_string().contains("matrix 2 "), "{e}")
            }
            other => panic!("{other:?}"),
        }
        let mut neg = m;
        neg[2] = [-neg[2][0], -neg[2][1], -neg[2][2], neg[2][3]];
        assert!(matches!(from_matrix(&neg, 0.0), Err(Error::NonPositiveDeterminant { .. })));
    }

    #[test]
    fn exp_coords_scipy_values() {
        // scipy: RigidTransform.from_components([1,2,3], Rotation.from_rotvec([.3,-.2,.5])).as_exp_coords()
        let a = mk([0.3, -0.2, 0.5], [1.0, 2.0, 3.0]);
        let e = to_exp_coords(&a);
        let want = [0.3, -0.2, 0.5, 1.8033546372818674, 2.1127794306714534, 2.563098989899461];
        assert!(close(&e, &want, 1e-14), "{e:?}");
        // ... and its dual quaternion.
        let dq = to_dual_quat(&a);
        let want = [
            0.14763625576652628,
            -0.09842417051101753,
            0.2460604262775438,
            0.9528748528860296,
            0.8701341084870848,
            1.0512990233970472,
            1.2324639383070093,
            -0.3444845967885613,
        ];
        assert!(close(&dq, &want, 1e-15), "{dq:?}");
    }

    #[test]
    fn exp_coords_pure_translation_and_tiny_angles() {
        let t = from_exp_coords(&[0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
        assert_eq!(t, Transform { rotation: IDENTITY, translation: [1.0, 2.0, 3.0] });
        for a in [0.0, 1e-300, 1e-12, 1e-7, 1e-3, 0.5, 1.0, 2.0, 3.1] {
            let e = [a * 0.6, 0.0, -a * 0.8, 1.0, -2.0, 0.5];
            let back = to_exp_coords(&from_exp_coords(&e));
            assert!(close(&back, &e, 2e-15 * (1.0 + a)), "{a}: {back:?}");
        }
    }

    #[test]
    fn exp_coords_screw_about_offset_axis() {
        // Rotation by pi/2 about the z axis through (1, 0, 0), no pitch:
        // x -> Rz x + (I - Rz)(1, 0, 0) = Rz x + (1, -1, 0).
        let h = std::f64::consts::FRAC_PI_2;
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let a = Transform { rotation: [0.0, 0.0, s, s], translation: [1.0, -1.0, 0.0] };
        // v = -w x p for a pure rotation about an axis through p: w = (0,0,h), p = (1,0,0) -> v = (0, -h, 0).
        let e = to_exp_coords(&a);
        assert!(close(&e, &[0.0, 0.0, h, 0.0, -h, 0.0], 1e-15), "{e:?}");
        // Half of it: rotation by pi/4 about the same axis.
        let half = pow(&a, 0.5);
        let p = apply(&half, &[1.0, 0.0, 0.0]);
        assert!(close(&p, &[1.0, 0.0, 0.0], 1e-15), "{p:?}");
    }

    #[test]
    fn dual_quat_normalization_like_scipy() {
        // scipy: dq = tf.as_dual_quat() * 2; dq[5] += 0.3; RigidTransform.from_dual_quat(dq).as_matrix()
        let a = mk([0.3, -0.2, 0.5], [1.0, 2.0, 3.0]);
        let mut dq = to_dual_quat(&a).map(|x| 2.0 * x);
        dq[5] += 0.3;
        let b = from_dual_quat(&dq);
        assert!(close(
            &b.translation,
            &[0.9261818721167371, 2.2858624558658085, 3.0442908767299586],
            1e-14
        ));
        let z = from_dual_quat(&[0.0; 8]);
        assert_eq!(z, Transform::IDENTITY);
    }

    #[test]
    fn pow_special_cases_and_scipy_value() {
        let a = mk([0.3, -0.2, 0.5], [1.0, 2.0, 3.0]);
        assert_eq!(pow(&a, 0.0), Transform::IDENTITY);
        assert_eq!(pow(&a, 1.0), a);
        assert_eq!(pow(&a, -1.0), inv(&a));
        // scipy: (tf ** 0.5).as_matrix()[:3, 3]
        let h = pow(&a, 0.5);
        assert!(close(
            &h.translation,
            &[0.7015985210021274, 1.0503996302505318, 1.3992007394989363],
            1e-14
        ));
        let hh = compose(&h, &h);
        assert!(same_tf(&hh, &a, 1e-14));
        let p2 = pow(&a, 2.0);
        assert!(same_tf(&p2, &compose(&a, &a), 1e-13));
    }

    #[test]
    fn sclerp_endpoints_midpoint_and_rotation_part() {
        let a = mk([0.3, -0.2, 0.5], [1.0, 2.0, 3.0]);
        let b = mk([-1.0, 0.4, 2.0], [-2.0, 0.5, 1.0]);
        assert_eq!(sclerp(&a, &b, 0.0), a);
        assert_eq!(sclerp(&a, &b, 1.0), b);
        let m = sclerp(&a, &b, 0.5);
        // The midpoint m satisfies m = a (a^-1 b)^(1/2), so (a^-1 m)^2 = a^-1 b.
        let r = compose(&inv(&a), &m);
        assert!(same_tf(&compose(&r, &r), &compose(&inv(&a), &b), 1e-13));
        let q = interpolation::slerp(&a.rotation, &b.rotation, 0.3, true);
        assert!(quaternion::dot(&sclerp(&a, &b, 0.3).rotation, &q).abs() > 1.0 - 1e-15);
        let d = decoupled_lerp(&a, &b, 0.25);
        assert!(close(&d.translation, &[0.25, 1.625, 2.5], 1e-15));
    }

    #[test]
    fn batch_broadcasting_and_parallel_path() {
        let n = crate::batch::PAR_THRESHOLD + 11;
        let tfs: Vec<f64> = (0..n)
            .flat_map(|i| {
                mk([0.001 * i as f64, 0.2, -0.1], [0.001 * i as f64, 1.0, 2.0]).to_array()
            })
            .collect();
        let one = mk([0.5, 0.1, 0.0], [0.0, 1.0, 0.0]).to_array();
        let mut out = vec![0.0; 7 * n];
        compose_batch(&one, &tfs, &mut out).unwrap();
        let k = n - 3;
        let want = compose(&tf(&one), &tf(tfs[7 * k..7 * k + 7].try_into().unwrap()));
        assert!(close(&out[7 * k..7 * k + 7], &want.to_array(), 0.0));
        let mut inv = vec![0.0; 7 * n];
        inv_batch(&tfs, &mut inv).unwrap();
        let mut id = vec![0.0; 7 * n];
        compose_batch(&tfs, &inv, &mut id).unwrap();
        for c in id.chunks_exact(7).step_by(101) {
            assert!(close(c, &Transform::IDENTITY.to_array(), 1e-11), "{c:?}");
        }
        let mut m = vec![0.0; 16 * n];
        to_matrix_batch(&tfs, &mut m).unwrap();
        let mut back = vec![0.0; 7 * n];
        from_matrix_batch(&m, &mut back, 1e-12).unwrap();
        for (x, y) in back.chunks_exact(7).zip(tfs.chunks_exact(7)).step_by(97) {
            assert!(same_tf(&tf(x.try_into().unwrap()), &tf(y.try_into().unwrap()), 1e-12));
        }
        let mut dq = vec![0.0; 8 * n];
        to_dual_quat_batch(&tfs, &mut dq, true).unwrap();
        from_dual_quat_batch(&dq, &mut back, true).unwrap();
        for (x, y) in back.chunks_exact(7).zip(tfs.chunks_exact(7)) {
            // the same transform; the quaternion is scipy's member of the pair
            assert!(same_tf(&tf(x.try_into().unwrap()), &tf(y.try_into().unwrap()), 1e-12));
        }
        let mut e = vec![0.0; 6 * n];
        to_exp_coords_batch(&tfs, &mut e).unwrap();
        from_exp_coords_batch(&e, &mut back).unwrap();
        for (x, y) in back.chunks_exact(7).zip(tfs.chunks_exact(7)) {
            assert!(
                same_tf(&tf(x.try_into().unwrap()), &tf(y.try_into().unwrap()), 1e-13),
                "{x:?} {y:?}"
            );
        }
        let mut s = vec![0.0; 7 * n];
        sclerp_batch(&tfs, &one, &[0.0], &mut s).unwrap();
        assert_eq!(s, tfs);
        assert!(sclerp_batch(&tfs, &tfs[..14], &[0.5], &mut s).is_err());
    }

    #[test]
    fn apply_matrix_matches_apply_and_uses_the_block_as_given() {
        let a = mk([0.3, -0.2, 0.5], [1.0, 2.0, 3.0]);
        let m = to_matrix(&a);
        let x = [0.7, -1.1, 2.3];
        assert!(close(&apply_matrix(&m, &x, false), &apply(&a, &x), 1e-15));
        assert!(close(&apply_matrix(&m, &x, true), &apply_inverse(&a, &x), 1e-15));
        // a scaled block is applied as it is: diag(2, 3, 4), t = (1, 0, 0)
        let mut s = [[0.0; 4]; 4];
        (s[0][0], s[1][1], s[2][2], s[0][3], s[3][3]) = (2.0, 3.0, 4.0, 1.0, 1.0);
        assert_eq!(apply_matrix(&s, &[1.0, 1.0, 1.0], false), [3.0, 3.0, 4.0]);
        assert_eq!(apply_matrix(&s, &[3.0, 1.0, 1.0], true), [4.0, 3.0, 4.0]);
        let mut out = vec![0.0; 6];
        apply_matrix_batch(m.as_flattened(), &[x, x].concat(), &mut out, false).unwrap();
        assert_eq!(&out[3..], &apply_matrix(&m, &x, false));
    }

    #[test]
    fn matrix_sign_quat_hand_cases() {
        let c = std::f64::consts::FRAC_1_SQRT_2;
        // largest magnitude positive; identity keeps w > 0
        assert_eq!(matrix_sign_quat(&[0.0, 0.0, 0.0, -1.0]), [-0.0, -0.0, -0.0, 1.0]);
        assert_eq!(matrix_sign_quat(&[0.1, -0.9, 0.2, 0.3]), [-0.1, 0.9, -0.2, -0.3]);
        // exact ties go to x before y before z before w (numpy's argmax order)
        assert_eq!(matrix_sign_quat(&[-c, 0.0, 0.0, c]), [c, -0.0, -0.0, -c]);
        assert_eq!(matrix_sign_quat(&[0.0, -c, c, 0.0]), [-0.0, c, -c, -0.0]);
        assert_eq!(matrix_sign_quat(&[-0.5, 0.5, 0.5, 0.5]), [0.5, -0.5, -0.5, -0.5]);
        // the dual quaternion uses it: -q gives the same dual quaternion as q
        let a = mk([0.3, -0.2, 0.5], [1.0, 2.0, 3.0]);
        let b = Transform {
            rotation: quaternion::scale(&a.rotation, -1.0),
            translation: a.translation,
        };
        assert_eq!(to_dual_quat(&a), to_dual_quat(&b));
    }

    #[test]
    fn exp_coords_huge_translation_stays_finite() {
        let m = f64::MAX;
        // angle 1 about x, v = (M, 0, M): t = v + (1 - cos 1) n x v + (1 - sin 1) n x (n x v)
        let t = from_exp_coords(&[1.0, 0.0, 0.0, m, 0.0, m]).translation;
        let want = [m, -(1.0 - 1f64.cos()) * m, 1f64.sin() * m];
        for k in 0..3 {
            assert!((t[k] - want[k]).abs() <= 1e-15 * m, "{t:?}");
        }
        // the logarithm of a huge translation inverts it
        let a = mk([0.2, -0.3, 0.1], [m / 2.0, -m / 2.0, m / 3.0]);
        let back = from_exp_coords(&to_exp_coords(&a));
        for k in 0..3 {
            assert!((back.translation[k] - a.translation[k]).abs() <= 1e-14 * m);
        }
        // subnormal rotation vectors: the axis is found by division
        let t = from_exp_coords(&[5e-324, 0.0, 0.0, 1.0, 2.0, 3.0]).translation;
        assert_eq!(t, [1.0, 2.0, 3.0]);
    }

    proptest! {
        #[test]
        fn prop_inverse_is_identity(a in arb_tf()) {
            let i = compose(&a, &inv(&a));
            prop_assert!(same_tf(&i, &Transform::IDENTITY, 1e-13));
            let j = compose(&inv(&a), &a);
            prop_assert!(same_tf(&j, &Transform::IDENTITY, 1e-13));
        }

        #[test]
        fn prop_associative_and_nested_apply(a in arb_tf(), b in arb_tf(), c in arb_tf(),
                                             x in prop::array::uniform3(-5.0..5.0f64)) {
            let l = compose(&compose(&a, &b), &c);
            let r = compose(&a, &compose(&b, &c));
            prop_assert!(same_tf(&l, &r, 1e-12));
            let y1 = apply(&compose(&a, &b), &x);
            let y2 = apply(&a, &apply(&b, &x));
            prop_assert!(close(&y1, &y2, 1e-12));
            prop_assert!(close(&apply_inverse(&a, &apply(&a, &x)), &x, 1e-12));
            let m = mat4_mul(&to_matrix(&a), &to_matrix(&b));
            prop_assert!(close(m.as_flattened(), to_matrix(&compose(&a, &b)).as_flattened(), 1e-12));
        }

        #[test]
        fn prop_exp_log_and_dual_roundtrip(a in arb_tf()) {
            if rotation::magnitude(&a.rotation) < 3.1 {
                let back = from_exp_coords(&to_exp_coords(&a));
                prop_assert!(same_tf(&back, &a, 1e-12));
            }
            prop_assert!(same_tf(&from_dual_quat(&to_dual_quat(&a)), &a, 1e-13));
        }
    }

    #[test]
    fn chain_is_the_product_of_matrices_along_the_tree() {
        let parents = [-1, 0, 1, 0, -1, 4];
        let (runs, j) = (3, parents.len());
        let local: Vec<Transform> = (0..runs * j)
            .map(|i| {
                let x = i as f64;
                mk([0.3 * x.sin(), -0.7 + 0.1 * x, 0.5 * x.cos()], [x, 1.0 - x, 0.5 * x * x])
            })
            .collect();
        let flat: Vec<f64> = local.iter().flat_map(|t| t.to_array()).collect();
        let mut out = vec![0.0; flat.len()];
        chain_batch(&parents, &flat, &mut out).unwrap();
        for r in 0..runs {
            let mut want: Vec<Mat4> = Vec::new();
            for (i, &p) in parents.iter().enumerate() {
                let m = to_matrix(&local[r * j + i]);
                want.push(if p < 0 { m } else { mat4_mul(&want[p as usize], &m) });
            }
            for (i, w) in want.iter().enumerate() {
                let got = tf(arr(&out[7 * (r * j + i)..7 * (r * j + i) + 7]));
                assert!(close(to_matrix(&got).as_flattened(), w.as_flattened(), 1e-12), "{r} {i}");
            }
        }
    }

    #[test]
    fn chain_rejects_bad_parents_and_lengths() {
        let one = Transform::IDENTITY.to_array();
        let mut out = [0.0; 14];
        assert!(matches!(
            chain_batch(&[-1, 1], &[one, one].concat(), &mut out),
            Err(Error::InvalidArgument(_))
        ));
        assert!(matches!(
            chain_batch(&[-1, 0], &one, &mut out[..7]),
            Err(Error::Length { what: "local", .. })
        ));
        assert!(matches!(
            chain_batch(&[-1, 0], &[one, one].concat(), &mut out[..7]),
            Err(Error::OutputLength { .. })
        ));
        assert!(chain_batch(&[], &[], &mut []).is_ok());
        assert!(matches!(chain_batch(&[], &one, &mut out[..7]), Err(Error::Length { .. })));
    }

    #[test]
    fn mean_of_transforms_by_hand() {
        // translations (0, 0, 0), (2, 0, 0), (4, 0, 3) with weights 1, 1, 2: (2.5, 0, 1.5).
        // Rotations by a_i about z: the chordal mean maximises sum w_i cos(a_i - b), so it
        // is the rotation about z by b = atan2(sum w_i sin a_i, sum w_i cos a_i).
        let (angles, w) = ([-0.4, 0.2, 0.1], [1.0, 1.0, 2.0]);
        let ts = [[0.0; 3], [2.0, 0.0, 0.0], [4.0, 0.0, 3.0]];
        let flat: Vec<f64> =
            (0..3).flat_map(|i| mk([0.0, 0.0, angles[i]], ts[i]).to_array()).collect();
        let about_z = |w: [f64; 3]| {
            let s: f64 = (0..3).map(|i| w[i] * angles[i].sin()).sum();
            let c: f64 = (0..3).map(|i| w[i] * angles[i].cos()).sum();
            mk([0.0, 0.0, s.atan2(c)], [0.0; 3]).rotation
        };
        let m = mean(&flat, Some(&w)).unwrap();
        assert!(close(&m.translation, &[2.5, 0.0, 1.5], 1e-15));
        assert!(quaternion::dot(&m.rotation, &about_z(w)).abs() > 1.0 - 1e-15);
        let u = mean(&flat, None).unwrap();
        assert!(close(&u.translation, &[2.0, 0.0, 1.0], 1e-15));
        assert!(quaternion::dot(&u.rotation, &about_z([1.0; 3])).abs() > 1.0 - 1e-15);
        // zero weights give a NaN translation; no transforms is an error
        assert!(mean(&flat, Some(&[0.0; 3])).unwrap().translation.iter().all(|x| x.is_nan()));
        let empty =
            Err(Error::InvalidArgument("Mean of an empty transform set is undefined.".into()));
        assert_eq!(mean(&[], None), empty);
        assert_eq!(mean_batch(&[], None, 0, &mut []), empty.map(|_: Transform| ()));
        assert!(matches!(mean(&flat, Some(&[1.0])), Err(Error::Shape { what: "weights", .. })));
    }

    #[test]
    fn mean_batch_is_the_mean_of_each_group() {
        let tfs: Vec<Transform> =
            (0..6).map(|i| mk([0.1 * i as f64, 0.0, 0.2], [i as f64, 0.0, -(i as f64)])).collect();
        let flat: Vec<f64> = tfs.iter().flat_map(|t| t.to_array()).collect();
        let w = [1.0, 2.0, 3.0, 1.0, 0.5, 0.25];
        let mut out = [0.0; 14];
        mean_batch(&flat, Some(&w), 3, &mut out).unwrap();
        for g in 0..2 {
            let want = mean(&flat[21 * g..21 * (g + 1)], Some(&w[3 * g..3 * g + 3])).unwrap();
            assert_eq!(tf(arr(&out[7 * g..7 * g + 7])), want);
        }
        // group 0 by hand: (0 + 2 + 6) / 6 along x
        assert!((out[4] - 8.0 / 6.0).abs() < 1e-15);
    }
}
