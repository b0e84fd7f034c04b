//! Euler angles for all 12 axis sequences, intrinsic (`"XYZ"`, rotating axes) and
//! extrinsic (`"xyz"`, fixed axes), plus Davenport angles about arbitrary axes.
//!
//! Intrinsic `"ABC"` with angles `(a, b, c)` is `R_A(a) R_B(b) R_C(c)`; extrinsic
//! `"abc"` is `R_C(c) R_B(b) R_A(a)`; so `"XYZ"` and `"zyx"` with reversed angles are
//! the same rotation. Angles are recovered from the quaternion directly
//! (Bernardes & Viollet, 2022), with the first and third angle in `[-pi, pi]` and the
//! middle one in `[-pi/2, pi/2]` (Tait-Bryan) or `[0, pi]` (proper Euler).

use crate::error::{Error, Result};
use crate::fastmath::{self, select, Flavour, Full};
use crate::quaternion;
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

    /// Parses a sequence of exactly three axes (the angles are to be computed from a
    /// rotation): any other number of characters is an error, checked before the
    /// letters (scipy's message and order), then as [`EulerSeq::parse`].
    ///
    /// # Examples
    ///
    /// ```
    /// use kinemath::euler::{self, EulerSeq};
    /// let seq = EulerSeq::parse_three("XYZ").unwrap();
    /// let q = euler::to_quat(&seq, &[0.1, 0.2, 0.3]);
    /// let (angles, locked) = euler::from_quat(&seq, &q);
    /// assert!(!locked && (angles[2] - 0.3).abs() < 1e-15);
    /// assert_eq!(
    ///     EulerSeq::parse_three("XY").unwrap_err().to_string(),
    ///     "Expected 3 axes, got XY."
    /// );
    /// ```
    pub fn parse_three(seq: &str) -> Result<EulerSeq> {
        if seq.chars().count() != 3 {
            return Err(three_axes_expected(seq));
        }
        EulerSeq::parse(seq)
    }
}

/// The error of a sequence that is not three axes long.
pub(crate) fn three_axes_expected(seq: impl std::fmt::Display) -> Error {
    Error::InvalidSequence(format!("Expected 3 axes, got {seq}."))
}

/// The sequence as it is written: `"XYZ"` (intrinsic) or `"zxz"` (extrinsic).
impl std::fmt::Display for EulerSeq {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let letters = if self.intrinsic { ['X', 'Y', 'Z'] } else { ['x', 'y', 'z'] };
        for &a in &self.axes[..self.len] {
            write!(f, "{}", letters[a])?;
        }
        Ok(())
    }
}

#[inline(always)]
fn elementary<F: Flavour>(axis: usize, angle: f64) -> Quat {
    let (s, c) = F::sin_cos(0.5 * angle);
    [select(axis == 0, s, 0.0), select(axis == 1, s, 0.0), select(axis == 2, s, 0.0), c]
}

/// The unit quaternion of Euler angles `angles[..seq.len]` in sequence `seq`. The
/// half-angle sines and cosines are [`fastmath::sin_cos`]'s (libm's for angles
/// beyond `2 SIN_COS_MAX`, 16384 radians).
#[must_use]
#[inline(always)]
pub fn to_quat(seq: &EulerSeq, angles: &[f64]) -> Quat {
    let (axes, intrinsic) = (&seq.axes, seq.intrinsic);
    match seq.len {
        1 => to_quat_in::<Full, 1>(axes, intrinsic, &[angles[0]]),
        2 => to_quat_in::<Full, 2>(axes, intrinsic, &[angles[0], angles[1]]),
        _ => to_quat_in::<Full, 3>(axes, intrinsic, &[angles[0], angles[1], angles[2]]),
    }
}

/// [`to_quat`] for the `N` axes `axes[..N]` in either [`Flavour`]: the batch kernel
/// runs [`fastmath::Fast`] (fully branch-free) and redoes its NaN results with
/// [`Full`] (which is [`to_quat`]).
#[inline(always)]
pub fn to_quat_in<F: Flavour, const N: usize>(
    axes: &[usize; 3],
    intrinsic: bool,
    angles: &[f64; N],
) -> Quat {
    let mut q = elementary::<F>(axes[0], angles[0]);
    for i in 1..N {
        let e = elementary::<F>(axes[i], angles[i]);
        q = if intrinsic { quaternion::mul(&q, &e) } else { quaternion::mul(&e, &q) };
    }
    q
}

/// Shared final step of the quaternion-to-angles method: from the four numbers
/// `a, b, c, d` of the (possibly transformed) quaternion, the three angles and whether
/// the middle angle is at a gimbal lock (then the third angle is zero). Branch-free.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn angles_from_abcd(
    extrinsic: bool,
    symmetric: bool,
    sign: f64,
    lamb: f64,
    a: f64,
    b: f64,
    c: f64,
    d: f64,
) -> ([f64; 3], bool) {
    let half_sum = fastmath::atan2(b, a);
    let half_diff = fastmath::atan2(d, c);
    // a, b, c, d are bounded by 2 in magnitude, so plain square roots cannot overflow.
    let mid = 2.0 * fastmath::atan2_first_quadrant((c * c + d * d).sqrt(), (a * a + b * b).sqrt());
    let case1 = mid.abs() <= GIMBAL_EPS;
    let case2 = (mid - PI).abs() <= GIMBAL_EPS;
    let locked = case1 | case2;
    // In a lock all of the rotation about the (coincident) outer axes goes into the
    // first angle (index 0) and the third is zero; else the first angle of the
    // sequence is half_sum - half_diff and the third half_sum + half_diff.
    let lock0 = select(case1, 2.0 * half_sum, 2.0 * half_diff * select(extrinsic, -1.0, 1.0));
    let (diff, sum) = (half_sum - half_diff, half_sum + half_diff);
    let angles0 = select(locked, lock0, select(extrinsic, diff, sum));
    let angles2 = select(locked, 0.0, select(extrinsic, sum, diff));
    // Unless symmetric: the third angle of the sequence (index 2 if extrinsic, else 0)
    // times sign, and the middle one shifted by lambda. (Factors of 1 and a shift by 0
    // otherwise, which change nothing: selects rather than branches.)
    let angles0 = angles0 * select(!symmetric & !extrinsic, sign, 1.0);
    let angles2 = angles2 * select(!symmetric & extrinsic, sign, 1.0);
    let mid = mid - select(symmetric, 0.0, lamb);
    // The middle angle is in range by construction; the outer ones lie within
    // [-2pi, 2pi], so one shift wraps them into [-pi, pi].
    let wrap = |x: f64| select(x > PI, x - 2.0 * PI, select(x < -PI, x + 2.0 * PI, x));
    ([wrap(angles0), mid, wrap(angles2)], locked)
}

/// The per-sequence constants of [`from_quat`]: the permutation `(i, j, k)` of the
/// axes whose quaternion components enter the method, its sign, and the kind of
/// sequence. [`crate::batch`] picks `q[i], q[j], q[k]` with constant indices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuatToEuler {
    pub i: usize,
    pub j: usize,
    pub k: usize,
    sign: f64,
    symmetric: bool,
    extrinsic: bool,
}

impl QuatToEuler {
    /// The constants of the 3-axis sequence `seq`.
    #[must_use]
    pub fn new(seq: &EulerSeq) -> QuatToEuler {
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
        let sign =
            ((i as i64 - j as i64) * (j as i64 - k as i64) * (k as i64 - i as i64) / 2) as f64;
        QuatToEuler { i, j, k, sign, symmetric, extrinsic }
    }

    /// [`from_quat`] from the components `w = q[3]`, `qi = q[i]`, `qj = q[j]`, `qk = q[k]`.
    #[must_use]
    #[inline(always)]
    pub fn angles(&self, w: f64, qi: f64, qj: f64, qk: f64) -> ([f64; 3], bool) {
        let (sign, sym) = (self.sign, self.symmetric);
        let qks = qk * sign;
        let (a, b) = (select(sym, w, w - qj), select(sym, qi, qi + qks));
        let (c, d) = (select(sym, qj, qj + w), select(sym, qks, qks - qi));
        angles_from_abcd(self.extrinsic, sym, sign, PI / 2.0, a, b, c, d)
    }
}

/// Euler angles of the unit quaternion `q` in the 3-axis sequence `seq`, and whether a
/// gimbal lock was detected (middle angle within [`GIMBAL_EPS`] of 0 or pi for proper
/// Euler sequences, of +-pi/2 for Tait-Bryan ones). In a lock the third angle is set
/// to zero and the first carries the whole rotation about the outer axes, so
/// `to_quat(seq, angles)` reproduces `q` (up to sign) exactly at an exact lock and to
/// within [`GIMBAL_EPS`] inside the tolerance band.
#[must_use]
#[inline(always)]
pub fn from_quat(seq: &EulerSeq, q: &Quat) -> ([f64; 3], bool) {
    let m = QuatToEuler::new(seq);
    m.angles(q[3], q[m.i], q[m.j], q[m.k])
}

/// Checks the number of Davenport axes: 1 to 3 (scipy's message otherwise).
pub fn check_davenport_count(k: usize) -> Result<()> {
    if k == 0 || k > 3 {
        return Err(Error::InvalidSequence(format!("Expected up to 3 axes, got {k}")));
    }
    Ok(())
}

/// Checks Davenport axes: 1 to 3 of them ([`check_davenport_count`]), normalised (a
/// zero axis is an error) and consecutive axes orthogonal within 1e-7; returns the
/// unit axes. `kinemath.Rotation.from_davenport` runs it through the bindings before
/// looking at the angles (scipy's order).
pub fn check_davenport_axes(axes: &[Vec3]) -> Result<Vec<Vec3>> {
    check_davenport_count(axes.len())?;
    let mut out = Vec::with_capacity(axes.len());
    for a in axes {
        out.push(
            vector::normalize(a).map_err(|_| Error::ZeroNorm { what: "axis", index: out.len() })?,
        );
    }
    for w in out.windows(2) {
        if vector::dot(&w[0], &w[1]).abs() > 1e-7 {
            return Err(Error::InvalidSequence("Consecutive axes must be orthogonal.".into()));
        }
    }
    Ok(out)
}

/// The rotation of Davenport angles about unit, consecutively orthogonal `axes`
/// (checked by [`check_davenport_axes`]): intrinsic `R_1 R_2 R_3`, extrinsic
/// `R_3 R_2 R_1`, each `R_i` by `angles[i]` about `axes[i]`: `[sin(a/2) n, cos(a/2)]`
/// straight from the unit axis (no rotation vector to normalise back).
#[must_use]
pub fn davenport_to_quat(axes: &[Vec3], extrinsic: bool, angles: &[f64]) -> Quat {
    let mut q = quaternion::IDENTITY;
    for (axis, &angle) in axes.iter().zip(angles) {
        let (s, c) = (0.5 * angle).sin_cos();
        let qi = [s * axis[0], s * axis[1], s * axis[2], c];
        q = if extrinsic { quaternion::mul(&qi, &q) } else { quaternion::mul(&q, &qi) };
    }
    q
}

/// Davenport angles of `q` about three unit, consecutively orthogonal axes, and
/// whether a gimbal lock was detected. The middle angle lies in `[-lambda, pi - lambda]`
/// where `lambda` is the angle between the first and third axis; for the 12 Euler
/// sequences this reproduces [`from_quat`].
#[must_use]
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
    use crate::support::same_rotation;

    pub const ALL: [&str; 24] = [
        "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ", "xyz",
        "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",
    ];

    #[test]
    fn davenport_axes_are_checked_in_scipys_order() {
        let x = [1.0, 0.0, 0.0];
        let msg = |e: Error| e.to_string();
        for k in [0, 4] {
            let want = format!("Expected up to 3 axes, got {k}");
            assert_eq!(check_davenport_count(k).map_err(msg), Err(want.clone()));
            assert_eq!(check_davenport_axes(&vec![x; k]).map_err(msg), Err(want));
        }
        // the count before the orthogonality of (x, x)
        assert!(check_davenport_axes(&[x, x]).unwrap_err().to_string().contains("orthogonal"));
        assert!(check_davenport_axes(&[x; 4]).unwrap_err().to_string().contains("up to 3"));
        assert_eq!(check_davenport_axes(&[[0.0, 0.0, 2.0]]).unwrap(), vec![[0.0, 0.0, 1.0]]);
    }

    #[test]
    fn parse_rejects_bad_sequences() {
        for bad in ["", "XYZX", "XyZ", "XXY", "abc", "XYY"] {
            assert!(EulerSeq::parse(bad).is_err(), "{bad}");
        }
        assert!(!EulerSeq::parse("zyx").unwrap().intrinsic);
        for s in ALL {
            assert_eq!(EulerSeq::parse_three(s).unwrap().to_string(), s);
        }
        for bad in ["", "XY", "XYZX", "xy"] {
            assert_eq!(
                EulerSeq::parse_three(bad).unwrap_err().to_string(),
                format!("Expected 3 axes, got {bad}.")
            );
        }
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
