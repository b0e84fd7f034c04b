//! 3x3 matrices as row-major `[[f64; 3]; 3]` (the layout of a C-ordered numpy
//! `(3, 3)` array); vectors are columns, so `M v` is `mul_vec(M, v)`.

use crate::eigen;
use crate::error::{Error, Result};
use crate::quaternion;
use crate::{Mat3, Quat, Vec3};

/// The identity matrix.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// `A B`.
#[must_use]
#[inline]
pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

/// `M v`.
#[must_use]
#[inline(always)]
pub fn mul_vec(m: &Mat3, v: &Vec3) -> Vec3 {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// `M^T`.
#[must_use]
#[inline]
pub fn transpose(m: &Mat3) -> Mat3 {
    [[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]]
}

/// `det M` by cofactor expansion along the first row.
#[must_use]
#[inline]
pub fn determinant(m: &Mat3) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// The largest `|m_ij|`, or `None` when an entry is NaN or infinite. One branch-free
/// pass (`x * 0` is NaN exactly for non-finite `x`).
#[must_use]
#[inline(always)]
pub fn max_abs_finite(m: &Mat3) -> Option<f64> {
    let (mut big, mut poison) = (0.0f64, 0.0f64);
    for x in m.iter().flatten() {
        let a = x.abs();
        big = if a > big { a } else { big };
        poison += x * 0.0;
    }
    (poison == 0.0).then_some(big)
}

/// `2^k M` for the power of two that brings `big`, the largest `|m_ij|`
/// ([`max_abs_finite`]), into `[1, 2)` when it lies outside `[2^-100, 2^100]`, else `M`
/// itself (bit for bit). Exact (a power-of-two scaling), and positive, so it changes
/// neither the rotation nearest to `M` nor the sign of `det M`, while `det` and
/// `M^T M` of the result can no longer overflow or underflow. The zero matrix is
/// returned as it is.
#[must_use]
#[inline(always)]
pub fn rescaled(m: &Mat3, big: f64) -> Mat3 {
    const LO: f64 = 7.888609052210118e-31; // 2^-100
    const HI: f64 = 1.2676506002282294e30; // 2^100
    if (LO..=HI).contains(&big) || big == 0.0 {
        return *m;
    }
    // 2^-e in two exact steps: 2^-e itself is not representable for e near -1074.
    let e = big.log2().floor() as i32;
    let (f1, f2) = (2f64.powi(-(e / 2)), 2f64.powi(-(e - e / 2)));
    m.map(|row| row.map(|x| x * f1 * f2))
}

/// `M^-1` by the adjugate, with `M M^-1 = I`. A singular matrix (det exactly 0)
/// is an error; for rotations use [`transpose`], which is exact.
#[allow(
    clippy::needless_range_loop,
    reason = "entry (i, j) reads the cofactor rows and columns by index"
)]
pub fn inverse(m: &Mat3) -> Result<Mat3> {
    let d = determinant(m);
    if d == 0.0 {
        return Err(Error::Singular { what: "matrix" });
    }
    let inv_d = 1.0 / d;
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let (i1, i2) = ((j + 1) % 3, (j + 2) % 3);
            let (j1, j2) = ((i + 1) % 3, (i + 2) % 3);
            r[i][j] = (m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1]) * inv_d;
        }
    }
    Ok(r)
}

/// True when `M^T M = I` entry-wise within `tol` and `det M > 0`: a proper rotation.
#[must_use]
#[allow(
    clippy::needless_range_loop,
    clippy::neg_cmp_op_on_partial_ord,
    reason = "entry-wise against the identity; `!(d <= tol)` also rejects NaN"
)]
pub fn is_rotation(m: &Mat3, tol: f64) -> bool {
    let g = mul(&transpose(m), m);
    for i in 0..3 {
        for j in 0..3 {
            let e = if i == j { 1.0 } else { 0.0 };
            if !((g[i][j] - e).abs() <= tol) {
                return false;
            }
        }
    }
    determinant(m) > 0.0
}

/// True when the Gram matrix `M M^T` is the identity to `|g - e| <= 1e-12 + 1e-5 |e|`
/// entry-wise (numpy's `isclose` with `atol = 1e-12`): such a matrix is converted
/// directly, any other one is first projected onto the nearest rotation.
#[must_use]
#[allow(
    clippy::needless_range_loop,
    clippy::neg_cmp_op_on_partial_ord,
    reason = "entry-wise against the identity; `!(d <= tol)` also rejects NaN"
)]
pub fn is_orthogonal(m: &Mat3) -> bool {
    let g = mul(m, &transpose(m));
    for i in 0..3 {
        for j in 0..3 {
            let e = if i == j { 1.0 } else { 0.0 };
            if !((g[i][j] - e).abs() <= 1e-12 + 1e-5 * e) {
                return false;
            }
        }
    }
    true
}

/// The rotation closest to `M` in the Frobenius norm, as a unit quaternion
/// (`argmax_R tr(R^T M)`, the orthogonal Procrustes solution `U V^T`), computed
/// by Horn's method: the eigenvector of the largest eigenvalue of the symmetric 4x4
/// matrix built from `M`. For `det M > 0` this equals the polar factor of `M`.
#[must_use]
pub fn nearest_rotation(m: &Mat3) -> Quat {
    // Horn's K for maximizing tr(R^T M): with S = M (R acts on the right side).
    let (sxx, sxy, sxz) = (m[0][0], m[0][1], m[0][2]);
    let (syx, syy, syz) = (m[1][0], m[1][1], m[1][2]);
    let (szx, szy, szz) = (m[2][0], m[2][1], m[2][2]);
    // Components ordered (x, y, z, w).
    let k = [
        [sxx - syy - szz, sxy + syx, sxz + szx, szy - syz],
        [sxy + syx, syy - sxx - szz, syz + szy, sxz - szx],
        [sxz + szx, syz + szy, szz - sxx - syy, syx - sxy],
        [szy - syz, sxz - szx, syx - sxy, sxx + syy + szz],
    ];
    let (_, v) = eigen::largest_symmetric(&k);
    quaternion::normalize(&v).unwrap_or([f64::NAN; 4])
}

/// The elementary rotation about x by `angle` (right-handed, active).
#[must_use]
pub fn rot_x(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

/// The elementary rotation about y by `angle` (right-handed, active).
#[must_use]
pub fn rot_y(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// The elementary rotation about z by `angle` (right-handed, active).
#[must_use]
pub fn rot_z(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_times_matrix_is_identity() {
        let m = [[2.0, 1.0, 0.5], [-1.0, 3.0, 0.2], [0.3, 0.1, 4.0]];
        let p = mul(&m, &inverse(&m).unwrap());
        for i in 0..3 {
            for j in 0..3 {
                assert!((p[i][j] - IDENTITY[i][j]).abs() < 1e-15);
            }
        }
        assert!(inverse(&[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]]).is_err());
    }

    #[test]
    fn nearest_rotation_of_scaled_rotation() {
        let r = mul(&rot_z(0.7), &rot_x(-1.2));
        let mut m = r;
        for row in m.iter_mut() {
            for x in row.iter_mut() {
                *x *= 3.5;
            }
        }
        let q = nearest_rotation(&m);
        let back = quaternion::to_matrix(&q);
        for i in 0..3 {
            for j in 0..3 {
                assert!((back[i][j] - r[i][j]).abs() < 1e-14);
            }
        }
        assert!(is_rotation(&back, 1e-12));
        assert!(!is_rotation(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]], 1e-9));
    }
}
