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

/// Numbers per keyframe record of a slerp table: `[qx, qy, qz, qw, rx, ry, rz, t]`,
/// the keyframe quaternion `q_i`, the rotation vector `r_i` of `q_i* q_{i+1}` (zero
/// for the last keyframe) and the keyframe time `t_i`. A record is 64 bytes and
/// holds everything a query in segment `i` reads besides the times, which the
/// search reads from the compact keyframe times kept beside the table (8 bytes per
/// keyframe, more of them cached than of the records): a random query misses the
/// cache on its one record, not on the next record's time too.
pub const SLERP_RECORD: usize = 8;

/// Builds the records of a slerp table over borrowed keyframes (see
/// [`SLERP_RECORD`]): checks the keyframes as [`SlerpTable::new`], writes `8 n`
/// numbers into `table` (in parallel) and returns the table's bucket
/// index ([`slerp_table_index`], computed from `times`). With [`slerp_table_eval`]
/// this is [`SlerpTable`] over a caller-provided buffer (e.g. a numpy array).
pub fn slerp_table_build(times: &[f64], quats: &[f64], table: &mut [f64]) -> Result<Vec<u32>> {
    let n = check_keyframes(times, quats)?;
    if table.len() != SLERP_RECORD * n {
        return Err(Error::InvalidArgument(format!(
            "slerp table: expected {} numbers, got {}",
            SLERP_RECORD * n,
            table.len()
        )));
    }
    fill_table(times, quats, table)?;
    Ok(segment_index(times))
}

/// The records of checked keyframes, in pieces of [`batch::CHUNK`] records over the
/// threads: per piece, the relative rotation vectors of its segments by
/// [`batch::map2`] over the overlapping windows `q_i`, `q_{i+1}`, then the times,
/// while the piece is in cache.
fn fill_table(times: &[f64], quats: &[f64], table: &mut [f64]) -> Result<()> {
    let n = times.len();
    let fill = |start: usize, r: &mut [f64]| -> Result<()> {
        let m = r.len() / SLERP_RECORD;
        let segs = m.min(n - 1 - start); // all but the last keyframe start a segment
        let (p, q) = (
            &quats[4 * start..4 * (start + segs)],
            &quats[4 * (start + 1)..4 * (start + 1 + segs)],
        );
        batch::map2::<4, 4, SLERP_RECORD, _>(
            p,
            q,
            &mut r[..SLERP_RECORD * segs],
            #[inline(always)]
            |p, q| {
                let v = relative_rotvec(p, q);
                [p[0], p[1], p[2], p[3], v[0], v[1], v[2], 0.0]
            },
        )?;
        if segs < m {
            let p = quat_at(quats, n - 1);
            r[SLERP_RECORD * segs..].copy_from_slice(&[p[0], p[1], p[2], p[3], 0.0, 0.0, 0.0, 0.0]);
        }
        for (rec, &t) in r.chunks_exact_mut(SLERP_RECORD).zip(&times[start..start + m]) {
            rec[7] = t;
        }
        Ok(())
    };
    batch::for_pieces(table, SLERP_RECORD, fill).into_iter().collect()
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
/// (the records' times, kept beside them: the search reads these, and a query its
/// one record), with the bucket index of [`slerp_table_index`] (or an empty one).
/// Only the lengths are checked here: the records are trusted to be a built table
/// of these times. See [`SlerpTable::eval`].
pub fn slerp_table_eval(
    table: &[f64],
    times: &[f64],
    bins: &[u32],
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
    // A query reads one record.
    let knots = Keyed { times, payload: [(table, SLERP_RECORD, 1)] };
    let (lo, hi) = (times[0], times[times.len() - 1]);
    let gather = |k: usize, x: f64, cur: &mut Cursor| {
        if !(x >= lo && x <= hi) {
            return Err(out_of_range(lo, hi, x, k));
        }
        let i = cur.left(&knots, x);
        let rec = arr::<SLERP_RECORD>(&table[SLERP_RECORD * i..SLERP_RECORD * (i + 1)]);
        let alpha = (x - times[i]) / (times[i + 1] - times[i]);
        Ok(staged(arr::<4>(&rec[..4]), &[rec[4], rec[5], rec[6]], alpha))
    };
    for_queries_staged::<STAGED, 4, _, _, _>(&knots, bins, t, out, gather, offset_block)
}

/// Numbers staged per query by the searches of [`slerp_table_eval`] and
/// [`slerp_keyframes`]: `[q_i, alpha r_i, 0]`.
const STAGED: usize = 8;

#[inline(always)]
fn staged(q: &Quat, r: &Vec3, alpha: f64) -> [f64; STAGED] {
    [q[0], q[1], q[2], q[3], alpha * r[0], alpha * r[1], alpha * r[2], 0.0]
}

/// `normalize(q exp(v))` for the staged `[q, v, 0]` of a block of queries:
/// [`batch::map_checked`] of [`rotvec::to_quat_in`] (vectorised, redone with
/// [`Full`] for the rare NaN) and [`quaternion::mul_normalized`].
fn offset_block(staged: &[f64], out: &mut [f64]) -> Result<()> {
    #[inline(always)]
    fn offset<F: Flavour>(s: &[f64; STAGED]) -> Quat {
        quaternion::mul_normalized(
            &[s[0], s[1], s[2], s[3]],
            &rotvec::to_quat_in::<F>(&[s[4], s[5], s[6]]),
        )
    }
    // Closures, not the functions by name: a function passed by name stays an
    // out-of-line call in the vectorised loop (evaluation measured 3x slower).
    #[allow(clippy::redundant_closure)]
    batch::map_checked::<STAGED, 4, _, _>(
        staged,
        out,
        #[inline(always)]
        |s| offset::<Fast>(s),
        |s| offset::<Full>(s),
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
}

impl SlerpTable {
    /// Builds the table from `n >= 2` strictly increasing finite `times` and `n`
    /// unit quaternions (`4n` numbers, `[x, y, z, w]`, used as given). The records
    /// are computed in parallel for long sequences.
    pub fn new(times: &[f64], quats: &[f64]) -> Result<Self> {
        let mut records = vec![[0.0; SLERP_RECORD]; times.len()];
        let bins = slerp_table_build(times, quats, records.as_flattened_mut())?;
        Ok(SlerpTable { records, times: times.to_vec(), bins })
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
        *arr::<3>(&self.records[i][4..7])
    }

    /// The records ([`SLERP_RECORD`]).
    #[must_use]
    pub fn records(&self) -> &[[f64; SLERP_RECORD]] {
        &self.records
    }

    /// Interpolated rotations at the query times `t` (4 numbers each in `out`). A
    /// query outside `[times[0], times[n-1]]` (or NaN) is an error naming the range
    /// and the first offending index. Queries in any order (see the search notes on
    /// the cursor): ascending runs are merged against the keyframes, others found by
    /// a galloping search from their bucket in the segment index. Parallel over
    /// queries above [`batch::PAR_THRESHOLD`].
    pub fn eval(&self, t: &[f64], out: &mut [f64]) -> Result<()> {
        slerp_table_eval(self.records.as_flattened(), &self.times, &self.bins, t, out)
    }
}

/// One-shot [`SlerpTable`] evaluation over borrowed keyframes, without building
/// the table: each query computes its segment's relative rotation vector itself.
/// Same results, bit for bit, as `SlerpTable::new(times, quats)?.eval(t, out)`;
/// cheaper when there are not many more queries than keyframes.
pub fn slerp_keyframes(times: &[f64], quats: &[f64], t: &[f64], out: &mut [f64]) -> Result<()> {
    check_keyframes(times, quats)?;
    let (lo, hi) = (times[0], times[times.len() - 1]);
    let knots = Keyed { times, payload: [(quats, 4, 2)] };
    let gather = |k: usize, x: f64, cur: &mut Cursor| {
        if !(x >= lo && x <= hi) {
            return Err(out_of_range(lo, hi, x, k));
        }
        let i = cur.left(times, x);
        let (p, q) = (quat_at(quats, i), quat_at(quats, i + 1));
        let alpha = (x - times[i]) / (times[i + 1] - times[i]);
        Ok(staged(&p, &relative_rotvec(&p, &q), alpha))
    };
    for_queries_staged::<STAGED, 4, _, _, _>(&knots, &[], t, out, gather, offset_block)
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
            assert_eq!(&a[4 * k..4 * k + 4], &want);
        }
        // Descending queries, and the borrowed-buffer kernels.
        let rev: Vec<f64> = sorted.iter().rev().copied().collect();
        let mut c = vec![0.0; 4 * m];
        let mut rec = vec![0.0; SLERP_RECORD * n];
        assert_eq!(slerp_table_build(&times, &quats, &mut rec).unwrap(), slerp_table_index(&rec));
        assert_eq!(rec.as_slice(), table.records().as_flattened());
        assert_eq!(table.quat(n - 1), quat_at(&quats, n - 1));
        assert_eq!(table.time(n - 1), times[n - 1]);
        assert_eq!(table.rotvec(5), relative_rotvec(&quat_at(&quats, 5), &quat_at(&quats, 6)));
        slerp_table_eval(&rec, &times, &[], &rev, &mut c).unwrap();
        for k in (0..m).step_by(97) {
            assert_eq!(&c[4 * k..4 * k + 4], &a[4 * (m - 1 - k)..4 * (m - k)]);
        }
        slerp_table_eval(&rec, &times, &slerp_table_index(&rec), &rev, &mut c).unwrap();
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
}
