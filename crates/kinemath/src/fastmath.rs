//! Branch-free `f64` elementary functions for the batch kernels.
//!
//! libm's `atan2` and `sin_cos` are opaque calls, so a loop that uses them runs one
//! element at a time. The functions here are plain arithmetic with selects instead of
//! branches, `#[inline(always)]`, so the loops in [`crate::batch`] vectorize (see
//! `batch::simd`). They use no FMA (Rust never contracts `a * b + c`), so every
//! build and every instruction set gives bit-identical results.
//!
//! Accuracy, measured against mpmath at 50 digits (`tools/fit_fastmath.py check`)
//! and against libm in the tests below: at most 2 ulp of the correctly rounded
//! result over the stated domains (the measured maxima are in the function docs).
//! The polynomial coefficients and split constants come from
//! `crates/kinemath/tools/fit_fastmath.py fit` (weighted Remez fits of the relative
//! error, computed with mpmath; the file documents the method).
//!
//! Where a branch-free form cannot cover every input at full speed (`sin_cos` beyond
//! [`SIN_COS_MAX`], norms that would need rescaling), it returns NaN instead: the
//! [`Flavour`] trait lets an element function be written once and run as [`Fast`] in
//! the vectorized loop and as [`Full`] for the few elements that came out NaN (see
//! `batch::map_checked`).

use std::f64::consts::FRAC_2_PI;

/// `if c { a } else { b }` with both computed: a select, which vectorizes.
#[must_use]
#[inline(always)]
pub(crate) fn select(c: bool, a: f64, b: f64) -> f64 {
    if c {
        a
    } else {
        b
    }
}

/// `c[0] + c[1] x + ... + c[5] x^5` by Estrin's scheme: pairs `c[2i] + c[2i+1] x`,
/// then pairs of those with `x^2`, `x^4`. A dependency chain of three multiply-adds
/// instead of Horner's five, so that the vectorized loops are not bound by latency.
#[inline(always)]
fn poly6(x: f64, c: &[f64; 6]) -> f64 {
    let x2 = x * x;
    let (p0, p1, p2) = (c[0] + c[1] * x, c[2] + c[3] * x, c[4] + c[5] * x);
    (p0 + p1 * x2) + p2 * (x2 * x2)
}

/// [`poly6`] for 13 coefficients: four levels instead of twelve.
#[inline(always)]
fn poly13(x: f64, c: &[f64; 13]) -> f64 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let p = |i: usize| c[i] + c[i + 1] * x;
    let q0 = p(0) + p(2) * x2;
    let q1 = p(4) + p(6) * x2;
    let q2 = p(8) + p(10) * x2;
    (q0 + q1 * x4) + (q2 + c[12] * x4) * (x4 * x4)
}

/// `(s, e)` with `s = fl(a + b)` and `s + e = a + b` exactly (Knuth's TwoSum).
#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

// ------------------------------------------------------------------------ atan2

/// Arguments `t = min/max` above this are reduced with `atan(t) = pi/4 + atan((t-1)/(t+1))`;
/// then the reduced result is at least `atan(9/16) > 1/2`, and `t - 1` is exact.
const ATAN_SPLIT: f64 = 9.0 / 16.0;
/// pi/4 rounded to a double (`0x1.921fb54442d18p-1`, whose last three bits are zero,
/// so `k * PI4_HI` is exact for `k <= 4`) and the rest of pi/4.
const PI4_HI: f64 = std::f64::consts::FRAC_PI_4;
const PI4_LO: f64 = 3.061616997868383e-17; // 0x1.1a62633145c07p-55
/// `atan(t) = t + t s P(s)`, `s = t^2`, `t <= 9/16`: relative error <= 2^-57.8.
const ATAN_P: [f64; 13] = [
    -0.3333333333333302,   // -0x1.555555555551dp-2
    0.1999999999992086,    // 0x1.9999999992a38p-3
    -0.14285714278699005,  // -0x1.2492492229371p-3
    0.11111110797113383,   // 0x1.c71c70ef55614p-4
    -0.09090900773247179,  // -0x1.745d00f1f6e58p-4
    0.07692165459970059,   // 0x1.3b12336dc23d9p-4
    -0.06665013079532192,  // -0x1.10ffba40a3f6ap-4
    0.058688693979733524,  // 0x1.e0c71ca93689fp-5
    -0.051847247349908136, // -0x1.a8bb8ef82ce07p-5
    0.044344438044379986,  // 0x1.6b4506e51f9f8p-5
    -0.03369213166706601,  // -0x1.140185748ff85p-5
    0.019235868126096043,  // 0x1.3b291420c0889p-6
    -0.005839009768687785, // -0x1.7eaa53ff5eaffp-8
];

/// `atan2(y, x)`: the angle of the point `(x, y)` in `[-pi, pi]`, for every pair of
/// `f64` including the IEEE special cases (`atan2(+-0, -0) = +-pi`,
/// `atan2(+-0, +0) = +-0`, `atan2(y, +-0) = +-pi/2`, infinities; NaN in gives NaN).
///
/// Accuracy: at most 2 ulp of the correctly rounded result everywhere; measured max
/// 1.46 ulp against mpmath (200,000 random and adversarial points, all magnitudes
/// from subnormal to `f64::MAX`), 1 ulp from libm (10^6 points). The largest errors
/// are for results just below 1/2 (`t` just above 1/2), where the rounding of
/// `t = min/max` counts double. Method: `t` (one division), for `t > 9/16` reduced
/// with `atan(t) = pi/4 + atan((t-1)/(t+1))`, a degree-27 odd minimax polynomial, and
/// the octant constant `k pi/4` added in double-length arithmetic.
#[must_use]
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    atan2_of_abs(y.abs(), x.abs(), x.is_sign_negative()).copysign(y)
}

/// [`atan2`] in the first quadrant: `atan2(y, x)` for `y >= 0` and `x >= 0` (`x =
/// -0` taken as `+0`), bit for bit, and NaN if either is NaN. The angle of a
/// rotation from `(|v|, w)` or `(|v|, |w|)`, without [`atan2`]'s signs.
#[must_use]
#[inline(always)]
pub fn atan2_first_quadrant(y: f64, x: f64) -> f64 {
    atan2_of_abs(y, x, false)
}

/// `|atan2(y, x)|` from `ay = |y|`, `ax = |x|` and the sign of `x` ([`atan2`]).
#[inline(always)]
fn atan2_of_abs(ay: f64, ax: f64, neg_x: bool) -> f64 {
    let swap = ay > ax;
    let (mn, mx) = (select(swap, ax, ay), select(swap, ay, ax));
    // Scaled by a power of two: halved above 1 so that mn + mx cannot overflow, raised
    // from the subnormal range so that the split test below is not rounded. Exact
    // except that halving may round a subnormal mn, by at most one ulp of the (then
    // subnormal) result.
    let f = select(mx > 1.0, 0.5, select(mx < 1e-290, 4.149515568880993e180, 1.0)); // 2^600
    let (mn, mx) = (mn * f, mx * f);
    // Both zero (0/0) and both infinite (inf/inf) are the limits t = 0 and t = 1,
    // that is u = 0 unreduced and reduced.
    let zero = ax + ay == 0.0; // both zero (NaN is not)
    let both_inf = (ax == f64::INFINITY) & (ay == f64::INFINITY);
    let reduce = (mn > ATAN_SPLIT * mx) | both_inf;
    // (mn - mx) / (mn + mx) is (t - 1) / (t + 1), with mn - mx exact (Sterbenz).
    let u = select(reduce, mn - mx, mn) / select(reduce, mn + mx, mx);
    let u = select(zero | both_inf, 0.0, u);
    let s = u * u;
    // |atan2| = k pi/4 + sigma * atan(u) with, by octant,
    //   x >= 0, !swap: k = 0 (+1), sigma = +1      x >= 0, swap: k = 2 (-1), sigma = -1
    //   x < 0,   swap: k = 2 (+1), sigma = +1      x < 0, !swap: k = 4 (-1), sigma = -1
    // where (+-1) is added when reduced (the pi/4 of the reduction).
    let flip = neg_x != swap;
    let k =
        select(swap, 2.0, select(neg_x, 4.0, 0.0)) + select(reduce, select(flip, -1.0, 1.0), 0.0);
    let v = f64::from_bits(u.to_bits() ^ ((flip as u64) << 63)); // sigma * u
    let c_hi = k * PI4_HI;
    // Fast2Sum: |c_hi| >= |v| whenever c_hi != 0 (|v| <= 9/16), exact when c_hi == 0.
    let hi = c_hi + v;
    let lo = (v - (hi - c_hi)) + k * PI4_LO;
    hi + (lo + v * s * poly13(s, &ATAN_P))
}

// ---------------------------------------------------------------------- sin_cos

/// Largest `|x|` for which [`sin_cos_or_nan`] computes `sin` and `cos`: rotation
/// half-angles of up to 8192 radians (about 1300 turns).
pub const SIN_COS_MAX: f64 = 8192.0;
/// pi/2 in Cody-Waite parts: two of 39 bits (`k * part` is exact for `|k| < 2^14`,
/// and `|k| <= 5215` here) and the next 53 bits; `pi/2 - sum = 2.1e-40`. Over
/// `|x| <= SIN_COS_MAX` no double is closer than 2^-60.5 to a multiple of pi/2, so
/// the reduced argument has relative error below 2^-57.
const PIO2_1: f64 = 1.5707963267923333; // 0x1.921fb54440000p+0
const PIO2_2: f64 = 2.5633441515905732e-12; // 0x1.68c234c4c4000p-39
const PIO2_3: f64 = 3.9455541665632055e-24; // 0x1.3145c06e0e689p-78
/// Adding and subtracting this rounds to an integer (for |values| < 2^51), and the
/// low bits of the sum are that integer in two's complement.
const ROUND_MAGIC: f64 = 6755399441055744.0; // 1.5 * 2^52
/// `sin(r) = r + r z S(z)`, `z = r^2`, `|r| <= pi/4`: relative error <= 2^-57.9.
const SIN_S: [f64; 6] = [
    -0.1666666666666663,     // -0x1.5555555555548p-3
    0.00833333333332184,     // 0x1.111111110f730p-7
    -0.00019841269829358528, // -0x1.a01a019be9217p-13
    2.755731353851444e-06,   // 0x1.71de35552b55dp-19
    -2.5050734389349813e-08, // -0x1.ae5e4b83eb3e3p-26
    1.589543329946712e-10,   // 0x1.5d8b559851df2p-33
];
/// `cos(r) = 1 - z/2 + z^2 C(z)`, `|r| <= pi/4`: relative error <= 2^-63.9.
const COS_C: [f64; 6] = [
    0.041666666666666595,    // 0x1.555555555554bp-5
    -0.0013888888888873342,  // -0x1.6c16c16c15015p-10
    2.480158728900208e-05,   // 0x1.a01a019c8f254p-16
    -2.7557314217038855e-07, // -0x1.27e4f7f19148ap-22
    2.087570539602735e-09,   // 0x1.1ee9dbcefbc1cp-29
    -1.1358749239764857e-11, // -0x1.8fa6848725f8dp-37
];

/// `(sin x, cos x)` for `|x| <= SIN_COS_MAX`, and `(NaN, NaN)` for every other `x`
/// (larger, infinite or NaN), branch-free: batch kernels use it in their vectorized
/// loop and recompute the (rare) elements with NaN output with [`sin_cos`].
///
/// Accuracy: at most 2 ulp of the correctly rounded results on the whole range;
/// measured max 0.77 ulp (sin) and 0.82 ulp (cos) against mpmath, 1 ulp from libm,
/// including the doubles nearest to every multiple of pi/2 in range (where `sin` or
/// `cos` is tiny); `sin(+-0) = +-0`, `cos(0) = 1`, and `sin(x) = x` for tiny `x`.
/// Method: `x = k pi/2 + r` with `r` in double-length arithmetic (three-part pi/2),
/// minimax polynomials for `|r| <= pi/4`, and the quadrant `k mod 4` applied by
/// swapping and sign flips.
#[must_use]
#[inline(always)]
pub fn sin_cos_or_nan(x: f64) -> (f64, f64) {
    let kr = x * FRAC_2_PI + ROUND_MAGIC;
    let quadrant = kr.to_bits();
    let k = kr - ROUND_MAGIC;
    // r = x - k pi/2 as r + rl: x - k PIO2_1 and k PIO2_2 are exact, the sum of those
    // two exactly r + l; rl = l - k PIO2_3 is below 2^-52 |r| + 2^-65.5 and so below
    // 0.04 |r| (|r| >= 2^-60.5), small enough for the first-order corrections below.
    let (r, l) = two_sum(x - k * PIO2_1, -(k * PIO2_2));
    let rl = l - k * PIO2_3;
    let z = r * r;
    let hz = 0.5 * z;
    // sin(r + rl) = sin r + rl cos r, cos(r + rl) = cos r - rl sin r, to first order.
    let sin_r = r + (rl + (z * r * poly6(z, &SIN_S) - hz * rl));
    let w = 1.0 - hz;
    let cos_r = w + (((1.0 - w) - hz) + (z * z * poly6(z, &COS_C) - r * rl));
    // sin x = [s, c, -s, -c][k mod 4], cos x = [c, -s, -c, s][k mod 4]
    let odd = quadrant & 1 == 1;
    let s = select(odd, cos_r, sin_r);
    let c = select(odd, sin_r, cos_r);
    let s = f64::from_bits(s.to_bits() ^ ((quadrant & 2) << 62));
    let c = f64::from_bits(c.to_bits() ^ ((quadrant.wrapping_add(1) & 2) << 62));
    let s = select(x == 0.0, x, s); // keeps the sign of -0
    let ok = x.abs() <= SIN_COS_MAX;
    (select(ok, s, f64::NAN), select(ok, c, f64::NAN))
}

/// `(sin x, cos x)` for every `x`: [`sin_cos_or_nan`] for `|x| <= SIN_COS_MAX`
/// (bit-identical results), libm beyond. This one branches, so it suits scalar code
/// and the fallback of the batch kernels, not their vectorized loops.
#[must_use]
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= SIN_COS_MAX {
        sin_cos_or_nan(x)
    } else {
        x.sin_cos()
    }
}

// ------------------------------------------------------------------------- norm

/// `2^600`, `2^-600`: the rescaling factors of [`rescale`].
const TWO_600: f64 = 4.149515568880993e180;
const TWO_M600: f64 = 2.409919865102884e-181;
/// Magnitudes outside `[2^-500, 2^500]` are rescaled by [`rescale`].
const TWO_500: f64 = 3.273390607896142e150;
const TWO_M500: f64 = 3.054936363499605e-151;

/// The largest `|a_i|`, branch-free (NaN components may or may not be ignored; the
/// callers propagate NaN through their arithmetic anyway).
#[must_use]
#[inline(always)]
pub fn max_abs<const N: usize>(a: &[f64; N]) -> f64 {
    let mut m = a[0].abs();
    for x in &a[1..] {
        let x = x.abs();
        m = select(x > m, x, m);
    }
    m
}

/// Exact power-of-two factors `(f, 1 / f)` that bring a magnitude `m` (the largest
/// component of a vector, [`max_abs`]) into `[2^-474, 2^424]`: `1` inside
/// `[2^-500, 2^500]`, `2^-600` above, `2^600` below (subnormals included). Scaling a
/// vector by `f` is exact, and the squares and products of the scaled components
/// neither overflow nor lose precision to underflow; results linear in the vector
/// are scaled back by `1 / f`. Branch-free.
#[must_use]
#[inline(always)]
pub fn rescale(m: f64) -> (f64, f64) {
    let (big, small) = (m > TWO_500, m < TWO_M500);
    (
        select(big, TWO_M600, select(small, TWO_600, 1.0)),
        select(big, TWO_600, select(small, TWO_M600, 1.0)),
    )
}

/// The Euclidean norm `|a|` of an `N`-vector, scale-invariant: the components are
/// first scaled by the exact power of two of [`rescale`], so `norm(2^k a) == 2^k
/// norm(a)` exactly for every `k` that keeps the result finite, and the result neither
/// overflows nor underflows for any finite input (within 1 ulp of the correctly
/// rounded norm). In `[2^-500, 2^500]` no scaling happens: it is the square root of
/// the sum of squares. An infinite component gives infinity, else NaN propagates (as
/// `hypot`). Branch-free.
#[must_use]
#[inline(always)]
pub fn norm<const N: usize>(a: &[f64; N]) -> f64 {
    let (f, g) = rescale(max_abs(a));
    let mut s = 0.0;
    let mut inf = false;
    for x in a {
        let y = x * f;
        s += y * y;
        inf |= x.abs() == f64::INFINITY;
    }
    select(inf, f64::INFINITY, s.sqrt() * g)
}

/// `(a / |a|, a == 0)` for an `N`-vector, scale-invariant and branch-free: `a` is
/// first scaled by the exact power of two of [`rescale`], so a subnormal or huge `a`
/// gives the same unit vector as `2^k a`; the zero vector gives NaN (flagged `true`),
/// and NaN propagates.
#[must_use]
#[inline(always)]
pub fn normalize_flagged<const N: usize>(a: &[f64; N]) -> ([f64; N], bool) {
    let (f, _) = rescale(max_abs(a));
    let mut u = *a;
    for x in &mut u {
        *x *= f;
    }
    let n = u[1..].iter().fold(u[0] * u[0], |s, x| s + x * x).sqrt();
    let inv = 1.0 / n;
    for x in &mut u {
        *x *= inv;
    }
    (u, n == 0.0)
}

/// [`norm`] of a 3-vector.
#[must_use]
#[inline(always)]
pub fn norm3(a: &[f64; 3]) -> f64 {
    norm(a)
}

/// [`norm`] of an `N`-vector where its sum of squares is in `(1e-300, 1e300)` (then
/// no scaling happens in [`norm`] and this is the same square root of the same sum,
/// bit for bit) or it is the zero vector (0); NaN for every other input. Branch-free,
/// for the fast flavour of a kernel whose fallback uses [`norm`].
#[must_use]
#[inline(always)]
pub fn norm_or_nan<const N: usize>(a: &[f64; N]) -> f64 {
    let mut s = 0.0;
    let mut zero = true;
    for x in a {
        s += x * x;
        zero &= *x == 0.0;
    }
    select(zero | ((s > 1e-300) & (s < 1e300)), s.sqrt(), f64::NAN)
}

/// `a / |a|` where the sum of squares of `a` is in `(1e-300, 1e300)`, NaN elsewhere
/// (the zero vector included): bit for bit [`normalize_flagged`]'s unit vector on
/// that range (no scaling happens there), branch-free, for the fast flavour of a
/// kernel whose fallback uses [`normalize_flagged`].
#[must_use]
#[inline(always)]
pub fn normalize_or_nan<const N: usize>(a: &[f64; N]) -> [f64; N] {
    let s = a[1..].iter().fold(a[0] * a[0], |s, x| s + x * x);
    let inv = select((s > 1e-300) & (s < 1e300), 1.0 / s.sqrt(), f64::NAN);
    let mut u = *a;
    for x in &mut u {
        *x *= inv;
    }
    u
}

// --------------------------------------------------------------------- flavours

/// The functions above that come in two flavours, for element functions written once
/// and used both ways by [`crate::batch::map_checked`]: [`Fast`] is branch-free and
/// returns NaN for the (rare) inputs it does not cover, [`Full`] covers every input
/// and gives bit-identical results wherever [`Fast`]'s are not NaN.
pub trait Flavour {
    /// `(sin x, cos x)`: [`sin_cos_or_nan`] or [`sin_cos`].
    fn sin_cos(x: f64) -> (f64, f64);
    /// `|a|`: [`norm_or_nan`] or [`norm3`].
    fn norm3(a: &[f64; 3]) -> f64;
}

/// Branch-free, NaN outside the common range (see [`Flavour`]).
pub struct Fast;

/// Every input (see [`Flavour`]).
pub struct Full;

/// `impl Flavour for $flavour` with the methods calling the functions named.
macro_rules! impl_flavour {
    ($flavour:ty: sin_cos = $sin_cos:path, norm3 = $norm3:path) => {
        impl Flavour for $flavour {
            #[inline(always)]
            fn sin_cos(x: f64) -> (f64, f64) {
                $sin_cos(x)
            }
            #[inline(always)]
            fn norm3(a: &[f64; 3]) -> f64 {
                $norm3(a)
            }
        }
    };
}

impl_flavour!(Fast: sin_cos = sin_cos_or_nan, norm3 = norm_or_nan);
impl_flavour!(Full: sin_cos = sin_cos, norm3 = norm3);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::support::XorShift;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    /// Distance in ulps between two doubles of the same sign (the number of doubles
    /// between them); both NaN counts as equal.
    fn ulps(a: f64, b: f64) -> u64 {
        if a.is_nan() && b.is_nan() {
            return 0;
        }
        if a.is_nan() || b.is_nan() {
            return u64::MAX;
        }
        let ord = |x: f64| {
            let b = x.to_bits() as i64;
            if b < 0 {
                i64::MIN - b
            } else {
                b
            }
        };
        (ord(a) as i128 - ord(b) as i128).unsigned_abs() as u64
    }

    /// What the tests here draw besides [`XorShift`]'s uniform numbers.
    trait Draws {
        fn next(&mut self) -> u64;
        fn sign(&mut self) -> f64;
        /// log-uniform magnitude in [2^lo, 2^hi], random sign
        fn log_uniform(&mut self, lo: f64, hi: f64) -> f64;
    }

    impl Draws for XorShift {
        fn next(&mut self) -> u64 {
            self.next_u64()
        }
        fn sign(&mut self) -> f64 {
            if self.next_u64() & 1 == 0 {
                1.0
            } else {
                -1.0
            }
        }
        fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.sign() * self.uniform(lo, hi).exp2()
        }
    }

    /// A generator with a well-mixed start for the small seed `k`.
    fn seeded(k: u64) -> XorShift {
        XorShift(k.wrapping_mul(0x9e3779b97f4a7c15))
    }

    fn atan2_points() -> Vec<(f64, f64)> {
        let mut rng = seeded(1);
        let mut p = Vec::new();
        for _ in 0..200_000 {
            p.push((rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)));
        }
        for _ in 0..200_000 {
            p.push((rng.log_uniform(-1070.0, 1023.0), rng.log_uniform(-1070.0, 1023.0)));
        }
        for _ in 0..200_000 {
            // nearby magnitudes: all octants, both sides of the reduction split
            let x = rng.log_uniform(-20.0, 20.0);
            p.push((x * rng.log_uniform(-6.0, 6.0), x));
        }
        for i in 0..100_000 {
            // the unit circle, and around t = 9/16 and t = 1
            let a = -PI + 2.0 * PI * i as f64 / 100_000.0;
            p.push((a.sin(), a.cos()));
            let t = ATAN_SPLIT * (1.0 + rng.uniform(-1e-6, 1e-6));
            p.push((t * rng.sign(), rng.sign()));
            let t = 1.0 + rng.uniform(-1e-6, 1e-6);
            p.push((rng.sign(), t * rng.sign()));
        }
        for _ in 0..100_000 {
            // near the axes (tiny angles, near pi/2 and pi) and huge / tiny pairs
            p.push((rng.log_uniform(-60.0, 0.0), rng.sign()));
            p.push((rng.sign(), rng.log_uniform(-60.0, 0.0)));
            p.push((rng.log_uniform(1000.0, 1023.9), rng.log_uniform(1000.0, 1023.9)));
        }
        p
    }

    #[test]
    fn atan2_within_2_ulp_of_libm() {
        let mut worst = (0, 0.0, 0.0);
        for (y, x) in atan2_points() {
            let d = ulps(atan2(y, x), y.atan2(x));
            if d > worst.0 {
                worst = (d, y, x);
            }
        }
        eprintln!("atan2: max {} ulp from libm at ({:e}, {:e})", worst.0, worst.1, worst.2);
        assert!(worst.0 <= 2, "{worst:?}");
    }

    #[test]
    fn atan2_special_cases() {
        let inf = f64::INFINITY;
        let cases: &[(f64, f64, f64)] = &[
            (0.0, 0.0, 0.0),
            (-0.0, 0.0, -0.0),
            (0.0, -0.0, PI),
            (-0.0, -0.0, -PI),
            (0.0, -1.0, PI),
            (-0.0, -1.0, -PI),
            (0.0, -1e-300, PI),
            (0.0, 1.0, 0.0),
            (-0.0, 1.0, -0.0),
            (1.0, 0.0, FRAC_PI_2),
            (1.0, -0.0, FRAC_PI_2),
            (-1.0, 0.0, -FRAC_PI_2),
            (-1.0, -0.0, -FRAC_PI_2),
            (1e-300, 0.0, FRAC_PI_2),
            (1.0, 1.0, FRAC_PI_4),
            (-1.0, -1.0, -3.0 * FRAC_PI_4),
            (1.0, inf, 0.0),
            (-1.0, inf, -0.0),
            (1.0, -inf, PI),
            (-1.0, -inf, -PI),
            (inf, 1.0, FRAC_PI_2),
            (-inf, -1.0, -FRAC_PI_2),
            (inf, inf, FRAC_PI_4),
            (inf, -inf, 3.0 * FRAC_PI_4),
            (-inf, inf, -FRAC_PI_4),
            (-inf, -inf, -3.0 * FRAC_PI_4),
            (f64::MAX, f64::MAX, FRAC_PI_4),
            (f64::MAX, -f64::MAX, 3.0 * FRAC_PI_4),
            (5e-324, 5e-324, FRAC_PI_4),
            (5e-324, -5e-324, 3.0 * FRAC_PI_4),
            (1e-300, 1e300, 0.0),
        ];
        for &(y, x, want) in cases {
            let got = atan2(y, x);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "atan2({y:e}, {x:e}) = {got:e}, want {want:e}"
            );
            assert_eq!(got.to_bits(), y.atan2(x).to_bits(), "atan2({y:e}, {x:e}) vs libm");
        }
        for (y, x) in [
            (f64::NAN, 1.0),
            (1.0, f64::NAN),
            (f64::NAN, f64::NAN),
            (0.0, f64::NAN),
            (f64::NAN, -0.0),
            (inf, f64::NAN),
        ] {
            assert!(atan2(y, x).is_nan(), "atan2({y}, {x})");
        }
        // tiny ratios are exact: atan(t) = t
        assert_eq!(atan2(1e-300, 1.0), 1e-300);
        assert_eq!(atan2(-3e-310, 1.0), -3e-310);
    }

    #[test]
    fn atan2_first_quadrant_is_atan2_there() {
        let inf = f64::INFINITY;
        let specials = [(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, -0.0), (0.0, -0.0), (inf, 1.0)];
        let specials = specials.into_iter().chain([(1.0, inf), (inf, inf), (5e-324, 1.0)]);
        for (y, x) in atan2_points().into_iter().map(|(y, x)| (y.abs(), x.abs())).chain(specials) {
            let got = atan2_first_quadrant(y, x);
            // x = -0 is taken as +0
            assert_eq!(got.to_bits(), atan2(y, x.abs()).to_bits(), "({y:e}, {x:e})");
            assert!(ulps(got, y.atan2(x.abs())) <= 2, "({y:e}, {x:e}) vs libm");
        }
        for (y, x) in [(f64::NAN, 1.0), (1.0, f64::NAN), (0.0, f64::NAN), (inf, f64::NAN)] {
            assert!(atan2_first_quadrant(y, x).is_nan(), "({y}, {x})");
        }
    }

    fn sin_cos_points() -> Vec<f64> {
        let mut rng = seeded(2);
        let mut p = Vec::new();
        for _ in 0..300_000 {
            p.push(rng.uniform(-SIN_COS_MAX, SIN_COS_MAX));
        }
        for _ in 0..300_000 {
            p.push(rng.uniform(-2.0 * PI, 2.0 * PI));
        }
        for _ in 0..100_000 {
            p.push(rng.log_uniform(-1074.0, 13.0));
        }
        // the doubles nearest to multiples of pi/2 (sin or cos tiny) and neighbours
        let kmax = (SIN_COS_MAX / FRAC_PI_2) as i64;
        for k in -kmax..=kmax {
            let x = k as f64 * FRAC_PI_2;
            let b = x.to_bits();
            for d in [0u64, 1, 2, 3] {
                p.push(f64::from_bits(b + d));
                p.push(f64::from_bits(b.saturating_sub(d)));
            }
        }
        // multiples of pi/4 (the reduction boundary)
        for k in -1000..=1000 {
            p.push(k as f64 * FRAC_PI_4);
        }
        p.retain(|x| x.abs() <= SIN_COS_MAX);
        p
    }

    #[test]
    fn sin_cos_within_2_ulp_of_libm() {
        let (mut ws, mut wc) = ((0, 0.0), (0, 0.0));
        for x in sin_cos_points() {
            let (s, c) = sin_cos_or_nan(x);
            let (ls, lc) = x.sin_cos();
            let (ds, dc) = (ulps(s, ls), ulps(c, lc));
            if ds > ws.0 {
                ws = (ds, x);
            }
            if dc > wc.0 {
                wc = (dc, x);
            }
            assert_eq!(sin_cos(x), (s, c));
        }
        eprintln!(
            "sin: max {} ulp from libm at {:e}; cos: max {} ulp at {:e}",
            ws.0, ws.1, wc.0, wc.1
        );
        assert!(ws.0 <= 2 && wc.0 <= 2, "{ws:?} {wc:?}");
    }

    #[test]
    fn sin_cos_special_cases() {
        for x in [0.0, -0.0, 1e-300, -1e-300, 5e-324, -5e-324, 1e-200, 1e-9] {
            let (s, c) = sin_cos_or_nan(x);
            assert_eq!(s.to_bits(), x.to_bits(), "sin({x:e})");
            assert_eq!(c, 1.0, "cos({x:e})");
        }
        assert_eq!(sin_cos_or_nan(FRAC_PI_2), FRAC_PI_2.sin_cos());
        assert_eq!(sin_cos_or_nan(PI), PI.sin_cos());
        assert_eq!(sin_cos_or_nan(-PI), (-PI).sin_cos());
        for x in [SIN_COS_MAX.next_up(), -1e4, 1e300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let (s, c) = sin_cos_or_nan(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
            let (ls, lc) = x.sin_cos();
            let (fs, fc) = sin_cos(x);
            assert!(ulps(fs, ls) == 0 && ulps(fc, lc) == 0, "{x}: falls back to libm");
        }
        let (s, c) = sin_cos_or_nan(SIN_COS_MAX);
        assert!(s.is_finite() && c.is_finite());
    }

    #[test]
    fn norm3_is_the_sum_of_squares_or_hypot() {
        let mut rng = seeded(3);
        for _ in 0..100_000 {
            let a = [
                rng.log_uniform(-20.0, 20.0),
                rng.log_uniform(-20.0, 20.0),
                rng.log_uniform(-20.0, 20.0),
            ];
            let s = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            assert_eq!(norm3(&a).to_bits(), s.to_bits(), "{a:?}");
        }
        for _ in 0..100_000 {
            let e = if rng.next() & 1 == 0 { -1074.0 } else { 1023.0 };
            let a = [
                rng.log_uniform(e - 60.0, e).clamp(-f64::MAX, f64::MAX),
                rng.log_uniform(-1074.0, 1023.0),
                0.0,
            ];
            let (got, want) = (norm3(&a), a[0].hypot(a[1]));
            assert!(ulps(got, want) <= 1, "{a:?}: {got:e} vs {want:e}");
        }
        // scale invariance: powers of two factor out exactly
        for a in [[0.3, -1.7, 2.9], [1.0, 1e-17, 0.0]] {
            for k in [-1070, -600, -300, 0, 300, 600, 1000] {
                let f = 2f64.powf(k as f64);
                assert_eq!(norm3(&a.map(|x| x * f)), norm3(&a) * f, "{a:?} 2^{k}");
            }
        }
        assert_eq!(norm(&[5e-324, 0.0, 0.0, 0.0]), 5e-324);
        assert_eq!(norm(&[f64::MAX, 0.0, 0.0, 0.0]), f64::MAX);
        assert_eq!(norm3(&[0.0, -0.0, 0.0]), 0.0);
        assert_eq!(norm3(&[3e-320, 4e-320, 0.0]), 3e-320f64.hypot(4e-320));
        assert_eq!(norm3(&[3e300, 4e300, 0.0]), 5e300);
        assert_eq!(norm3(&[f64::INFINITY, f64::NAN, 0.0]), f64::INFINITY);
        assert_eq!(norm3(&[1.0, f64::NEG_INFINITY, 0.0]), f64::INFINITY);
        assert!(norm3(&[1.0, f64::NAN, 0.0]).is_nan());
        for a in [
            [0.0, 0.0, 0.0],
            [-0.0, 0.0, -0.0],
            [1.0, 2.0, 3.0],
            [1e-140, 0.0, 0.0],
            [1e140, 1.0, 0.0],
        ] {
            assert_eq!(norm_or_nan(&a), norm3(&a));
        }
        for a in [
            [1e-160, 0.0, 0.0],
            [1e-300, 0.0, -0.0],
            [1e160, 0.0, 0.0],
            [f64::INFINITY, 0.0, 0.0],
            [f64::NAN, 0.0, 0.0],
        ] {
            assert!(norm_or_nan(&a).is_nan());
        }
    }

    #[test]
    fn norm_and_normalize_or_nan_are_the_unscaled_case() {
        let mut rng = seeded(6);
        for _ in 0..100_000 {
            let e = rng.uniform(-200.0, 200.0);
            let a: [f64; 4] = std::array::from_fn(|_| rng.log_uniform(e - 30.0, e));
            let (n, u) = (norm_or_nan(&a), normalize_or_nan(&a));
            let s: f64 = a.iter().map(|x| x * x).sum();
            if s > 1e-300 && s < 1e300 {
                assert_eq!(n.to_bits(), norm(&a).to_bits(), "{a:?}");
                let v = normalize_flagged(&a).0;
                assert!(u.iter().zip(&v).all(|(x, y)| x.to_bits() == y.to_bits()), "{a:?}");
            } else {
                assert!(n.is_nan() && u.iter().all(|x| x.is_nan()), "{a:?}");
            }
        }
        assert_eq!(norm_or_nan(&[0.0, -0.0, 0.0, 0.0]), 0.0);
        assert!(normalize_or_nan(&[0.0; 4]).iter().all(|x| x.is_nan()));
        assert!(norm_or_nan(&[f64::INFINITY, 0.0]).is_nan());
    }

    /// Writes `fn x y f(x, y)` lines (hex floats) for `tools/fit_fastmath.py check`,
    /// which compares them with mpmath. Run with `FASTMATH_SAMPLES=path`.
    #[test]
    #[ignore]
    fn dump_samples() {
        use std::fmt::Write;
        let path = std::env::var("FASTMATH_SAMPLES").expect("FASTMATH_SAMPLES");
        let hex = |x: f64| -> String {
            if x.is_nan() {
                return "nan".into();
            }
            if x.is_infinite() {
                return if x > 0.0 { "inf".into() } else { "-inf".into() };
            }
            // Python's float.fromhex format: [-]0x1.<13 hex digits>p<exp> (or subnormal)
            let b = x.to_bits();
            let sign = if b >> 63 == 1 { "-" } else { "" };
            let e = ((b >> 52) & 0x7ff) as i64;
            let m = b & ((1 << 52) - 1);
            if e == 0 {
                format!("{sign}0x0.{m:013x}p-1022")
            } else {
                format!("{sign}0x1.{m:013x}p{}", e - 1023)
            }
        };
        let mut s = String::new();
        let mut rng = seeded(4);
        for (i, (y, x)) in atan2_points().into_iter().enumerate() {
            if i % 20 == 0 || x.abs() > 1e300 || y.abs() < 1e-300 {
                writeln!(s, "atan2 {} {} {}", hex(y), hex(x), hex(atan2(y, x))).unwrap();
            }
        }
        let mut band = seeded(5);
        for _ in 0..40_000 {
            // the worst region: t = min/max just above 1/2, results just below 1/2
            let t = 0.5 + 0.0625 * band.unit();
            let (y, x) = (t * band.sign(), band.sign());
            let (y, x) = if band.next() & 1 == 0 { (y, x) } else { (x, y) };
            writeln!(s, "atan2 {} {} {}", hex(y), hex(x), hex(atan2(y, x))).unwrap();
        }
        for (i, x) in sin_cos_points().into_iter().enumerate() {
            if i % 20 == 0 || rng.next().is_multiple_of(8) {
                let (sn, cs) = sin_cos_or_nan(x);
                writeln!(s, "sin {} 0x0p+0 {}", hex(x), hex(sn)).unwrap();
                writeln!(s, "cos {} 0x0p+0 {}", hex(x), hex(cs)).unwrap();
            }
        }
        std::fs::write(path, s).unwrap();
    }
}
