//! Euler angles for all 12 axis sequences, intrinsic (`"XYZ"`, rotating axes) and
//! extrinsic (`"xyz"`, fixed axes), plus Davenport angles about arbitrary axes.
//!
//! Intrinsic `"ABC"` with angles `(a, b, c)` is `R_A(a) R_B(b) R_C(c)`; extrinsic
//! `"abc"` is `R_C(c) R_B(b) R_A(a)`; so `"XYZ"` and `"zyx"` with reversed angles are
//! the same rotation. Angles are recovered from the quaternion directly
//! (Bernardes & Viollet, 2022), with the first and third angle in `[-pi, pi]` and the
//! middle one in `[-pi/2, pi/2]` (Tait-Bryan) or `[0, pi]` (proper Euler).

use crate::error::{Error, Result};
use crate::quaternion;
use crate::rotvec;
use crate::vector;
use crate::{Quat, Vec3};
use std::f64::consts::PI;

/// Angles closer than this (radians) to a gimbal-lock configuration are reported as
/// locked and the third angle is set to zero.
pub const GIMBAL_EPS: f64 = 1e-7;

/// A parsed axis sequence: 1 to 3 axes (0 = x, 1 = y, 2 = z), consecutive axes
/// distinct, all intrinsic (uppercase) or all extrinsic (lowercase).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EulerSeq {
    pub axes: [usize; 3],
    pub len: usize,
    pub intrinsic: bool,
}

impl EulerSeq {
    /// Parses `"XYZ"`, `"zxz"`, `"Y"`, ... Mixed case, letters other than x/y/z, a
    /// repeated adjacent axis or a length outside 1..=3 are errors.
    pub fn parse(seq: &str) -> Result<EulerSeq> {
        let chars: Vec<char> = seq.chars().collect();
        if chars.is_empty() || chars.len() > 3 {
            return Err(Error::InvalidSequence(format!(
                "Expected axis specification to be a non-empty string of up to 3 characters, got {seq}"
            )));
        }
        let upper = chars.iter().all(|c| matches!(c, 'X' | 'Y' | 'Z'));
        let lower = chars.iter().all(|c| matches!(c, 'x' | 'y' | 'z'));
        if !(upper || lower) {
            return Err(Error::InvalidSequence(format!(
                "Expected axes from `seq` to be from ['x', 'y', 'z'] or ['X', 'Y', 'Z'], got {seq}"
            )));
        }
        if chars.windows(2).any(|w| w[0] == w[1]) {
            return Err(Error::InvalidSequence(format!(
                "Expected consecutive axes to be different, got {seq}"
            )));
        }
        let mut axes = [0usize; 3];
        for (i, c) in chars.iter().enumerate() {
            axes[i] = match c.to_ascii_lowercase() {
                'x' => 0,
                'y' => 1,
                _ => 2,
            };
        }
        Ok(EulerSeq { axes, len: chars.len(), intrinsic: upper })
    }
}

#[inline(always)]
fn elementary(axis: usize, angle: f64) -> Quat {
    let (s, c) = (0.5 * angle).sin_cos();
    let mut q = [0.0, 0.0, 0.0, c];
    q[axis] = s;
    q
}

/// The unit quaternion of Euler angles `angles[..seq.len]` in sequence `seq`.
#[inline(always)]
pub fn to_quat(seq: &EulerSeq, angles: &[f64]) -> Quat {
    let mut q = elementary(seq.axes[0], angles[0]);
    for i in 1..seq.len {
        let e = elementary(seq.axes[i], angles[i]);
        q = if seq.intrinsic { quaternion::mul(&q, &e) } else { quaternion::mul(&e, &q) };
    }
    q
}

/// Shared final step of the quaternion-to-angles method: from the four numbers
/// `a, b, c, d` of the (possibly transformed) quaternion, the three angles and whether
/// the middle angle is at a gimbal lock (then the third angle is zero).
#[inline(always)]
fn angles_from_abcd(extrinsic: bool, symmetric: bool, sign: f64, lamb: f64, a: f64, b: f64, c: f64, d: f64) -> ([f64; 3], bool) {
    let half_sum = b.atan2(a);
    let half_diff = d.atan2(c);
    let mut angles = [0.0; 3];
    // a, b, c, d are bounded by 2 in magnitude, so plain square roots cannot overflow.
    angles[1] = 2.0 * (c * c + d * d).sqrt().atan2((a * a + b * b).sqrt());
    let (first, third) = if extrinsic { (0, 2) } else { (2, 0) };
    let case1 = angles[1].abs() <= GIMBAL_EPS;
    let case2 = (angles[1] - PI).abs() <= GIMBAL_EPS;
    let locked = case1 || case2;
    if locked {
        // All of the rotation about the (coincident) outer axes goes into the first angle.
        angles[0] = if case1 { 2.0 * half_sum } else { 2.0 * half_diff * if extrinsic { -1.0 } else { 1.0 } };
        angles[2] = 0.0;
    } else {
        angles[first] = half_sum - half_diff;
        angles[third] = half_sum + half_diff;
    }
    if !symmetric {
        angles[third] *= sign;
        angles[1] -= lamb;
    }
    // The middle angle is in range by construction; the outer ones lie within
    // [-2pi, 2pi], so one shift wraps them into [-pi, pi].
    for k in [0, 2] {
        if angles[k] > PI {
            angles[k] -= 2.0 * PI;
        } else if angles[k] < -PI {
            angles[k] += 2.0 * PI;
        }
    }
    (angles, locked)
}

/// Euler angles of the unit quaternion `q` in the 3-axis sequence `seq`, and whether a
/// gimbal lock was detected (middle angle within [`GIMBAL_EPS`] of 0 or pi for proper
/// Euler sequences, of +-pi/2 for Tait-Bryan ones). In a lock the third angle is set
/// to zero and the first carries the whole rotation about the outer axes, so
/// `to_quat(seq, angles)` reproduces `q` (up to sign) exactly at an exact lock and to
/// within [`GIMBAL_EPS`] inside the tolerance band.
#[inline(always)]
pub fn from_quat(seq: &EulerSeq, q: &Quat) -> ([f64; 3], bool) {
    debug_assert_eq!(seq.len, 3);
    let extrinsic = !seq.intrinsic;
    let (mut i, j, mut k) = (seq.axes[0], seq.axes[1], seq.axes[2]);
    if !extrinsic {
        std::mem::swap(&mut i, &mut k);
    }
    let symmetric = i == k;
    if symmetric {
        k = 3 - i - j;
    }
    let sign = ((i as i64 - j as i64) * (j as i64 - k as i64) * (k as i64 - i as i64) / 2) as f64;
    let (a, b, c, d) = if symmetric {
        (q[3], q[i], q[j], q[k] * sign)
    } else {
        (q[3] - q[j], q[i] + q[k] * sign, q[j] + q[3], q[k] * sign - q[i])
    };
    angles_from_abcd(extrinsic, symmetric, sign, PI / 2.0, a, b, c, d)
}

/// Checks Davenport axes: unit length after normalising (zero is an error) and
/// consecutive axes orthogonal within 1e-7.
pub fn check_davenport_axes(axes: &[Vec3]) -> Result<Vec<Vec3>> {
    if axes.is_empty() || axes.len() > 3 {
        return Err(Error::InvalidArgument(format!("Expected up to 3 axes, got {}", axes.len())));
    }
    let mut out = Vec::with_capacity(axes.len());
    for a in axes {
        out.push(vector::normalize(a).map_err(|_| Error::ZeroNorm { what: "axis", index: out.len() })?);
    }
    for w in out.windows(2) {
        if vector::dot(&w[0], &w[1]).abs() > 1e-7 {
            return Err(Error::InvalidArgument("Consecutive axes must be orthogonal.".into()));
        }
    }
    Ok(out)
}

/// The rotation of Davenport angles about unit, consecutively orthogonal `axes`
/// (checked by [`check_davenport_axes`]): intrinsic `R_1 R_2 R_3`, extrinsic
/// `R_3 R_2 R_1`, each `R_i` by `angles[i]` about `axes[i]`.
pub fn davenport_to_quat(axes: &[Vec3], extrinsic: bool, angles: &[f64]) -> Quat {
    let mut q = quaternion::IDENTITY;
    for (axis, &angle) in axes.iter().zip(angles) {
        let qi = rotvec::to_quat(&vector::scale(axis, angle));
        q = if extrinsic { quaternion::mul(&qi, &q) } else { quaternion::mul(&q, &qi) };
    }
    q
}

/// Davenport angles of `q` about three unit, consecutively orthogonal axes, and
/// whether a gimbal lock was detected. The middle angle lies in `[-lambda, pi - lambda]`
/// where `lambda` is the angle between the first and third axis; for the 12 Euler
/// sequences this reproduces [`from_quat`].
pub fn quat_to_davenport(q: &Quat, axes: &[Vec3; 3], extrinsic: bool) -> ([f64; 3], bool) {
    let (mut n1, mut n2, mut n3) = (axes[0], axes[1], axes[2]);
    if !extrinsic {
        std::mem::swap(&mut n1, &mut n3);
    }
    let mut n_cross = vector::cross(&n1, &n2);
    let mut lamb = vector::dot(&n3, &n_cross).atan2(vector::dot(&n3, &n1));
    let flipped = lamb < 0.0;
    if flipped {
        n2 = vector::scale(&n2, -1.0);
        lamb = -lamb;
        n_cross = vector::scale(&n_cross, -1.0);
    }
    let (s, c) = (0.5 * lamb).sin_cos();
    let q_lamb = [s * n2[0], s * n2[1], s * n2[2], c];
    let qt = quaternion::mul(&q_lamb, q);
    let v = [qt[0], qt[1], qt[2]];
    let (mut angles, locked) = angles_from_abcd(
        extrinsic,
        false,
        1.0,
        lamb,
        qt[3],
        vector::dot(&v, &n1),
        vector::dot(&v, &n2),
        vector::dot(&v, &n_cross),
    );
    if flipped {
        angles[1] = -angles[1];
    }
    (angles, locked)
}

#[cfg(test)]
mod tests {
    use super::*;

    pub const ALL: [&str; 24] = [
        "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ", "xyz", "xzy", "yxz",
        "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",
    ];

    fn same_rotation(p: &Quat, q: &Quat, tol: f64) -> bool {
        quaternion::dot(p, q).abs() >= 1.0 - tol
    }

    #[test]
    fn parse_rejects_bad_sequences() {
        for bad in ["", "XYZX", "XyZ", "XXY", "abc", "XYY"] {
            assert!(EulerSeq::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(EulerSeq::parse("zyx").unwrap().intrinsic, false);
    }

    #[test]
    fn roundtrip_all_sequences() {
        let angles = [0.3, -0.4, 1.2];
        for s in ALL {
            let seq = EulerSeq::parse(s).unwrap();
            let mut a = angles;
            if seq.axes[0] == seq.axes[2] {
                a[1] = 0.9; // proper Euler: middle angle in (0, pi)
            }
            let q = to_quat(&seq, &a);
            let (back, locked) = from_quat(&seq, &q);
            assert!(!locked);
            for i in 0..3 {
                assert!((back[i] - a[i]).abs() < 1e-14, "{s}: {back:?} vs {a:?}");
            }
        }
    }

    #[test]
    fn gimbal_lock_reproduces_rotation() {
        for s in ALL {
            let seq = EulerSeq::parse(s).unwrap();
            let mid = if seq.axes[0] == seq.axes[2] { 0.0 } else { PI / 2.0 };
            for m in [mid, -mid, PI] {
                if seq.axes[0] != seq.axes[2] && m == PI {
                    continue;
                }
                let q = to_quat(&seq, &[0.4, m, -0.25]);
                let (back, locked) = from_quat(&seq, &q);
                assert!(locked, "{s} {m}");
                assert_eq!(back[2], 0.0);
                assert!(same_rotation(&to_quat(&seq, &back), &q, 1e-14), "{s}: {back:?}");
            }
        }
    }

    #[test]
    fn davenport_matches_euler() {
        let e = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let q = quaternion::normalize(&[0.1, 0.5, -0.3, 0.8]).unwrap();
        for s in ALL {
            let seq = EulerSeq::parse(s).unwrap();
            let axes = [e[seq.axes[0]], e[seq.axes[1]], e[seq.axes[2]]];
            let (a, _) = quat_to_davenport(&q, &axes, !seq.intrinsic);
            let (b, _) = from_quat(&seq, &q);
            for i in 0..3 {
                assert!((a[i] - b[i]).abs() < 1e-13, "{s}: {a:?} vs {b:?}");
            }
        }
    }
}
