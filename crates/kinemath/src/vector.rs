//! 3-vectors as `[f64; 3]`: dot, cross, norm, the skew matrix and its inverse,
//! and the minimal rotation between two directions, with the batch kernels of
//! `kinemath.vec` (`skew_batch`, `vee_batch`, `rotation_between_batch`).

use crate::batch::{check_len, map};
use crate::error::{Error, Result};
use crate::fastmath;
use crate::{Mat3, Quat, Vec3};

/// `a . b`.
#[must_use]
#[inline(always)]
pub fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a x b`; satisfies `skew(a) * b == cross(a, b)` and `dot(a, cross(a, b)) == 0`.
#[must_use]
#[inline(always)]
pub fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Euclidean norm `|a|`, scale-invariant ([`fastmath::norm`]): the square root of
/// the sum of squares for components in `[2^-500, 2^500]`, and for larger or smaller
/// ones the same after an exact power-of-two rescaling, so it neither overflows nor
/// underflows for any finite input (within 1 ulp of `hypot`).
#[must_use]
#[inline(always)]
pub fn norm(a: &Vec3) -> f64 {
    fastmath::norm(a)
}

/// `s * a`.
#[must_use]
#[inline(always)]
pub fn scale(a: &Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `a + b`.
#[must_use]
#[inline(always)]
pub fn add(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a - b`.
#[must_use]
#[inline(always)]
pub fn sub(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a / |a|`, scale-invariant: `a` is first scaled by an exact power of two
/// ([`fastmath::rescale`]), so subnormal and huge vectors give the same direction as
/// `2^k a`. The zero vector has no direction and is an error; NaN propagates.
pub fn normalize(a: &Vec3) -> Result<Vec3> {
    let (u, zero) = normalize_flagged(a);
    if zero {
        return Err(Error::ZeroNorm { what: "vector", index: 0 });
    }
    Ok(u)
}

/// [`normalize`] without the error ([`fastmath::normalize_flagged`]), branch-free:
/// `(a / |a|, a == 0)` (NaN for zero).
#[must_use]
#[inline(always)]
pub fn normalize_flagged(a: &Vec3) -> (Vec3, bool) {
    fastmath::normalize_flagged(a)
}

/// The skew-symmetric matrix `[a]x` with `[a]x b = a x b` and `[a]x^T = -[a]x`.
#[must_use]
pub fn skew(a: &Vec3) -> Mat3 {
    [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
}

/// The inverse of [`skew`]: `vee(skew(a)) == a`. For a matrix that is not exactly
/// skew-symmetric this returns the vector of its skew-symmetric part `(M - M^T) / 2`.
#[must_use]
pub fn vee(m: &Mat3) -> Vec3 {
    [0.5 * (m[2][1] - m[1][2]), 0.5 * (m[0][2] - m[2][0]), 0.5 * (m[1][0] - m[0][1])]
}

/// A unit vector perpendicular to `a` (which must be non-zero): `a` crossed with the
/// basis axis along which `a` is smallest, so the result is never ill-conditioned.
#[must_use]
pub fn perpendicular(a: &Vec3) -> Vec3 {
    let (ax, ay, az) = (a[0].abs(), a[1].abs(), a[2].abs());
    let e = if ax <= ay && ax <= az {
        [1.0, 0.0, 0.0]
    } else if ay <= az {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    normalize_flagged(&cross(a, &e)).0
}

/// The minimal rotation (as a unit quaternion, xyzw) taking direction `a` to direction `b`:
/// `rotate(q, a/|a|) == b/|b|` with the rotation axis along `a x b`.
///
/// Backward stable at every angle: the part of `b` perpendicular to `a`,
/// `d = b - (a.b) a`, gives the axis `a x d/|d|` (a cross product of orthogonal
/// vectors, so exactly perpendicular to `a` to rounding) and the angle
/// `atan2(|d|, a.b)`. Even for nearly antiparallel input the result maps `a` onto `b`
/// to a few ulps, although the axis itself is then ill-conditioned. Exactly
/// antiparallel input gives a rotation by pi about an axis perpendicular to `a`;
/// zero vectors are an error; NaN propagates.
///
/// # Examples
///
/// ```
/// use kinemath::{quaternion, vector};
/// let q = vector::rotation_between(&[1.0, 0.0, 0.0], &[0.0, 0.0, 2.0]).unwrap();
/// let r = quaternion::rotate(&q, &[1.0, 0.0, 0.0]);
/// assert!((r[0].abs() + r[1].abs() + (r[2] - 1.0).abs()) < 1e-15);
/// // antiparallel: a half turn about an axis perpendicular to `a`
/// let h = vector::rotation_between(&[0.0, 1.0, 0.0], &[0.0, -1.0, 0.0]).unwrap();
/// assert_eq!(h[3], 0.0);
/// ```
pub fn rotation_between(a: &Vec3, b: &Vec3) -> Result<Quat> {
    let ua = normalize(a).map_err(|_| Error::ZeroNorm { what: "vector `a`", index: 0 })?;
    let ub = normalize(b).map_err(|_| Error::ZeroNorm { what: "vector `b`", index: 0 })?;
    let c = dot(&ua, &ub);
    let d = sub(&ub, &scale(&ua, c));
    let s = norm(&d);
    if s.is_nan() || c.is_nan() {
        return Ok([f64::NAN; 4]);
    }
    // `d` of rounding size may point anywhere, so the axis is normalised explicitly.
    let (n, zero) = normalize_flagged(&cross(&ua, &d));
    if zero {
        if c > 0.0 {
            return Ok([0.0, 0.0, 0.0, 1.0]);
        }
        let p = perpendicular(&ua);
        return Ok([p[0], p[1], p[2], 0.0]);
    }
    let (sh, ch) = (0.5 * s.atan2(c)).sin_cos();
    Ok([n[0] * sh, n[1] * sh, n[2] * sh, ch])
}

// --------------------------------------------- batch kernels of `kinemath.vec`

/// The skew matrices [`skew`] of `n` vectors (9 numbers each, row-major).
pub fn skew_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<3, 9, _>(
        input,
        out,
        #[inline(always)]
        |a| {
            let m = skew(a);
            [m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]]
        },
    )
}

/// The vectors [`vee`] of `n` row-major 3x3 matrices.
pub fn vee_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<9, 3, _>(
        input,
        out,
        #[inline(always)]
        |m| vee(&[[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]),
    )
}

/// `out[i] = rotation_between(a[i], b[i])` as `[x, y, z, w]` quaternions, with
/// broadcasting (either operand may hold one vector). The first zero vector is an
/// error at its (broadcast) index, naming `a` or `b`.
pub fn rotation_between_batch(a: &[f64], b: &[f64], out: &mut [f64]) -> Result<()> {
    let na = check_len("a", a.len(), 3)?;
    let nb = check_len("b", b.len(), 3)?;
    if !(na == nb || na == 1 || nb == 1) {
        return Err(Error::Broadcast { counts: vec![na, nb] });
    }
    // 0 when either operand is empty
    let n = if na == 1 { nb } else { na };
    if out.len() != 4 * n {
        return Err(Error::OutputLength { expected: 4 * n, got: out.len() });
    }
    for (i, o) in out.chunks_exact_mut(4).enumerate() {
        let (ia, ib) = (if na == 1 { 0 } else { i }, if nb == 1 { 0 } else { i });
        let va = [a[3 * ia], a[3 * ia + 1], a[3 * ia + 2]];
        let vb = [b[3 * ib], b[3 * ib + 1], b[3 * ib + 2]];
        o.copy_from_slice(&rotation_between(&va, &vb).map_err(|e| e.at(i))?);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::support::{close, same_rotation};

    #[test]
    fn skew_matches_cross_and_vee_inverts() {
        let a = [0.3, -1.2, 2.5];
        let b = [-0.7, 0.4, 1.1];
        let s = skew(&a);
        let sb = crate::matrix::mul_vec(&s, &b);
        assert!(close(&sb, &cross(&a, &b), 1e-15));
        assert_eq!(vee(&s), a);
        let mut m = [0.0; 9];
        skew_batch(&a, &mut m).unwrap();
        assert_eq!(m, [0.0, -2.5, -1.2, 2.5, 0.0, -0.3, 1.2, 0.3, 0.0]);
        let mut back = [0.0; 3];
        vee_batch(&m, &mut back).unwrap();
        assert_eq!(back, a);
    }

    #[test]
    fn rotation_between_batch_broadcasts_and_reports_index() {
        let a = [1.0, 0.0, 0.0];
        let b = [0.0, 1.0, 0.0, 0.0, 0.0, 3.0];
        let mut out = [0.0; 8];
        rotation_between_batch(&a, &b, &mut out).unwrap();
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!(same_rotation(&[out[0], out[1], out[2], out[3]], &[0.0, 0.0, s, s], 1e-15));
        assert!(same_rotation(&[out[4], out[5], out[6], out[7]], &[0.0, -s, 0.0, s], 1e-15));
        let z = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let e = rotation_between_batch(&a, &z, &mut out).unwrap_err();
        assert_eq!(e.to_string(), "Found zero-norm vector `b` at index 1.");
    }

    #[test]
    fn normalize_zero_is_error() {
        assert!(normalize(&[0.0, 0.0, 0.0]).is_err());
    }

    #[test]
    fn rotation_between_antiparallel() {
        for a in [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.3, -0.2, 0.9]] {
            let b = scale(&a, -3.0);
            let q = rotation_between(&a, &b).unwrap();
            let r = crate::quaternion::rotate(&q, &normalize(&a).unwrap());
            let ub = normalize(&b).unwrap();
            assert!(close(&r, &ub, 1e-15), "{r:?} vs {ub:?}");
        }
    }

    #[test]
    fn rotation_between_nearly_antiparallel_is_backward_stable() {
        let a = [1.0, 1e-9, 0.0];
        let b = [-1.0, 0.0, 0.0];
        let q = rotation_between(&a, &b).unwrap();
        let r = crate::quaternion::rotate(&q, &normalize(&a).unwrap());
        assert!(close(&r, &b, 1e-15), "{r:?}");
    }

    #[test]
    fn rotation_between_parallel_is_identity() {
        let q = rotation_between(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]).unwrap();
        assert_eq!(q, [0.0, 0.0, 0.0, 1.0]);
    }
}
