//! SO(3) Jacobians and the series behind them, shared by the rigid transforms
//! ([`crate::rigid`]: the SE(3) exponential and logarithm) and the rotation spline
//! ([`crate::interpolation`]).
//!
//! Every SO(3) Jacobian has the form `I + a [r]x + b [r]x^2` with coefficients that
//! are smooth functions of the angle `|r|` ([`k_cos`], [`k_sin`], [`k_cot`]). Their
//! closed forms cancel catastrophically at small angles, so below [`SERIES_BELOW`]
//! they are evaluated from Taylor series: exact to rounding at every angle.

use crate::{fastmath, quaternion, vector, Mat3, Vec3};

/// Evaluates `sum c[k] x2^k` by Horner's rule.
#[must_use]
#[inline(always)]
pub(crate) fn poly(c: &[f64], x2: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ck| acc * x2 + ck)
}

/// Below this angle the Jacobian factors use their Taylor series; the series are
/// truncated where the next term is below 1e-18 relative at this angle, and the
/// closed forms lose at most ~60 ulp to cancellation above it.
pub(crate) const SERIES_BELOW: f64 = 1.0;

/// The series `sum c[k] x^(2k)` ([`poly`]) for `|x|` below [`SERIES_BELOW`], the closed
/// form `closed(x)` above.
#[inline(always)]
fn series_or(x: f64, c: &[f64], closed: impl FnOnce(f64) -> f64) -> f64 {
    if x.abs() < SERIES_BELOW {
        poly(c, x * x)
    } else {
        closed(x)
    }
}

/// Series of `(x - sin x) / x^3` in `x^2`.
const K_SIN: [f64; 9] = [
    1.0 / 6.0,
    -1.0 / 120.0,
    1.0 / 5040.0,
    -1.0 / 362880.0,
    1.0 / 39916800.0,
    -1.0 / 6227020800.0,
    1.0 / 1307674368000.0,
    -1.0 / 355687428096000.0,
    1.0 / 121645100408832000.0,
];

/// `|B_2n| / (2n)!` for `n = 1..12`: the series of `(1 - (x/2) cot(x/2)) / x^2` in `x^2`.
const K_COT: [f64; 12] = [
    0.08333333333333333,
    0.001388888888888889,
    3.306878306878307e-05,
    8.267195767195768e-07,
    2.08767569878681e-08,
    5.284190138687493e-10,
    1.3382536530684679e-11,
    3.3896802963225827e-13,
    8.586062056277845e-15,
    2.174868698558062e-16,
    5.5090028283602295e-18,
    1.3954464685812522e-19,
];

/// `(1 - cos x) / x^2`, computed as `sinc(x/2)^2 / 2`: no cancellation at any `x`,
/// relative error a few ulp; `k_cos(0) = 1/2`.
#[must_use]
#[inline(always)]
pub fn k_cos(x: f64) -> f64 {
    let s = quaternion::sinc(0.5 * x);
    0.5 * s * s
}

/// `(x - sin x) / x^3`; `k_sin(0) = 1/6`. Taylor series below |x| = 1, closed form
/// above; relative error below ~1e-14 everywhere.
#[must_use]
#[inline(always)]
pub fn k_sin(x: f64) -> f64 {
    series_or(x, &K_SIN, |x| (x - x.sin()) / (x * x * x))
}

/// `(1 - (x/2) cot(x/2)) / x^2`; `k_cot(0) = 1/12`, `k_cot(pi) = 1/pi^2`, poles at
/// `x = +-2 pi`. Bernoulli series below |x| = 1, closed form above; relative error
/// below ~1e-14 on `(-2 pi, 2 pi)` away from the poles.
#[must_use]
#[inline(always)]
pub fn k_cot(x: f64) -> f64 {
    series_or(x, &K_COT, |x| {
        let h = 0.5 * x;
        (1.0 - h * h.cos() / h.sin()) / (x * x)
    })
}

/// `(a k_cos(a), a^2 k_sin(a)) = ((1 - cos a) / a, 1 - sin(a) / a)` for `a >= 0`: the
/// left Jacobian's factors on the unit axis, bounded for every angle (both `0` at
/// `a = 0`, the second tends to 1 as `a` grows), so nothing overflows for huge `a`.
#[inline(always)]
fn axis_jacobian_factors(a: f64) -> (f64, f64) {
    let f2 = if a < SERIES_BELOW { a * a * poly(&K_SIN, a * a) } else { 1.0 - a.sin() / a };
    (a * k_cos(a), f2)
}

/// The unit axis `r / |r|` and the angle `|r|` of a rotation vector; the zero vector
/// gives the axis `0` (every Jacobian below is the identity there).
#[inline(always)]
fn axis_angle(r: &Vec3) -> (Vec3, f64) {
    let a = vector::norm(r);
    // a division (not a reciprocal, which overflows for subnormal `a`)
    let n = if a > 0.0 { [r[0] / a, r[1] / a, r[2] / a] } else { [0.0; 3] };
    (n, a)
}

/// `v + k1 [n]x v + k2 [n]x^2 v` for a unit (or zero) axis `n`, linear in `v` and
/// scale-invariant: `v` is rescaled by an exact power of two
/// ([`fastmath::rescale`]) when its largest component is outside `[2^-500, 2^500]`,
/// so the cross products neither overflow (`|v|` up to `f64::MAX`) nor lose the
/// precision of subnormal components; the result is scaled back.
#[inline(always)]
fn jacobian_on_axis(n: &Vec3, k1: f64, k2: f64, v: &Vec3) -> Vec3 {
    let (f, g) = fastmath::rescale(fastmath::max_abs(v));
    let v = vector::scale(v, f);
    let c1 = vector::cross(n, &v);
    let c2 = vector::cross(n, &c1);
    std::array::from_fn(|k| (v[k] + k1 * c1[k] + k2 * c2[k]) * g)
}

/// `J_l(r) v` with the left Jacobian of SO(3), `J_l(r) = I + k_cos(|r|) [r]x +
/// k_sin(|r|) [r]x^2` (the matrix `V` of the SE(3) exponential: a screw motion by
/// exponential coordinates `(r, v)` translates by `J_l(r) v`). `J_l(0) = I`; exact
/// to rounding at small `|r|`. Evaluated on the unit axis `n = r / |r|` as `v + (1 -
/// cos a) / a [n]x v + (1 - sin(a) / a) [n]x^2 v` with `v` rescaled by a power of
/// two, so neither a huge `|r|` nor a huge or subnormal `v` overflows or underflows
/// an intermediate: the result is finite whenever it is representable.
#[must_use]
#[inline(always)]
pub fn left_jacobian_apply(r: &Vec3, v: &Vec3) -> Vec3 {
    let (n, a) = axis_angle(r);
    let (k1, k2) = axis_jacobian_factors(a);
    jacobian_on_axis(&n, k1, k2, v)
}

/// `J_l(r)^-1 v = v - [r]x v / 2 + k_cot(|r|) [r]x^2 v`, the inverse of
/// [`left_jacobian_apply`] for `|r| < 2 pi` (singular at `2 pi`). Evaluated on the
/// unit axis as `v - (a / 2) [n]x v + a^2 k_cot(a) [n]x^2 v` (`a^2 k_cot(a) <= 1` for
/// `a <= pi`), scale-invariant in `v` as [`left_jacobian_apply`].
#[must_use]
#[inline(always)]
pub fn left_jacobian_inv_apply(r: &Vec3, v: &Vec3) -> Vec3 {
    let (n, a) = axis_angle(r);
    jacobian_on_axis(&n, -0.5 * a, a * a * k_cot(a), v)
}

/// The matrix `I + a [r]x + b [r]x^2` (all SO(3) Jacobians have this form; `[r]x^2
/// = r r^T - |r|^2 I`).
#[must_use]
#[inline]
pub fn jacobian_matrix(r: &Vec3, a: f64, b: f64) -> Mat3 {
    let s = vector::skew(r);
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let s2 = r[i] * r[j] - if i == j { vector::dot(r, r) } else { 0.0 };
            m[i][j] = if i == j { 1.0 } else { 0.0 } + a * s[i][j] + b * s2;
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matrix;
    use crate::support::close;

    #[test]
    fn series_match_closed_forms_at_switch() {
        for x in [0.999_999f64, 1.0, 1.000_001] {
            let (c, s) = (x.cos(), x.sin());
            assert!(((1.0 - c) / (x * x) - k_cos(x)).abs() < 1e-15);
            assert!(((x - s) / (x * x * x) - k_sin(x)).abs() < 1e-15);
            let h = 0.5 * x;
            assert!(((1.0 - h / h.tan()) / (x * x) - k_cot(x)).abs() < 1e-15);
        }
        assert_eq!(k_cos(0.0), 0.5);
        assert_eq!(k_sin(0.0), 1.0 / 6.0);
        assert_eq!(k_cot(0.0), 1.0 / 12.0);
        let pi = std::f64::consts::PI;
        assert!((k_cot(pi) - 1.0 / (pi * pi)).abs() < 1e-16);
    }

    #[test]
    fn jacobian_inverse_pair() {
        for r in [[0.0, 0.0, 0.0], [1e-9, 2e-9, -1e-9], [0.3, -0.2, 0.5], [2.0, 1.0, -1.5]] {
            let v = [0.7, -1.1, 2.3];
            let back = left_jacobian_inv_apply(&r, &left_jacobian_apply(&r, &v));
            assert!(close(&back, &v, 1e-14), "{r:?}: {back:?}");
            let m = jacobian_matrix(&r, k_cos(vector::norm(&r)), k_sin(vector::norm(&r)));
            assert!(close(&matrix::mul_vec(&m, &v), &left_jacobian_apply(&r, &v), 1e-14));
        }
    }
}
