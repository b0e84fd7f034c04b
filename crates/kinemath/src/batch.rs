//! Batch kernels over flat, contiguous `f64` buffers (`n` quaternions are `4n`
//! numbers, `n` matrices `9n`, ...). No allocation per element; above
//! [`PAR_THRESHOLD`] elements the work is split over rayon's thread pool in chunks
//! of [`CHUNK`] elements. Binary kernels broadcast an operand of one element
//! against `n`. Every kernel reports the index of the first failing element.

use crate::error::{Error, Result};
use crate::euler::{self, EulerSeq};
use crate::{quaternion, rotation, rotvec, Mat3, Quat, Vec3};
use rayon::prelude::*;

/// Element count from which kernels run in parallel. Measured with
/// `bench/threshold.py`: below a few thousand elements the cost of waking the
/// pool exceeds the work for the cheapest kernels.
pub const PAR_THRESHOLD: usize = 16_384;
/// Elements per parallel task.
pub const CHUNK: usize = 4_096;

#[inline(always)]
fn arr<const N: usize>(s: &[f64]) -> &[f64; N] {
    // Callers pass `chunks_exact(N)` pieces, so this never fails.
    s.try_into().expect("chunk length")
}

fn check_len(what: &str, len: usize, width: usize) -> Result<usize> {
    if len % width != 0 {
        return Err(Error::InvalidArgument(format!("{what}: length {len} is not a multiple of {width}")));
    }
    Ok(len / width)
}

/// `out[i] = f(input[i])` for every element.
pub fn map<const I: usize, const O: usize, F>(input: &[f64], out: &mut [f64], f: F) -> Result<()>
where
    F: Fn(&[f64; I]) -> [f64; O] + Sync,
{
    let n = check_len("input", input.len(), I)?;
    if out.len() != n * O {
        return Err(Error::InvalidArgument(format!("output: expected {} numbers, got {}", n * O, out.len())));
    }
    let run = |inp: &[f64], o: &mut [f64]| {
        for (a, b) in inp.chunks_exact(I).zip(o.chunks_exact_mut(O)) {
            b.copy_from_slice(&f(arr::<I>(a)));
        }
    };
    if n < PAR_THRESHOLD {
        run(input, out);
    } else {
        input.par_chunks(I * CHUNK).zip(out.par_chunks_mut(O * CHUNK)).for_each(|(a, b)| run(a, b));
    }
    Ok(())
}

/// Like [`map`] for a fallible `f`; returns the error of the lowest failing index.
pub fn try_map<const I: usize, const O: usize, F>(input: &[f64], out: &mut [f64], f: F) -> Result<()>
where
    F: Fn(&[f64; I]) -> Result<[f64; O]> + Sync,
{
    let n = check_len("input", input.len(), I)?;
    if out.len() != n * O {
        return Err(Error::InvalidArgument(format!("output: expected {} numbers, got {}", n * O, out.len())));
    }
    let run = |base: usize, inp: &[f64], o: &mut [f64]| -> Result<()> {
        for (k, (a, b)) in inp.chunks_exact(I).zip(o.chunks_exact_mut(O)).enumerate() {
            match f(arr::<I>(a)) {
                Ok(v) => b.copy_from_slice(&v),
                Err(e) => return Err(with_index(e, base + k)),
            }
        }
        Ok(())
    };
    if n < PAR_THRESHOLD {
        run(0, input, out)
    } else {
        let errs: Vec<Error> = input
            .par_chunks(I * CHUNK)
            .zip(out.par_chunks_mut(O * CHUNK))
            .enumerate()
            .filter_map(|(c, (a, b))| run(c * CHUNK, a, b).err())
            .collect();
        match errs.into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

fn with_index(e: Error, index: usize) -> Error {
    match e {
        Error::ZeroNorm { what, .. } => Error::ZeroNorm { what, index },
        Error::NotRotation { det, .. } => Error::NotRotation { index, det },
        other => other,
    }
}

/// `out[i] = f(a[i or 0], b[i or 0])`: each operand holds one element or `n`.
pub fn map2<const A: usize, const B: usize, const O: usize, F>(a: &[f64], b: &[f64], out: &mut [f64], f: F) -> Result<()>
where
    F: Fn(&[f64; A], &[f64; B]) -> [f64; O] + Sync,
{
    let na = check_len("first operand", a.len(), A)?;
    let nb = check_len("second operand", b.len(), B)?;
    let n = if na == 1 { nb } else { na };
    if !(na == nb || na == 1 || nb == 1) {
        return Err(Error::InvalidArgument(format!("cannot broadcast {na} elements against {nb}")));
    }
    if out.len() != n * O {
        return Err(Error::InvalidArgument(format!("output: expected {} numbers, got {}", n * O, out.len())));
    }
    // Three loops so that each inner loop is a plain zip without index arithmetic.
    let run = |start: usize, o: &mut [f64]| {
        let m = o.len() / O;
        if na == 1 && nb != 1 {
            let x = arr::<A>(&a[..A]);
            for (r, y) in o.chunks_exact_mut(O).zip(b[start * B..(start + m) * B].chunks_exact(B)) {
                r.copy_from_slice(&f(x, arr::<B>(y)));
            }
        } else if nb == 1 && na != 1 {
            let y = arr::<B>(&b[..B]);
            for (r, x) in o.chunks_exact_mut(O).zip(a[start * A..(start + m) * A].chunks_exact(A)) {
                r.copy_from_slice(&f(arr::<A>(x), y));
            }
        } else {
            let xs = a[start * A..(start + m) * A].chunks_exact(A);
            let ys = b[start * B..(start + m) * B].chunks_exact(B);
            for ((r, x), y) in o.chunks_exact_mut(O).zip(xs).zip(ys) {
                r.copy_from_slice(&f(arr::<A>(x), arr::<B>(y)));
            }
        }
    };
    if n < PAR_THRESHOLD {
        run(0, out);
    } else {
        out.par_chunks_mut(O * CHUNK).enumerate().for_each(|(c, o)| run(c * CHUNK, o));
    }
    Ok(())
}

/// `out[i] = f(input[i])` for a scalar-valued `f`.
pub fn map_scalar<const I: usize, F>(input: &[f64], out: &mut [f64], f: F) -> Result<()>
where
    F: Fn(&[f64; I]) -> f64 + Sync,
{
    map::<I, 1, _>(input, out, |x| [f(x)])
}

// ---------------------------------------------------------------- conversions

/// Normalises `n` quaternions (zero norm is an error at its index; NaN propagates).
/// With `scalar_first` the input is `[w, x, y, z]` and the output `[x, y, z, w]`.
pub fn quat_normalize(input: &[f64], out: &mut [f64], scalar_first: bool) -> Result<()> {
    // One branch-free pass that counts zero norms; only if there are any, a second
    // scan finds the first one to report.
    #[inline(always)]
    fn unit(q: &Quat) -> ([f64; 4], bool) {
        let n = quaternion::norm(q);
        (quaternion::scale(q, 1.0 / n), n == 0.0)
    }
    let zeros = if scalar_first {
        map_count::<4, 4, _>(input, out, |q| unit(&[q[1], q[2], q[3], q[0]]))?
    } else {
        map_count::<4, 4, _>(input, out, unit)?
    };
    if zeros > 0 {
        let i = input.chunks_exact(4).position(|q| q.iter().all(|&x| x == 0.0)).unwrap_or(0);
        return Err(Error::ZeroNorm { what: "quaternion", index: i });
    }
    Ok(())
}

/// Copies `[x, y, z, w]` quaternions out, optionally canonical (`w >= 0`) and/or
/// reordered to `[w, x, y, z]`.
pub fn quat_export(input: &[f64], out: &mut [f64], canonical: bool, scalar_first: bool) -> Result<()> {
    map::<4, 4, _>(input, out, |q| {
        let q = if canonical { quaternion::canonical(q) } else { *q };
        if scalar_first {
            [q[3], q[0], q[1], q[2]]
        } else {
            q
        }
    })
}

/// Quaternions to row-major rotation matrices (9 numbers each).
pub fn quat_to_matrix(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<4, 9, _>(input, out, |q| {
        let m = quaternion::to_matrix(q);
        [m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]]
    })
}

#[inline(always)]
fn mat3(m: &[f64; 9]) -> Mat3 {
    [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
}

/// Rotation matrices to unit quaternions; see [`rotation::from_matrix`].
pub fn matrix_to_quat(input: &[f64], out: &mut [f64], assume_valid: bool) -> Result<()> {
    try_map::<9, 4, _>(input, out, |m| rotation::from_matrix(&mat3(m), assume_valid))
}

/// Rotation vectors (times `scale`, e.g. degrees to radians) to quaternions.
pub fn rotvec_to_quat(input: &[f64], out: &mut [f64], scale: f64) -> Result<()> {
    map::<3, 4, _>(input, out, |r| rotvec::to_quat(&[r[0] * scale, r[1] * scale, r[2] * scale]))
}

/// Quaternions to rotation vectors, multiplied by `scale`.
pub fn quat_to_rotvec(input: &[f64], out: &mut [f64], scale: f64) -> Result<()> {
    map::<4, 3, _>(input, out, |q| {
        let r = rotvec::from_quat(q);
        [r[0] * scale, r[1] * scale, r[2] * scale]
    })
}

/// Modified Rodrigues parameters to quaternions.
pub fn mrp_to_quat(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<3, 4, _>(input, out, |p| rotvec::mrp_to_quat(p))
}

/// Quaternions to modified Rodrigues parameters (`|p| <= 1`).
pub fn quat_to_mrp(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<4, 3, _>(input, out, |q| rotvec::quat_to_mrp(q))
}

/// Euler angles (`seq.len` per rotation, times `scale`) to quaternions.
pub fn euler_to_quat(seq: &EulerSeq, angles: &[f64], out: &mut [f64], scale: f64) -> Result<()> {
    match seq.len {
        1 => map::<1, 4, _>(angles, out, |a| euler::to_quat(seq, &[a[0] * scale])),
        2 => map::<2, 4, _>(angles, out, |a| euler::to_quat(seq, &[a[0] * scale, a[1] * scale])),
        _ => map::<3, 4, _>(angles, out, |a| euler::to_quat(seq, &[a[0] * scale, a[1] * scale, a[2] * scale])),
    }
}

/// Like [`map`] for an `f` that also flags elements; returns how many were flagged.
pub fn map_count<const I: usize, const O: usize, F>(input: &[f64], out: &mut [f64], f: F) -> Result<usize>
where
    F: Fn(&[f64; I]) -> ([f64; O], bool) + Sync,
{
    let n = check_len("input", input.len(), I)?;
    if out.len() != n * O {
        return Err(Error::InvalidArgument(format!("output: expected {} numbers, got {}", n * O, out.len())));
    }
    let run = |inp: &[f64], o: &mut [f64]| -> usize {
        let mut count = 0;
        for (a, b) in inp.chunks_exact(I).zip(o.chunks_exact_mut(O)) {
            let (v, flag) = f(arr::<I>(a));
            b.copy_from_slice(&v);
            count += flag as usize;
        }
        count
    };
    if n < PAR_THRESHOLD {
        Ok(run(input, out))
    } else {
        Ok(input.par_chunks(I * CHUNK).zip(out.par_chunks_mut(O * CHUNK)).map(|(a, b)| run(a, b)).sum())
    }
}

/// Quaternions to Euler angles of a 3-axis `seq` (times `scale`); returns how many
/// rotations were at a gimbal lock.
pub fn quat_to_euler(seq: &EulerSeq, input: &[f64], out: &mut [f64], scale: f64) -> Result<usize> {
    if seq.len != 3 {
        return Err(Error::InvalidSequence(format!("Expected 3 axes, got {}.", seq.len)));
    }
    map_count::<4, 3, _>(input, out, |q| {
        let (a, locked) = euler::from_quat(seq, q);
        ([a[0] * scale, a[1] * scale, a[2] * scale], locked)
    })
}

/// Davenport angles about `axes` (one set of 1 to 3 axes shared by all) to quaternions.
pub fn davenport_to_quat(axes: &[Vec3], extrinsic: bool, angles: &[f64], out: &mut [f64], scale: f64) -> Result<()> {
    let axes = euler::check_davenport_axes(axes)?;
    let k = axes.len();
    let n = check_len("angles", angles.len(), k)?;
    if out.len() != 4 * n {
        return Err(Error::InvalidArgument("output length mismatch".into()));
    }
    for (a, o) in angles.chunks_exact(k).zip(out.chunks_exact_mut(4)) {
        let scaled: Vec<f64> = a.iter().map(|x| x * scale).collect();
        o.copy_from_slice(&euler::davenport_to_quat(&axes, extrinsic, &scaled));
    }
    Ok(())
}

/// Quaternions to Davenport angles about three shared axes; returns the lock count.
pub fn quat_to_davenport(axes: &[Vec3], extrinsic: bool, input: &[f64], out: &mut [f64], scale: f64) -> Result<usize> {
    let axes = euler::check_davenport_axes(axes)?;
    if axes.len() != 3 {
        return Err(Error::InvalidArgument(format!("Expected 3 axes, got {}.", axes.len())));
    }
    let ax = [axes[0], axes[1], axes[2]];
    map_count::<4, 3, _>(input, out, |q| {
        let (a, locked) = euler::quat_to_davenport(q, &ax, extrinsic);
        ([a[0] * scale, a[1] * scale, a[2] * scale], locked)
    })
}

// ------------------------------------------------------------------ operations

/// `out = normalize(p * q)` element-wise with broadcasting (composition of rotations).
pub fn compose(p: &[f64], q: &[f64], out: &mut [f64]) -> Result<()> {
    map2::<4, 4, 4, _>(p, q, out, |a, b| {
        let r = quaternion::mul(a, b);
        let n = quaternion::norm_squared(&r).sqrt();
        quaternion::scale(&r, 1.0 / n)
    })
}

/// The inverse rotations (conjugates of unit quaternions).
pub fn inv(input: &[f64], out: &mut [f64]) -> Result<()> {
    map::<4, 4, _>(input, out, |q| quaternion::conj(q))
}

/// Rotates vectors by unit quaternions (or by their inverses), with broadcasting.
pub fn apply(q: &[f64], v: &[f64], out: &mut [f64], inverse: bool) -> Result<()> {
    if inverse {
        map2::<4, 3, 3, _>(q, v, out, |a, b| quaternion::rotate_inverse(a, b))
    } else {
        map2::<4, 3, 3, _>(q, v, out, |a, b| quaternion::rotate(a, b))
    }
}

/// Rotation angles in `[0, pi]`.
pub fn magnitude(input: &[f64], out: &mut [f64]) -> Result<()> {
    map_scalar::<4, _>(input, out, rotation::magnitude)
}

/// `q^n` for every quaternion.
pub fn pow(input: &[f64], out: &mut [f64], n: f64) -> Result<()> {
    map::<4, 4, _>(input, out, |q| rotation::pow(q, n))
}

/// The angle of `q_i^-1 p_i` (the geodesic distance), with broadcasting.
pub fn angle_between(p: &[f64], q: &[f64], out: &mut [f64]) -> Result<()> {
    map2::<4, 4, 1, _>(p, q, out, |a, b| [rotation::magnitude(&quaternion::mul(b, &quaternion::conj(a)))])
}

/// Means over `groups` consecutive runs of `k` quaternions each (`weights` has one
/// entry per quaternion), in parallel over groups.
pub fn mean_groups(quats: &[f64], weights: Option<&[f64]>, k: usize, out: &mut [f64]) -> Result<()> {
    if k == 0 {
        return Err(Error::InvalidArgument("Mean of an empty rotation set is undefined.".into()));
    }
    let groups = check_len("quaternions", quats.len(), 4 * k)?;
    if out.len() != 4 * groups || weights.is_some_and(|w| w.len() != groups * k) {
        return Err(Error::InvalidArgument("mean: length mismatch".into()));
    }
    let results: Vec<Result<Quat>> = (0..groups)
        .into_par_iter()
        .with_min_len(64)
        .map(|g| rotation::mean(&quats[g * 4 * k..(g + 1) * 4 * k], weights.map(|w| &w[g * k..(g + 1) * k])))
        .collect();
    for (o, r) in out.chunks_exact_mut(4).zip(results) {
        o.copy_from_slice(&r?);
    }
    Ok(())
}

/// [`rotation::reduce`] for every quaternion; writes the reduced quaternions and
/// the chosen left and right indices.
pub fn reduce(input: &[f64], left: &[Quat], right: &[Quat], out: &mut [f64], li: &mut [i64], ri: &mut [i64]) -> Result<()> {
    let n = check_len("quaternions", input.len(), 4)?;
    if out.len() != 4 * n || li.len() != n || ri.len() != n {
        return Err(Error::InvalidArgument("reduce: length mismatch".into()));
    }
    for (i, q) in input.chunks_exact(4).enumerate() {
        let (r, l, rr) = rotation::reduce(arr::<4>(q), left, right);
        out[4 * i..4 * i + 4].copy_from_slice(&r);
        li[i] = l as i64;
        ri[i] = rr as i64;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_and_serial_agree() {
        let n = PAR_THRESHOLD * 3 + 17;
        let q: Vec<f64> = (0..4 * n).map(|i| ((i * 7919) % 1000) as f64 / 500.0 - 1.0 + 1e-3).collect();
        let mut a = vec![0.0; 4 * n];
        quat_normalize(&q, &mut a, false).unwrap();
        for (i, c) in q.chunks_exact(4).enumerate().step_by(997) {
            let e = quaternion::normalize(arr::<4>(c)).unwrap();
            for k in 0..4 {
                assert!((a[4 * i + k] - e[k]).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn zero_norm_index_reported_in_parallel() {
        let n = PAR_THRESHOLD * 2;
        let mut q = vec![0.5; 4 * n];
        for k in 0..4 {
            q[4 * (n - 5) + k] = 0.0;
            q[4 * (n - 2) + k] = 0.0;
        }
        let mut out = vec![0.0; 4 * n];
        match quat_normalize(&q, &mut out, false) {
            Err(Error::ZeroNorm { index, .. }) => assert_eq!(index, n - 5),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn broadcasting_mismatch_is_error() {
        let mut out = vec![0.0; 8];
        assert!(compose(&[0.0; 8], &[0.0; 12], &mut out).is_err());
    }
}
