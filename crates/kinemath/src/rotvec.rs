//! Rotation vectors (axis times angle), axis-angle pairs, modified Rodrigues
//! parameters, and Rodrigues' rotation formula.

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
#[inline(always)]
pub fn to_quat(r: &Vec3) -> Quat {
    to_quat_in::<Full>(r)
}

/// [`to_quat`] in either [`Flavour`]: the batch kernel runs [`fastmath::Fast`] (fully
/// branch-free) and redoes its NaN results with [`Full`] (which is [`to_quat`]).
#[inline(always)]
pub fn to_quat_in<F: Flavour>(r: &Vec3) -> Quat {
    let angle = F::norm3(r);
    let (sh, ch) = F::sin_cos(0.5 * angle);
    let a2 = angle * angle;
    let series = 0.5 - a2 * (1.0 / 48.0) + a2 * a2 * (1.0 / 3840.0);
    let s = if angle <= SMALL_ANGLE {
        series
    } else {
        sh / angle
    };
    [r[0] * s, r[1] * s, r[2] * s, ch]
}

/// The rotation vector of the unit quaternion `q`, with angle in `[0, pi]`:
/// `to_quat(from_quat(q)) == canonical(q)`. The angle is `2 atan2(|v|, |w|)`, which
/// is accurate everywhere, including angle 0 (series for `angle / sin(angle/2)`) and
/// angle pi (where `w = 0` and the axis is the unit vector part). Above the series
/// range the result is `(v / |v|) angle` (no sine; independent of `|q|`), within
/// about 3 ulp of pi. Branch-free.
#[inline(always)]
pub fn from_quat(q: &Quat) -> Vec3 {
    from_quat_in::<Full>(q)
}

/// [`from_quat`] in either [`Flavour`] (the batch kernel runs [`fastmath::Fast`] and
/// redoes its NaN results with [`Full`]).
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
    let n = vector::normalize(axis).map_err(|_| Error::ZeroNorm {
        what: "axis",
        index: 0,
    })?;
    let (s, c) = (0.5 * angle).sin_cos();
    Ok([n[0] * s, n[1] * s, n[2] * s, c])
}

/// Axis and angle in `[0, pi]` of the unit quaternion `q`. At angle 0 the axis is not
/// determined and `[1, 0, 0]` is returned.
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
#[inline]
pub fn mrp_to_quat(p: &Vec3) -> Quat {
    let p2 = vector::dot(p, p);
    let d = 1.0 + p2;
    [
        2.0 * p[0] / d,
        2.0 * p[1] / d,
        2.0 * p[2] / d,
        (1.0 - p2) / d,
    ]
}

/// The modified Rodrigues parameters of `q`, on the shadow-set branch with
/// `|p| <= 1` (angle <= pi): `sign(w) v / (1 + |w|)`.
#[inline]
pub fn quat_to_mrp(q: &Quat) -> Vec3 {
    let sign = if q[3] < 0.0 { -1.0 } else { 1.0 };
    let d = 1.0 + sign * q[3];
    [sign * q[0] / d, sign * q[1] / d, sign * q[2] / d]
}

/// Rodrigues' rotation formula: `v cos t + (k x v) sin t + k (k . v)(1 - cos t)` with
/// `k = axis/|axis|`. Equals `rotate(axis_angle_to_quat(axis, t), v)`. Zero axis: error.
pub fn rodrigues(axis: &Vec3, angle: f64, v: &Vec3) -> Result<Vec3> {
    let k = vector::normalize(axis).map_err(|_| Error::ZeroNorm {
        what: "axis",
        index: 0,
    })?;
    let (s, c) = angle.sin_cos();
    let kxv = vector::cross(&k, v);
    let kdv = vector::dot(&k, v) * (1.0 - c);
    Ok([
        v[0] * c + kxv[0] * s + k[0] * kdv,
        v[1] * c + kxv[1] * s + k[1] * kdv,
        v[2] * c + kxv[2] * s + k[2] * kdv,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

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
        for i in 0..3 {
            assert!((r1[i] - r2[i]).abs() < 1e-14);
        }
    }
}
