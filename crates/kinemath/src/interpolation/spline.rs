//! scipy's `RotationSpline` ([`RotationSplineTable`]): a cubic in the rotation
//! vector per segment, with angular rates that make the angular acceleration
//! continuous, found by a block-tridiagonal solve iterated on its quadratic term.

use super::search::{for_queries, Cursor, Keyed};
use super::{check_keyframes, relative_rotvec};
use crate::batch::arr;
use crate::error::{Error, Result};
use crate::so3::{jacobian_matrix, k_cos, k_cot, k_sin, poly, SERIES_BELOW};
use crate::{matrix, quaternion, rotvec, vector, Mat3, Quat, Vec3};

// Series of (2(1 - cos x) - x sin x) / x^4 and (3 sin x - x cos x - 2x) / x^5 in x^2.
const NL_K1: [f64; 9] = [
    0.08333333333333333,
    -0.005555555555555556,
    0.00014880952380952382,
    -2.204585537918871e-06,
    2.08767569878681e-08,
    -1.376489471727567e-10,
    6.691268265342339e-13,
    -2.499073114973796e-15,
    7.398571721961897e-18,
];
const NL_K2: [f64; 9] = [
    -0.016666666666666666,
    0.0007936507936507937,
    -1.6534391534391536e-05,
    2.0041686708353376e-07,
    -1.6059043836821615e-09,
    9.17659647818378e-12,
    -3.936040156083729e-14,
    1.3153016394598927e-16,
    -3.523129391410427e-19,
];

/// `A(r) w = J_r(r)^-1 w = w + [r]x w / 2 + k_cot |r| [r]x^2 w`: angular rate `w` to
/// rotation-vector derivative at rotation vector `r`. (The solver uses the same map
/// in matrix form, [`jacobian_matrix`]`(r, 1/2, k_cot)`; this form checks it.)
#[cfg(test)]
fn rate_to_rotvec_dot(r: &Vec3, w: &Vec3) -> Vec3 {
    let c1 = vector::cross(r, w);
    let c2 = vector::cross(r, &c1);
    let k = k_cot(vector::norm(r));
    [w[0] + 0.5 * c1[0] + k * c2[0], w[1] + 0.5 * c1[1] + k * c2[1], w[2] + 0.5 * c1[2] + k * c2[2]]
}

/// `J_r(r) d = d - k_cos [r]x d + k_sin [r]x^2 d`: rotation-vector derivative `d` to
/// angular rate.
#[inline(always)]
fn rotvec_dot_to_rate(r: &Vec3, d: &Vec3) -> Vec3 {
    let c1 = vector::cross(r, d);
    let c2 = vector::cross(r, &c1);
    let a = vector::norm(r);
    let (k1, k2) = (k_cos(a), k_sin(a));
    [d[0] - k1 * c1[0] + k2 * c2[0], d[1] - k1 * c1[1] + k2 * c2[1], d[2] - k1 * c1[2] + k2 * c2[2]]
}

/// The part of the angular acceleration quadratic in the rotation-vector derivative
/// `d` (scipy's `_angular_acceleration_nonlinear_term`), with series below |r| = 1.
#[inline(always)]
fn accel_nonlinear(r: &Vec3, d: &Vec3) -> Vec3 {
    let x = vector::norm(r);
    let dp = vector::dot(r, d);
    let cp = vector::cross(r, d);
    let ccp = vector::cross(r, &cp);
    let dccp = vector::cross(d, &cp);
    let (k1, k2) = if x < SERIES_BELOW {
        let x2 = x * x;
        (poly(&NL_K1, x2), poly(&NL_K2, x2))
    } else {
        let (s, c) = x.sin_cos();
        let x2 = x * x;
        ((-x * s - 2.0 * (c - 1.0)) / (x2 * x2), (-2.0 * x + 3.0 * s - x * c) / (x2 * x2 * x))
    };
    let k3 = k_sin(x);
    [
        dp * (k1 * cp[0] + k2 * ccp[0]) + k3 * dccp[0],
        dp * (k1 * cp[1] + k2 * ccp[1]) + k3 * dccp[1],
        dp * (k1 * cp[2] + k2 * ccp[2]) + k3 * dccp[2],
    ]
}

#[inline(always)]
fn axpy(a: f64, x: &Vec3, y: &Vec3) -> Vec3 {
    [a * x[0] + y[0], a * x[1] + y[1], a * x[2] + y[2]]
}

fn mat_scale(m: &Mat3, s: f64) -> Mat3 {
    m.map(|row| row.map(|x| x * s))
}

fn mat_sub(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = *a;
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] -= b[i][j];
        }
    }
    c
}

/// The factorisation of the block-tridiagonal system `sub_r x_{r-1} + d_r x_r +
/// sup_r x_{r+1} = b_r` (3x3 blocks, `d_r` scalar) by block Gaussian elimination
/// without pivoting between blocks (the system is block diagonally dominant).
struct BlockTridiagonal {
    sub: Vec<Mat3>,
    minv: Vec<Mat3>,
    cprime: Vec<Mat3>,
}

impl BlockTridiagonal {
    fn new(sub: Vec<Mat3>, diag: &[f64], sup: &[Mat3]) -> Result<Self> {
        let m = diag.len();
        let mut minv = Vec::with_capacity(m);
        let mut cprime: Vec<Mat3> = Vec::with_capacity(m);
        for r in 0..m {
            let mut mr = mat_scale(&matrix::IDENTITY, diag[r]);
            if r > 0 {
                mr = mat_sub(&mr, &matrix::mul(&sub[r], &cprime[r - 1]));
            }
            let inv = matrix::inverse(&mr).map_err(|_| {
                Error::NotConverged("RotationSpline: singular angular-rate system".into())
            })?;
            cprime.push(if r + 1 < m { matrix::mul(&inv, &sup[r]) } else { [[0.0; 3]; 3] });
            minv.push(inv);
        }
        Ok(BlockTridiagonal { sub, minv, cprime })
    }

    fn solve(&self, b: &[Vec3]) -> Vec<Vec3> {
        let m = b.len();
        let mut y: Vec<Vec3> = Vec::with_capacity(m);
        for r in 0..m {
            let rhs = if r > 0 {
                vector::sub(&b[r], &matrix::mul_vec(&self.sub[r], &y[r - 1]))
            } else {
                b[r]
            };
            y.push(matrix::mul_vec(&self.minv[r], &rhs));
        }
        for r in (0..m.saturating_sub(1)).rev() {
            y[r] = vector::sub(&y[r], &matrix::mul_vec(&self.cprime[r], &y[r + 1]));
        }
        y
    }
}

/// Maximum iterations and relative tolerance of the angular-rate solve (scipy's).
const SPLINE_MAX_ITER: usize = 10;
const SPLINE_TOL: f64 = 1e-9;

/// The error of a rate iteration that left the finite numbers (keyframes far apart
/// in time after close ones make the quadratic term grow without bound). scipy's
/// banded solver rejects the right-hand side with this message.
fn diverged() -> Error {
    Error::NotConverged(
        "array must not contain infs or NaNs: the angular rates of the rotation spline diverged (keyframe \
         intervals too uneven)"
            .to_string(),
    )
}

/// What [`RotationSplineTable::eval`] computes: scipy's `order` 0, 1 or 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SplineOrder {
    /// The rotations (order 0).
    Rotation,
    /// The angular rates (order 1).
    Rate,
    /// The angular accelerations (order 2).
    Acceleration,
}

impl SplineOrder {
    /// The order of scipy's `RotationSpline.__call__`: 0, 1 or 2, anything else an
    /// error with scipy's message.
    pub fn from_index(order: i64) -> Result<Self> {
        match order {
            0 => Ok(SplineOrder::Rotation),
            1 => Ok(SplineOrder::Rate),
            2 => Ok(SplineOrder::Acceleration),
            _ => Err(Error::InvalidArgument("`order` must be 0, 1 or 2.".into())),
        }
    }

    /// Numbers per query time: 4 (a quaternion) for rotations, 3 otherwise.
    #[must_use]
    pub fn width(self) -> usize {
        match self {
            SplineOrder::Rotation => 4,
            SplineOrder::Rate | SplineOrder::Acceleration => 3,
        }
    }
}

/// Rotation interpolation with continuous angular rate and acceleration, as scipy's
/// `RotationSpline`: on segment `i` the rotation is `q_i exp(r_i(s))`, `s = t -
/// times[i]`, with `r_i` a cubic in `s` (`r_i(0) = 0`, `r_i(dt_i)` the rotation
/// vector of `q_i* q_{i+1}`) whose end slopes are set by the keyframe angular rates.
/// The interior rates solve the acceleration-continuity equations, which are linear
/// in the rates except for a term quadratic in the rotation-vector derivatives; as
/// scipy, that term is iterated (up to 10 block-tridiagonal solves, stopping when
/// every rate changes by less than `1e-9 (1 + |rate|)`). The end rates are the
/// chord rates `r_0 / dt_0` and `r_last / dt_last`. With two keyframes the spline is
/// the slerp.
///
/// Evaluation extrapolates with the end polynomials outside the keyframe range and
/// returns NaN for NaN times (scipy's `PPoly` behaviour). The Jacobian factors use
/// series below an angle of 1, so small rotations are exact to rounding (scipy's
/// closed forms lose digits just above 1e-4; differences stay below ~1e-12).
#[derive(Debug, Clone)]
pub struct RotationSplineTable {
    times: Vec<f64>,
    quats: Vec<Quat>,
    /// Per segment `[c0, c1, c2]`: `r_i(s) = ((c0 s + c1) s + c2) s`.
    coeffs: Vec<[Vec3; 3]>,
}

impl RotationSplineTable {
    /// Fits the spline to `n >= 2` strictly increasing finite `times` and `n` unit
    /// quaternions (`4n` numbers). An error if the rate iteration leaves the finite
    /// numbers (as scipy, whose banded solve then raises "array must not contain
    /// infs or NaNs"); every spline returned is finite at its keyframes.
    pub fn new(times: &[f64], quats: &[f64]) -> Result<Self> {
        let n = check_keyframes(times, quats)?;
        let qs: Vec<Quat> = quats.chunks_exact(4).map(|c| *arr::<4>(c)).collect();
        let ns = n - 1;
        let dt: Vec<f64> = (0..ns).map(|i| times[i + 1] - times[i]).collect();
        let rv: Vec<Vec3> = (0..ns).map(|i| relative_rotvec(&qs[i], &qs[i + 1])).collect();
        let mut rates: Vec<Vec3> = (0..ns).map(|i| vector::scale(&rv[i], 1.0 / dt[i])).collect();
        let first = rates[0];
        let rvdot: Vec<Vec3> =
            if n == 2 { rates.clone() } else { Self::solve_rates(&dt, &rv, &mut rates, &first)? };
        let coeffs = (0..ns)
            .map(|i| {
                let h = dt[i];
                let w = if i == 0 { first } else { rates[i - 1] };
                let (r, d) = (rv[i], rvdot[i]);
                let mut c0 = [0.0; 3];
                let mut c1 = [0.0; 3];
                for k in 0..3 {
                    c0[k] = (-2.0 * r[k] + h * w[k] + h * d[k]) / (h * h * h);
                    c1[k] = (3.0 * r[k] - 2.0 * h * w[k] - h * d[k]) / (h * h);
                }
                [c0, c1, w]
            })
            .collect();
        Ok(RotationSplineTable { times: times.to_vec(), quats: qs, coeffs })
    }

    /// Solves for the interior angular rates. On entry `rates[k] = rv[k] / dt[k]`;
    /// on exit `rates[k]` (k < n - 2) is the rate at keyframe `k + 1` and
    /// `rates[n - 2]` the chord rate of the last segment. Returns the
    /// rotation-vector derivatives at the end of every segment.
    fn solve_rates(dt: &[f64], rv: &[Vec3], rates: &mut [Vec3], first: &Vec3) -> Result<Vec<Vec3>> {
        let ns = dt.len();
        let m = ns - 1;
        let a: Vec<Mat3> =
            rv.iter().map(|r| jacobian_matrix(r, 0.5, k_cot(vector::norm(r)))).collect();
        let ainv: Vec<Mat3> = rv
            .iter()
            .map(|r| {
                let x = vector::norm(r);
                jacobian_matrix(r, -k_cos(x), k_sin(x))
            })
            .collect();
        let sub: Vec<Mat3> = (0..m).map(|r| mat_scale(&ainv[r], 2.0 / dt[r])).collect();
        let sup: Vec<Mat3> = (0..m).map(|r| mat_scale(&a[r + 1], 2.0 / dt[r + 1])).collect();
        let diag: Vec<f64> = (0..m).map(|r| 4.0 * (1.0 / dt[r] + 1.0 / dt[r + 1])).collect();
        let system = BlockTridiagonal::new(sub, &diag, &sup)?;
        let mut b0: Vec<Vec3> = (0..m)
            .map(|r| {
                let (h0, h1) = (dt[r], dt[r + 1]);
                vector::scale(
                    &axpy(1.0 / (h0 * h0), &rv[r], &vector::scale(&rv[r + 1], 1.0 / (h1 * h1))),
                    6.0,
                )
            })
            .collect();
        b0[0] = axpy(-2.0 / dt[0], &matrix::mul_vec(&ainv[0], first), &b0[0]);
        b0[m - 1] =
            axpy(-2.0 / dt[ns - 1], &matrix::mul_vec(&a[ns - 1], &rates[ns - 1]), &b0[m - 1]);
        for _ in 0..SPLINE_MAX_ITER {
            let b: Vec<Vec3> = (0..m)
                .map(|r| {
                    vector::sub(
                        &b0[r],
                        &accel_nonlinear(&rv[r], &matrix::mul_vec(&a[r], &rates[r])),
                    )
                })
                .collect();
            if !b.as_flattened().iter().all(|x| x.is_finite()) {
                return Err(diverged());
            }
            let new = system.solve(&b);
            let mut converged = true;
            for r in 0..m {
                for k in 0..3 {
                    // Written so that NaN never converges, as numpy's `all(delta < tol)`.
                    converged &=
                        (new[r][k] - rates[r][k]).abs() < SPLINE_TOL * (1.0 + new[r][k].abs());
                }
                rates[r] = new[r];
            }
            if converged {
                break;
            }
        }
        let rvdot: Vec<Vec3> = (0..ns).map(|k| matrix::mul_vec(&a[k], &rates[k])).collect();
        if !rates.as_flattened().iter().chain(rvdot.as_flattened()).all(|x| x.is_finite()) {
            return Err(diverged());
        }
        Ok(rvdot)
    }

    /// The keyframe times.
    #[must_use]
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The keyframe quaternions, as given to [`RotationSplineTable::new`].
    #[must_use]
    pub fn quats(&self) -> &[Quat] {
        &self.quats
    }

    /// Per segment `[c0, c1, c2]` with `r_i(s) = ((c0 s + c1) s + c2) s`; `c2` is the
    /// angular rate at the segment start.
    #[must_use]
    pub fn coefficients(&self) -> &[[Vec3; 3]] {
        &self.coeffs
    }

    /// Evaluates at the query times `t`: [`SplineOrder::Rotation`] gives rotations (4
    /// numbers per time, `normalize(q_i exp(r_i(s)))`), [`SplineOrder::Rate`] the
    /// angular rate `J_r(r) r'` and [`SplineOrder::Acceleration`] the angular
    /// acceleration `J_r(r) r'' + (quadratic term)` (3 numbers each, rad/s and
    /// rad/s^2, as scipy: body-frame, i.e. `2 vec(q* dq/dt)` for the interpolated
    /// `q`); [`SplineOrder::width`] numbers per time in `out`. Times outside the
    /// keyframes extrapolate; NaN times give NaN. The segment of a time equal to an
    /// interior knot is the one starting there (`r = 0` exactly, so the spline passes
    /// through the keyframe rotations exactly, up to normalisation). Parallel over
    /// queries above [`crate::batch::PAR_THRESHOLD`].
    pub fn eval(&self, t: &[f64], order: SplineOrder, out: &mut [f64]) -> Result<()> {
        let times = &self.times[..];
        let knots = Keyed {
            times,
            payload: [
                (self.coeffs.as_flattened().as_flattened(), 9, 1),
                (self.quats.as_flattened(), 4, 1),
            ],
            settled_reads_payload_only: false,
        };
        let locate = |x: f64, cur: &mut Cursor| {
            let i = cur.right(times, x);
            (i, x - times[i])
        };
        match order {
            SplineOrder::Rotation => for_queries::<4, _, _>(&knots, &[], t, out, |_, x, cur| {
                let (i, s) = locate(x, cur);
                let [c0, c1, c2] = &self.coeffs[i];
                let r: Vec3 = std::array::from_fn(|k| ((c0[k] * s + c1[k]) * s + c2[k]) * s);
                Ok(quaternion::mul_normalized(&self.quats[i], &rotvec::to_quat(&r)))
            }),
            SplineOrder::Rate => for_queries::<3, _, _>(&knots, &[], t, out, |_, x, cur| {
                let (i, s) = locate(x, cur);
                let [c0, c1, c2] = &self.coeffs[i];
                let r: Vec3 = std::array::from_fn(|k| ((c0[k] * s + c1[k]) * s + c2[k]) * s);
                let d: Vec3 = std::array::from_fn(|k| (3.0 * c0[k] * s + 2.0 * c1[k]) * s + c2[k]);
                Ok(rotvec_dot_to_rate(&r, &d))
            }),
            SplineOrder::Acceleration => {
                for_queries::<3, _, _>(&knots, &[], t, out, |_, x, cur| {
                    let (i, s) = locate(x, cur);
                    let [c0, c1, c2] = &self.coeffs[i];
                    let r: Vec3 = std::array::from_fn(|k| ((c0[k] * s + c1[k]) * s + c2[k]) * s);
                    let d: Vec3 =
                        std::array::from_fn(|k| (3.0 * c0[k] * s + 2.0 * c1[k]) * s + c2[k]);
                    let dd: Vec3 = std::array::from_fn(|k| 6.0 * c0[k] * s + 2.0 * c1[k]);
                    Ok(vector::add(&rotvec_dot_to_rate(&r, &dd), &accel_nonlinear(&r, &d)))
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::keyframes;
    use super::super::{quat_at, slerp, SlerpTable};
    use super::*;
    use crate::support::{close, rotation_angle};

    /// The rotations, rates and accelerations of `sp` at the times `t`.
    fn eval_all(sp: &RotationSplineTable, t: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (mut q, mut w, mut a) =
            (vec![0.0; 4 * t.len()], vec![0.0; 3 * t.len()], vec![0.0; 3 * t.len()]);
        sp.eval(t, SplineOrder::Rotation, &mut q).unwrap();
        sp.eval(t, SplineOrder::Rate, &mut w).unwrap();
        sp.eval(t, SplineOrder::Acceleration, &mut a).unwrap();
        (q, w, a)
    }

    #[test]
    fn rate_maps_are_inverse_and_tables_are_sync() {
        fn is_sync<T: Sync + Send>() {}
        is_sync::<SlerpTable>();
        is_sync::<RotationSplineTable>();
        for r in [[0.0, 0.0, 0.0], [1e-7, -2e-7, 0.0], [0.3, -0.2, 0.9], [1.5, 2.0, -1.0]] {
            let w = [0.4, -1.3, 0.8];
            let d = rate_to_rotvec_dot(&r, &w);
            assert!(close(&rotvec_dot_to_rate(&r, &d), &w, 1e-14));
            let x = vector::norm(&r);
            let a = jacobian_matrix(&r, 0.5, k_cot(x));
            assert!(close(&matrix::mul_vec(&a, &w), &d, 1e-14));
        }
    }

    #[test]
    fn spline_two_keyframes_is_slerp() {
        let (times, quats) = keyframes(2);
        let sp = RotationSplineTable::new(&times, &quats).unwrap();
        let t = [times[0], 0.2, times[1]];
        let mut out = vec![0.0; 12];
        sp.eval(&t, SplineOrder::Rotation, &mut out).unwrap();
        for (k, &x) in t.iter().enumerate() {
            let a = (x - times[0]) / (times[1] - times[0]);
            let want = slerp(&quat_at(&quats, 0), &quat_at(&quats, 1), a, true);
            assert!(rotation_angle(arr::<4>(&out[4 * k..4 * k + 4]), &want) < 1e-15);
        }
        let mut w = vec![0.0; 9];
        sp.eval(&t, SplineOrder::Rate, &mut w).unwrap();
        // Body-frame rate J_r(r) r' with r' = rv / dt parallel to r: constant rv / dt.
        let rv = relative_rotvec(&quat_at(&quats, 0), &quat_at(&quats, 1));
        let body = vector::scale(&rv, 1.0 / (times[1] - times[0]));
        for k in 0..3 {
            assert!(close(&w[3 * k..3 * k + 3], &body, 1e-15), "{w:?} {body:?}");
        }
        assert!(SplineOrder::from_index(3).is_err());
        assert_eq!(SplineOrder::from_index(2), Ok(SplineOrder::Acceleration));
    }

    #[test]
    fn spline_passes_through_keyframes_and_is_c2() {
        let (times, quats) = keyframes(9);
        let sp = RotationSplineTable::new(&times, &quats).unwrap();
        let mut out = vec![0.0; 4 * times.len()];
        sp.eval(&times, SplineOrder::Rotation, &mut out).unwrap();
        for i in 0..times.len() {
            assert!(
                rotation_angle(arr::<4>(&out[4 * i..4 * i + 4]), &quat_at(&quats, i)) < 1e-14,
                "{i}"
            );
        }
        // Rate and acceleration continuous at interior knots; the rotation too.
        for (i, &ti) in times.iter().enumerate().take(times.len() - 1).skip(1) {
            let h = 1e-7;
            let (q, w, a) = eval_all(&sp, &[ti - h, ti + h]);
            assert!(rotation_angle(arr::<4>(&q[..4]), arr::<4>(&q[4..])) < 1e-5);
            // Rates are in the body frame of the interpolated rotation, continuous too.
            assert!(close(&w[..3], &w[3..], 1e-5), "rate {i}: {w:?}");
            assert!(close(&a[..3], &a[3..], 1e-5), "accel {i}: {a:?}");
        }
    }

    #[test]
    fn spline_rate_matches_finite_difference() {
        let (times, quats) = keyframes(6);
        let sp = RotationSplineTable::new(&times, &quats).unwrap();
        let t = 1.3;
        let h = 1e-6;
        let mut q = vec![0.0; 8];
        sp.eval(&[t - h, t + h], SplineOrder::Rotation, &mut q).unwrap();
        let mut w = vec![0.0; 3];
        sp.eval(&[t], SplineOrder::Rate, &mut w).unwrap();
        // Body rate 2 vec(q* dq/dt) by central differences.
        let dq = quaternion::scale(
            &quaternion::sub(arr::<4>(&q[4..]), arr::<4>(&q[..4])),
            1.0 / (2.0 * h),
        );
        let mid =
            quaternion::normalize(&quaternion::add(arr::<4>(&q[..4]), arr::<4>(&q[4..]))).unwrap();
        let wq = quaternion::scale(&quaternion::mul(&quaternion::conj(&mid), &dq), 2.0);
        let wb = [wq[0], wq[1], wq[2]];
        assert!(close(&wb, &w, 1e-7), "{wb:?} {w:?}");
    }

    #[test]
    fn spline_extrapolates_and_nan() {
        let (times, quats) = keyframes(5);
        let sp = RotationSplineTable::new(&times, &quats).unwrap();
        let mut out = vec![0.0; 12];
        sp.eval(&[times[0] - 1.0, times[4] + 1.0, f64::NAN], SplineOrder::Rotation, &mut out)
            .unwrap();
        assert!(out[..8].iter().all(|x| x.is_finite()));
        assert!(out[8..].iter().all(|x| x.is_nan()));
    }

    #[test]
    fn spline_scipy_reference() {
        // scipy 1.17: RotationSpline([0, 10, 20, 40],
        //   Rotation.from_euler('XYZ', [[-10,20,30],[0,15,40],[-30,45,30],[20,45,90]], degrees=True))
        // evaluated at [0, 5, 10, 17.5, 33, 40, -3, 45] (the last two extrapolate).
        let times = [0.0, 10.0, 20.0, 40.0];
        let quats = [
            -0.03813457647485015,
            0.18930785741199999,
            0.2392983377447303,
            0.9515485246437885,
            0.044642586970855824,
            0.12265449964846552,
            0.3390941135865684,
            0.9316534201490776,
            -0.13529902503654923,
            0.41893669686035134,
            0.13529902503654923,
            0.8876262680160252,
            0.3799281965909152,
            0.15304591873303097,
            0.6903455270798546,
            0.5963678105290181,
        ];
        let sp = RotationSplineTable::new(&times, &quats).unwrap();
        let (q, w, a) = eval_all(&sp, &[0.0, 5.0, 10.0, 17.5, 33.0, 40.0, -3.0, 45.0]);
        let q_ref = [
            -0.038134576474850156,
            0.189307857412,
            0.23929833774473033,
            0.9515485246437886,
            0.02353874151630668,
            0.13021767867996387,
            0.312084611392901,
            0.9407935369350559,
            0.044642586970855824,
            0.12265449964846552,
            0.3390941135865684,
            0.9316534201490776,
            -0.103000817456147,
            0.3518547248163683,
            0.17520981576064593,
            0.9137234837131437,
            0.16309772476573883,
            0.33163448771134213,
            0.48706701392727236,
            0.7913175232993677,
            0.37992819659091526,
            0.15304591873303086,
            0.6903455270798546,
            0.5963678105290184,
            -0.043995153722068615,
            0.18479216901524795,
            0.2300621921211454,
            0.9544567399709768,
            0.44301480432749774,
            0.12151891105599782,
            0.7391635434405851,
            0.49255283315680126,
        ];
        let w_ref = [
            0.008664413165972181,
            -0.016714697495089994,
            0.022651785067488026,
            0.012168113651269859,
            -0.028750990034320814,
            0.032571093659041116,
            -0.00328951171061487,
            0.03111287517358419,
            -0.018048098782827655,
            -0.00909275975710134,
            0.07660852107900896,
            -0.04449170861172468,
            0.013460264752878606,
            -0.052034561882395705,
            0.11472404886601135,
            0.017071536900992515,
            -0.029568769275805977,
            0.08134316884595284,
            -0.0038360281632283545,
            0.025187919959540273,
            -0.011735034814069992,
            0.02310984835636412,
            0.008401079189573068,
            0.009575290741551449,
        ];
        let a_ref = [
            0.0028029603882381436,
            -0.00962903403138465,
            0.007935446873242474,
            -0.0012976289994979435,
            0.004801254645470002,
            -0.004018227709836113,
            -0.004767955005919851,
            0.019144339931757,
            -0.01625945678293212,
            0.0024784864459624634,
            -0.006965288822415918,
            0.009434262097529322,
            0.0002337940833889713,
            4.695111982356312e-06,
            0.0006235558236911409,
            0.0007930003429164275,
            0.005977023974677798,
            -0.010338173914736347,
            0.005567939634806653,
            -0.01830945668521292,
            0.014969990495459436,
            0.0019727261253288247,
            0.009152031480209865,
            -0.018284355942833463,
        ];
        let err =
            |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err(&q, &q_ref) < 1e-14, "{}", err(&q, &q_ref));
        assert!(err(&w, &w_ref) < 1e-15, "{}", err(&w, &w_ref));
        assert!(err(&a, &a_ref) < 1e-15, "{}", err(&a, &a_ref));
    }
}
