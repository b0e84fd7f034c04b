//! Operations on rotations that combine representations: checked matrix
//! conversion, magnitude, powers, the chordal mean, Wahba's problem
//! (`align_vectors`) and reduction by symmetry groups.

use crate::batch::{
    arr, check_len, inline_map, map, map2, map_checked, map_count, map_count_up_to, try_map,
    UP_TO_AVX512,
};
use crate::eigen;
use crate::error::{Error, Result};
use crate::euler::{self, EulerSeq};
use crate::fastmath::{self, Fast, Flavour, Full};
use crate::matrix;
use crate::quaternion::{self, IDENTITY};
use crate::rotvec;
use crate::vector;
use crate::{Mat3, Quat, Vec3};

mod groups;
pub use groups::{group, Group};

/// The unit quaternion of a rotation matrix. Unless `assume_valid`, a matrix with
/// `det <= 0` is an error and a matrix that is not orthogonal (see
/// [`matrix::is_orthogonal`]) is replaced by its nearest rotation
/// ([`matrix::nearest_rotation`]), so any positive-determinant matrix is accepted.
/// Scale-invariant: `s M` gives the rotation of `M` for every `s > 0`, subnormal and
/// huge entries included (see [`matrix::rescaled`]). A NaN or infinite entry gives
/// NaN.
///
/// # Examples
///
/// ```
/// use kinemath::rotation::from_matrix;
/// // the rotation by pi/2 about z, and twice that matrix: the same rotation
/// let m = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
/// let q = from_matrix(&m, false).unwrap();
/// let h = std::f64::consts::FRAC_1_SQRT_2;
/// assert!((q[2] - h).abs() < 1e-15 && (q[3] - h).abs() < 1e-15);
/// let q2 = from_matrix(&m.map(|r| r.map(|x| 2.0 * x)), false).unwrap();
/// assert!(q.iter().zip(&q2).all(|(a, b)| (a - b).abs() < 1e-15));
/// // a reflection is not a rotation
/// let mirror = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
/// assert!(from_matrix(&mirror, false).is_err());
/// ```
#[inline(always)]
pub fn from_matrix(m: &Mat3, assume_valid: bool) -> Result<Quat> {
    let Some(big) = matrix::max_abs_finite(m) else {
        return Ok([f64::NAN; 4]);
    };
    if !assume_valid {
        let r = matrix::rescaled(m, big);
        let det = matrix::determinant(&r);
        if det <= 0.0 {
            return Err(Error::NonPositiveDeterminant { index: 0, det: matrix::determinant(m) });
        }
        if !matrix::is_orthogonal(&r) {
            return Ok(matrix::nearest_rotation(&r));
        }
        return Ok(quaternion::from_matrix(&r));
    }
    Ok(quaternion::from_matrix(m))
}

/// The rotation angle in `[0, pi]` of a unit quaternion: `2 atan2(|v|, |w|)`, accurate
/// at 0 and at pi alike (no `acos`). Branch-free ([`fastmath`]).
#[must_use]
#[inline(always)]
pub fn magnitude(q: &Quat) -> f64 {
    magnitude_in::<Full>(q)
}

/// [`magnitude`] in either [`Flavour`] (the batch kernel runs [`fastmath::Fast`] and
/// redoes its NaN results with [`Full`]).
#[must_use]
#[inline(always)]
pub fn magnitude_in<F: Flavour>(q: &Quat) -> f64 {
    2.0 * fastmath::atan2_first_quadrant(F::norm3(&[q[0], q[1], q[2]]), q[3].abs())
}

/// The rotation `q^n`: `n` times the (shortest) rotation vector of `q`. Exactly the
/// identity for `n = 0`, `q` for `n = 1` and its inverse for `n = -1`.
#[must_use]
#[inline]
pub fn pow(q: &Quat, n: f64) -> Quat {
    if n == 0.0 {
        IDENTITY
    } else if n == 1.0 {
        *q
    } else if n == -1.0 {
        quaternion::conj(q)
    } else {
        pow_general_in::<Full>(q, n)
    }
}

/// `q^n` by the rotation vector, `to_quat(n from_quat(q))`: [`pow`] for `n` other
/// than 0 and +-1, in either [`Flavour`] ([`pow_batch`] runs [`fastmath::Fast`] and
/// redoes its NaN results with [`Full`]).
#[must_use]
#[inline(always)]
fn pow_general_in<F: Flavour>(q: &Quat, n: f64) -> Quat {
    rotvec::to_quat_in::<F>(&vector::scale(&rotvec::from_quat_in::<F>(q), n))
}

/// The weighted chordal L2 mean of unit quaternions given as a flat `[x, y, z, w]`
/// buffer: the eigenvector of the largest eigenvalue of `sum_i w_i q_i q_i^T`
/// (Markley et al., 2007). Invariant under `q_i -> -q_i`. Returns NaN when the
/// input contains NaN; an empty set is an error.
#[allow(clippy::needless_range_loop, reason = "the lower triangle mirrors the upper one by index")]
pub fn mean(quats: &[f64], weights: Option<&[f64]>) -> Result<Quat> {
    let n = quats.len() / 4;
    if n == 0 {
        return Err(empty_mean());
    }
    let mut k = [[0.0; 4]; 4];
    for (i, q) in quats.chunks_exact(4).enumerate() {
        let w = weights.map_or(1.0, |w| w[i]);
        for (r, row) in k.iter_mut().enumerate() {
            for (c, kc) in row.iter_mut().enumerate().skip(r) {
                *kc += w * q[r] * q[c];
            }
        }
    }
    for r in 0..4 {
        for c in 0..r {
            k[r][c] = k[c][r];
        }
    }
    if k.iter().flatten().any(|x| !x.is_finite()) {
        return Ok([f64::NAN; 4]);
    }
    let (_, v) = eigen::largest_symmetric(&k);
    Ok(v)
}

/// The error of a mean over no rotations (scipy's message).
fn empty_mean() -> Error {
    Error::InvalidArgument("Mean of an empty rotation set is undefined.".into())
}

/// The solution of Wahba's problem: the rotation `C` minimising
/// `sum_i w_i |a_i - C b_i|^2`, its root sum of squared distances, and, on request,
/// the sensitivity matrix of the estimate.
#[derive(Debug, Clone, Copy)]
pub struct Alignment {
    pub rotation: Quat,
    pub rssd: f64,
    pub sensitivity: Option<Mat3>,
    /// False when the optimum is not unique or poorly defined (finite weights, more
    /// than one pair): the second and third singular values of `B` sum to less than
    /// `1e-16` times the first, scipy's criterion for its warning.
    pub unique: bool,
}

/// Aligns the vectors `b` onto `a` (`rotate(q, b_i) ~ a_i`).
///
/// With all weights finite and more than one pair, this is the SVD (Kabsch) solution
/// on `B = sum w_i a_i b_i^T`, det-corrected, computed by one-sided Jacobi
/// ([`eigen::svd3`]), which keeps the accuracy of weights of very different sizes.
/// With one infinite weight (or a single pair) that pair is aligned exactly (the
/// minimal rotation, stable for antiparallel vectors) and the remaining rotation about
/// it minimises the rest. Negative weights, more than one infinite weight, zero primary
/// vectors, or a sensitivity request in the exact-pair case are errors.
pub fn align_vectors(
    a: &[Vec3],
    b: &[Vec3],
    weights: &[f64],
    want_sensitivity: bool,
) -> Result<Alignment> {
    let n = a.len();
    if weights.iter().any(|&w| w < 0.0) {
        return Err(Error::InvalidArgument("`weights` may not contain negative values".into()));
    }
    let n_inf = if n == 1 { 1 } else { weights.iter().filter(|w| w.is_infinite()).count() };
    if n_inf > 1 {
        return Err(Error::InvalidArgument("Only one infinite weight is allowed".into()));
    }
    // The solution depends on `a`, `b` and the weights only up to positive factors, so
    // each is scaled by an exact power of two that brings its largest magnitude to
    // [1, 2): the products `w a b^T` then neither overflow (inputs near 1e300) nor
    // underflow (subnormal inputs). The residual uses one factor for `a` and `b`.
    let ka = pow2_exponent(a.iter().flatten());
    let kb = pow2_exponent(b.iter().flatten());
    let kab = ka.min(kb);
    // An even exponent for the weights, so that sqrt of their factor is exact.
    let kw = pow2_exponent(weights.iter().filter(|w| w.is_finite())) & !1;
    let a_s: Vec<Vec3> = a.iter().map(|v| v.map(|x| mul_pow2(x, ka))).collect();
    let b_s: Vec<Vec3> = b.iter().map(|v| v.map(|x| mul_pow2(x, kb))).collect();
    let w_s: Vec<f64> = weights.iter().map(|&w| mul_pow2(w, kw)).collect();
    let rssd_of = |q: &Quat| {
        let a_r: Vec<Vec3> = a.iter().map(|v| v.map(|x| mul_pow2(x, kab))).collect();
        let b_r: Vec<Vec3> = b.iter().map(|v| v.map(|x| mul_pow2(x, kab))).collect();
        mul_pow2(residual(&a_r, &b_r, &w_s, q), -kab - kw / 2)
    };
    if n_inf == 1 {
        if want_sensitivity {
            return Err(Error::InvalidArgument(
                "Cannot return sensitivity matrix with an infinite weight or one vector pair"
                    .into(),
            ));
        }
        let q = align_with_primary(&a_s, &b_s, &w_s)?;
        return Ok(Alignment { rotation: q, rssd: rssd_of(&q), sensitivity: None, unique: true });
    }
    let mut bm = [[0.0; 3]; 3];
    for i in 0..n {
        let w = w_s[i];
        for r in 0..3 {
            for c in 0..3 {
                bm[r][c] += w * a_s[i][r] * b_s[i][c];
            }
        }
    }
    // Kabsch: B = U S V^T, C = U diag(1, 1, d) V^T with d = det(U V^T) = +-1.
    let (mut u, mut sv, v) = eigen::svd3(&bm);
    if matrix::determinant(&u) * matrix::determinant(&v) < 0.0 {
        for row in u.iter_mut() {
            row[2] = -row[2];
        }
        sv[2] = -sv[2];
    }
    let q = quaternion::from_matrix(&matrix::mul(&u, &matrix::transpose(&v)));
    // The residual is summed directly rather than as `sum |a|^2 + |b|^2 - 2 tr(C^T B)`,
    // which cancels catastrophically for good fits.
    let rssd = rssd_of(&q);
    let sensitivity = if want_sensitivity {
        // Of the scaled problem; the sensitivity of the original is `2^(ka + kb)` times
        // it (it scales as mean(w) / |B| and B carries the factor of a, b and w).
        let zeta = (sv[0] + sv[1]) * (sv[1] + sv[2]) * (sv[2] + sv[0]);
        let kappa = sv[0] * sv[1] + sv[1] * sv[2] + sv[2] * sv[0];
        let mean_w = w_s.iter().sum::<f64>() / n as f64;
        let bbt = matrix::mul(&bm, &matrix::transpose(&bm));
        let mut out = [[0.0; 3]; 3];
        for r in 0..3 {
            for k in 0..3 {
                let e = if r == k { kappa } else { 0.0 };
                out[r][k] = mul_pow2(mean_w / zeta * (e + bbt[r][k]), ka + kb);
            }
        }
        Some(out)
    } else {
        None
    };
    // (NaN singular values count as unique: no warning for NaN input)
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let unique = !(sv[1] + sv[2] < 1e-16 * sv[0]);
    Ok(Alignment { rotation: q, rssd, sensitivity, unique })
}

/// The exponent `k` with `2^k max|x|` in `[1, 2)` over the finite non-zero `x`
/// (`0` when there is none).
fn pow2_exponent<'a>(xs: impl Iterator<Item = &'a f64>) -> i32 {
    let m = xs.map(|x| x.abs()).filter(|x| x.is_finite()).fold(0.0, f64::max);
    if m == 0.0 {
        return 0;
    }
    let (m, extra) = if m < f64::MIN_POSITIVE { (m * 2f64.powi(64), 64) } else { (m, 0) };
    let e = ((m.to_bits() >> 52) & 0x7ff) as i32 - 1023 - extra;
    -e
}

/// `x 2^k`, exact unless the result overflows or underflows; `k` in `[-2100, 2100]`
/// (applied in two halves, so neither factor overflows).
fn mul_pow2(x: f64, k: i32) -> f64 {
    x * 2f64.powi(k / 2) * 2f64.powi(k - k / 2)
}

fn align_with_primary(a: &[Vec3], b: &[Vec3], weights: &[f64]) -> Result<Quat> {
    let n = a.len();
    let p = if n == 1 { 0 } else { weights.iter().position(|w| w.is_infinite()).unwrap_or(0) };
    let ((a_pri, a_zero), (_, b_zero)) =
        (vector::normalize_flagged(&a[p]), vector::normalize_flagged(&b[p]));
    if a_zero || b_zero {
        return Err(Error::InvalidArgument("Cannot align zero length primary vectors".into()));
    }
    let q_pri = vector::rotation_between(&b[p], &a[p])?;
    let mut q = q_pri;
    if n > 1 {
        let (mut s, mut c) = (0.0, 0.0);
        for i in (0..n).filter(|&i| i != p) {
            let ci = quaternion::rotate(&q_pri, &b[i]);
            s += weights[i] * vector::dot(&vector::cross(&ci, &a[i]), &a_pri);
            c += weights[i]
                * (vector::dot(&ci, &a[i]) - vector::dot(&ci, &a_pri) * vector::dot(&a[i], &a_pri));
        }
        let phi = s.atan2(c);
        q = quaternion::mul(&rotvec::to_quat(&vector::scale(&a_pri, phi)), &q_pri);
    }
    Ok(q)
}

/// `sqrt(sum w_i |a_i - R b_i|^2)` over the finite weights.
fn residual(a: &[Vec3], b: &[Vec3], weights: &[f64], q: &Quat) -> f64 {
    let mut ssd = 0.0;
    for i in 0..a.len() {
        let w = if weights[i].is_infinite() { 0.0 } else { weights[i] };
        if w != 0.0 {
            let d = vector::sub(&a[i], &quaternion::rotate(q, &b[i]));
            ssd += w * vector::dot(&d, &d);
        }
    }
    ssd.sqrt()
}

/// Reduces `p` by the symmetry sets `left` and `right`: the product `l p r` of
/// smallest rotation angle (largest `|w|`) over all `l`, `r`, with their indices.
/// An empty set stands for the identity alone.
#[must_use]
#[inline]
pub fn reduce(p: &Quat, left: &[Quat], right: &[Quat]) -> (Quat, usize, usize) {
    let id = [IDENTITY];
    let left = if left.is_empty() { &id[..] } else { left };
    let right = if right.is_empty() { &id[..] } else { right };
    let mut best = (f64::NEG_INFINITY, IDENTITY, 0, 0);
    for (i, l) in left.iter().enumerate() {
        let lp = quaternion::mul(l, p);
        for (j, r) in right.iter().enumerate() {
            let q = quaternion::mul(&lp, r);
            if q[3].abs() > best.0 {
                best = (q[3].abs(), q, i, j);
            }
        }
    }
    if best.0 == f64::NEG_INFINITY {
        return ([f64::NAN; 4], 0, 0);
    }
    (best.1, best.2, best.3)
}

// ------------------------------------------- batch kernels of the Rotation class

/// Normalises `n` quaternions (zero norm is an error at its index; NaN propagates).
/// With `scalar_first` the input is `[w, x, y, z]` and the output `[x, y, z, w]`.
pub fn from_quat_batch(input: &[f64], out: &mut [f64], scalar_first: bool) -> Result<()> {
    // One branch-free pass that counts zero norms; only if there are any, a second
    // scan finds the first one to report.
    #[inline(always)]
    fn unit(q: &Quat) -> ([f64; 4], bool) {
        quaternion::normalize_flagged(q)
    }
    let zeros = if scalar_first {
        map_count::<4, 4, _>(
            input,
            out,
            #[inline(always)]
            |q| unit(&[q[1], q[2], q[3], q[0]]),
        )?
    } else {
        inline_map!(map_count::<4, 4>(input, out, unit))?
    };
    if zeros > 0 {
        let i = input.chunks_exact(4).position(|q| q.iter().all(|&x| x == 0.0)).unwrap_or(0);
        return Err(Error::ZeroNormQuaternion { index: i });
    }
    Ok(())
}

/// The quaternion `q` (`[x, y, z, w]`) as `Rotation.as_quat` gives it: the one of
/// `q, -q` with `w >= 0` if `canonical` ([`quaternion::canonical`]), in the order
/// `[w, x, y, z]` if `scalar_first`.
#[must_use]
#[inline(always)]
pub fn to_quat(q: &Quat, canonical: bool, scalar_first: bool) -> Quat {
    let q = if canonical { quaternion::canonical(q) } else { *q };
    if scalar_first {
        [q[3], q[0], q[1], q[2]]
    } else {
        q
    }
}

/// [`to_quat`] of every quaternion.
pub fn to_quat_batch(
    input: &[f64],
    out: &mut [f64],
    canonical: bool,
    scalar_first: bool,
) -> Result<()> {
    // One loop per flag pair, so that the flags are constants inside it: a flag
    // tested in the loop keeps it from vectorising (measured 2.5x slower than a
    // copy at N = 100,000).
    macro_rules! run {
        ($c:literal, $s:literal) => {
            map::<4, 4, _>(
                input,
                out,
                #[inline(always)]
                |q| to_quat(q, $c, $s),
            )
        };
    }
    match (canonical, scalar_first) {
        (false, false) => run!(false, false),
        (true, false) => run!(true, false),
        (false, true) => run!(false, true),
        (true, true) => run!(true, true),
    }
}

/// The rotation matrix of the unit quaternion `q` ([`quaternion::to_matrix`]),
/// row-major: the layout of `Rotation.as_matrix`.
#[must_use]
#[inline(always)]
pub fn to_matrix(q: &Quat) -> [f64; 9] {
    let m = quaternion::to_matrix(q);
    [m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]]
}

/// [`to_matrix`] of every quaternion (9 numbers each, row-major).
pub fn to_matrix_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(map::<4, 9>(input, out, to_matrix))
}

#[inline(always)]
fn mat3(m: &[f64; 9]) -> Mat3 {
    [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
}

/// Rotation matrices to unit quaternions; see [`from_matrix`].
pub fn from_matrix_batch(input: &[f64], out: &mut [f64], assume_valid: bool) -> Result<()> {
    try_map::<9, 4, _>(
        input,
        out,
        #[inline(always)]
        move |m| from_matrix(&mat3(m), assume_valid),
    )
}

/// Rotation vectors (times `scale`, e.g. degrees to radians) to quaternions.
pub fn from_rotvec_batch(input: &[f64], out: &mut [f64], scale: f64) -> Result<()> {
    map_checked::<3, 4, _, _>(
        input,
        out,
        #[inline(always)]
        move |r| rotvec::to_quat_in::<Fast>(&[r[0] * scale, r[1] * scale, r[2] * scale]),
        move |r| rotvec::to_quat_in::<Full>(&[r[0] * scale, r[1] * scale, r[2] * scale]),
    )
}

/// Quaternions to rotation vectors, multiplied by `scale`.
pub fn to_rotvec_batch(input: &[f64], out: &mut [f64], scale: f64) -> Result<()> {
    map_checked::<4, 3, _, _>(
        input,
        out,
        #[inline(always)]
        move |q| rotvec::from_quat_in::<Fast>(q).map(|x| x * scale),
        move |q| rotvec::from_quat_in::<Full>(q).map(|x| x * scale),
    )
}

/// Modified Rodrigues parameters to quaternions.
pub fn from_mrp_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(map::<3, 4>(input, out, rotvec::mrp_to_quat))
}

/// Quaternions to modified Rodrigues parameters (`|p| <= 1`).
pub fn to_mrp_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(map::<4, 3>(input, out, rotvec::quat_to_mrp))
}

/// Euler angles (`seq.len` per rotation, times `scale`) to quaternions.
pub fn from_euler_batch(seq: &EulerSeq, angles: &[f64], out: &mut [f64], scale: f64) -> Result<()> {
    // One loop per length and kind, so that both are constants inside it. The
    // closures capture by value: a load through a captured reference could alias
    // the output, and keeps the loop from vectorizing.
    let axes = seq.axes;
    macro_rules! run {
        ($n:literal, $intrinsic:literal) => {
            map_checked::<$n, 4, _, _>(
                angles,
                out,
                #[inline(always)]
                move |a| euler::to_quat_in::<Fast, $n>(&axes, $intrinsic, &a.map(|x| x * scale)),
                move |a| euler::to_quat_in::<Full, $n>(&axes, $intrinsic, &a.map(|x| x * scale)),
            )
        };
    }
    match (seq.len, seq.intrinsic) {
        (1, _) => run!(1, true),
        (2, true) => run!(2, true),
        (2, false) => run!(2, false),
        (_, true) => run!(3, true),
        (_, false) => run!(3, false),
    }
}

/// Quaternions to Euler angles of a 3-axis `seq` (times `scale`); returns how many
/// rotations were at a gimbal lock. A `seq` of fewer axes is an error (the message of
/// [`EulerSeq::parse_three`], which callers parsing user input use).
pub fn to_euler_batch(seq: &EulerSeq, input: &[f64], out: &mut [f64], scale: f64) -> Result<usize> {
    if seq.len != 3 {
        return Err(euler::three_axes_expected(seq));
    }
    let m = euler::QuatToEuler::new(seq);
    // One loop per axis permutation, so that the components are picked with constant
    // indices (a variable index would be a gather); captures by value (see
    // `from_euler_batch`).
    macro_rules! run {
        ($i:literal, $j:literal, $k:literal) => {
            map_count_up_to::<UP_TO_AVX512, 4, 3, _>(
                input,
                out,
                #[inline(always)]
                move |q| {
                    let (a, locked) = m.angles(q[3], q[$i], q[$j], q[$k]);
                    ([a[0] * scale, a[1] * scale, a[2] * scale], locked)
                },
            )
        };
    }
    match (m.i, m.j, m.k) {
        (0, 1, _) => run!(0, 1, 2),
        (0, 2, _) => run!(0, 2, 1),
        (1, 0, _) => run!(1, 0, 2),
        (1, 2, _) => run!(1, 2, 0),
        (2, 0, _) => run!(2, 0, 1),
        _ => run!(2, 1, 0),
    }
}

/// Davenport angles about `axes` (one set of 1 to 3 axes shared by all) to quaternions.
pub fn from_davenport_batch(
    axes: &[Vec3],
    extrinsic: bool,
    angles: &[f64],
    out: &mut [f64],
    scale: f64,
) -> Result<()> {
    let axes = euler::check_davenport_axes(axes)?;
    let k = axes.len();
    let n = check_len("angles", angles.len(), k)?;
    if out.len() != 4 * n {
        return Err(Error::OutputLength { expected: 4 * n, got: out.len() });
    }
    for (a, o) in angles.chunks_exact(k).zip(out.chunks_exact_mut(4)) {
        let scaled: Vec<f64> = a.iter().map(|x| x * scale).collect();
        o.copy_from_slice(&euler::davenport_to_quat(&axes, extrinsic, &scaled));
    }
    Ok(())
}

/// Quaternions to Davenport angles about three shared axes; returns the lock count.
pub fn to_davenport_batch(
    axes: &[Vec3],
    extrinsic: bool,
    input: &[f64],
    out: &mut [f64],
    scale: f64,
) -> Result<usize> {
    let axes = euler::check_davenport_axes(axes)?;
    if axes.len() != 3 {
        return Err(Error::InvalidSequence(format!("Expected 3 axes, got {}.", axes.len())));
    }
    let ax = [axes[0], axes[1], axes[2]];
    map_count::<4, 3, _>(
        input,
        out,
        #[inline(always)]
        move |q| {
            let (a, locked) = euler::quat_to_davenport(q, &ax, extrinsic);
            ([a[0] * scale, a[1] * scale, a[2] * scale], locked)
        },
    )
}

// ------------------------------------------------------------------ operations

/// `out = normalize(p * q)` element-wise with broadcasting (composition of rotations).
pub fn compose_batch(p: &[f64], q: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(map2::<4, 4, 4>(p, q, out, quaternion::mul_normalized))
}

/// The inverse rotations (conjugates of unit quaternions).
pub fn inv_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    inline_map!(map::<4, 4>(input, out, quaternion::conj))
}

/// Rotates vectors by unit quaternions (or by their inverses), with broadcasting.
pub fn apply_batch(q: &[f64], v: &[f64], out: &mut [f64], inverse: bool) -> Result<()> {
    if inverse {
        inline_map!(map2::<4, 3, 3>(q, v, out, quaternion::rotate_inverse))
    } else {
        inline_map!(map2::<4, 3, 3>(q, v, out, quaternion::rotate))
    }
}

/// Rotation angles in `[0, pi]`.
pub fn magnitude_batch(input: &[f64], out: &mut [f64]) -> Result<()> {
    map_checked::<4, 1, _, _>(
        input,
        out,
        #[inline(always)]
        |q| [magnitude_in::<Fast>(q)],
        |q| [magnitude_in::<Full>(q)],
    )
}

/// `q^n` for every quaternion ([`pow`]); vectorised for `n` other than 0 and +-1.
pub fn pow_batch(input: &[f64], out: &mut [f64], n: f64) -> Result<()> {
    if n == 0.0 || n.abs() == 1.0 {
        return map::<4, 4, _>(
            input,
            out,
            #[inline(always)]
            move |q| pow(q, n),
        );
    }
    map_checked::<4, 4, _, _>(
        input,
        out,
        #[inline(always)]
        move |q| pow_general_in::<Fast>(q, n),
        move |q| pow_general_in::<Full>(q, n),
    )
}

/// The angle of `q_i^-1 p_i` (the geodesic distance), with broadcasting.
pub fn angle_between_batch(p: &[f64], q: &[f64], out: &mut [f64]) -> Result<()> {
    map2::<4, 4, 1, _>(
        p,
        q,
        out,
        #[inline(always)]
        |a, b| [magnitude(&quaternion::mul(b, &quaternion::conj(a)))],
    )
}

/// Means over `groups` consecutive runs of `k` quaternions each (`weights` has one
/// entry per quaternion), in parallel over groups.
pub fn mean_batch(quats: &[f64], weights: Option<&[f64]>, k: usize, out: &mut [f64]) -> Result<()> {
    group_means::<4, 4>("quaternions", quats, weights, k, out, mean)
}

/// The loop of the mean kernels ([`mean_batch`], [`crate::rigid::mean_batch`]):
/// `mean` of each of `groups` consecutive runs of `k` elements of `N` numbers
/// (`data` is `groups * k * N`, `weights` has one entry per element), written as `O`
/// numbers per group, in parallel over groups. `k == 0` is an empty set: the error
/// `mean` gives for one.
pub(crate) fn group_means<const N: usize, const O: usize>(
    what: &'static str,
    data: &[f64],
    weights: Option<&[f64]>,
    k: usize,
    out: &mut [f64],
    mean: impl Fn(&[f64], Option<&[f64]>) -> Result<[f64; O]> + Sync,
) -> Result<()> {
    if k == 0 {
        return mean(&[], None).map(|_| ());
    }
    let groups = check_len(what, data.len(), N * k)?;
    if out.len() != O * groups {
        return Err(Error::OutputLength { expected: O * groups, got: out.len() });
    }
    if let Some(w) = weights.filter(|w| w.len() != groups * k) {
        return Err(Error::Length { what: "weights", len: w.len(), width: groups * k });
    }
    // Groups in pieces of 64 on all threads: a mean is expensive (an eigenvector).
    let group =
        |g: usize| mean(&data[g * N * k..(g + 1) * N * k], weights.map(|w| &w[g * k..(g + 1) * k]));
    let pieces = out.chunks_mut(64 * O).enumerate();
    crate::batch::in_parallel(pieces, |(c, o)| -> Result<()> {
        for (i, o) in o.chunks_exact_mut(O).enumerate() {
            o.copy_from_slice(&group(64 * c + i)?);
        }
        Ok(())
    })
    .into_iter()
    .collect()
}

/// [`reduce`] for every quaternion; writes the reduced quaternions and
/// the chosen left and right indices.
pub fn reduce_batch(
    input: &[f64],
    left: &[Quat],
    right: &[Quat],
    out: &mut [f64],
    li: &mut [i64],
    ri: &mut [i64],
) -> Result<()> {
    let n = check_len("quaternions", input.len(), 4)?;
    if out.len() != 4 * n || li.len() != n || ri.len() != n {
        return Err(Error::OutputLength {
            expected: 4 * n,
            got: out.len().min(4 * li.len()).min(4 * ri.len()),
        });
    }
    for (i, q) in input.chunks_exact(4).enumerate() {
        let (r, l, rr) = reduce(arr::<4>(q), left, right);
        out[4 * i..4 * i + 4].copy_from_slice(&r);
        li[i] = l as i64;
        ri[i] = rr as i64;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vectorised `pow_batch` (fast flavour, exact fallback) gives [`pow`]'s
    /// results bit for bit: edge rotations (angle 0, tiny, pi, subnormal parts),
    /// random ones and NaN, for exponents that take every path, including ones that
    /// push the angle past the fast sine's range.
    #[test]
    fn pow_batch_matches_pow() {
        let mut rng = crate::support::XorShift(0x9e37_79b9);
        let mut qs: Vec<Quat> = crate::support::edge_unit_quats();
        for _ in 0..1_000 {
            let q: Quat = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
            qs.push(quaternion::normalize(&q).unwrap());
        }
        qs.push([f64::NAN, 0.0, 0.0, 1.0]);
        let flat: Vec<f64> = qs.concat();
        let mut out = vec![0.0; flat.len()];
        for n in [0.0, 1.0, -1.0, 0.5, -0.3, 2.0, 7.25, -1e-300, 3e3, -1e5, f64::NAN] {
            pow_batch(&flat, &mut out, n).unwrap();
            for (q, o) in qs.iter().zip(out.chunks_exact(4)) {
                let want = pow(q, n);
                assert!(crate::support::same_bits(o, &want), "{q:?} ^ {n}: {o:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn align_recovers_known_rotation() {
        let q = quaternion::normalize(&[0.2, -0.4, 0.1, 0.9]).unwrap();
        let b = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, 0.5, -2.0]];
        let a: Vec<Vec3> = b.iter().map(|v| quaternion::rotate(&q, v)).collect();
        let res = align_vectors(&a, &b, &[1.0, 2.0, 0.5], true).unwrap();
        assert!(quaternion::dot(&res.rotation, &q).abs() > 1.0 - 1e-14);
        assert!(res.rssd < 1e-7);
        let res = align_vectors(&a, &b, &[f64::INFINITY, 1.0, 1.0], false).unwrap();
        assert!(quaternion::dot(&res.rotation, &q).abs() > 1.0 - 1e-14);
    }

    #[test]
    fn from_matrix_is_scale_invariant_and_nan_for_non_finite() {
        let q = quaternion::normalize(&[0.2, -0.4, 0.1, 0.9]).unwrap();
        let m = quaternion::to_matrix(&q);
        for s in [1e300, 1e-300, 1e-310, 2f64.powi(-1000), 1.0] {
            let r = from_matrix(&m.map(|row| row.map(|x| x * s)), false).unwrap();
            assert!(quaternion::dot(&r, &q).abs() > 1.0 - 1e-12, "{s}: {r:?}");
        }
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let mut mb = m;
            mb[1][2] = bad;
            assert!(from_matrix(&mb, false).unwrap().iter().all(|x| x.is_nan()));
            assert!(from_matrix(&mb, true).unwrap().iter().all(|x| x.is_nan()));
        }
        assert!(from_matrix(&[[0.0; 3]; 3], false).is_err());
    }

    #[test]
    fn align_is_scale_invariant() {
        let q = quaternion::normalize(&[0.2, -0.4, 0.1, 0.9]).unwrap();
        let b = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, 0.5, -2.0]];
        let mut a: Vec<Vec3> = b.iter().map(|v| quaternion::rotate(&q, v)).collect();
        a[2][0] += 1e-3; // a residual to compare
        let w = [1.0, 2.0, 0.5];
        let base = align_vectors(&a, &b, &w, true).unwrap();
        for (sa, sb, sw) in
            [(1e300, 1e300, 1.0), (1e-310, 1e-310, 1.0), (1e300, 1e-300, 1e-310), (1.0, 1.0, 1e300)]
        {
            let a2: Vec<Vec3> = a.iter().map(|v| vector::scale(v, sa)).collect();
            let b2: Vec<Vec3> = b.iter().map(|v| vector::scale(v, sb)).collect();
            let w2 = w.map(|x| x * sw);
            let r = align_vectors(&a2, &b2, &w2, false).unwrap();
            assert!(
                quaternion::dot(&r.rotation, &base.rotation).abs() > 1.0 - 1e-15,
                "{sa} {sb} {sw}"
            );
            if sa == sb {
                let want = base.rssd * sa * sw.sqrt();
                assert!((r.rssd - want).abs() <= 1e-10 * want, "{sa}: {} vs {want}", r.rssd);
            }
            let r = align_vectors(&a2, &b2, &[f64::INFINITY, 2.0 * sw, 0.5 * sw], false).unwrap();
            let p = align_vectors(&a, &b, &[f64::INFINITY, 2.0, 0.5], false).unwrap();
            assert!(
                quaternion::dot(&r.rotation, &p.rotation).abs() > 1.0 - 1e-15,
                "inf {sa} {sb} {sw}"
            );
        }
        // the sensitivity scales as 1 / (|a| |b|)
        let a2: Vec<Vec3> = a.iter().map(|v| vector::scale(v, 1e100)).collect();
        let s2 = align_vectors(&a2, &b, &w, true).unwrap().sensitivity.unwrap();
        let s1 = base.sensitivity.unwrap();
        assert!((s2[0][0] * 1e100 - s1[0][0]).abs() < 1e-12 * s1[0][0].abs());
    }

    #[test]
    fn align_flags_non_unique_optimum() {
        let a = [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let b = [[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]];
        assert!(!align_vectors(&a, &b, &[1.0, 1.0], false).unwrap().unique);
        let b2 = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]];
        assert!(
            align_vectors(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &b2, &[1.0, 1.0], false)
                .unwrap()
                .unique
        );
    }

    #[test]
    fn mean_of_double_cover_pair() {
        let q = quaternion::normalize(&[0.2, -0.4, 0.1, 0.9]).unwrap();
        let mut buf = q.to_vec();
        buf.extend(quaternion::scale(&q, -1.0));
        let m = mean(&buf, None).unwrap();
        assert!(quaternion::dot(&m, &q).abs() > 1.0 - 1e-15);
    }

    #[test]
    fn magnitude_at_pi_and_zero() {
        assert_eq!(magnitude(&IDENTITY), 0.0);
        assert!((magnitude(&[0.0, 1.0, 0.0, 0.0]) - std::f64::consts::PI).abs() < 1e-15);
        assert!((magnitude(&[0.0, -1.0, 0.0, -1e-300]) - std::f64::consts::PI).abs() < 1e-15);
    }
}
