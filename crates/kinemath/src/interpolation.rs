//! Interpolation of vectors, rotations and keyframed rotation sequences.
//!
//! Per-element functions ([`lerp`], [`quat_lerp`], [`nlerp`], [`slerp`],
//! [`rotvec_lerp`], [`rotvec_offset`], [`matrix_lerp`]) have batch kernels (the
//! `*_batch` functions) that broadcast all three operands `p`, `q`, `t` through
//! [`map3`]. Keyframe interpolators: [`SlerpTable`] (scipy's `Slerp`) and
//! [`RotationSplineTable`] (scipy's `RotationSpline`), both evaluated in parallel
//! over query times above [`PAR_THRESHOLD`].

use crate::batch::{CHUNK, PAR_THRESHOLD};
use crate::error::{Error, Result};
use crate::rigid::{jacobian_matrix, k_cos, k_cot, k_sin, poly, SERIES_BELOW};
use crate::{matrix, quaternion, rotation, rotvec, vector, Mat3, Quat, Vec3};
use rayon::prelude::*;

// -------------------------------------------------------------- broadcasting

#[inline(always)]
fn arr<const N: usize>(s: &[f64]) -> &[f64; N] {
    s.try_into().expect("chunk length")
}

fn count(what: &str, len: usize, width: usize) -> Result<usize> {
    if len % width != 0 {
        return Err(Error::InvalidArgument(format!(
            "{what}: length {len} is not a multiple of {width}"
        )));
    }
    Ok(len / width)
}

/// `out[i] = f(a[i or 0], b[i or 0], c[i or 0])`: each operand holds one element or
/// `n` (numpy broadcasting of a leading dimension; an operand of zero elements
/// broadcasts only against single elements). Parallel above [`PAR_THRESHOLD`].
pub fn map3<const A: usize, const B: usize, const C: usize, const O: usize, F>(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    out: &mut [f64],
    f: F,
) -> Result<()>
where
    F: Fn(&[f64; A], &[f64; B], &[f64; C]) -> [f64; O] + Sync,
{
    let na = count("first operand", a.len(), A)?;
    let nb = count("second operand", b.len(), B)?;
    let nc = count("third operand", c.len(), C)?;
    let n = if na == 0 || nb == 0 || nc == 0 {
        0
    } else {
        na.max(nb).max(nc)
    };
    if [na, nb, nc].iter().any(|&k| k != n && k != 1) {
        return Err(Error::InvalidArgument(format!(
            "cannot broadcast {na}, {nb} and {nc} elements together"
        )));
    }
    if out.len() != n * O {
        return Err(Error::InvalidArgument(format!(
            "output: expected {} numbers, got {}",
            n * O,
            out.len()
        )));
    }
    let run = |start: usize, o: &mut [f64]| {
        for (k, r) in o.chunks_exact_mut(O).enumerate() {
            let i = start + k;
            let x = if na == 1 {
                &a[..A]
            } else {
                &a[i * A..(i + 1) * A]
            };
            let y = if nb == 1 {
                &b[..B]
            } else {
                &b[i * B..(i + 1) * B]
            };
            let z = if nc == 1 {
                &c[..C]
            } else {
                &c[i * C..(i + 1) * C]
            };
            r.copy_from_slice(&f(arr::<A>(x), arr::<B>(y), arr::<C>(z)));
        }
    };
    if n < PAR_THRESHOLD {
        run(0, out);
    } else {
        out.par_chunks_mut(O * CHUNK)
            .enumerate()
            .for_each(|(k, o)| run(k * CHUNK, o));
    }
    Ok(())
}

// ---------------------------------------------------------------- per element

/// `a + t (b - a)` for `t < 1/2` and `b - (1 - t)(b - a)` otherwise: exactly `a`
/// at `t = 0`, exactly `b` at `t = 1`, and exactly `a` for all `t` when `a == b`.
#[inline(always)]
fn lerp1(a: f64, b: f64, t: f64) -> f64 {
    if t < 0.5 {
        a + t * (b - a)
    } else {
        b - (1.0 - t) * (b - a)
    }
}

/// Linear interpolation `(1 - t) a + t b` of 3-vectors; exact endpoints
/// (`lerp(a, b, 0) == a`, `lerp(a, b, 1) == b`), extrapolates outside `[0, 1]`.
#[inline(always)]
pub fn lerp(a: &Vec3, b: &Vec3, t: f64) -> Vec3 {
    [
        lerp1(a[0], b[0], t),
        lerp1(a[1], b[1], t),
        lerp1(a[2], b[2], t),
    ]
}

/// Raw component-wise lerp of two 4-vectors (not normalised; `|result| < 1`
/// between distinct unit quaternions). Exact endpoints as [`lerp`].
#[inline(always)]
pub fn quat_lerp(p: &Quat, q: &Quat, t: f64) -> Quat {
    [
        lerp1(p[0], q[0], t),
        lerp1(p[1], q[1], t),
        lerp1(p[2], q[2], t),
        lerp1(p[3], q[3], t),
    ]
}

#[inline(always)]
fn hemisphere(p: &Quat, q: &Quat, shortest: bool) -> Quat {
    if shortest && quaternion::dot(p, q) < 0.0 {
        quaternion::scale(q, -1.0)
    } else {
        *q
    }
}

/// Normalised lerp `normalize((1 - t) p + t q)`; with `shortest`, `q` is replaced by
/// `-q` when `p . q < 0` (same rotation). Same path as [`slerp`] but not constant
/// speed (exact at `t = 0, 1/2, 1`). Returns `p` at `t = 0` and (the possibly flipped)
/// `q` at `t = 1` exactly. When the lerp vanishes (`q = -p`, `t = 1/2`, without
/// `shortest`) it falls back to [`slerp`] instead of dividing by zero.
#[inline]
pub fn nlerp(p: &Quat, q: &Quat, t: f64, shortest: bool) -> Quat {
    let q = hemisphere(p, q, shortest);
    if t == 0.0 {
        return *p;
    }
    if t == 1.0 {
        return q;
    }
    let r = quat_lerp(p, &q, t);
    let n = quaternion::norm(&r);
    if n == 0.0 {
        return slerp(p, &q, t, false);
    }
    quaternion::scale(&r, 1.0 / n)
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
#[inline]
pub fn slerp(p: &Quat, q: &Quat, t: f64, shortest: bool) -> Quat {
    let q = hemisphere(p, q, shortest);
    if t == 0.0 {
        return *p;
    }
    if t == 1.0 {
        return q;
    }
    let theta = 2.0
        * quaternion::norm(&quaternion::sub(&q, p))
            .atan2(quaternion::norm(&quaternion::add(&q, p)));
    let d = quaternion::dot(p, &q);
    let w = quaternion::sub(&q, &quaternion::scale(p, d));
    let wn = quaternion::norm(&w);
    let u = if wn > 1e-3 {
        quaternion::scale(&w, 1.0 / wn)
    } else if wn > 0.0 && d > -1.0 + 1e-15 {
        // Re-orthogonalise: rounding in `w` is amplified by 1 / |w|. Both
        // normalisations rescale by a power of two first, so a subnormal `w` (an
        // angle below 1e-308) still gives a unit direction.
        let (u, _) = quaternion::normalize_flagged(&w);
        let u = quaternion::sub(&u, &quaternion::scale(p, quaternion::dot(&u, p)));
        quaternion::normalize_flagged(&u).0
    } else if d > 0.0 || theta == 0.0 {
        return *p;
    } else {
        // p * i
        [p[3], p[2], -p[1], -p[0]]
    };
    let (s, c) = (t * theta).sin_cos();
    [
        c * p[0] + s * u[0],
        c * p[1] + s * u[1],
        c * p[2] + s * u[2],
        c * p[3] + s * u[3],
    ]
}

/// Linear interpolation of the rotation vectors (angles in `[0, pi]`) of `p` and `q`,
/// mapped back by the exponential: `to_quat(lerp(rv(p), rv(q), t))`. The naive
/// method: neither constant speed nor, in general, a geodesic; it jumps where a
/// rotation vector wraps at pi. Gives `canonical(p)` at `t = 0` and `canonical(q)` at
/// `t = 1` to rounding; exact for tiny angles (series in `rotvec`).
#[inline]
pub fn rotvec_lerp(p: &Quat, q: &Quat, t: f64) -> Quat {
    rotvec::to_quat(&lerp(&rotvec::from_quat(p), &rotvec::from_quat(q), t))
}

/// `normalize(p exp(t log(p* q)))` with `log` the rotation vector (angle in
/// `[0, pi]`) of the normalised product `p* q`: scipy's `Slerp` construction
/// (`p * Rotation.from_rotvec(t * (p.inv() * q).as_rotvec())`). Equals
/// `slerp(p, q, t, true)` to rounding (same sign too, for `t` in `[0, 1]`); exact to
/// rounding for nearly equal `p`, `q` (the angle comes from `atan2`). At a relative
/// angle of exactly pi the axis sign follows [`quaternion::canonical`].
#[inline(always)]
pub fn rotvec_offset(p: &Quat, q: &Quat, t: f64) -> Quat {
    let rv = relative_rotvec(p, q);
    quaternion::mul_normalized(p, &rotvec::to_quat(&vector::scale(&rv, t)))
}

/// Entry-wise `(1 - t) A + t B` of 3x3 matrices: deliberately naive, the result is
/// not a rotation in general (`matrix_lerp(R_y(-90), R_y(90), 1/2) = diag(0, 1, 0)`).
/// Exact endpoints.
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
    let n = count("quaternions", quats.len(), 4)?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(Error::InvalidArgument(format!(
            "`dt` must be positive and finite, got {dt:?}"
        )));
    }
    let m = n.saturating_sub(1);
    if out.len() != m {
        return Err(Error::InvalidArgument(format!(
            "output: expected {m} numbers, got {}",
            out.len()
        )));
    }
    let q = |i: usize| arr::<4>(&quats[4 * i..4 * i + 4]);
    let run = |start: usize, o: &mut [f64]| {
        for (k, r) in o.iter_mut().enumerate() {
            let i = start + k;
            *r = rotation::magnitude(&quaternion::mul(&quaternion::conj(q(i)), q(i + 1))) / dt;
        }
    };
    if m < PAR_THRESHOLD {
        run(0, out);
    } else {
        out.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(k, o)| run(k * CHUNK, o));
    }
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

/// [`nlerp`] with broadcasting.
pub fn nlerp_batch(p: &[f64], q: &[f64], t: &[f64], out: &mut [f64], shortest: bool) -> Result<()> {
    map3::<4, 4, 1, 4, _>(p, q, t, out, |x, y, s| nlerp(x, y, s[0], shortest))
}

/// [`slerp`] with broadcasting.
pub fn slerp_batch(p: &[f64], q: &[f64], t: &[f64], out: &mut [f64], shortest: bool) -> Result<()> {
    map3::<4, 4, 1, 4, _>(p, q, t, out, |x, y, s| slerp(x, y, s[0], shortest))
}

/// [`rotvec_lerp`] with broadcasting.
pub fn rotvec_lerp_batch(p: &[f64], q: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map3::<4, 4, 1, 4, _>(p, q, t, out, |x, y, s| rotvec_lerp(x, y, s[0]))
}

/// [`rotvec_offset`] with broadcasting.
pub fn rotvec_offset_batch(p: &[f64], q: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map3::<4, 4, 1, 4, _>(p, q, t, out, |x, y, s| rotvec_offset(x, y, s[0]))
}

/// [`matrix_lerp`] over row-major matrices (9 numbers each) with broadcasting.
pub fn matrix_lerp_batch(a: &[f64], b: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    map3::<9, 9, 1, 9, _>(a, b, t, out, |x, y, s| {
        let m = matrix_lerp(&mat3(x), &mat3(y), s[0]);
        [
            m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
        ]
    })
}

#[inline(always)]
fn mat3(m: &[f64; 9]) -> Mat3 {
    [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
}

// ------------------------------------------------------------------ keyframes

/// Keyframe times as the searches see them: a plain slice, or one field of
/// fixed-size records ([`Strided`]).
trait Knots: Sync {
    fn count(&self) -> usize;
    fn at(&self, i: usize) -> f64;
    /// Prefetches what a query in segment `i` will read (a hint only).
    fn prefetch(&self, i: usize);
}

/// A hint to the CPU that the cache line of `x` will be read soon. No effect on
/// results; a no-op off x86_64.
#[inline(always)]
fn prefetch<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `prefetcht0` only moves a cache line closer; it cannot fault, writes
    // nothing and reads nothing observable. The pointer comes from a reference. SSE
    // is part of the x86_64 baseline.
    unsafe {
        core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(
            (x as *const T).cast::<i8>(),
        )
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

impl Knots for [f64] {
    #[inline(always)]
    fn count(&self) -> usize {
        self.len()
    }
    #[inline(always)]
    fn at(&self, i: usize) -> f64 {
        self[i]
    }
    #[inline(always)]
    fn prefetch(&self, i: usize) {
        prefetch(&self[i]);
    }
}

/// Field `offset` of consecutive records of `stride` numbers.
struct Strided<'a> {
    data: &'a [f64],
    stride: usize,
    offset: usize,
}

impl Knots for Strided<'_> {
    #[inline(always)]
    fn count(&self) -> usize {
        self.data.len() / self.stride
    }
    #[inline(always)]
    fn at(&self, i: usize) -> f64 {
        self.data[i * self.stride + self.offset]
    }
    #[inline(always)]
    fn prefetch(&self, i: usize) {
        // Records i and i + 1 (a record may also straddle two lines).
        let a = i * self.stride;
        let b = ((i + 2) * self.stride).min(self.data.len()) - 1;
        prefetch(&self.data[a]);
        prefetch(&self.data[(a + b) / 2]);
        prefetch(&self.data[b]);
    }
}

/// Plain keyframe times with per-keyframe payload arrays (`(data, width)`) that a
/// query in segment `i` reads at `i` (and `i + 1`), for prefetching.
struct Keyed<'a, const P: usize> {
    times: &'a [f64],
    payload: [(&'a [f64], usize); P],
}

impl<const P: usize> Knots for Keyed<'_, P> {
    #[inline(always)]
    fn count(&self) -> usize {
        self.times.len()
    }
    #[inline(always)]
    fn at(&self, i: usize) -> f64 {
        self.times[i]
    }
    #[inline(always)]
    fn prefetch(&self, i: usize) {
        prefetch(&self.times[i]);
        for (data, w) in self.payload {
            let a = i * w;
            let b = ((i + 2) * w).min(data.len()) - 1;
            prefetch(&data[a]);
            prefetch(&data[b]);
        }
    }
}

/// First index `p` in `0..=a.count()` with `!pred(a[p])`, for a predicate that
/// holds on a prefix of `a`, by galloping from `guess` then bisecting: `O(log d)`
/// probes for a guess `d` places off.
#[inline]
fn partition_from<K: Knots + ?Sized>(a: &K, guess: usize, pred: impl Fn(f64) -> bool) -> usize {
    let n = a.count();
    let g = guess.min(n - 1);
    let (mut lo, mut hi);
    let mut step = 1;
    if pred(a.at(g)) {
        lo = g + 1;
        loop {
            let h = g + step;
            if h >= n {
                hi = n;
                break;
            }
            if !pred(a.at(h)) {
                hi = h;
                break;
            }
            lo = h + 1;
            step <<= 1;
        }
    } else {
        hi = g;
        loop {
            if step > g {
                lo = 0;
                break;
            }
            let l = g - step;
            if pred(a.at(l)) {
                lo = l + 1;
                break;
            }
            hi = l;
            step <<= 1;
        }
    }
    // Invariant: pred holds below lo, fails at hi (or hi == n).
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(a.at(mid)) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Search state carried from one query to the next within a chunk of queries:
/// the last segment and whether the queries have been ascending so far. Ascending
/// queries start from the last segment and gallop forward (a merge: `O(1)`
/// amortised for dense queries, `O(log gap)` for sparse ones); once a query
/// descends, every query starts from the uniform-spacing guess instead (`O(1)` for
/// evenly spaced keyframes, `O(log n)` at worst), which does not depend on the
/// previous query, so the memory accesses of successive random queries overlap.
#[derive(Clone, Copy)]
struct Cursor<'a> {
    seg: usize,
    last: f64,
    ascending: bool,
    t0: f64,
    scale: f64,
    max_seg: usize,
    bins: &'a [u32],
    bin_scale: f64,
}

impl<'a> Cursor<'a> {
    /// A cursor over `times`; `bins` is a [`segment_index`] of them, or empty to
    /// guess from uniform spacing.
    fn new<K: Knots + ?Sized>(times: &K, bins: &'a [u32]) -> Self {
        let n = times.count();
        let span = times.at(n - 1) - times.at(0);
        Cursor {
            seg: 0,
            last: f64::NEG_INFINITY,
            ascending: true,
            t0: times.at(0),
            scale: (n - 1) as f64 / span,
            max_seg: n - 2,
            bins,
            bin_scale: bins.len() as f64 / span,
        }
    }

    /// Prefetches the bucket of `t` (a hint only; nothing without an index).
    #[inline(always)]
    fn prefetch_bucket(&self, t: f64) {
        if !self.bins.is_empty() {
            let b = (((t - self.t0) * self.bin_scale) as usize).min(self.bins.len() - 1);
            prefetch(&self.bins[b]);
        }
    }

    /// The start segment for `t`: from the bucket index when there is one (at most
    /// a step or two from the answer whatever the spacing), else the segment `t`
    /// would be in if the keyframes were evenly spaced. NaN gives 0.
    #[inline(always)]
    fn guess(&self, t: f64) -> usize {
        if self.bins.is_empty() {
            (((t - self.t0) * self.scale) as usize).min(self.max_seg)
        } else {
            let b = (((t - self.t0) * self.bin_scale) as usize).min(self.bins.len() - 1);
            self.bins[b] as usize
        }
    }

    #[inline(always)]
    fn start(&mut self, t: f64) -> usize {
        self.ascending &= t >= self.last;
        self.last = t;
        if self.ascending {
            self.seg
        } else {
            self.guess(t)
        }
    }

    /// scipy `Slerp`'s segment of `t` in `[t_0, t_last]`: `searchsorted(times, t) - 1`
    /// (left side), with `t_0` in segment 0.
    #[inline(always)]
    fn left<K: Knots + ?Sized>(&mut self, times: &K, t: f64) -> usize {
        let g = self.start(t);
        let i = if times.at(g) < t && t <= times.at(g + 1) {
            g
        } else if t <= self.t0 {
            0
        } else {
            partition_from(times, g, |x| x < t) - 1
        };
        self.seg = i;
        i
    }

    /// scipy `PPoly`'s interval of `t`: `searchsorted(times, t, 'right') - 1` clipped
    /// to `[0, n - 2]` (the end segments extrapolate; NaN gives 0).
    #[inline(always)]
    fn right<K: Knots + ?Sized>(&mut self, times: &K, t: f64) -> usize {
        let g = self.start(t);
        let i = if times.at(g) <= t && t < times.at(g + 1) {
            g
        } else if !(t > self.t0) {
            0
        } else if t >= times.at(self.max_seg + 1) {
            self.max_seg
        } else {
            (partition_from(times, g, |x| x <= t) - 1).min(self.max_seg)
        };
        self.seg = i;
        i
    }
}

/// Queries ahead whose data [`for_queries`] prefetches once queries stop ascending.
const PREFETCH_AHEAD: usize = 8;

/// Runs `f(index, t, cursor)` for every query time, writing `O` numbers each, in
/// parallel chunks above [`PAR_THRESHOLD`]; returns the error of the lowest failing
/// index. For non-ascending queries the keyframe data of the query
/// [`PREFETCH_AHEAD`] places ahead (at its uniform-spacing guess) is prefetched:
/// random queries are otherwise bound by one memory latency each, as a query's
/// work is too long for the CPU to overlap the next one's misses by itself.
fn for_queries<const O: usize, K: Knots + ?Sized, F>(
    times: &K,
    bins: &[u32],
    t: &[f64],
    out: &mut [f64],
    f: F,
) -> Result<()>
where
    F: Fn(usize, f64, &mut Cursor) -> Result<[f64; O]> + Sync,
{
    if out.len() != O * t.len() {
        return Err(Error::InvalidArgument(format!(
            "output: expected {} numbers, got {}",
            O * t.len(),
            out.len()
        )));
    }
    let run = |start: usize, ts: &[f64], o: &mut [f64]| -> Result<()> {
        let mut cur = Cursor::new(times, bins);
        for (k, (&x, r)) in ts.iter().zip(o.chunks_exact_mut(O)).enumerate() {
            if !cur.ascending {
                // two stages: the bucket of a query far ahead, then (its bucket now
                // cached) the keyframe data of a nearer one
                if let Some(&y) = ts.get(k + 2 * PREFETCH_AHEAD) {
                    cur.prefetch_bucket(y);
                }
                if let Some(&y) = ts.get(k + PREFETCH_AHEAD) {
                    times.prefetch(cur.guess(y));
                }
            }
            r.copy_from_slice(&f(start + k, x, &mut cur)?);
        }
        Ok(())
    };
    if t.len() < PAR_THRESHOLD {
        run(0, t, out)
    } else {
        let errs: Vec<Error> = t
            .par_chunks(CHUNK)
            .zip(out.par_chunks_mut(O * CHUNK))
            .enumerate()
            .filter_map(|(c, (ts, o))| run(c * CHUNK, ts, o).err())
            .collect();
        errs.into_iter().next().map_or(Ok(()), Err)
    }
}

/// Checks keyframes: at least 2, one quaternion per time, times finite and strictly
/// increasing (in parallel for long sequences). Returns the keyframe count.
fn check_keyframes(times: &[f64], quats: &[f64]) -> Result<usize> {
    let n = times.len();
    if quats.len() % 4 != 0 {
        return Err(Error::InvalidArgument(format!(
            "quaternions: length {} is not a multiple of 4",
            quats.len()
        )));
    }
    if quats.len() / 4 != n {
        return Err(Error::InvalidArgument(format!(
            "Expected number of rotations to be equal to number of timestamps given, got {} rotations and {n} timestamps.",
            quats.len() / 4
        )));
    }
    if n < 2 {
        return Err(Error::InvalidArgument(format!(
            "At least 2 keyframes are required, got {n}."
        )));
    }
    let scan = |a: usize, b: usize| {
        (a..b).find(|&i| !times[i].is_finite() || (i + 1 < n && !(times[i + 1] > times[i])))
    };
    let first_bad = if n < PAR_THRESHOLD {
        scan(0, n)
    } else {
        (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .find_map_first(|c| scan(c * CHUNK, ((c + 1) * CHUNK).min(n)))
    };
    match first_bad {
        None => Ok(n),
        Some(i) if !times[i].is_finite() => Err(Error::InvalidArgument(format!(
            "Times must be finite, got {:?} at index {i}.",
            times[i]
        ))),
        Some(i) => Err(Error::InvalidArgument(format!(
            "Times must be in strictly increasing order (times[{i}] = {:?}, times[{}] = {:?}).",
            times[i],
            i + 1,
            times[i + 1]
        ))),
    }
}

#[inline(always)]
fn quat_at(quats: &[f64], i: usize) -> Quat {
    *arr::<4>(&quats[4 * i..4 * i + 4])
}

/// `p* q` grouped as `(pw qv - qw pv - pv x qv, pw qw + pv . qv)` (scipy's grouping
/// of the Hamilton product): for `q == p` every term of the vector part cancels
/// exactly, so equal keyframes give a relative rotation of exactly 0 (a constant
/// attitude has exactly zero rate). Equals `quaternion::mul(&conj(p), q)` to rounding.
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
/// unit-scale quaternions; if it underflows to 0 the limit `2 v / w` is used.
#[inline(always)]
fn relative_rotvec(p: &Quat, q: &Quat) -> Vec3 {
    let r = quaternion::canonical(&conj_mul(p, q));
    let vn = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let s = if vn == 0.0 {
        2.0 / r[3]
    } else {
        2.0 * vn.atan2(r[3]) / vn
    };
    [r[0] * s, r[1] * s, r[2] * s]
}

fn range_error(lo: f64, hi: f64, t: f64, i: usize) -> Error {
    Error::InvalidArgument(format!(
        "Interpolation times must be within the range [{lo:?}, {hi:?}], both inclusive (got {t:?} at index {i})."
    ))
}

/// Numbers per keyframe record of a slerp table: `[qx, qy, qz, qw, rx, ry, rz, t]`,
/// the keyframe quaternion `q_i`, the rotation vector `r_i` of `q_i* q_{i+1}` (zero
/// for the last keyframe) and the keyframe time `t_i`. A record is one 64-byte
/// cache line and holds everything a query in segment `i` reads besides `t_{i+1}`
/// (the next record), so a random query costs about one cache miss.
pub const SLERP_RECORD: usize = 8;

/// Builds the records of a slerp table over borrowed keyframes (see
/// [`SLERP_RECORD`]): checks the keyframes as [`SlerpTable::new`] and writes `8 n`
/// numbers into `table`, in parallel. With [`slerp_table_eval`] this is
/// [`SlerpTable`] over a caller-provided buffer (e.g. a numpy array).
pub fn slerp_table_build(times: &[f64], quats: &[f64], table: &mut [f64]) -> Result<()> {
    let n = check_keyframes(times, quats)?;
    if table.len() != SLERP_RECORD * n {
        return Err(Error::InvalidArgument(format!(
            "slerp table: expected {} numbers, got {}",
            SLERP_RECORD * n,
            table.len()
        )));
    }
    fill_table(times, quats, table);
    Ok(())
}

fn fill_table(times: &[f64], quats: &[f64], table: &mut [f64]) {
    let n = times.len();
    let fill = |start: usize, r: &mut [f64]| {
        for (k, rec) in r.chunks_exact_mut(SLERP_RECORD).enumerate() {
            let i = start + k;
            let p = quat_at(quats, i);
            let v = if i + 1 < n {
                relative_rotvec(&p, &quat_at(quats, i + 1))
            } else {
                [0.0; 3]
            };
            rec.copy_from_slice(&[p[0], p[1], p[2], p[3], v[0], v[1], v[2], times[i]]);
        }
    };
    if n < PAR_THRESHOLD {
        fill(0, table);
    } else {
        table
            .par_chunks_mut(SLERP_RECORD * CHUNK)
            .enumerate()
            .for_each(|(c, r)| fill(c * CHUNK, r));
    }
}

/// A bucket index over the keyframe times of a slerp table (one bucket per
/// keyframe): bucket `b` holds the segment that contains `t_0 + b (t_last - t_0) /
/// n`, so [`slerp_table_eval`] finds any query's segment within a step or two of its
/// bucket, for random queries and unevenly spaced keyframes alike. Empty (meaning:
/// guess from uniform spacing) for tables of more than `u32::MAX` keyframes.
pub fn slerp_table_index(table: &[f64]) -> Vec<u32> {
    let knots = Strided {
        data: table,
        stride: SLERP_RECORD,
        offset: 7,
    };
    segment_index(&knots)
}

fn segment_index<K: Knots + ?Sized>(times: &K) -> Vec<u32> {
    let n = times.count();
    if n < 2 || n > u32::MAX as usize {
        return Vec::new();
    }
    let (t0, span) = (times.at(0), times.at(n - 1) - times.at(0));
    let edge = |b: usize| t0 + span * (b as f64 / n as f64);
    // Each chunk of buckets finds its first segment by bisection, then merges.
    let fill = |first: usize, out: &mut [u32]| {
        let mut seg = (partition_from(times, 0, |x| x <= edge(first)).max(1) - 1).min(n - 2);
        for (k, o) in out.iter_mut().enumerate() {
            let e = edge(first + k);
            while seg < n - 2 && times.at(seg + 1) <= e {
                seg += 1;
            }
            *o = seg as u32;
        }
    };
    let mut bins = vec![0u32; n];
    if n < PAR_THRESHOLD {
        fill(0, &mut bins);
    } else {
        bins.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, o)| fill(c * CHUNK, o));
    }
    bins
}

/// Evaluates the slerp table of [`slerp_table_build`] (only its length is checked
/// here), with the bucket index of [`slerp_table_index`] (or an empty one). See
/// [`SlerpTable::eval`].
pub fn slerp_table_eval(table: &[f64], bins: &[u32], t: &[f64], out: &mut [f64]) -> Result<()> {
    if table.len() % SLERP_RECORD != 0 || table.len() < 2 * SLERP_RECORD {
        return Err(Error::InvalidArgument(format!(
            "slerp table: {} numbers is not a table of at least 2 records of {SLERP_RECORD}",
            table.len()
        )));
    }
    let knots = Strided {
        data: table,
        stride: SLERP_RECORD,
        offset: 7,
    };
    let (lo, hi) = (knots.at(0), knots.at(knots.count() - 1));
    for_queries::<4, _, _>(&knots, bins, t, out, |k, x, cur| {
        if !(x >= lo && x <= hi) {
            return Err(range_error(lo, hi, x, k));
        }
        let i = cur.left(&knots, x);
        let rec = arr::<SLERP_RECORD>(&table[SLERP_RECORD * i..SLERP_RECORD * (i + 1)]);
        let alpha = (x - rec[7]) / (knots.at(i + 1) - rec[7]);
        let r = [rec[4] * alpha, rec[5] * alpha, rec[6] * alpha];
        Ok(quaternion::mul_normalized(
            &[rec[0], rec[1], rec[2], rec[3]],
            &rotvec::to_quat(&r),
        ))
    })
}

/// Piecewise slerp between keyframes, as scipy's `Slerp`: for a query `t` in
/// segment `i` (`times[i] < t <= times[i+1]`, and `times[0]` in segment 0),
/// `normalize(q_i exp(alpha r_i))` with `alpha = (t - times[i]) / (times[i+1] -
/// times[i])` and `r_i` the rotation vector of `q_i* q_{i+1}` (shortest path, angle
/// in `[0, pi]`). Passes through every keyframe rotation (to rounding: the product
/// is normalised as scipy's); constant angular speed within each segment; continuous
/// in rotation but not in angular velocity at keyframes.
///
/// Stored as one [`SLERP_RECORD`] per keyframe (quaternion, relative rotation
/// vector, time). [`slerp_table_build`] + [`slerp_table_eval`] do the same over a
/// caller-provided buffer, and [`slerp_keyframes`] without any table.
#[derive(Debug, Clone)]
pub struct SlerpTable {
    records: Vec<[f64; SLERP_RECORD]>,
    bins: Vec<u32>,
}

impl SlerpTable {
    /// Builds the table from `n >= 2` strictly increasing finite `times` and `n`
    /// unit quaternions (`4n` numbers, `[x, y, z, w]`, used as given). The records
    /// are computed in parallel for long sequences.
    pub fn new(times: &[f64], quats: &[f64]) -> Result<Self> {
        let n = check_keyframes(times, quats)?;
        let mut records = vec![[0.0; SLERP_RECORD]; n];
        fill_table(times, quats, records.as_flattened_mut());
        let bins = slerp_table_index(records.as_flattened());
        Ok(SlerpTable { records, bins })
    }

    /// The number of keyframes.
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Always false: a table has at least 2 keyframes.
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// Keyframe time `i`.
    pub fn time(&self, i: usize) -> f64 {
        self.records[i][7]
    }

    /// Keyframe quaternion `i` (as given to [`SlerpTable::new`]).
    pub fn quat(&self, i: usize) -> Quat {
        *arr::<4>(&self.records[i][..4])
    }

    /// The rotation vector of `q_i* q_{i+1}` (segment `i`; zero for the last keyframe).
    pub fn rotvec(&self, i: usize) -> Vec3 {
        *arr::<3>(&self.records[i][4..7])
    }

    /// The records ([`SLERP_RECORD`]).
    pub fn records(&self) -> &[[f64; SLERP_RECORD]] {
        &self.records
    }

    /// Interpolated rotations at the query times `t` (4 numbers each in `out`). A
    /// query outside `[times[0], times[n-1]]` (or NaN) is an error naming the range
    /// and the first offending index. Queries in any order (see the search notes on
    /// the cursor): ascending runs are merged against the keyframes, others found by
    /// a galloping search from their bucket in the segment index. Parallel over queries above
    /// [`PAR_THRESHOLD`].
    pub fn eval(&self, t: &[f64], out: &mut [f64]) -> Result<()> {
        slerp_table_eval(self.records.as_flattened(), &self.bins, t, out)
    }
}

/// One-shot [`SlerpTable`] evaluation over borrowed keyframes, without building
/// the table: each query computes its segment's relative rotation vector itself.
/// Same results, bit for bit, as `SlerpTable::new(times, quats)?.eval(t, out)`;
/// cheaper when there are not many more queries than keyframes.
pub fn slerp_keyframes(times: &[f64], quats: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    check_keyframes(times, quats)?;
    let (lo, hi) = (times[0], times[times.len() - 1]);
    let knots = Keyed {
        times,
        payload: [(quats, 4)],
    };
    for_queries::<4, _, _>(&knots, &[], t, out, |k, x, cur| {
        if !(x >= lo && x <= hi) {
            return Err(range_error(lo, hi, x, k));
        }
        let i = cur.left(times, x);
        let (p, q) = (quat_at(quats, i), quat_at(quats, i + 1));
        let alpha = (x - times[i]) / (times[i + 1] - times[i]);
        Ok(quaternion::mul_normalized(
            &p,
            &rotvec::to_quat(&vector::scale(&relative_rotvec(&p, &q), alpha)),
        ))
    })
}

// ---------------------------------------------------------------- the spline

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
    [
        w[0] + 0.5 * c1[0] + k * c2[0],
        w[1] + 0.5 * c1[1] + k * c2[1],
        w[2] + 0.5 * c1[2] + k * c2[2],
    ]
}

/// `J_r(r) d = d - k_cos [r]x d + k_sin [r]x^2 d`: rotation-vector derivative `d` to
/// angular rate.
#[inline(always)]
fn rotvec_dot_to_rate(r: &Vec3, d: &Vec3) -> Vec3 {
    let c1 = vector::cross(r, d);
    let c2 = vector::cross(r, &c1);
    let a = vector::norm(r);
    let (k1, k2) = (k_cos(a), k_sin(a));
    [
        d[0] - k1 * c1[0] + k2 * c2[0],
        d[1] - k1 * c1[1] + k2 * c2[1],
        d[2] - k1 * c1[2] + k2 * c2[2],
    ]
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
        (
            (-x * s - 2.0 * (c - 1.0)) / (x2 * x2),
            (-2.0 * x + 3.0 * s - x * c) / (x2 * x2 * x),
        )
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
                Error::InvalidArgument("RotationSpline: singular angular-rate system".into())
            })?;
            cprime.push(if r + 1 < m {
                matrix::mul(&inv, &sup[r])
            } else {
                [[0.0; 3]; 3]
            });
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
    Error::InvalidArgument(
        "array must not contain infs or NaNs: the angular rates of the rotation spline diverged (keyframe \
         intervals too uneven)"
            .to_string(),
    )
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
        let rv: Vec<Vec3> = (0..ns)
            .map(|i| relative_rotvec(&qs[i], &qs[i + 1]))
            .collect();
        let mut rates: Vec<Vec3> = (0..ns)
            .map(|i| vector::scale(&rv[i], 1.0 / dt[i]))
            .collect();
        let first = rates[0];
        let rvdot: Vec<Vec3> = if n == 2 {
            rates.clone()
        } else {
            Self::solve_rates(&dt, &rv, &mut rates, &first)?
        };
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
        Ok(RotationSplineTable {
            times: times.to_vec(),
            quats: qs,
            coeffs,
        })
    }

    /// Solves for the interior angular rates. On entry `rates[k] = rv[k] / dt[k]`;
    /// on exit `rates[k]` (k < n - 2) is the rate at keyframe `k + 1` and
    /// `rates[n - 2]` the chord rate of the last segment. Returns the
    /// rotation-vector derivatives at the end of every segment.
    fn solve_rates(dt: &[f64], rv: &[Vec3], rates: &mut [Vec3], first: &Vec3) -> Result<Vec<Vec3>> {
        let ns = dt.len();
        let m = ns - 1;
        let a: Vec<Mat3> = rv
            .iter()
            .map(|r| jacobian_matrix(r, 0.5, k_cot(vector::norm(r))))
            .collect();
        let ainv: Vec<Mat3> = rv
            .iter()
            .map(|r| {
                let x = vector::norm(r);
                jacobian_matrix(r, -k_cos(x), k_sin(x))
            })
            .collect();
        let sub: Vec<Mat3> = (0..m).map(|r| mat_scale(&ainv[r], 2.0 / dt[r])).collect();
        let sup: Vec<Mat3> = (0..m)
            .map(|r| mat_scale(&a[r + 1], 2.0 / dt[r + 1]))
            .collect();
        let diag: Vec<f64> = (0..m)
            .map(|r| 4.0 * (1.0 / dt[r] + 1.0 / dt[r + 1]))
            .collect();
        let system = BlockTridiagonal::new(sub, &diag, &sup)?;
        let mut b0: Vec<Vec3> = (0..m)
            .map(|r| {
                let (h0, h1) = (dt[r], dt[r + 1]);
                vector::scale(
                    &axpy(
                        1.0 / (h0 * h0),
                        &rv[r],
                        &vector::scale(&rv[r + 1], 1.0 / (h1 * h1)),
                    ),
                    6.0,
                )
            })
            .collect();
        b0[0] = axpy(-2.0 / dt[0], &matrix::mul_vec(&ainv[0], first), &b0[0]);
        b0[m - 1] = axpy(
            -2.0 / dt[ns - 1],
            &matrix::mul_vec(&a[ns - 1], &rates[ns - 1]),
            &b0[m - 1],
        );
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
        if !rates
            .as_flattened()
            .iter()
            .chain(rvdot.as_flattened())
            .all(|x| x.is_finite())
        {
            return Err(diverged());
        }
        Ok(rvdot)
    }

    /// The keyframe times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The keyframe quaternions, as given to [`RotationSplineTable::new`].
    pub fn quats(&self) -> &[Quat] {
        &self.quats
    }

    /// Per segment `[c0, c1, c2]` with `r_i(s) = ((c0 s + c1) s + c2) s`; `c2` is the
    /// angular rate at the segment start.
    pub fn coefficients(&self) -> &[[Vec3; 3]] {
        &self.coeffs
    }

    /// Evaluates at the query times `t`: `order = 0` gives rotations (4 numbers per
    /// time, `normalize(q_i exp(r_i(s)))`), `1` the angular rate `J_r(r) r'` and `2`
    /// the angular acceleration `J_r(r) r'' + (quadratic term)` (3 numbers each,
    /// rad/s and rad/s^2, as scipy: body-frame, i.e. `2 vec(q* dq/dt)` for the
    /// interpolated `q`). Any other order is an error. Times
    /// outside the keyframes extrapolate; NaN times give NaN. The segment of a time
    /// equal to an interior knot is the one starting there (`r = 0` exactly, so the
    /// spline passes through the keyframe rotations exactly, up to normalisation).
    pub fn eval(&self, t: &[f64], order: usize, out: &mut [f64]) -> Result<()> {
        let times = &self.times[..];
        let knots = Keyed {
            times,
            payload: [
                (self.coeffs.as_flattened().as_flattened(), 9),
                (self.quats.as_flattened(), 4),
            ],
        };
        let locate = |x: f64, cur: &mut Cursor| {
            let i = cur.right(times, x);
            (i, x - times[i])
        };
        match order {
            0 => for_queries::<4, _, _>(&knots, &[], t, out, |_, x, cur| {
                let (i, s) = locate(x, cur);
                let [c0, c1, c2] = &self.coeffs[i];
                let r: Vec3 = std::array::from_fn(|k| ((c0[k] * s + c1[k]) * s + c2[k]) * s);
                Ok(quaternion::mul_normalized(
                    &self.quats[i],
                    &rotvec::to_quat(&r),
                ))
            }),
            1 => for_queries::<3, _, _>(&knots, &[], t, out, |_, x, cur| {
                let (i, s) = locate(x, cur);
                let [c0, c1, c2] = &self.coeffs[i];
                let r: Vec3 = std::array::from_fn(|k| ((c0[k] * s + c1[k]) * s + c2[k]) * s);
                let d: Vec3 = std::array::from_fn(|k| (3.0 * c0[k] * s + 2.0 * c1[k]) * s + c2[k]);
                Ok(rotvec_dot_to_rate(&r, &d))
            }),
            2 => for_queries::<3, _, _>(&knots, &[], t, out, |_, x, cur| {
                let (i, s) = locate(x, cur);
                let [c0, c1, c2] = &self.coeffs[i];
                let r: Vec3 = std::array::from_fn(|k| ((c0[k] * s + c1[k]) * s + c2[k]) * s);
                let d: Vec3 = std::array::from_fn(|k| (3.0 * c0[k] * s + 2.0 * c1[k]) * s + c2[k]);
                let dd: Vec3 = std::array::from_fn(|k| 6.0 * c0[k] * s + 2.0 * c1[k]);
                Ok(vector::add(
                    &rotvec_dot_to_rate(&r, &dd),
                    &accel_nonlinear(&r, &d),
                ))
            }),
            _ => Err(Error::InvalidArgument("`order` must be 0, 1 or 2.".into())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI};

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    fn angle(p: &Quat, q: &Quat) -> f64 {
        rotation::magnitude(&quaternion::mul(&quaternion::conj(p), q))
    }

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
        assert!(close(
            &lerp(&a, &b, 0.5),
            &[0.2, -0.4, 0.5 * (1e10 - 7.0)],
            1e-15 * 1e10
        ));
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
            (angle(&long, &rotvec::to_quat(&[0.0, 0.0, -3.0 * PI / 4.0]))).abs() < 1e-15,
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
        assert!(close(
            &nlerp(&p, &q, 0.5, true),
            &slerp(&p, &q, 0.5, true),
            1e-16
        ));
        // rotvec lerp between Rx(90) and Ry(90) at 1/2: rotvec (pi/4, pi/4, 0).
        let a = rotvec::to_quat(&[FRAC_PI_2, 0.0, 0.0]);
        let b = rotvec::to_quat(&[0.0, FRAC_PI_2, 0.0]);
        let m = rotvec_lerp(&a, &b, 0.5);
        assert!(close(
            &rotvec::from_quat(&m),
            &[PI / 4.0, PI / 4.0, 0.0],
            1e-15
        ));
        // ... which differs from the slerp midpoint (not a geodesic in general).
        assert!(angle(&m, &slerp(&a, &b, 0.5, true)) > 1e-3);
    }

    #[test]
    fn angular_speed_hand_values() {
        let qs: Vec<f64> = (0..5)
            .flat_map(|i| rotvec::to_quat(&[0.0, 0.1 * (i * i) as f64, 0.0]))
            .collect();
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
        let q: Vec<f64> = [
            [0.0, 0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2],
            [FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2],
        ]
        .concat();
        let mut out = vec![0.0; 8];
        slerp_batch(&p, &q, &[0.5], &mut out, true).unwrap();
        assert!(close(
            &out[..4],
            &slerp(&p, arr::<4>(&q[..4]), 0.5, true),
            0.0
        ));
        // Single p, q; many t.
        let mut out = vec![0.0; 12];
        slerp_batch(&p, &q[..4], &[0.0, 0.5, 1.0], &mut out, true).unwrap();
        assert_eq!(&out[8..], &q[..4]);
        assert!(slerp_batch(&p, &q, &[0.1, 0.2, 0.3], &mut out, true).is_err());
        let mut empty: Vec<f64> = vec![];
        slerp_batch(&p, &[], &[0.5], &mut empty, true).unwrap();
    }

    fn keyframes(n: usize) -> (Vec<f64>, Vec<f64>) {
        let times: Vec<f64> = (0..n)
            .map(|i| i as f64 * 0.5 + 0.01 * ((i * 7) % 5) as f64)
            .collect();
        let quats: Vec<f64> = (0..n)
            .flat_map(|i| {
                let x = i as f64;
                rotvec::to_quat(&[(0.7 * x).sin() * 2.0, (0.3 * x).cos(), 0.4 * x.sin() - 0.2])
            })
            .collect();
        (times, quats)
    }

    #[test]
    fn slerp_table_matches_pairwise_and_errors() {
        let (times, quats) = keyframes(7);
        let table = SlerpTable::new(&times, &quats).unwrap();
        let ts = [times[0], 0.3, times[2], 1.77, times[6], 0.7, 0.2];
        let mut out = vec![0.0; 4 * ts.len()];
        table.eval(&ts, &mut out).unwrap();
        let mut out2 = vec![0.0; 4 * ts.len()];
        slerp_keyframes(&times, &quats, &ts, &mut out2).unwrap();
        assert_eq!(out, out2);
        assert!(
            close(&out[..4], &quats[..4], 1e-15),
            "{:?} {:?}",
            &out[..4],
            &quats[..4]
        );
        for (k, &t) in ts.iter().enumerate() {
            let i = times.partition_point(|&x| x < t).max(1) - 1;
            let a = (t - times[i]) / (times[i + 1] - times[i]);
            let want = slerp(&quat_at(&quats, i), &quat_at(&quats, i + 1), a, true);
            assert!(
                angle(arr::<4>(&out[4 * k..4 * k + 4]), &want) < 1e-15,
                "{t}"
            );
        }
        // Knot values are reached (segment i, alpha = 1).
        assert!(angle(arr::<4>(&out[8..12]), &quat_at(&quats, 2)) < 1e-15);
        assert!(table.eval(&[times[6] + 1e-12], &mut out[..4]).is_err());
        match table.eval(&[0.1, f64::NAN], &mut out[..8]) {
            Err(Error::InvalidArgument(m)) => {
                assert!(m.contains("index 1") && m.contains("[0.0, "), "{m}")
            }
            other => panic!("{other:?}"),
        }
        assert!(SlerpTable::new(&[0.0, 1.0, 1.0], &quats[..12]).is_err());
        assert!(SlerpTable::new(&[0.0, f64::NAN], &quats[..8]).is_err());
        assert!(SlerpTable::new(&[0.0], &quats[..4]).is_err());
        assert!(SlerpTable::new(&[0.0, 1.0], &quats[..12]).is_err());
    }

    #[test]
    fn slerp_table_parallel_random_and_sorted_queries() {
        let n = PAR_THRESHOLD + 123;
        let (times, quats) = keyframes(n);
        let table = SlerpTable::new(&times, &quats).unwrap();
        let (t0, t1) = (times[0], times[n - 1]);
        let m = 3 * PAR_THRESHOLD;
        let sorted: Vec<f64> = (0..m)
            .map(|k| t0 + (t1 - t0) * k as f64 / (m - 1) as f64)
            .collect();
        let random: Vec<f64> = (0..m)
            .map(|k| t0 + (t1 - t0) * ((k * 7919) % m) as f64 / (m - 1) as f64)
            .collect();
        let mut a = vec![0.0; 4 * m];
        let mut b = vec![0.0; 4 * m];
        table.eval(&sorted, &mut a).unwrap();
        table.eval(&random, &mut b).unwrap();
        for k in (0..m).step_by(331) {
            let j = (k * 7919) % m;
            assert_eq!(&b[4 * k..4 * k + 4], &a[4 * j..4 * j + 4]);
            let t = sorted[k];
            let i = times.partition_point(|&x| x < t).max(1) - 1;
            let al = (t - times[i]) / (times[i + 1] - times[i]);
            let want = rotvec_offset(&quat_at(&quats, i), &quat_at(&quats, i + 1), al);
            assert_eq!(&a[4 * k..4 * k + 4], &want);
        }
        // Descending queries, and the borrowed-buffer kernels.
        let rev: Vec<f64> = sorted.iter().rev().copied().collect();
        let mut c = vec![0.0; 4 * m];
        let mut rec = vec![0.0; SLERP_RECORD * n];
        slerp_table_build(&times, &quats, &mut rec).unwrap();
        assert_eq!(rec.as_slice(), table.records().as_flattened());
        assert_eq!(table.quat(n - 1), quat_at(&quats, n - 1));
        assert_eq!(table.time(n - 1), times[n - 1]);
        assert_eq!(
            table.rotvec(5),
            relative_rotvec(&quat_at(&quats, 5), &quat_at(&quats, 6))
        );
        slerp_table_eval(&rec, &[], &rev, &mut c).unwrap();
        for k in (0..m).step_by(97) {
            assert_eq!(&c[4 * k..4 * k + 4], &a[4 * (m - 1 - k)..4 * (m - k)]);
        }
        slerp_table_eval(&rec, &slerp_table_index(&rec), &rev, &mut c).unwrap();
        for k in (0..m).step_by(97) {
            assert_eq!(&c[4 * k..4 * k + 4], &a[4 * (m - 1 - k)..4 * (m - k)]);
        }
        slerp_keyframes(&times, &quats, &random, &mut c).unwrap();
        assert_eq!(b, c);
        let mut bad = sorted.clone();
        bad[m - 10] = t1 + 1.0;
        bad[m - 5] = f64::NAN;
        match table.eval(&bad, &mut a) {
            Err(Error::InvalidArgument(msg)) => {
                assert!(msg.contains(&format!("index {}", m - 10)), "{msg}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn partition_from_agrees_with_partition_point() {
        let a: Vec<f64> = (0..50).map(|i| (i / 3) as f64).collect();
        for g in [0, 1, 7, 25, 49, 60] {
            for t in [-1.0, 0.0, 0.5, 3.0, 8.0, 16.0, 17.0] {
                assert_eq!(
                    partition_from(a.as_slice(), g, |x| x < t),
                    a.partition_point(|&x| x < t)
                );
                assert_eq!(
                    partition_from(a.as_slice(), g, |x| x <= t),
                    a.partition_point(|&x| x <= t)
                );
                let rec: Vec<f64> = a.iter().flat_map(|&x| [0.0, x, 9.0]).collect();
                let s = Strided {
                    data: &rec,
                    stride: 3,
                    offset: 1,
                };
                assert_eq!(
                    partition_from(&s, g, |x| x < t),
                    a.partition_point(|&x| x < t)
                );
            }
        }
    }

    #[test]
    fn rate_maps_are_inverse_and_tables_are_sync() {
        fn is_sync<T: Sync + Send>() {}
        is_sync::<SlerpTable>();
        is_sync::<RotationSplineTable>();
        for r in [
            [0.0, 0.0, 0.0],
            [1e-7, -2e-7, 0.0],
            [0.3, -0.2, 0.9],
            [1.5, 2.0, -1.0],
        ] {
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
        sp.eval(&t, 0, &mut out).unwrap();
        for (k, &x) in t.iter().enumerate() {
            let a = (x - times[0]) / (times[1] - times[0]);
            let want = slerp(&quat_at(&quats, 0), &quat_at(&quats, 1), a, true);
            assert!(angle(arr::<4>(&out[4 * k..4 * k + 4]), &want) < 1e-15);
        }
        let mut w = vec![0.0; 9];
        sp.eval(&t, 1, &mut w).unwrap();
        // Body-frame rate J_r(r) r' with r' = rv / dt parallel to r: constant rv / dt.
        let rv = relative_rotvec(&quat_at(&quats, 0), &quat_at(&quats, 1));
        let body = vector::scale(&rv, 1.0 / (times[1] - times[0]));
        for k in 0..3 {
            assert!(close(&w[3 * k..3 * k + 3], &body, 1e-15), "{w:?} {body:?}");
        }
        assert!(sp.eval(&t, 3, &mut w).is_err());
    }

    #[test]
    fn spline_passes_through_keyframes_and_is_c2() {
        let (times, quats) = keyframes(9);
        let sp = RotationSplineTable::new(&times, &quats).unwrap();
        let mut out = vec![0.0; 4 * times.len()];
        sp.eval(&times, 0, &mut out).unwrap();
        for i in 0..times.len() {
            assert!(
                angle(arr::<4>(&out[4 * i..4 * i + 4]), &quat_at(&quats, i)) < 1e-14,
                "{i}"
            );
        }
        // Rate and acceleration continuous at interior knots; the rotation too.
        for i in 1..times.len() - 1 {
            let h = 1e-7;
            let t = [times[i] - h, times[i] + h];
            let mut q = vec![0.0; 8];
            let mut w = vec![0.0; 6];
            let mut a = vec![0.0; 6];
            sp.eval(&t, 0, &mut q).unwrap();
            sp.eval(&t, 1, &mut w).unwrap();
            sp.eval(&t, 2, &mut a).unwrap();
            assert!(angle(arr::<4>(&q[..4]), arr::<4>(&q[4..])) < 1e-5);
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
        sp.eval(&[t - h, t + h], 0, &mut q).unwrap();
        let mut w = vec![0.0; 3];
        sp.eval(&[t], 1, &mut w).unwrap();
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
        sp.eval(&[times[0] - 1.0, times[4] + 1.0, f64::NAN], 0, &mut out)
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
        let t = [0.0, 5.0, 10.0, 17.5, 33.0, 40.0, -3.0, 45.0];
        let mut q = vec![0.0; 32];
        let mut w = vec![0.0; 24];
        let mut a = vec![0.0; 24];
        sp.eval(&t, 0, &mut q).unwrap();
        sp.eval(&t, 1, &mut w).unwrap();
        sp.eval(&t, 2, &mut a).unwrap();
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
        let err = |x: &[f64], y: &[f64]| {
            x.iter()
                .zip(y)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        assert!(err(&q, &q_ref) < 1e-14, "{}", err(&q, &q_ref));
        assert!(err(&w, &w_ref) < 1e-15, "{}", err(&w, &w_ref));
        assert!(err(&a, &a_ref) < 1e-15, "{}", err(&a, &a_ref));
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
            prop_assert!((quaternion::norm(&s) - 1.0).abs() < 1e-15);
            let n = nlerp(&p, &q, t, shortest);
            prop_assert!((quaternion::norm(&n) - 1.0).abs() < 1e-15);
        }
    }
}
