//! Rotation vectors (axis times angle), axis-angle pairs, modified Rodrigues
//! parameters, and Rodrigues' rotation formula (with its batch kernel
//! `rodrigues_batch`, `kinemath.vec.rodrigues`).

use crate::batch::{check_len, map2};
use crate::error::{Error, Result};
use crate::fastmath::{self, Flavour, Full};
use crate::quaternion;
use crate::vector;
use crate::{Quat, Vec3};

/// Below this angle (radians) the series expansions are used.
const SMALL_ANGLE: f64 = 1e-3;

/// The unit quaternion of the rotation vector `r` (axis `r/|r|`, angle `|r|`):
/// `(sin(|r|/2) r/|r|, cos(|r|/2))`. For `|r| <= 1e-3` the factor `sin(|r|/2)/|r|` is
/// its Taylor series `1/2 - |r|^2/48 + |r|^4/3840`, exact to rounding; angles above
/// pi wrap naturally (the quaternion then has `w < 0`). The half-angle sine and
/// cosine are [`fastmath::sin_cos`]'s (libm's for angles beyond `2 SIN_COS_MAX`,
/// 16384 radians).
#[must_use]
#[inline(always)]
pub fn to_quat(r: &Vec3) -> Quat {
    to_quat_in::<Full>(r)
}

/// [`to_quat`] in either [`Flavour`]: the batch kernel runs [`fastmath::Fast`] (fully
/// branch-free) and redoes its NaN results with [`Full`] (which is [`to_quat`]).
#[must_use]
#[inline(always)]
pub fn to_quat_in<F: Flavour>(r: &Vec3) -> Quat {
    let angle = F::norm3(r);
    let (sh, ch) = F::sin_cos(0.5 * angle);
    let a2 = angle * angle;
    let series = 0.5 - a2 * (1.0 / 48.0) + a2 * a2 * (1.0 / 3840.0);
    let s = if angle <= SMALL_ANGLE { series } else { sh / angle };
    [r[0] * s, r[1] * s, r[2] * s, ch]
}

/// The rotation vector of the unit quaternion `q`, with angle in `[0, pi]`:
/// `to_quat(from_quat(q)) == canonical(q)`. The angle is `2 atan2(|v|, |w|)`, which
/// is accurate everywhere, including angle 0 (series for `angle / sin(angle/2)`) and
/// angle pi (where `w = 0` and the axis is the unit vector part). Above the series
/// range the result is `(v / |v|) angle` (no sine; independent of `|q|`), within
/// about 3 ulp of pi. Branch-free.
#[must_use]
#[inline(always)]
pub fn from_quat(q: &Quat) -> Vec3 {
    from_quat_in::<Full>(q)
}

/// [`from_quat`] in either [`Flavour`] (the batch kernel runs [`fastmath::Fast`] and
/// redoes its NaN results with [`Full`]).
#[must_use]
#[inline(always)]
pub fn from_quat_in<F: Flavour>(q: &Quat) -> Vec3 {
    let q = quaternion::canonical(q);
    let vn = F::norm3(&[q[0], q[1], q[2]]);
    let angle = 2.0 * fastmath::atan2(vn, q[3]);
    let a2 = angle * angle;
    let series = 2.0 + a2 * (1.0 / 12.0) + a2 * a2 * (7.0 / 2880.0);
    // Above the series range: the unit axis `v / |v|` times the angle. Each component
    // has two roundings besides those of `|v|` and the angle; forming the factor
    // `angle / sin(angle / 2)` first (as `angle sqrt(1 + (w/|v|)^2)`) has about twice
    // the error.
    let small = angle <= SMALL_ANGLE;
    let r = |i: usize| {
        if small {
            q[i] * series
        } else {
            q[i] / vn * angle
        }
    };
    [r(0), r(1), r(2)]
}

/// The unit quaternion of a rotation by `angle` about `axis` (normalised here; a zero
/// axis is an error).
pub fn axis_angle_to_quat(axis: &Vec3, angle: f64) -> Result<Quat> {
    let n = vector::normalize(axis).map_err(|_| Error::ZeroNorm { what: "axis", index: 0 })?;
    let (s, c) = (0.5 * angle).sin_cos();
    Ok([n[0] * s, n[1] * s, n[2] * s, c])
}

/// Axis and angle in `[0, pi]` of the unit quaternion `q`. At angle 0 the axis is not
/// determined and `[1, 0, 0]` is returned.
#[must_use]
pub fn quat_to_axis_angle(q: &Quat) -> (Vec3, f64) {
    let q = quaternion::canonical(q);
    let v = [q[0], q[1], q[2]];
    let vn = vector::norm(&v);
    let angle = 2.0 * vn.atan2(q[3]);
    if vn == 0.0 {
        return ([1.0, 0.0, 0.0], angle);
    }
    (vector::scale(&v, 1.0 / vn), angle)
}

/// The unit quaternion of the modified Rodrigues parameters `p = n tan(angle/4)`:
/// `((2p, 1 - |p|^2) / (1 + |p|^2))`.
#[must_use]
#[inline]
pub fn mrp_to_quat(p: &Vec3) -> Quat {
    let p2 = vector::dot(p, p);
    let d = 1.0 + p2;
    [2.0 * p[0] / d, 2.0 * p[1] / d, 2.0 * p[2] / d, (1.0 - p2) / d]
}

/// The modified Rodrigues parameters of `q`, on the shadow-set branch with
/// `|p| <= 1` (angle <= pi): `sign(w) v / (1 + |w|)`.
#[must_use]
#[inline]
pub fn quat_to_mrp(q: &Quat) -> Vec3 {
    let sign = if q[3] < 0.0 { -1.0 } else { 1.0 };
    let d = 1.0 + sign * q[3];
    [sign * q[0] / d, sign * q[1] / d, sign * q[2] / d]
}

/// Rodrigues' rotation formula: `v cos t + (k x v) sin t + k (k . v)(1 - cos t)` with
/// `k = axis/|axis|`. Equals `rotate(axis_angle_to_quat(axis, t), v)`. Zero axis: error.
pub fn rodrigues(axis: &Vec3, angle: f64, v: &Vec3) -> Result<Vec3> {
    let k = vector::normalize(axis).map_err(|_| Error::ZeroNorm { what: "axis", index: 0 })?;
    let (s, c) = angle.sin_cos();
    let kxv = vector::cross(&k, v);
    let kdv = vector::dot(&k, v) * (1.0 - c);
    Ok([
        v[0] * c + kxv[0] * s + k[0] * kdv,
        v[1] * c + kxv[1] * s + k[1] * kdv,
        v[2] * c + kxv[2] * s + k[2] * kdv,
    ])
}

/// `out[i] = rodrigues(axis_i, angle_i, v[i])` with broadcasting, the axis and
/// angle packed as `[kx, ky, kz, angle]` (4 numbers per element). The first zero axis
/// is an error at its index (found by a scan before the loop, which then has no error
/// path).
pub fn rodrigues_batch(axis_angle: &[f64], v: &[f64], out: &mut [f64]) -> Result<()> {
    check_len("axis", axis_angle.len(), 4)?;
    if let Some(i) = axis_angle.chunks_exact(4).position(|c| c[..3].iter().all(|&x| x == 0.0)) {
        return Err(Error::ZeroNorm { what: "axis", index: i });
    }
    map2::<4, 3, 3, _>(axis_angle, v, out, |k, v| {
        rodrigues(&[k[0], k[1], k[2]], k[3], v).unwrap_or([f64::NAN; 3])
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::support::close;

    #[test]
    fn tiny_angle_roundtrip_is_exact() {
        for a in [0.0, 1e-12, 1e-6, 1e-3, 0.5] {
            let r = [a * 0.6, -a * 0.8, 0.0];
            let back = from_quat(&to_quat(&r));
            for i in 0..3 {
                assert!((back[i] - r[i]).abs() <= 1e-16 + 1e-15 * a, "{a}: {back:?}");
            }
        }
    }

    #[test]
    fn angle_pi_keeps_axis() {
        let r = [std::f64::consts::PI, 0.0, 0.0];
        let back = from_quat(&to_quat(&r));
        assert!((back[0] - std::f64::consts::PI).abs() < 1e-15 && back[1] == 0.0);
    }

    #[test]
    fn rodrigues_matches_quaternion() {
        let axis = [0.2, -0.5, 1.3];
        let v = [1.0, 2.0, -0.5];
        let a = 2.1;
        let r1 = rodrigues(&axis, a, &v).unwrap();
        let r2 = quaternion::rotate(&axis_angle_to_quat(&axis, a).unwrap(), &v);
        assert!(close(&r1, &r2, 1e-15), "{r1:?} vs {r2:?}");
        let mut out = [0.0; 6];
        let packed = [axis[0], axis[1], axis[2], a];
        rodrigues_batch(&packed, &[v, [0.0; 3]].concat(), &mut out).unwrap();
        assert_eq!(&out[..3], &r1[..]);
        let zero = [0.0, 0.0, 0.0, 1.0];
        let e = rodrigues_batch(&[packed, zero].concat(), &v, &mut out).unwrap_err();
        assert_eq!(e, Error::ZeroNorm { what: "axis", index: 1 });
    }
}
