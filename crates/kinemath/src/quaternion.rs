//! Quaternions as a full algebra, stored `[x, y, z, w]` (scalar last).
//!
//! General (non-unit) quaternions are supported by the algebraic functions
//! (`add`, `mul`, `exp`, `log`, `pow`, ...). Functions that interpret a quaternion as
//! a rotation (`rotate`, `to_matrix`) assume a unit quaternion; `q` and `-q` are the
//! same rotation (the double cover) and [`canonical`] picks one of the pair.
//!
//! Each operation of `kinemath.quat` has its batch kernel here beside it
//! (`mul_batch`, `conj_batch`, ...): flat buffers of `[x, y, z, w]` quaternions, run
//! by the maps of [`crate::batch`]; binary kernels broadcast an operand of one
//! element against `n`.

use crate::batch::{check_len, inline_map, map2};
use crate::error::{Error, Result};
use crate::fastmath;
use crate::vector;
use crate::{Mat3, Quat, Vec3};

/// The identity rotation `[0, 0, 0, 1]`.
pub const IDENTITY: Quat = [0.0, 0.0, 0.0, 1.0];

#[inline(always)]
fn vec_part(q: &Quat) -> Vec3 {
    [q[0], q[1], q[2]]
}

/// `p + q`.
#[must_use]
#[inline(always)]
pub fn add(p: &Quat, q: &Quat) -> Quat {
    [p[0] + q[0], p[1] + q[1], p[2] + q[2], p[3] + q[3]]
}

/// `p - q`.
#[must_use]
#[inline(always)]
pub fn sub(p: &Quat, q: &Quat) -> Quat {
    [p[0] - q[0], p[1] - q[1], p[2] - q[2], p[3] - q[3]]
}

/// `s * q`.
#[must_use]
#[inline(always)]
pub fn scale(q: &Quat, s: f64) -> Quat {
    [q[0] * s, q[1] * s, q[2] * s, q[3] * s]
}

/// The Hamilton product `p q`: `(pw qw - pv.qv, pw qv + qw pv + pv x qv)`.
/// As rotations, `p q` applies `q` first, then `p`. Associative, not commutative.
///
/// # Examples
///
/// ```
/// use kinemath::quaternion::mul;
/// let (i, j) = ([1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]);
/// assert_eq!(mul(&i, &j), [0.0, 0.0, 1.0, 0.0]); // i j = k
/// assert_eq!(mul(&j, &i), [0.0, 0.0, -1.0, 0.0]); // j i = -k
/// ```
#[must_use]
#[inline(always)]
pub fn mul(p: &Quat, q: &Quat) -> Quat {
    let (px, py, pz, pw) = (p[0], p[1], p[2], p[3]);
    let (qx, qy, qz, qw) = (q[0], q[1], q[2], q[3]);
    [
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
        pw * qw - px * qx - py * qy - pz * qz,
    ]
}

/// `p q / |p q|`: the composition of two rotations, renormalised so that long
/// chains of products do not drift from unit norm (each call restores `|r| = 1` to
/// about 1 ulp, whatever the inputs' drift). `p = q = 0` gives NaN.
#[inline(always)]
#[must_use]
pub fn mul_normalized(p: &Quat, q: &Quat) -> Quat {
    let r = mul(p, q);
    scale(&r, 1.0 / norm_squared(&r).sqrt())
}

/// The conjugate `q* = (-v, w)`; satisfies `q q* = |q|^2`.
#[must_use]
#[inline(always)]
pub fn conj(q: &Quat) -> Quat {
    [-q[0], -q[1], -q[2], q[3]]
}

/// The 4-vector dot product `p . q`; `|p . q|` is the cosine of half the angle between
/// two unit rotations.
#[must_use]
#[inline(always)]
pub fn dot(p: &Quat, q: &Quat) -> f64 {
    p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3]
}

/// `|q|^2`.
#[must_use]
#[inline(always)]
pub fn norm_squared(q: &Quat) -> f64 {
    dot(q, q)
}

/// `|q|`, scale-invariant ([`fastmath::norm`]): neither overflows nor underflows
/// for any finite `q` (within 1 ulp of the correctly rounded norm).
#[must_use]
#[inline(always)]
pub fn norm(q: &Quat) -> f64 {
    fastmath::norm(q)
}

/// `q / |q|`, scale-invariant: `q` is first scaled by an exact power of two
/// ([`fastmath::rescale`]), so a subnormal or huge `q` gives the same unit quaternion
/// as `2^k q` (`[5e-324, 0, 0, 0]` is `[1, 0, 0, 0]`). A zero quaternion is an error;
/// NaN propagates.
#[inline]
pub fn normalize(q: &Quat) -> Result<Quat> {
    let (u, zero) = normalize_flagged(q);
    if zero {
        return Err(Error::ZeroNormQuaternion { index: 0 });
    }
    Ok(u)
}

/// [`normalize`] without the error ([`fastmath::normalize_flagged`]), branch-free
/// (vectorizes): `(q / |q|, q == 0)`;
/// the zero quaternion gives NaN.
#[must_use]
#[inline(always)]
pub fn normalize_flagged(q: &Quat) -> (Quat, bool) {
    fastmath::normalize_flagged(q)
}

/// The multiplicative inverse `q^-1 = q* / |q|^2`, with `q q^-1 = q^-1 q = 1`.
/// Zero has no inverse and is an error.
/// Computed as `(q/|q|)* / |q|` (scale-invariant: no squared norm that could
/// underflow or overflow).
pub fn inv(q: &Quat) -> Result<Quat> {
    let u = normalize(q)?;
    let c = conj(&u);
    let n = norm(q);
    Ok([c[0] / n, c[1] / n, c[2] / n, c[3] / n])
}

/// `sin(x) / x`, exact to rounding near 0 by its Taylor series.
#[must_use]
#[inline]
pub(crate) fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        let x2 = x * x;
        1.0 - x2 / 6.0 + x2 * x2 / 120.0
    } else {
        x.sin() / x
    }
}

/// The quaternion exponential `exp(q) = e^w (cos|v|, sin|v| v/|v|)`.
/// For a pure quaternion `(theta/2 * n, 0)` it is the rotation by `theta` about `n`.
/// Exact near `v = 0` (series for `sin|v| / |v|`).
#[must_use]
pub fn exp(q: &Quat) -> Quat {
    let v = vec_part(q);
    let a = vector::norm(&v);
    let ew = q[3].exp();
    let s = ew * sinc(a);
    [v[0] * s, v[1] * s, v[2] * s, ew * a.cos()]
}

/// The principal logarithm `log(q) = (ln|q|, atan2(|v|, w) v/|v|)`, with
/// `exp(log(q)) == q`. For a unit quaternion, `2 log(q)` is the rotation vector of
/// `q` (angle in `[0, 2 pi]`). For negative real `q` (`v = 0`, `w < 0`) the axis is
/// not determined; the x axis is used, giving `(ln|q|, pi, 0, 0)`. `log(0)` is an error.
pub fn log(q: &Quat) -> Result<Quat> {
    let n = norm(q);
    if n == 0.0 {
        return Err(Error::ZeroNormQuaternion { index: 0 });
    }
    let v = vec_part(q);
    let a = vector::norm(&v);
    let angle = a.atan2(q[3]);
    if a == 0.0 {
        if q[3] < 0.0 {
            return Ok([std::f64::consts::PI, 0.0, 0.0, n.ln()]);
        }
        return Ok([0.0, 0.0, 0.0, n.ln()]);
    }
    // atan2 is accurate for every (a, w), and `a` is exact, so angle / a has no
    // cancellation even for tiny angles.
    let s = angle / a;
    Ok([v[0] * s, v[1] * s, v[2] * s, n.ln()])
}

/// `q^t = exp(t log q)` for real `t`; `q^0 = 1`, `q^1 = q`, `q^-1 = inv(q)` (to
/// rounding). For unit `q` this is the rotation about the same axis by `t` times the
/// angle. `pow(0, t)` is an error ([`log`]).
pub fn pow(q: &Quat, t: f64) -> Result<Quat> {
    let l = log(q)?;
    Ok(exp(&scale(&l, t)))
}

/// Rotates `v` by the unit quaternion `q`: the vector part of `q (v, 0) q*`, i.e.
/// `R(q) v`, as the product [`to_matrix`]`(q) v`. The matrix entries are bounded by 1
/// and each output is a three-term dot product, so the error is within about 2 ulp of
/// `|v|` (the form `v + 2w (u x v) + 2 u x (u x v)` has intermediate terms up to
/// `2|v|` that cancel, about twice the error). Scale-invariant: `v` is rescaled by an
/// exact power of two ([`fastmath::rescale`]) when its largest component is outside
/// `[2^-500, 2^500]`, so the sums cannot overflow (`|v|` up to `f64::MAX` is fine) and
/// subnormal components keep their relative precision. Branch-free.
///
/// # Panics
///
/// With the feature `assert-preconditions`, if `|q|^2` is not within `1e-6` of 1
/// (NaN passes). Without it a non-unit `q` rotates by `q / |q|`, as [`to_matrix`].
#[must_use]
#[inline(always)]
pub fn rotate(q: &Quat, v: &Vec3) -> Vec3 {
    precondition_unit(q);
    rotate_by_matrix(&to_matrix(q), v)
}

/// `R(q)^T v`, the inverse rotation of `v` by unit `q`: the transpose of
/// [`to_matrix`]`(q)` applied to `v`. No conjugate is formed; the result is
/// bit-identical to `rotate(conj(q), v)`, whose matrix is exactly that transpose.
/// Same precision and scale invariance as [`rotate`].
///
/// # Panics
///
/// With the feature `assert-preconditions`, if `|q|^2` is not within `1e-6` of 1
/// (NaN passes).
#[must_use]
#[inline(always)]
pub fn rotate_inverse(q: &Quat, v: &Vec3) -> Vec3 {
    precondition_unit(q);
    let m = to_matrix(q);
    let mt =
        [[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]];
    rotate_by_matrix(&mt, v)
}

/// `m v` for a matrix with entries bounded by 1, `v` first rescaled by an exact power
/// of two (and the result scaled back) so that the sums neither overflow nor lose the
/// precision of subnormal components.
#[inline(always)]
fn rotate_by_matrix(m: &Mat3, v: &Vec3) -> Vec3 {
    let (f, g) = fastmath::rescale(fastmath::max_abs(v));
    let v = vector::scale(v, f);
    let r = |i: usize| (m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2]) * g;
    [r(0), r(1), r(2)]
}

/// The unit-quaternion precondition of the functions that read `q` as a rotation
/// (checked only with the feature `assert-preconditions`).
#[inline(always)]
fn precondition_unit(q: &Quat) {
    let _ = q;
    crate::precondition!(
        {
            let d = (norm_squared(q) - 1.0).abs();
            d.is_nan() || d <= 1e-6
        },
        "expected a unit quaternion, got {q:?}"
    );
}

/// The sandwich product `q (v, 0) q*` for a general quaternion: `|q|^2 R(q/|q|) v`.
#[must_use]
pub fn sandwich(q: &Quat, v: &Vec3) -> Vec3 {
    let p = mul(&mul(q, &[v[0], v[1], v[2], 0.0]), &conj(q));
    [p[0], p[1], p[2]]
}

/// One of the pair `{q, -q}` chosen uniquely: `w > 0`, or on ties at zero the first
/// non-zero of `x`, `y`, `z` positive (scipy's rule). Branch-free (vectorizes).
#[must_use]
#[inline(always)]
pub fn canonical(q: &Quat) -> Quat {
    // `a < 0 | (a == 0 & rest)` is "if a != 0 { a < 0 } else { rest }", NaN included.
    let z = q[2] < 0.0;
    let y = (q[1] < 0.0) | ((q[1] == 0.0) & z);
    let x = (q[0] < 0.0) | ((q[0] == 0.0) & y);
    let flip = (q[3] < 0.0) | ((q[3] == 0.0) & x);
    scale(q, if flip { -1.0 } else { 1.0 })
}

/// The rotation matrix of `q / |q|`; satisfies `to_matrix(q) v == rotate(q, v)` and
/// `to_matrix(q) == to_matrix(-q)`. The entries are the usual quadratic forms
/// (`w^2 + x^2 - y^2 - z^2`, `2 (xy - zw)`, ...) divided by `|q|^2`, which removes the
/// error of a stored unit quaternion whose norm is 1 only to rounding (about 1.6 ulp
/// in the angle metric instead of 2 to 3). For `|q|` far from 1 the squares may
/// overflow or underflow; rotations are stored normalised.
///
/// # Panics
///
/// With the feature `assert-preconditions`, if `|q|^2` is zero (the matrix would be
/// NaN; NaN and infinite components pass and give NaN).
#[must_use]
#[inline(always)]
pub fn to_matrix(q: &Quat) -> Mat3 {
    crate::precondition!(norm_squared(q) != 0.0, "expected a non-zero quaternion");
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    let (x2, y2, z2, w2) = (x * x, y * y, z * z, w * w);
    let s = 1.0 / (x2 + y2 + z2 + w2);
    let d = 2.0 * s;
    let (xy, zw, xz, yw, yz, xw) = (x * y, z * w, x * z, y * w, y * z, x * w);
    [
        [(x2 - y2 - z2 + w2) * s, (xy - zw) * d, (xz + yw) * d],
        [(xy + zw) * d, (-x2 + y2 - z2 + w2) * s, (yz - xw) * d],
        [(xz - yw) * d, (yz + xw) * d, (-x2 - y2 + z2 + w2) * s],
    ]
}

/// The unit quaternion of an orthonormal matrix with det +1 (Shepperd's method):
/// the largest of `trace, m00, m11, m22` selects which component is computed from
/// the diagonal, so no branch divides by a small number. Satisfies
/// `to_matrix(from_matrix(m)) == m` to rounding for every rotation, including
/// angle pi. A non-orthonormal input gives the quaternion of a nearby matrix; use
/// [`crate::matrix::nearest_rotation`] first for the exact nearest rotation.
#[must_use]
#[inline(always)]
pub fn from_matrix(m: &Mat3) -> Quat {
    let tr = m[0][0] + m[1][1] + m[2][2];
    let q = if tr >= m[0][0] && tr >= m[1][1] && tr >= m[2][2] {
        [m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1], 1.0 + tr]
    } else if m[0][0] >= m[1][1] && m[0][0] >= m[2][2] {
        [1.0 - tr + 2.0 * m[0][0], m[1][0] + m[0][1], m[2][0] + m[0][2], m[2][1] - m[1][2]]
    } else if m[1][1] >= m[2][2] {
        [m[1][0] + m[0][1], 1.0 - tr + 2.0 * m[1][1], m[2][1] + m[1][2], m[0][2] - m[2][0]]
    } else {
        [m[2][0] + m[0][2], m[2][1] + m[1][2], 1.0 - tr + 2.0 * m[2][2], m[1][0] - m[0][1]]
    };
    normalize_flagged(&q).0
}

// ------------------------------------------- batch kernels of `kinemath.quat`

/// `out[i] = mul(p[i], q[i])` (broadcasting): the Hamilton products.
pub fn mul_batch(p: &[f64], q: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(map2::<4, 4, 4>(p, q, out, mul))
}

/// `out[i] = dot(p[i], q[i])` (broadcasting), one number each.
pub fn dot_batch(p: &[f64], q: &[f64], out: &mut [f64]) -> Result<()> {
    map2::<4, 4, 1, _>(
        p,
        q,
        out,
        #[inline(always)]
        |a, b| [dot(a, b)],
    )
}

/// The conjugates [`conj`].
pub fn conj_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(map::<4, 4>(input, out, conj))
}

/// The inverses [`inv`]; the first zero quaternion is an error at its index.
pub fn inv_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(try_map::<4, 4>(input, out, inv))
}

/// The norms [`norm`], one number each.
pub fn norm_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(map_scalar::<4>(input, out, norm))
}

/// The unit quaternions [`normalize`]; the first zero quaternion is an error at its
/// index.
pub fn normalize_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(try_map::<4, 4>(input, out, normalize))
}

/// The exponentials [`exp`].
pub fn exp_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(map::<4, 4>(input, out, exp))
}

/// The logarithms [`log`]; the first zero quaternion is an error at its index.
pub fn log_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(try_map::<4, 4>(input, out, log))
}

/// The index of the first zero quaternion (all four components `== 0`) of a flat
/// buffer, as an error.
fn find_zero(q: &[f64]) -> Result<()> {
    match q.chunks_exact(4).position(|c| c.iter().all(|&x| x == 0.0)) {
        Some(i) => Err(Error::ZeroNormQuaternion { index: i }),
        None => Ok(()),
    }
}

/// `out[i] = pow(q[i], t[i])` (broadcasting; `t` holds one number per element). A
/// zero quaternion is an error at its index (found by a scan before the loop, which
/// then has no error path).
pub fn pow_batch(q: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    check_len("q", q.len(), 4)?;
    find_zero(q)?;
    map2::<4, 1, 4, _>(q, t, out, |x, t| pow(x, t[0]).unwrap_or([f64::NAN; 4]))
}

/// `out[i]` = the vector part of `q v q^-1` (broadcasting): `v[i]` rotated by
/// `q[i] / |q[i]|`, computed as the sandwich `q (v, 0) q*` ([`sandwich`]) divided by
/// `|q|^2`, so `q` need not be unit. A zero quaternion is an error at its index.
pub fn rotate_batch(q: &[f64], v: &[f64], out: &mut [f64]) -> Result<()> {
    check_len("q", q.len(), 4)?;
    find_zero(q)?;
    map2::<4, 3, 3, _>(q, v, out, |x, v| {
        let n2 = norm_squared(x);
        let s = sandwich(x, v);
        [s[0] / n2, s[1] / n2, s[2] / n2]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::support::{close, same_rotation};

    #[test]
    fn hamilton_units() {
        let i = [1.0, 0.0, 0.0, 0.0];
        let j = [0.0, 1.0, 0.0, 0.0];
        let k = [0.0, 0.0, 1.0, 0.0];
        assert_eq!(mul(&i, &j), k);
        assert_eq!(mul(&j, &i), scale(&k, -1.0));
        assert_eq!(mul(&i, &i), [0.0, 0.0, 0.0, -1.0]);
        assert_eq!(mul(&mul(&i, &j), &k), [0.0, 0.0, 0.0, -1.0]);
    }

    #[test]
    fn exp_log_roundtrip_general() {
        let q = [0.3, -1.1, 0.7, 2.0];
        let r = exp(&log(&q).unwrap());
        assert!(close(&r, &q, 1e-14));
        let m1 = [0.0, 0.0, 0.0, -2.0];
        assert!(close(&exp(&log(&m1).unwrap()), &m1, 1e-15));
    }

    #[test]
    fn inv_is_inverse() {
        let q = [0.3, -1.1, 0.7, 2.0];
        let r = mul(&q, &inv(&q).unwrap());
        assert!(close(&r, &IDENTITY, 1e-15));
        assert!(inv(&[0.0; 4]).is_err());
    }

    #[test]
    fn matrix_roundtrip_at_pi() {
        // rotation by pi about (1, 1, 0)/sqrt2: w = 0
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let q = [s, s, 0.0, 0.0];
        let back = from_matrix(&to_matrix(&q));
        assert!(same_rotation(&back, &q, 1e-15), "{back:?}");
        let c = canonical(&back);
        assert!(close(&c, &q, 1e-15), "{c:?}");
    }

    #[test]
    fn rotate_and_normalize_any_scale() {
        // rotation by pi about z: x -> -x, exactly, even at f64::MAX
        assert_eq!(rotate(&[0.0, 0.0, 1.0, 0.0], &[f64::MAX, 0.0, 0.0]), [-f64::MAX, 0.0, 0.0]);
        // by pi/2 about z: x -> y, for the smallest subnormal
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let r = rotate(&[0.0, 0.0, s, s], &[5e-324, 0.0, 0.0]);
        assert_eq!(r[1], 5e-324);
        assert_eq!(normalize(&[5e-324, 0.0, 0.0, 0.0]).unwrap(), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(normalize(&[1e300, 1e300, 1e300, 1e300]).unwrap(), [0.5; 4]);
        assert!(close(
            &mul(&[1e-200, 0.0, 0.0, 1e-200], &inv(&[1e-200, 0.0, 0.0, 1e-200]).unwrap()),
            &IDENTITY,
            1e-15
        ));
    }

    #[test]
    fn rotate_inverse_is_rotate_by_conjugate_bitwise() {
        let q = normalize(&[0.1, -0.7, 0.3, 0.6]).unwrap();
        for v in [[1.0, -2.0, 0.5], [5e-324, 0.0, 1e-310], [f64::MAX, 1.0, -1.0]] {
            let a = rotate_inverse(&q, &v);
            let b = rotate(&conj(&q), &v);
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{v:?}");
        }
    }

    #[test]
    fn batch_kernels_report_zero_index() {
        let q = [0.5, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0];
        let mut out = [0.0; 8];
        assert_eq!(inv_batch(&q, &mut out), Err(Error::ZeroNormQuaternion { index: 1 }));
        let mut out3 = [0.0; 6];
        assert_eq!(
            rotate_batch(&q, &[1.0, 0.0, 0.0], &mut out3),
            Err(Error::ZeroNormQuaternion { index: 1 })
        );
        assert_eq!(pow_batch(&q, &[2.0], &mut out), Err(Error::ZeroNormQuaternion { index: 1 }));
        // q = 2 (rotation by pi/2 about z, scaled): rotates by q/|q|
        let mut r = [0.0; 3];
        rotate_batch(&[0.0, 0.0, 2.0, 2.0], &[1.0, 0.0, 0.0], &mut r).unwrap();
        assert!(close(&r, &[0.0, 1.0, 0.0], 1e-15), "{r:?}");
    }

    #[test]
    fn pow_half_is_sqrt() {
        let q = normalize(&[0.1, 0.2, 0.3, 0.9]).unwrap();
        let h = pow(&q, 0.5).unwrap();
        assert!(close(&mul(&h, &h), &q, 1e-15));
        assert!(same_rotation(&mul(&h, &h), &q, 1e-15));
    }
}
