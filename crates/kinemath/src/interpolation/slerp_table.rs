//! scipy's `Slerp` as a table of keyframe records ([`SlerpTable`]), its kernels
//! over caller-provided buffers ([`slerp_table_build`], [`slerp_table_eval`]) and
//! the one-shot evaluation without a table ([`slerp_keyframes`]).

use super::search::{for_queries_staged, segment_index, Cursor, Keyed, Strided};
use super::{check_keyframes, quat_at, relative_rotvec};
use crate::batch::{self, arr};
use crate::error::{Error, Result};
use crate::fastmath::{Fast, Flavour, Full};
use crate::{quaternion, rotvec, Quat, Vec3};

/// The error of query `index` at time `t` outside the keyframe range `[lo, hi]`.
fn out_of_range(lo: f64, hi: f64, t: f64, index: usize) -> Error {
    Error::OutOfRange { index, t, lo, hi }
}

/// Numbers per keyframe record of a slerp table: `[qx, qy, qz, qw, sx, sy, sz, t]`,
/// the keyframe quaternion `q_i`, the rate `s_i = r_i (1 / (t_{i+1} - t_i))` of the
/// rotation vector `r_i` of `q_i* q_{i+1}` (zero for the last keyframe) and the
/// keyframe time `t_i`. A query `t` in segment `i` turns by `s_i (t - t_i)`, which is
/// scipy's `r_i (t - t_i) / (t_{i+1} - t_i)` to rounding, and reads nothing but its
/// record once the bucket index has settled its segment ([`slerp_table_eval`]).
///
/// A table whose keyframe gaps are not all within [`RATE_GAPS`] (about 1e-289 to
/// 1e289) holds `r_i` itself in place of `s_i` (the plain form, where a rate could
/// overflow or lose precision): its queries read the times as well, for scipy's
/// `alpha = (t - t_i) / (t_{i+1} - t_i)`.
///
/// A record is 64 bytes. The search reads the compact keyframe times kept beside the
/// table (8 bytes per keyframe, more of them cached than of the records).
pub const SLERP_RECORD: usize = 8;

/// The keyframe gaps for which a table holds rates ([`SLERP_RECORD`]): `2^-960` to
/// `2^960`, so that `1 / gap` is a normal number and a rate is finite.
pub const RATE_GAPS: std::ops::RangeInclusive<f64> =
    f64::from_bits((1023 - 960) << 52)..=f64::from_bits((1023 + 960) << 52);

/// Whether every gap of the keyframe `times` is in [`RATE_GAPS`] (branch-free, so
/// that the loop vectorises).
fn gaps_in_rate_range(times: &[f64]) -> bool {
    let gaps = times.iter().zip(times.get(1..).unwrap_or_default()).map(|(a, b)| b - a);
    gaps.fold(true, |ok, g| ok & RATE_GAPS.contains(&g))
}

/// Builds the records of a slerp table over borrowed keyframes (see
/// [`SLERP_RECORD`]): checks the keyframes as [`SlerpTable::new`], writes `8 n`
/// numbers into `table` (in parallel) and returns the table's bucket index
/// ([`slerp_table_index`], computed from `times`) and whether the records hold
/// rates (else the plain form). With [`slerp_table_eval`] this is [`SlerpTable`]
/// over a caller-provided buffer (e.g. a numpy array).
pub fn slerp_table_build(
    times: &[f64],
    quats: &[f64],
    table: &mut [f64],
) -> Result<(Vec<u32>, bool)> {
    let n = check_keyframes(times, quats)?;
    if table.len() != SLERP_RECORD * n {
        return Err(Error::InvalidArgument(format!(
            "slerp table: expected {} numbers, got {}",
            SLERP_RECORD * n,
            table.len()
        )));
    }
    // Rates unless a gap is out of range; then (rarely) again in the plain form.
    let rates = fill_table(times, quats, table, true)?;
    if !rates {
        fill_table(times, quats, table, false)?;
    }
    Ok((segment_index(times), rates))
}

/// Records per block of [`fill_table`] (their relative rotation vectors stay in L1).
const FILL_BLOCK: usize = 256;

/// Tables of at least this many bytes (a quarter million keyframes) are written with
/// streaming stores ([`batch::write_rows`]): such a table would not stay in cache
/// for its first evaluation anyway, and a build that does not read every line of
/// the table before writing it moves a third fewer bytes (1M keyframes, 2 threads:
/// build 8.3-9.4 -> 7.3-8.3 ms, build + random evaluation 24.9 -> 23.2 ms median).
const STREAM_TABLE_BYTES: usize = 16 << 20;

/// The records of checked keyframes, in pieces of [`batch::CHUNK`] records over the
/// threads: per piece, the inverse gaps (`1` for the plain form) in one vectorised
/// loop, then per block of [`FILL_BLOCK`] the relative rotation vectors of the
/// overlapping windows `q_i`, `q_{i+1}` by [`batch::map2_checked`] (AVX-512: rows of
/// 8, as the records are, would be written by scatters), then the records
/// `[q_i, r_i k_i, t_i]` from those, while the piece is in cache. With `rates`,
/// returns whether every gap is in [`RATE_GAPS`]: a piece with a gap out of range
/// writes nothing, and the table must then be filled in the plain form.
fn fill_table(times: &[f64], quats: &[f64], table: &mut [f64], rates: bool) -> Result<bool> {
    let n = times.len();
    let streaming = std::mem::size_of_val(table) >= STREAM_TABLE_BYTES;
    let fill = |start: usize, r: &mut [f64]| -> Result<bool> {
        let m = r.len() / SLERP_RECORD;
        let segs = m.min(n - 1 - start); // all but the last keyframe start a segment
        let ts = &times[start..start + segs + 1];
        if rates && !gaps_in_rate_range(ts) {
            return Ok(false);
        }
        let inv: Vec<f64> = if rates {
            ts.iter().zip(&ts[1..]).map(|(a, b)| 1.0 / (b - a)).collect()
        } else {
            vec![1.0; segs]
        };
        let fence = streaming.then(batch::StreamingStores::new);
        let mut rotvecs = [0.0; 3 * FILL_BLOCK];
        for b in (0..segs).step_by(FILL_BLOCK) {
            let e = (b + FILL_BLOCK).min(segs);
            let p = &quats[4 * (start + b)..4 * (start + e + 1)];
            let v = &mut rotvecs[..3 * (e - b)];
            // closures, not the function by name (see `offset_block`)
            #[allow(clippy::redundant_closure)]
            batch::map2_checked::<4, 4, 3, _, _>(
                &p[..p.len() - 4],
                &p[4..],
                v,
                #[inline(always)]
                |p, q| relative_rotvec(p, q),
                |p, q| relative_rotvec(p, q),
            )?;
            let rows = p.chunks_exact(4).zip(v.chunks_exact(3)).zip(&inv[b..e]).zip(&ts[b..e]);
            let records = rows
                .map(|(((q, v), k), t)| [q[0], q[1], q[2], q[3], v[0] * k, v[1] * k, v[2] * k, *t]);
            batch::write_rows(&mut r[SLERP_RECORD * b..SLERP_RECORD * e], fence.as_ref(), records);
        }
        if segs < m {
            let p = quat_at(quats, n - 1);
            let last = [p[0], p[1], p[2], p[3], 0.0, 0.0, 0.0, times[n - 1]];
            r[SLERP_RECORD * segs..].copy_from_slice(&last);
        }
        Ok(true)
    };
    let pieces: Result<Vec<bool>> =
        batch::for_pieces(table, SLERP_RECORD, fill).into_iter().collect();
    Ok(pieces?.into_iter().all(|ok| ok))
}

/// A bucket index over the keyframe times of a slerp table (one bucket per
/// keyframe): bucket `b` holds the segment that contains `t_0 + b (t_last - t_0) /
/// n`, so [`slerp_table_eval`] finds any query's segment within a step or two of its
/// bucket, for random queries and unevenly spaced keyframes alike. Empty (meaning:
/// guess from uniform spacing) for tables of 2^26 (67 million) keyframes or more.
#[must_use]
pub fn slerp_table_index(table: &[f64]) -> Vec<u32> {
    let knots = Strided { data: table, stride: SLERP_RECORD, offset: 7 };
    segment_index(&knots)
}

/// Evaluates the slerp table of [`slerp_table_build`] over its keyframe `times`
/// (the records' times, kept beside them: the search reads these), with the bucket
/// index of [`slerp_table_index`] (or an empty one) and the records' form (`rates`,
/// as the build returned it). Only the lengths are checked here: the records are
/// trusted to be a built table of these times. See [`SlerpTable::eval`].
pub fn slerp_table_eval(
    table: &[f64],
    times: &[f64],
    bins: &[u32],
    rates: bool,
    t: &[f64],
    out: &mut [f64],
) -> Result<()> {
    if !table.len().is_multiple_of(SLERP_RECORD)
        || table.len() < 2 * SLERP_RECORD
        || times.len() != table.len() / SLERP_RECORD
    {
        return Err(Error::InvalidArgument(format!(
            "slerp table: {} numbers and {} times is not a table of at least 2 records of {SLERP_RECORD}",
            table.len(),
            times.len()
        )));
    }
    // A query reads one record (with rates, nothing else once its segment is settled).
    let knots =
        Keyed { times, payload: [(table, SLERP_RECORD, 1)], settled_reads_payload_only: rates };
    let (lo, hi) = (times[0], times[times.len() - 1]);
    let gather = |k: usize, x: f64, cur: &mut Cursor| {
        if !(x >= lo && x <= hi) {
            return Err(out_of_range(lo, hi, x, k));
        }
        let i = cur.left(&knots, x);
        let rec = arr::<SLERP_RECORD>(&table[SLERP_RECORD * i..SLERP_RECORD * (i + 1)]);
        let (q, v) = (arr::<4>(&rec[..4]), [rec[4], rec[5], rec[6]]);
        Ok(if rates {
            staged(q, &v, x - rec[7])
        } else {
            staged(q, &v, (x - times[i]) / (times[i + 1] - times[i]))
        })
    };
    for_queries_staged::<4, 3, 4, _, _, _>(&knots, bins, t, out, gather, offset_block)
}

/// The rotation vectors `r_i` of `q_i* q_{i+1}` of a built table's `n - 1` segments
/// (3 numbers each in `out`), whatever the records' form: scipy's `Slerp.rotvecs`,
/// the numbers a plain table holds.
pub fn slerp_table_rotvecs(table: &[f64], out: &mut [f64]) -> Result<()> {
    let n = table.len() / SLERP_RECORD;
    if n < 2 {
        return batch::check_out(out, 0);
    }
    // consecutive records side by side, in parallel for long tables
    batch::map2::<SLERP_RECORD, SLERP_RECORD, 3, _>(
        &table[..SLERP_RECORD * (n - 1)],
        &table[SLERP_RECORD..SLERP_RECORD * n],
        out,
        #[inline(always)]
        |a, b| relative_rotvec(arr::<4>(&a[..4]), arr::<4>(&b[..4])),
    )
}

/// The rows staged per query by the searches of [`slerp_table_eval`] and
/// [`slerp_keyframes`]: `q_i` and `a v`, the rotation vector `v` (a rate or `r_i`)
/// times `a` (the time since `t_i`, or `alpha`).
#[inline(always)]
fn staged(q: &Quat, v: &Vec3, a: f64) -> (Quat, Vec3) {
    (*q, v.map(|c| a * c))
}

/// `normalize(q exp(v))` for the staged rows `q` and `v` of a block of queries:
/// [`batch::map2_checked`] of [`rotvec::to_quat_in`] (vectorised, redone with
/// [`Full`] for the rare NaN) and [`quaternion::mul_normalized`].
fn offset_block(q: &[f64], v: &[f64], out: &mut [f64]) -> Result<()> {
    #[inline(always)]
    fn offset<F: Flavour>(q: &Quat, v: &Vec3) -> Quat {
        quaternion::mul_normalized(q, &rotvec::to_quat_in::<F>(v))
    }
    // Closures, not the functions by name: a function passed by name stays an
    // out-of-line call in the vectorised loop (evaluation measured 3x slower).
    #[allow(clippy::redundant_closure)]
    batch::map2_checked::<4, 3, 4, _, _>(
        q,
        v,
        out,
        #[inline(always)]
        |q, v| offset::<Fast>(q, v),
        |q, v| offset::<Full>(q, v),
    )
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
    times: Vec<f64>,
    bins: Vec<u32>,
    rates: bool,
}

impl SlerpTable {
    /// Builds the table from `n >= 2` strictly increasing finite `times` and `n`
    /// unit quaternions (`4n` numbers, `[x, y, z, w]`, used as given). The records
    /// are computed in parallel for long sequences.
    pub fn new(times: &[f64], quats: &[f64]) -> Result<Self> {
        let mut records = vec![[0.0; SLERP_RECORD]; times.len()];
        let (bins, rates) = slerp_table_build(times, quats, records.as_flattened_mut())?;
        Ok(SlerpTable { records, times: times.to_vec(), bins, rates })
    }

    /// The number of keyframes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Always false: a table has at least 2 keyframes.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// Keyframe time `i`.
    #[must_use]
    pub fn time(&self, i: usize) -> f64 {
        self.times[i]
    }

    /// Keyframe quaternion `i` (as given to [`SlerpTable::new`]).
    #[must_use]
    pub fn quat(&self, i: usize) -> Quat {
        *arr::<4>(&self.records[i][..4])
    }

    /// The rotation vector of `q_i* q_{i+1}` (segment `i`; zero for the last keyframe).
    #[must_use]
    pub fn rotvec(&self, i: usize) -> Vec3 {
        if i + 1 < self.len() {
            relative_rotvec(&self.quat(i), &self.quat(i + 1))
        } else {
            [0.0; 3]
        }
    }

    /// Whether the records hold rates (else the plain form; see [`SLERP_RECORD`]).
    #[must_use]
    pub fn has_rates(&self) -> bool {
        self.rates
    }

    /// The records ([`SLERP_RECORD`]).
    #[must_use]
    pub fn records(&self) -> &[[f64; SLERP_RECORD]] {
        &self.records
    }

    /// Interpolated rotations at the query times `t` (4 numbers each in `out`). A
    /// query outside `[times[0], times[n-1]]` (or NaN) is an error naming the range
    /// and the first offending index. Queries in any order (see the search notes on
    /// the cursor): ascending runs are merged against the keyframes, others found
    /// from their bucket in the segment index. Parallel over queries above
    /// [`batch::PAR_THRESHOLD`].
    pub fn eval(&self, t: &[f64], out: &mut [f64]) -> Result<()> {
        slerp_table_eval(self.records.as_flattened(), &self.times, &self.bins, self.rates, t, out)
    }
}

/// One-shot [`SlerpTable`] evaluation over borrowed keyframes, without building
/// the table: each query computes its segment's relative rotation vector (and
/// rate) itself. Same results, bit for bit, as `SlerpTable::new(times,
/// quats)?.eval(t, out)`; cheaper when there are not many more queries than
/// keyframes.
pub fn slerp_keyframes(times: &[f64], quats: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    check_keyframes(times, quats)?;
    let rates = gaps_in_rate_range(times);
    let (lo, hi) = (times[0], times[times.len() - 1]);
    let knots = Keyed { times, payload: [(quats, 4, 2)], settled_reads_payload_only: false };
    let gather = |k: usize, x: f64, cur: &mut Cursor| {
        if !(x >= lo && x <= hi) {
            return Err(out_of_range(lo, hi, x, k));
        }
        let i = cur.left(times, x);
        let (p, q) = (quat_at(quats, i), quat_at(quats, i + 1));
        let r = relative_rotvec(&p, &q);
        Ok(if rates {
            let inv = 1.0 / (times[i + 1] - times[i]);
            staged(&p, &r.map(|c| c * inv), x - times[i])
        } else {
            staged(&p, &r, (x - times[i]) / (times[i + 1] - times[i]))
        })
    };
    for_queries_staged::<4, 3, 4, _, _, _>(&knots, &[], t, out, gather, offset_block)
}

#[cfg(test)]
mod tests {
    use super::super::tests::keyframes;
    use super::super::{rotvec_offset, slerp};
    use super::*;
    use crate::batch::PAR_THRESHOLD;
    use crate::support::{close, rotation_angle};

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
        assert!(close(&out[..4], &quats[..4], 1e-15), "{:?} {:?}", &out[..4], &quats[..4]);
        for (k, &t) in ts.iter().enumerate() {
            let i = times.partition_point(|&x| x < t).max(1) - 1;
            let a = (t - times[i]) / (times[i + 1] - times[i]);
            let want = slerp(&quat_at(&quats, i), &quat_at(&quats, i + 1), a, true);
            assert!(rotation_angle(arr::<4>(&out[4 * k..4 * k + 4]), &want) < 1e-15, "{t}");
        }
        // Knot values are reached (segment i, alpha = 1).
        assert!(rotation_angle(arr::<4>(&out[8..12]), &quat_at(&quats, 2)) < 1e-15);
        assert!(table.eval(&[times[6] + 1e-12], &mut out[..4]).is_err());
        match table.eval(&[0.1, f64::NAN], &mut out[..8]) {
            Err(e @ Error::OutOfRange { index: 1, .. }) => {
                let m = e.to_string();
                assert!(m.contains("index 1") && m.contains("[0.0, "), "{m}")
            }
            other => panic!("{other:?}"),
        }
        for (ts, n) in
            [(&[0.0, 1.0, 1.0][..], 3), (&[0.0, f64::NAN], 2), (&[0.0], 1), (&[0.0, 1.0], 3)]
        {
            assert!(matches!(SlerpTable::new(ts, &quats[..4 * n]), Err(Error::Keyframes(_))));
        }
    }

    #[test]
    fn streamed_table_is_the_plain_one() {
        // A table large enough for streaming stores, built into a 16-byte aligned
        // buffer (streamed) and one offset by a number (plain stores).
        let n = STREAM_TABLE_BYTES / (8 * SLERP_RECORD) + 5;
        let (times, quats) = keyframes(n);
        let mut a = vec![0.0; SLERP_RECORD * n + 2];
        let first = (a.as_ptr() as usize % 16) / 8; // a is 8-byte aligned
        let mut b = a.clone();
        let ia =
            slerp_table_build(&times, &quats, &mut a[first..first + SLERP_RECORD * n]).unwrap();
        let second = 1 - (b.as_ptr() as usize % 16) / 8;
        let ib =
            slerp_table_build(&times, &quats, &mut b[second..second + SLERP_RECORD * n]).unwrap();
        assert_eq!(ia, ib);
        assert_eq!(&a[first..first + SLERP_RECORD * n], &b[second..second + SLERP_RECORD * n]);
        // and against the records' definition, here and there
        for i in [0, 1, n / 2, n - 2] {
            let r = &a[first + SLERP_RECORD * i..first + SLERP_RECORD * (i + 1)];
            let v = relative_rotvec(&quat_at(&quats, i), &quat_at(&quats, i + 1));
            let k = 1.0 / (times[i + 1] - times[i]);
            assert_eq!(
                r,
                &[
                    quats[4 * i],
                    quats[4 * i + 1],
                    quats[4 * i + 2],
                    quats[4 * i + 3],
                    v[0] * k,
                    v[1] * k,
                    v[2] * k,
                    times[i]
                ]
            );
        }
    }

    #[test]
    fn slerp_table_parallel_random_and_sorted_queries() {
        let n = PAR_THRESHOLD + 123;
        let (times, quats) = keyframes(n);
        let table = SlerpTable::new(&times, &quats).unwrap();
        let (t0, t1) = (times[0], times[n - 1]);
        let m = 3 * PAR_THRESHOLD;
        let sorted: Vec<f64> = (0..m).map(|k| t0 + (t1 - t0) * k as f64 / (m - 1) as f64).collect();
        let random: Vec<f64> =
            (0..m).map(|k| t0 + (t1 - t0) * ((k * 7919) % m) as f64 / (m - 1) as f64).collect();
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
            assert!(rotation_angle(arr::<4>(&a[4 * k..4 * k + 4]), &want) < 1e-15, "{t}");
        }
        // Descending queries, and the borrowed-buffer kernels.
        let rev: Vec<f64> = sorted.iter().rev().copied().collect();
        let mut c = vec![0.0; 4 * m];
        let mut rec = vec![0.0; SLERP_RECORD * n];
        assert_eq!(
            slerp_table_build(&times, &quats, &mut rec).unwrap(),
            (slerp_table_index(&rec), true)
        );
        assert_eq!(rec.as_slice(), table.records().as_flattened());
        assert_eq!(table.quat(n - 1), quat_at(&quats, n - 1));
        assert_eq!(table.time(n - 1), times[n - 1]);
        assert_eq!(table.rotvec(5), relative_rotvec(&quat_at(&quats, 5), &quat_at(&quats, 6)));
        slerp_table_eval(&rec, &times, &[], true, &rev, &mut c).unwrap();
        for k in (0..m).step_by(97) {
            assert_eq!(&c[4 * k..4 * k + 4], &a[4 * (m - 1 - k)..4 * (m - k)]);
        }
        slerp_table_eval(&rec, &times, &slerp_table_index(&rec), true, &rev, &mut c).unwrap();
        for k in (0..m).step_by(97) {
            assert_eq!(&c[4 * k..4 * k + 4], &a[4 * (m - 1 - k)..4 * (m - k)]);
        }
        slerp_keyframes(&times, &quats, &random, &mut c).unwrap();
        assert_eq!(b, c);
        let mut bad = sorted.clone();
        bad[m - 10] = t1 + 1.0;
        bad[m - 5] = f64::NAN;
        match table.eval(&bad, &mut a) {
            Err(e @ Error::OutOfRange { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(&format!("index {}", m - 10)), "{msg}")
            }
            other => panic!("{other:?}"),
        }
    }

    /// Uneven knots (clusters, bursts of several knots per bucket): queries in random
    /// order, whose segments the index settles or the search finds, give the
    /// searched one-shot results bit for bit, and scipy's segments.
    #[test]
    fn slerp_table_settled_segments_over_uneven_knots() {
        let mut rng = crate::support::XorShift(0x51e7_7ab1);
        let n = 5_000;
        let mut times = vec![0.0];
        for k in 1..n {
            let gap = if k % 97 < 9 { 1e-7 * rng.unit() + 1e-12 } else { 3.0 * rng.unit() + 1e-9 };
            times.push(times[k - 1] + gap);
        }
        let quats: Vec<f64> = (0..n)
            .flat_map(|_| {
                quaternion::normalize(&std::array::from_fn(|_| rng.uniform(-1.0, 1.0))).unwrap()
            })
            .collect();
        let table = SlerpTable::new(&times, &quats).unwrap();
        assert!(table.has_rates());
        let (t0, t1) = (times[0], times[n - 1]);
        let mut ts: Vec<f64> = (0..20_000).map(|_| t0 + (t1 - t0) * rng.unit()).collect();
        for i in (0..n).step_by(7) {
            ts.extend([times[i], times[i].next_up().min(t1), times[i].next_down().max(t0)]);
        }
        let (mut a, mut b) = (vec![0.0; 4 * ts.len()], vec![0.0; 4 * ts.len()]);
        table.eval(&ts, &mut a).unwrap();
        slerp_keyframes(&times, &quats, &ts, &mut b).unwrap();
        assert_eq!(a, b);
        for (k, &t) in ts.iter().enumerate().step_by(13) {
            let i = times.partition_point(|&x| x < t).max(1) - 1;
            let al = (t - times[i]) / (times[i + 1] - times[i]);
            let want = slerp(&quat_at(&quats, i), &quat_at(&quats, i + 1), al, true);
            assert!(rotation_angle(arr::<4>(&a[4 * k..4 * k + 4]), &want) < 1e-14, "{t}");
        }
    }

    /// Gaps outside [`RATE_GAPS`] (subnormal, or about 1e300): the table holds the
    /// plain rotation vectors and evaluates scipy's formula, as the one-shot path.
    #[test]
    fn slerp_table_plain_form_for_extreme_gaps() {
        let (_, quats) = keyframes(4);
        for times in [[0.0, 5e-324, 1.0, 2.0], [-1e300, 0.0, 1e-300, 1e300]] {
            let table = SlerpTable::new(&times, &quats).unwrap();
            assert!(!table.has_rates());
            let r0 = relative_rotvec(&quat_at(&quats, 0), &quat_at(&quats, 1));
            assert_eq!(table.records()[0][4..7], r0);
            assert_eq!(table.records()[3][7], times[3]);
            let ts =
                [times[0], times[1], 0.5 * (times[1] + times[2]), times[2], times[3], times[1]];
            let (mut a, mut b) = (vec![0.0; 24], vec![0.0; 24]);
            table.eval(&ts, &mut a).unwrap();
            slerp_keyframes(&times, &quats, &ts, &mut b).unwrap();
            assert_eq!(a, b);
            for (k, &t) in ts.iter().enumerate() {
                let i = times.partition_point(|&x| x < t).max(1) - 1;
                let al = (t - times[i]) / (times[i + 1] - times[i]);
                let want = rotvec_offset(&quat_at(&quats, i), &quat_at(&quats, i + 1), al);
                assert_eq!(&a[4 * k..4 * k + 4], &want, "{t}");
            }
        }
        // In range: rates; the record's rate is the rotation vector over the gap.
        let times = [0.0, 0.25, 1.0, 2.0];
        let table = SlerpTable::new(&times, &quats).unwrap();
        assert!(table.has_rates());
        let r = relative_rotvec(&quat_at(&quats, 1), &quat_at(&quats, 2));
        assert_eq!(table.records()[1][4..7], r.map(|c| c * (1.0 / 0.75)));
        assert_eq!(
            table.records()[3],
            [quats[12], quats[13], quats[14], quats[15], 0.0, 0.0, 0.0, 2.0]
        );
        assert_eq!(table.rotvec(1), r);
        let mut rv = vec![0.0; 9];
        slerp_table_rotvecs(table.records().as_flattened(), &mut rv).unwrap();
        assert_eq!(rv[3..6], r);
    }
}
