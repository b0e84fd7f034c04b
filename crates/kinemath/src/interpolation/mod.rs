//! Interpolation of vectors, rotations and keyframed rotation sequences.
//!
//! Per-element functions ([`lerp`], [`quat_lerp`], [`nlerp`], [`slerp`],
//! [`rotvec_lerp`], [`rotvec_offset`], [`matrix_lerp`]) have batch kernels (the
//! `*_batch` functions) that broadcast all three operands `p`, `q`, `t` through
//! [`batch::map3`]. Keyframe interpolators: [`SlerpTable`] (scipy's `Slerp`,
//! [`slerp_table`]) and [`RotationSplineTable`] (scipy's `RotationSpline`,
//! [`spline`]), both evaluated over query times with the segment search of
//! [`search`] and the thread split of [`batch`] above [`batch::PAR_THRESHOLD`].

use crate::batch::{self, arr, broadcast_count, check_len, check_out, map3, mat3};
use crate::error::{Error, Result};
use crate::fastmath::{self, select, Fast, Flavour, Full};
use crate::{quaternion, rotation, rotvec, vector, Mat3, Quat, Vec3};

mod search;
pub mod slerp_table;
pub mod spline;

pub use slerp_table::{
    slerp_keyframes, slerp_table_build, slerp_table_eval, slerp_table_index, slerp_table_rotvecs,
    SlerpTable, RATE_GAPS, SLERP_RECORD,
};
pub use spline::{RotationSplineTable, SplineOrder};

// ---------------------------------------------------------------- per element

/// `a + t (b - a)` for `t < 1/2` and `b - (1 - t)(b - a)` otherwise: exactly `a`
/// at `t = 0`, exactly `b` at `t = 1`, and exactly `a` for all `t` when `a == b`.
#[inline(always)]
fn lerp1(a: f64, b: f64, t: f64) -> f64 {
    select(t < 0.5, a + t * (b - a), b - (1.0 - t) * (b - a))
}

/// Linear interpolation `(1 - t) a + t b` of 3-vectors; exact endpoints
/// (`lerp(a, b, 0) == a`, `lerp(a, b, 1) == b`), extrapolates outside `[0, 1]`.
#[must_use]
#[inline(always)]
pub fn lerp(a: &Vec3, b: &Vec3, t: f64) -> Vec3 {
    [lerp1(a[0], b[0], t), lerp1(a[1], b[1], t), lerp1(a[2], b[2], t)]
}

/// Raw component-wise lerp of two 4-vectors (not normalised; `|result| < 1`
/// between distinct unit quaternions). Exact endpoints as [`lerp`].
#[must_use]
#[inline(always)]
pub fn quat_lerp(p: &Quat, q: &Quat, t: f64) -> Quat {
    [lerp1(p[0], q[0], t), lerp1(p[1], q[1], t), lerp1(p[2], q[2], t), lerp1(p[3], q[3], t)]
}

/// The 4-vector norms of the two [`Flavour`]s, for the element functions written once
/// for both ([`slerp_in`], [`nlerp_in`]): [`Fast`] is branch-free and NaN where it would
/// need to rescale (sums of squares outside `(1e-300, 1e300)`), [`Full`] covers every
/// input, bit-identical to [`Fast`] wherever that one is not NaN.
pub(crate) trait Norms: Flavour {
    /// `|a|`: [`fastmath::norm_or_nan`] or [`fastmath::norm`].
    fn norm4(a: &Quat) -> f64;
    /// `a / |a|`: [`fastmath::normalize_or_nan`] or [`fastmath::normalize_flagged`].
    fn unit4(a: &Quat) -> Quat;
}

impl Norms for Fast {
    #[inline(always)]
    fn norm4(a: &Quat) -> f64 {
        fastmath::norm_or_nan(a)
    }
    #[inline(always)]
    fn unit4(a: &Quat) -> Quat {
        fastmath::normalize_or_nan(a)
    }
}

impl Norms for Full {
    #[inline(always)]
    fn norm4(a: &Quat) -> f64 {
        fastmath::norm(a)
    }
    #[inline(always)]
    fn unit4(a: &Quat) -> Quat {
        fastmath::normalize_flagged(a).0
    }
}

/// `if c { a } else { b }` for 4-vectors, both computed (a select per component).
#[inline(always)]
fn select4(c: bool, a: &Quat, b: &Quat) -> Quat {
    [select(c, a[0], b[0]), select(c, a[1], b[1]), select(c, a[2], b[2]), select(c, a[3], b[3])]
}

/// The frame of [`nlerp`] and [`slerp`]: with `shortest`, `q` is replaced by `-q`
/// when `p . q < 0` (the same rotation); then the result is exactly `p` at `t = 0`,
/// exactly that `q` at `t = 1`, and `between(q)` for every other `t`. Branch-free
/// (`between` is computed for every `t`).
#[inline(always)]
fn exact_ends(
    p: &Quat,
    q: &Quat,
    t: f64,
    shortest: bool,
    between: impl FnOnce(&Quat) -> Quat,
) -> Quat {
    let flip = shortest & (quaternion::dot(p, q) < 0.0);
    let q = quaternion::scale(q, select(flip, -1.0, 1.0));
    let r = between(&q);
    select4(t == 0.0, p, &select4(t == 1.0, &q, &r))
}

/// Normalised lerp `normalize((1 - t) p + t q)`; with `shortest`, `q` is replaced by
/// `-q` when `p . q < 0` (same rotation). Same path as [`slerp`] but not constant
/// speed (exact at `t = 0, 1/2, 1`). Returns `p` at `t = 0` and (the possibly flipped)
/// `q` at `t = 1` exactly. When the lerp vanishes (`q = -p`, `t = 1/2`, without
/// `shortest`) it falls back to [`slerp`] instead of dividing by zero.
#[must_use]
#[inline]
pub fn nlerp(p: &Quat, q: &Quat, t: f64, shortest: bool) -> Quat {
    let r = nlerp_in::<Full>(p, q, t, shortest);
    if r.iter().any(|x| x.is_nan()) && !has_nan(p, q, t) {
        // the lerp vanished (or underflowed to a subnormal norm)
        return slerp(p, q, t, false);
    }
    r
}

/// True if an operand holds NaN.
#[inline(always)]
fn has_nan(p: &Quat, q: &Quat, t: f64) -> bool {
    p.iter().chain(q).any(|x| x.is_nan()) || t.is_nan()
}

/// [`nlerp`] in either flavour, without its fallback: NaN where the lerp vanishes
/// (and, in [`Fast`], where its norm would need rescaling).
#[inline(always)]
fn nlerp_in<F: Norms>(p: &Quat, q: &Quat, t: f64, shortest: bool) -> Quat {
    exact_ends(
        p,
        q,
        t,
        shortest,
        #[inline(always)]
        |q| {
            let r = quat_lerp(p, q, t);
            let n = F::norm4(&r);
            quaternion::scale(&r, select(n == 0.0, f64::NAN, 1.0 / n))
        },
    )
}

/// Spherical linear interpolation of unit quaternions: the great-circle arc from
/// `p` to `q` at constant angular speed, `slerp(p, q, t) = p (p* q)^t`. With
/// `shortest`, `q` is flipped to `p`'s hemisphere first (the rotation takes the
/// short way, angle at most pi); without it the given 4-vector `q` is reached.
///
/// Computed as `cos(t th) p + sin(t th) u` with `th = 2 atan2(|q - p|, |q + p|)` (the
/// 4-vector angle, accurate everywhere) and `u` the unit part of `q` orthogonal to
/// `p`, so it is exact to rounding as `th -> 0` (no division by `sin th`). When
/// `q = -p` exactly (only without `shortest`) the arc is not determined; the circle
/// `p exp(t pi i)` through `p i` is used (the x axis, as [`quaternion::log`] picks
/// for a negative real quaternion). Near that point the direction of the arc is
/// ill-conditioned (inherently) but the result stays a unit quaternion, never NaN.
/// Endpoints are exact: `p` at `t = 0` and (the possibly flipped) `q` at `t = 1`;
/// `t` outside `[0, 1]` extrapolates along the circle.
///
/// `atan2` and `sin_cos` are [`fastmath`]'s (at most 2 ulp; libm's `sin_cos` only for
/// `|t th|` beyond [`fastmath::SIN_COS_MAX`]); the function is branch-free but for
/// that, and [`slerp_batch`] runs it vectorised.
///
/// # Examples
///
/// ```
/// use kinemath::interpolation::slerp;
/// let h = std::f64::consts::FRAC_1_SQRT_2;
/// // halfway from the identity to a quarter turn about z is an eighth turn
/// let q = slerp(&[0.0, 0.0, 0.0, 1.0], &[0.0, 0.0, h, h], 0.5, true);
/// let e = std::f64::consts::PI / 8.0;
/// assert!((q[2] - e.sin()).abs() < 1e-15 && (q[3] - e.cos()).abs() < 1e-15);
/// ```
#[must_use]
#[inline]
pub fn slerp(p: &Quat, q: &Quat, t: f64, shortest: bool) -> Quat {
    slerp_in::<Full>(p, q, t, shortest)
}

/// [`slerp`] in either flavour: [`slerp_batch`] runs [`Fast`] (fully branch-free,
/// NaN where a norm would need rescaling or `|t th|` exceeds
/// [`fastmath::SIN_COS_MAX`]) and redoes its NaN results with [`Full`] (which is
/// [`slerp`]).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(wn > 1e-3)` holds for NaN, on purpose
fn slerp_in<F: Norms>(p: &Quat, q: &Quat, t: f64, shortest: bool) -> Quat {
    exact_ends(
        p,
        q,
        t,
        shortest,
        #[inline(always)]
        |q| {
            let theta = 2.0
                * fastmath::atan2(
                    F::norm4(&quaternion::sub(q, p)),
                    F::norm4(&quaternion::add(q, p)),
                );
            let d = quaternion::dot(p, q);
            let w = quaternion::sub(q, &quaternion::scale(p, d));
            let wn = F::norm4(&w);
            let direct = quaternion::scale(&w, 1.0 / wn);
            // Small |w|: re-orthogonalise, as rounding in `w` is amplified by 1 / |w|.
            // Both normalisations rescale by a power of two first (in `Full`), so a
            // subnormal `w` (an angle below 1e-308) still gives a unit direction.
            let u = F::unit4(&w);
            let reorth =
                F::unit4(&quaternion::sub(&u, &quaternion::scale(p, quaternion::dot(&u, p))));
            // Degenerate: q = p (to rounding: the result is p), or q = -p (the arc through
            // p i). A NaN `wn` (`Fast` beyond its range, where `Full`'s is tiny) counts as
            // small: it is degenerate where `Full`'s is, elsewhere `reorth` and the result
            // are NaN, redone with `Full`.
            let small = !(wn > 1e-3);
            let degenerate = small & ((wn == 0.0) | !(d > -1.0 + 1e-15));
            let stay = degenerate & ((d > 0.0) | (theta == 0.0));
            let p_i = [p[3], p[2], -p[1], -p[0]];
            let u = select4(small, &select4(degenerate, &p_i, &reorth), &direct);
            let (s, c) = F::sin_cos(t * theta);
            let r = [
                c * p[0] + s * u[0],
                c * p[1] + s * u[1],
                c * p[2] + s * u[2],
                c * p[3] + s * u[3],
            ];
            select4(stay, p, &r)
        },
    )
}

/// Linear interpolation of the rotation vectors (angles in `[0, pi]`) of `p` and `q`,
/// mapped back by the exponential: `to_quat(lerp(rv(p), rv(q), t))`. The naive
/// method: neither constant speed nor, in general, a geodesic; it jumps where a
/// rotation vector wraps at pi. Gives `canonical(p)` at `t = 0` and `canonical(q)` at
/// `t = 1` to rounding; exact for tiny angles (series in `rotvec`).
#[must_use]
#[inline]
pub fn rotvec_lerp(p: &Quat, q: &Quat, t: f64) -> Quat {
    rotvec_lerp_in::<Full>(p, q, t)
}

/// [`rotvec_lerp`] in either flavour: [`rotvec_lerp_batch`] runs [`Fast`] and redoes
/// its NaN results with [`Full`] (which is [`rotvec_lerp`]).
#[must_use]
#[inline(always)]
fn rotvec_lerp_in<F: Flavour>(p: &Quat, q: &Quat, t: f64) -> Quat {
    let (a, b) = (rotvec::from_quat_in::<F>(p), rotvec::from_quat_in::<F>(q));
    rotvec::to_quat_in::<F>(&lerp(&a, &b, t))
}

/// `normalize(p exp(t log(p* q)))` with `log` the rotation vector (angle in
/// `[0, pi]`) of the normalised product `p* q`: scipy's `Slerp` construction
/// (`p * Rotation.from_rotvec(t * (p.inv() * q).as_rotvec())`). Equals
/// `slerp(p, q, t, true)` to rounding (same sign too, for `t` in `[0, 1]`); exact to
/// rounding for nearly equal `p`, `q` (the angle comes from `atan2`). At a relative
/// angle of exactly pi the axis sign follows [`quaternion::canonical`].
#[must_use]
#[inline(always)]
pub fn rotvec_offset(p: &Quat, q: &Quat, t: f64) -> Quat {
    rotvec_offset_in::<Full>(p, q, t)
}

/// [`rotvec_offset`] in either flavour: [`rotvec_offset_batch`] runs [`Fast`] and
/// redoes its NaN results with [`Full`] (which is [`rotvec_offset`]).
#[must_use]
#[inline(always)]
fn rotvec_offset_in<F: Flavour>(p: &Quat, q: &Quat, t: f64) -> Quat {
    let rv = relative_rotvec(p, q);
    quaternion::mul_normalized(p, &rotvec::to_quat_in::<F>(&vector::scale(&rv, t)))
}

/// Entry-wise `(1 - t) A + t B` of 3x3 matrices: deliberately naive, the result is
/// not a rotation in general (`matrix_lerp(R_y(-90), R_y(90), 1/2) = diag(0, 1, 0)`).
/// Exact endpoints.
#[must_use]
#[inline]
pub fn matrix_lerp(a: &Mat3, b: &Mat3, t: f64) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = lerp1(a[i][j], b[i][j], t);
        }
    }
    m
}

/// Angular speeds of a sampled motion: `out[i] = angle(q_i* q_{i+1}) / dt` for the
/// `n - 1` successive pairs of the `n` quaternions in `quats`, with the angle in
/// `[0, pi]` by [`rotation::magnitude`] (accurate at 0 and pi). `dt` must be
/// positive and finite.
pub fn angular_speed(quats: &[f64], dt: f64, out: &mut [f64]) -> Result<()> {
    let n = check_len("quaternions", quats.len(), 4)?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(Error::InvalidArgument(format!(
            "`dt` must be positive and finite, got {dt:?}"
        )));
    }
    check_out(out, n.saturating_sub(1))?;
    let q = |i: usize| arr::<4>(&quats[4 * i..4 * i + 4]);
    batch::for_pieces(out, 1, |start, o| {
        for (k, r) in o.iter_mut().enumerate() {
            let i = start + k;
            *r = rotation::magnitude(&quaternion::mul(&quaternion::conj(q(i)), q(i + 1))) / dt;
        }
    });
    Ok(())
}

// -------------------------------------------------------------- batch kernels

/// [`lerp`] over vectors `a`, `b` (3 each) and `t` (1 each), broadcast by [`map3`].
pub fn lerp_batch(a: &[f64], b: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map3::<3, 3, 1, 3, _>(a, b, t, out, |x, y, s| lerp(x, y, s[0]))
}

/// [`quat_lerp`] with broadcasting.
pub fn quat_lerp_batch(p: &[f64], q: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map3::<4, 4, 1, 4, _>(p, q, t, out, |x, y, s| quat_lerp(x, y, s[0]))
}

/// Elements per block of the packed operands of [`map_pqt_checked`] (36 KB).
const PACK_BLOCK: usize = 512;

/// `out[i] = f(p[i or 0], q[i or 0], t[i or 0])` for quaternions `p`, `q` and
/// parameters `t` broadcast as by [`map3`], for an element function with a fast and
/// an exact flavour: per block of [`PACK_BLOCK`] elements the operands are packed
/// side by side (9 numbers each) and run through [`batch::map_checked`] (vectorised
/// up to AVX-512; the elements that come out NaN are redone with `exact`), the
/// blocks split over threads by [`batch::for_pieces`].
fn map_pqt_checked<F, G>(
    p: &[f64],
    q: &[f64],
    t: &[f64],
    out: &mut [f64],
    fast: F,
    exact: G,
) -> Result<()>
where
    F: Fn(&Quat, &Quat, f64) -> Quat + Sync + Copy,
    G: Fn(&Quat, &Quat, f64) -> Quat + Sync + Copy,
{
    let counts = [
        check_len("first operand", p.len(), 4)?,
        check_len("second operand", q.len(), 4)?,
        t.len(),
    ];
    let n = broadcast_count(&counts)?;
    check_out(out, 4 * n)?;
    // stride 0 for a single element, 1 for one element per output
    let [sp, sq, st] = counts.map(|c| (c != 1) as usize);
    batch::for_pieces(out, 4, |start, o| -> Result<()> {
        let mut packed = vec![0.0; 9 * PACK_BLOCK.min(o.len() / 4)];
        for (b, ob) in o.chunks_mut(4 * PACK_BLOCK).enumerate() {
            let first = start + b * PACK_BLOCK;
            let pk = &mut packed[..9 * (ob.len() / 4)];
            for (k, e) in pk.as_chunks_mut::<9>().0.iter_mut().enumerate() {
                let (i, j, l) = (sp * (first + k), sq * (first + k), st * (first + k));
                e[..4].copy_from_slice(&p[4 * i..4 * i + 4]);
                e[4..8].copy_from_slice(&q[4 * j..4 * j + 4]);
                e[8] = t[l];
            }
            // by value: through a reference the closure would not be inlined in the loop
            batch::map_checked::<9, 4, _, _>(
                pk,
                ob,
                #[inline(always)]
                move |e| f9(e, fast),
                move |e| f9(e, exact),
            )?;
        }
        Ok(())
    })
    .into_iter()
    .collect()
}

/// `f` of the packed operands `[p, q, t]` of [`map_pqt_checked`].
#[inline(always)]
fn f9<G: Fn(&Quat, &Quat, f64) -> Quat>(e: &[f64; 9], f: G) -> Quat {
    f(&[e[0], e[1], e[2], e[3]], &[e[4], e[5], e[6], e[7]], e[8])
}

/// [`nlerp`] with broadcasting, vectorised ([`map_pqt_checked`]).
pub fn nlerp_batch(p: &[f64], q: &[f64], t: &[f64], out: &mut [f64], shortest: bool) -> Result<()> {
    let exact = move |a: &Quat, b: &Quat, s| nlerp(a, b, s, shortest);
    map_pqt_checked(
        p,
        q,
        t,
        out,
        #[inline(always)]
        move |a, b, s| nlerp_in::<Fast>(a, b, s, shortest),
        exact,
    )
}

/// [`slerp`] with broadcasting, vectorised ([`map_pqt_checked`]).
pub fn slerp_batch(p: &[f64], q: &[f64], t: &[f64], out: &mut [f64], shortest: bool) -> Result<()> {
    let exact = move |a: &Quat, b: &Quat, s| slerp(a, b, s, shortest);
    map_pqt_checked(
        p,
        q,
        t,
        out,
        #[inline(always)]
        move |a, b, s| slerp_in::<Fast>(a, b, s, shortest),
        exact,
    )
}

/// [`rotvec_lerp`] with broadcasting, vectorised ([`map_pqt_checked`]).
#[allow(clippy::redundant_closure)] // a closure inlines; a function by name stays a call
pub fn rotvec_lerp_batch(p: &[f64], q: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map_pqt_checked(
        p,
        q,
        t,
        out,
        #[inline(always)]
        |a, b, s| rotvec_lerp_in::<Fast>(a, b, s),
        rotvec_lerp,
    )
}

/// [`rotvec_offset`] with broadcasting, vectorised ([`map_pqt_checked`]).
#[allow(clippy::redundant_closure)] // a closure inlines; a function by name stays a call
pub fn rotvec_offset_batch(p: &[f64], q: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map_pqt_checked(
        p,
        q,
        t,
        out,
        #[inline(always)]
        |a, b, s| rotvec_offset_in::<Fast>(a, b, s),
        rotvec_offset,
    )
}

/// [`matrix_lerp`] over row-major matrices (9 numbers each) with broadcasting.
pub fn matrix_lerp_batch(a: &[f64], b: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map3::<9, 9, 1, 9, _>(a, b, t, out, |x, y, s| {
        let m = matrix_lerp(&mat3(x), &mat3(y), s[0]);
        [m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]]
    })
}

// ------------------------------------------------------------------ keyframes

/// Checks keyframes: at least 2, one quaternion per time, times finite and strictly
/// increasing (in parallel for long sequences). Returns the keyframe count. The
/// count checks give scipy's messages; the Python layer checks only what scipy
/// words differently (fewer than 2 rotations, the shape of `times`).
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(b > a)` rejects NaN too, on purpose
pub(crate) fn check_keyframes(times: &[f64], quats: &[f64]) -> Result<usize> {
    let n = times.len();
    let nq = check_len("quaternions", quats.len(), 4)?;
    if nq != n {
        return Err(Error::Keyframes(format!(
            "Expected number of rotations to be equal to number of timestamps given, got {nq} rotations and {n} timestamps."
        )));
    }
    if n < 2 {
        return Err(Error::Keyframes(format!("At least 2 keyframes are required, got {n}.")));
    }
    let scan = |a: usize, b: usize| {
        (a..b).find(|&i| !times[i].is_finite() || (i + 1 < n && !(times[i + 1] > times[i])))
    };
    let first_bad = batch::for_ranges(n, scan).into_iter().flatten().next();
    match first_bad {
        None => Ok(n),
        Some(i) if !times[i].is_finite() => {
            Err(Error::Keyframes(format!("Times must be finite, got {:?} at index {i}.", times[i])))
        }
        Some(i) => Err(Error::Keyframes(format!(
            "Times must be in strictly increasing order (times[{i}] = {:?}, times[{}] = {:?}).",
            times[i],
            i + 1,
            times[i + 1]
        ))),
    }
}

#[inline(always)]
pub(crate) fn quat_at(quats: &[f64], i: usize) -> Quat {
    *arr::<4>(&quats[4 * i..4 * i + 4])
}

/// `p* q` grouped as `(pw qv - qw pv - pv x qv, pw qw + pv . qv)` (scipy's grouping
/// of the Hamilton product): for `q == p` every term of the vector part cancels
/// exactly, so equal keyframes give a relative rotation of exactly 0 (a constant
/// attitude has exactly zero rate). Equals `quaternion::mul(&conj(p), q)` to rounding.
#[must_use]
#[inline(always)]
fn conj_mul(p: &Quat, q: &Quat) -> Quat {
    let (pv, qv) = ([p[0], p[1], p[2]], [q[0], q[1], q[2]]);
    let c = vector::cross(&pv, &qv);
    let v: Vec3 = std::array::from_fn(|k| (p[3] * qv[k] - q[3] * pv[k]) - c[k]);
    [v[0], v[1], v[2], p[3] * q[3] + vector::dot(&pv, &qv)]
}

/// The rotation vector (angle in `[0, pi]`) of `p* q`: `v 2 atan2(|v|, w) / |v|` on
/// the canonical (`w >= 0`) representative of the product. The angle comes from the
/// ratio `|v| : w` and the axis from `v / |v|`, so the result does not depend on the
/// scale of the product: it equals `rotvec::from_quat(normalize(p* q))` (scipy's
/// `(p.inv() * q).as_rotvec()`, which normalises) to a few ulp, without the
/// normalisation, the `sin` and the `hypot`s. `|v|` by `sqrt` of squares is exact for
/// unit-scale quaternions; if it underflows to 0 the limit `2 v / w` is used. The
/// `atan2` is [`fastmath::atan2_first_quadrant`] (as `w >= 0`: [`fastmath::atan2`]
/// without its signs, within 2 ulp, 1 ulp of libm's); branch-free, so the table
/// builds vectorise.
#[must_use]
#[inline(always)]
pub(crate) fn relative_rotvec(p: &Quat, q: &Quat) -> Vec3 {
    let r = quaternion::canonical(&conj_mul(p, q));
    let vn = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let s = select(vn == 0.0, 2.0 / r[3], 2.0 * fastmath::atan2_first_quadrant(vn, r[3]) / vn);
    [r[0] * s, r[1] * s, r[2] * s]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::matrix;
    use crate::support::{close, rotation_angle, same_bits};
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI};

    fn unit() -> impl Strategy<Value = Quat> {
        prop::array::uniform4(-1.0..1.0f64)
            .prop_filter("non-degenerate", |q| quaternion::norm(q) > 0.1)
            .prop_map(|q| quaternion::normalize(&q).unwrap())
    }

    #[test]
    fn lerp_exact_endpoints() {
        let a = [0.1, -3.7, 1e10];
        let b = [0.3, 2.9, -7.0];
        assert_eq!(lerp(&a, &b, 0.0), a);
        assert_eq!(lerp(&a, &b, 1.0), b);
        assert_eq!(lerp(&a, &a, 0.37), a);
        assert!(close(&lerp(&a, &b, 0.5), &[0.2, -0.4, 0.5 * (1e10 - 7.0)], 1e-15 * 1e10));
    }

    #[test]
    fn matrix_lerp_is_naive() {
        let m = matrix_lerp(&matrix::rot_y(-FRAC_PI_2), &matrix::rot_y(FRAC_PI_2), 0.5);
        let want = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]];
        assert!(close(m.as_flattened(), want.as_flattened(), 1e-16), "{m:?}");
    }

    #[test]
    fn slerp_hand_values() {
        // Identity to Rz(90): halfway is Rz(45) = (0, 0, sin 22.5, cos 22.5).
        let p = quaternion::IDENTITY;
        let q = [0.0, 0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2];
        let h = slerp(&p, &q, 0.5, true);
        let e = [0.0, 0.0, (PI / 8.0).sin(), (PI / 8.0).cos()];
        assert!(close(&h, &e, 1e-16), "{h:?}");
        // Shortest flips -q; the long way (shortest = false) goes through Rz(-135).
        let mq = quaternion::scale(&q, -1.0);
        assert!(close(&slerp(&p, &mq, 0.5, true), &e, 1e-16));
        let long = slerp(&p, &mq, 0.5, false);
        assert!(
            (rotation_angle(&long, &rotvec::to_quat(&[0.0, 0.0, -3.0 * PI / 4.0]))).abs() < 1e-15,
            "{long:?}"
        );
        assert_eq!(slerp(&p, &mq, 1.0, true), q);
        assert_eq!(slerp(&p, &mq, 1.0, false), mq);
    }

    #[test]
    fn slerp_nearly_equal_and_opposite() {
        let p = quaternion::normalize(&[0.1, 0.2, 0.3, 0.9]).unwrap();
        for eps in [0.0, 1e-300, 1e-17, 1e-12, 1e-8, 1e-5] {
            let q = quaternion::mul(&p, &rotvec::to_quat(&[eps, -2.0 * eps, 0.5 * eps]));
            for t in [0.25, 0.5, 0.9, 1.5] {
                let s = slerp(&p, &q, t, true);
                let want = quaternion::mul(
                    &p,
                    &rotvec::to_quat(&[t * eps, -2.0 * t * eps, 0.5 * t * eps]),
                );
                assert!(close(&s, &want, 2e-16), "{eps} {t}: {s:?} {want:?}");
            }
        }
        // q = -p exactly, long way: a full turn about p's body x axis, no NaN.
        let mp = quaternion::scale(&p, -1.0);
        for t in [0.25, 0.5, 0.75] {
            let s = slerp(&p, &mp, t, false);
            let want = quaternion::mul(&p, &[(t * PI).sin(), 0.0, 0.0, (t * PI).cos()]);
            assert!(close(&s, &want, 1e-15), "{s:?}");
            assert!(nlerp(&p, &mp, 0.5, false).iter().all(|x| x.is_finite()));
        }
        // Nearly opposite, long way: still unit.
        let q = quaternion::normalize(&quaternion::add(&mp, &[1e-12, 0.0, 0.0, 0.0])).unwrap();
        let s = slerp(&p, &q, 0.3, false);
        assert!((quaternion::norm(&s) - 1.0).abs() < 1e-15);
        // Rotations pi apart (4-vectors orthogonal): well-conditioned.
        let x180 = [1.0, 0.0, 0.0, 0.0];
        let h = slerp(&quaternion::IDENTITY, &x180, 0.5, true);
        assert!(close(&h, &[FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2], 2e-16));
    }

    #[test]
    fn nlerp_and_rotvec_lerp_values() {
        let p = quaternion::IDENTITY;
        let q = [0.0, 0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2];
        // nlerp agrees with slerp at 1/2.
        assert!(close(&nlerp(&p, &q, 0.5, true), &slerp(&p, &q, 0.5, true), 1e-16));
        // rotvec lerp between Rx(90) and Ry(90) at 1/2: rotvec (pi/4, pi/4, 0).
        let a = rotvec::to_quat(&[FRAC_PI_2, 0.0, 0.0]);
        let b = rotvec::to_quat(&[0.0, FRAC_PI_2, 0.0]);
        let m = rotvec_lerp(&a, &b, 0.5);
        assert!(close(&rotvec::from_quat(&m), &[PI / 4.0, PI / 4.0, 0.0], 1e-15));
        // ... which differs from the slerp midpoint (not a geodesic in general).
        assert!(rotation_angle(&m, &slerp(&a, &b, 0.5, true)) > 1e-3);
    }

    #[test]
    fn angular_speed_hand_values() {
        let qs: Vec<f64> =
            (0..5).flat_map(|i| rotvec::to_quat(&[0.0, 0.1 * (i * i) as f64, 0.0])).collect();
        let mut out = vec![0.0; 4];
        angular_speed(&qs, 0.5, &mut out).unwrap();
        assert!(close(&out, &[0.2, 0.6, 1.0, 1.4], 1e-14), "{out:?}");
        assert!(angular_speed(&qs, 0.0, &mut out).is_err());
        let mut none: Vec<f64> = vec![];
        angular_speed(&[], 1.0, &mut none).unwrap();
    }

    #[test]
    fn map3_broadcasting() {
        let p = [0.0, 0.0, 0.0, 1.0];
        let q: Vec<f64> =
            [[0.0, 0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2], [FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2]]
                .concat();
        let mut out = vec![0.0; 8];
        slerp_batch(&p, &q, &[0.5], &mut out, true).unwrap();
        assert!(close(&out[..4], &slerp(&p, arr::<4>(&q[..4]), 0.5, true), 0.0));
        // Single p, q; many t.
        let mut out = vec![0.0; 12];
        slerp_batch(&p, &q[..4], &[0.0, 0.5, 1.0], &mut out, true).unwrap();
        assert_eq!(&out[8..], &q[..4]);
        assert!(slerp_batch(&p, &q, &[0.1, 0.2, 0.3], &mut out, true).is_err());
        let mut empty: Vec<f64> = vec![];
        slerp_batch(&p, &[], &[0.5], &mut empty, true).unwrap();
    }

    /// Pairs that take every path of [`slerp_in`] and [`nlerp_in`]: random, equal,
    /// opposite, a tiny and a subnormal angle apart, nearly opposite, the edge
    /// rotations of the test support; parameters at the ends, inside, beyond
    /// (extrapolating past `SIN_COS_MAX`) and NaN.
    fn edge_pairs() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut rng = crate::support::XorShift(0x5eed_1e55);
        let mut pairs: Vec<(Quat, Quat)> = Vec::new();
        let edges = crate::support::edge_unit_quats();
        for a in &edges {
            for b in &edges {
                pairs.push((*a, *b));
            }
        }
        for _ in 0..2_000 {
            let p =
                quaternion::normalize(&std::array::from_fn(|_| rng.uniform(-1.0, 1.0))).unwrap();
            let q =
                quaternion::normalize(&std::array::from_fn(|_| rng.uniform(-1.0, 1.0))).unwrap();
            let e = 10f64.powf(rng.uniform(-320.0, -1.0));
            let near = quaternion::normalize(&quaternion::add(&p, &[e, -e, 0.5 * e, 0.0])).unwrap();
            let mp = quaternion::scale(&p, -1.0);
            pairs.extend([(p, q), (p, p), (p, mp), (p, near), (p, quaternion::scale(&near, -1.0))]);
            pairs.push((p, [p[0] + 5e-324, p[1], p[2], p[3]]));
        }
        let ts = [0.0, 1.0, 0.5, 0.25, -0.3, 1.7, 3e4, f64::NAN];
        let (mut p, mut q, mut t) = (Vec::new(), Vec::new(), Vec::new());
        for (k, (a, b)) in pairs.iter().enumerate() {
            p.extend(a);
            q.extend(b);
            t.push(if k % 3 == 0 { ts[k % ts.len()] } else { rng.unit() });
        }
        (p, q, t)
    }

    /// The vectorised kernels (fast flavour, exact fallback) give the per-element
    /// functions' results bit for bit, broadcasting included.
    #[test]
    fn interpolation_batches_match_element_functions() {
        let (p, q, t) = edge_pairs();
        let n = t.len();
        let mut out = vec![0.0; 4 * n];
        // `out` against the element function `f` at every pair; finite unless t is NaN
        let check = |name: &str,
                     out: &[f64],
                     f: &dyn Fn(&Quat, &Quat, f64) -> Quat,
                     finite: bool| {
            for i in 0..n {
                let (a, b, o) =
                    (&p[4 * i..4 * i + 4], &q[4 * i..4 * i + 4], &out[4 * i..4 * i + 4]);
                let want = f(arr(a), arr(b), t[i]);
                assert!(same_bits(o, &want), "{name} {i}: {a:?} {b:?} {} -> {o:?} {want:?}", t[i]);
                if finite && !t[i].is_nan() {
                    assert!(o.iter().all(|x| x.is_finite()), "{name} {i}");
                }
            }
        };
        for shortest in [true, false] {
            slerp_batch(&p, &q, &t, &mut out, shortest).unwrap();
            check("slerp", &out, &|a, b, s| slerp(a, b, s, shortest), true);
            nlerp_batch(&p, &q, &t, &mut out, shortest).unwrap();
            check("nlerp", &out, &|a, b, s| nlerp(a, b, s, shortest), false);
        }
        rotvec_lerp_batch(&p, &q, &t, &mut out).unwrap();
        check("rotvec_lerp", &out, &rotvec_lerp, true);
        rotvec_offset_batch(&p, &q, &t, &mut out).unwrap();
        check("rotvec_offset", &out, &rotvec_offset, true);
        // one p against many q, one t
        slerp_batch(&p[..4], &q, &t[2..3], &mut out, true).unwrap();
        for i in (0..n).step_by(7) {
            let want = slerp(arr(&p[..4]), arr(&q[4 * i..4 * i + 4]), t[2], true);
            assert!(same_bits(&out[4 * i..4 * i + 4], &want), "broadcast {i}");
        }
        assert!(matches!(
            slerp_batch(&p[..8], &q[..12], &t[..1], &mut out[..12], true),
            Err(Error::Broadcast { .. })
        ));
    }

    /// `n` unevenly spaced keyframes of a smooth motion: `(times, quats)`.
    pub(crate) fn keyframes(n: usize) -> (Vec<f64>, Vec<f64>) {
        let times: Vec<f64> =
            (0..n).map(|i| i as f64 * 0.5 + 0.01 * ((i * 7) % 5) as f64).collect();
        let quats: Vec<f64> = (0..n)
            .flat_map(|i| {
                let x = i as f64;
                rotvec::to_quat(&[(0.7 * x).sin() * 2.0, (0.3 * x).cos(), 0.4 * x.sin() - 0.2])
            })
            .collect();
        (times, quats)
    }

    proptest! {
        #[test]
        fn prop_slerp_equals_rotvec_offset(p in unit(), q in unit(), t in 0.0..1.0f64) {
            let s = slerp(&p, &q, t, true);
            let r = rotvec_offset(&p, &q, t);
            prop_assert!(close(&s, &r, 1e-14), "{:?} {:?}", s, r);
        }

        #[test]
        fn prop_slerp_endpoints_and_constant_speed(p in unit(), q in unit(), t in 0.0..1.0f64, shortest: bool) {
            prop_assert_eq!(slerp(&p, &q, 0.0, shortest), p);
            let q1 = slerp(&p, &q, 1.0, shortest);
            prop_assert!(q1 == q || q1 == quaternion::scale(&q, -1.0));
            // Angle travelled is proportional to t (4-vector angle, so also without shortest).
            let total = 2.0 * quaternion::dot(&p, &q1).clamp(-1.0, 1.0).acos();
            let s = slerp(&p, &q, t, shortest);
            let part = 2.0 * quaternion::dot(&p, &s).clamp(-1.0, 1.0).acos();
            prop_assert!((part - t * total).abs() < 1e-7, "{} {}", part, t * total);
            // Unit to a few ulp the short way. The long way (`shortest = false`) between
            // nearly antipodal quaternions divides by a small sin(theta): measured up to
            // 24 eps over 2e6 random pairs.
            let ulps = if shortest { 4.0 } else { 64.0 };
            prop_assert!((quaternion::norm(&s) - 1.0).abs() <= ulps * f64::EPSILON);
            let n = nlerp(&p, &q, t, shortest);
            prop_assert!((quaternion::norm(&n) - 1.0).abs() <= 4.0 * f64::EPSILON);
        }
    }
}
