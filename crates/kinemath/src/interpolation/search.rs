//! The segment search of the keyframe interpolators: knot sequences with prefetch
//! hints ([`Knots`]), a galloping search ([`partition_from`]), a per-chunk search
//! state ([`Cursor`]), a bucket index over the knots ([`segment_index`]) and the
//! query loops with the thread split of [`crate::batch`] ([`for_queries`], and
//! [`for_queries_staged`] for a search followed by a vectorised computation).

use crate::batch;
use crate::error::Result;

/// Keyframe times as the searches see them: a plain slice, or one field of
/// fixed-size records ([`Strided`]).
pub(super) trait Knots: Sync {
    fn count(&self) -> usize;
    fn at(&self, i: usize) -> f64;
    /// Prefetches what a search starting at segment `i` reads, for a query in
    /// segment `i` or `i + 1` (a hint only).
    fn prefetch(&self, i: usize);
    /// Prefetches what a query in segment `i` reads (a hint only).
    fn prefetch_segment(&self, i: usize) {
        self.prefetch(i);
    }
    /// Prefetches for a query starting at segment `i` (a hint only): what a query in
    /// segment `i` reads if the index `settled` that segment ([`Cursor::left`]) or
    /// the query cannot be further on, else ([`Knots::prefetch`]) what a query in
    /// segment `i` or `i + 1` reads when `two`.
    #[inline(always)]
    fn prefetch_start(&self, i: usize, settled: bool, two: bool) {
        if two && !settled {
            self.prefetch(i);
        } else {
            self.prefetch_segment(i);
        }
    }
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

/// Field `offset` of consecutive records of `stride` numbers: the keyframe times
/// inside a table's records, for building its [`segment_index`] (the query loops
/// search compact times, [`Keyed`]).
pub(super) struct Strided<'a> {
    pub(super) data: &'a [f64],
    pub(super) stride: usize,
    pub(super) offset: usize,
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
        prefetch(&self.data[i * self.stride + self.offset]);
    }
}

/// Plain keyframe times with per-keyframe payload arrays `(data, width, rows)`:
/// rows of `width` numbers, of which a query in segment `i` reads `rows` from row
/// `i` on (a slerp table's record: 1; keyframe quaternions `q_i, q_{i+1}`: 2). The
/// search reads the compact times only, so a random query misses the cache on the
/// rows it uses, not on other rows' times.
pub(super) struct Keyed<'a, const P: usize> {
    pub(super) times: &'a [f64],
    pub(super) payload: [(&'a [f64], usize, usize); P],
    /// Whether a query whose segment the index settles ([`Cursor::left`]) reads
    /// only its payload rows, not the times: then its prefetch skips the times.
    pub(super) settled_reads_payload_only: bool,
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
        self.prefetch_rows(i, 1);
    }
    #[inline(always)]
    fn prefetch_segment(&self, i: usize) {
        self.prefetch_rows(i, 0);
    }
    /// As the default, without branches (whether a random query's segment is
    /// settled is hard to predict): the same lines, except that a settled query that
    /// reads no times prefetches its first payload line again in their place.
    #[inline(always)]
    fn prefetch_start(&self, i: usize, settled: bool, two: bool) {
        self.prefetch_payload(i, usize::from(two & !settled));
        let time = &self.times[i];
        let row = self.payload.first().map_or(time, |&(data, w, _)| &data[i * w]);
        prefetch(if settled & self.settled_reads_payload_only { row } else { time });
    }
}

impl<const P: usize> Keyed<'_, P> {
    /// Prefetches the times at `i` and the payload rows of segment `i` and of the
    /// `extra` segments after it.
    #[inline(always)]
    fn prefetch_rows(&self, i: usize, extra: usize) {
        prefetch(&self.times[i]);
        self.prefetch_payload(i, extra);
    }

    /// Prefetches the payload rows of segment `i` and of the `extra` after it.
    #[inline(always)]
    fn prefetch_payload(&self, i: usize, extra: usize) {
        for (data, w, rows) in self.payload {
            let a = i * w;
            let b = ((i + rows + extra) * w).min(data.len()) - 1;
            prefetch(&data[a]);
            prefetch(&data[b]);
        }
    }
}

/// First index `p` in `0..=a.count()` with `!pred(a[p])`, for a predicate that
/// holds on a prefix of `a`, by galloping from `guess` then bisecting: `O(log d)`
/// probes for a guess `d` places off.
#[inline]
pub(super) fn partition_from<K: Knots + ?Sized>(
    a: &K,
    guess: usize,
    pred: impl Fn(f64) -> bool,
) -> usize {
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
/// queries start from the last segment, or from their bucket's segment in the
/// index when that is further on, and gallop forward (a merge: `O(1)` amortised for
/// dense queries, `O(1)` with an index and `O(log gap)` without for sparse ones).
/// Once a query descends, every query starts from its bucket's segment (without an
/// index, from the uniform-spacing guess: `O(1)` for evenly spaced keyframes,
/// `O(log n)` at worst), which does not depend on the previous query, so the memory
/// accesses of successive random queries overlap. [`scan`] works out each unsorted
/// query's bucket and start segment once, in the stages that prefetch for it
/// ([`Plan`]). From the start segment, the search steps to the next one without a
/// branch: the two are about as likely, which no branch predictor can guess.
pub(super) struct Cursor<'a> {
    seg: usize,
    last: f64,
    ascending: bool,
    t0: f64,
    scale: f64,
    max_seg: usize,
    bins: &'a [u32],
    bin_scale: f64,
    /// What [`scan`] worked out ahead for the queries it prefetches for, by their
    /// position in the piece modulo [`PLANS`].
    plans: [Plan; PLANS],
    /// The start segment of the query about to be searched, if [`scan`] planned it,
    /// and whether the index settles that this is the query's segment.
    planned: Option<usize>,
    settled: bool,
}

/// The work [`scan`] does ahead for an unsorted query at position `k`: its bucket
/// (when it prefetches the bucket), then its start segment (when it prefetches the
/// keyframe data there) and whether the index settles that this is its segment.
#[derive(Clone, Copy)]
struct Plan {
    k: usize,
    bucket: usize,
    start: Option<usize>,
    settled: bool,
}

/// Queries whose [`Plan`]s a cursor keeps: a power of two above the distance of the
/// first prefetch.
const PLANS: usize = 64;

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
            plans: [Plan { k: usize::MAX, bucket: 0, start: None, settled: false }; PLANS],
            planned: None,
            settled: false,
        }
    }

    /// The bucket of `t` (with an index).
    #[inline(always)]
    fn bucket(&self, t: f64) -> usize {
        (((t - self.t0) * self.bin_scale) as usize).min(self.bins.len() - 1)
    }

    /// The segment of bucket `b`'s left edge (with an index).
    #[inline(always)]
    fn bucket_segment(&self, b: usize) -> usize {
        (self.bins[b] >> INDEX_FRACTION_BITS) as usize
    }

    /// Prefetches the bucket of the query `t` at position `k` (a hint only; nothing
    /// without an index), and keeps the bucket for [`Cursor::prefetch_query`].
    #[inline(always)]
    fn prefetch_bucket(&mut self, k: usize, t: f64) {
        if !self.bins.is_empty() {
            let bucket = self.bucket(t);
            prefetch(&self.bins[bucket]);
            // and the next entry, which settles the query too: in the next line for
            // one bucket in 16
            prefetch(&self.bins[(bucket + 1).min(self.bins.len() - 1)]);
            self.plans[k % PLANS] = Plan { k, bucket, start: None, settled: false };
        }
    }

    /// Prefetches the keyframe data at the start segment of the query `t` at
    /// position `k` (its bucket cached and kept by [`Cursor::prefetch_bucket`]), and
    /// keeps the start segment for the query's search, with whether the index
    /// settles it.
    ///
    /// The bucket's entry says where in it the first knot past its left edge is,
    /// and the next bucket's entry (in the same cache line but for one bucket in
    /// 16) bounds the bucket's last segment. With `x(t) = (t - t_0) n / (t_last -
    /// t_0)` computed as [`segment_index`] computes it (nondecreasing in `t`, as
    /// each rounded step is), the query's bucket `b = floor(x(t))`, and `f(t)` the
    /// 64th of the bucket that `x(t)` is in (each also nondecreasing):
    /// - a query before the knot's 64th (`f(t) < f(t_{g+1})`) has `t < t_{g+1}`,
    ///   and `t > t_g` (or `g = 0`) as `floor(x(t_g)) < b`: it is in segment `g`;
    /// - a query after it (`f(t) > f(t_{g+1})`, within the bucket) has `t >
    ///   t_{g+1}`; if the next bucket's segment is `g + 1`, then `floor(x(t_{g+2}))
    ///   > b`, so `t < t_{g+2}`: it is in segment `g + 1`.
    ///
    /// Otherwise (the knot's own 64th, or a bucket with two knots) the search starts
    /// there and reads the times; only then are two rows prefetched.
    #[inline(always)]
    fn prefetch_query<K: Knots + ?Sized>(&mut self, times: &K, k: usize, t: f64) {
        let plan = self.plans[k % PLANS];
        let (g, settled) = if plan.k == k {
            let entry = self.bins[plan.bucket];
            let next = self
                .bins
                .get(plan.bucket + 1)
                .map_or(self.max_seg, |&e| (e >> INDEX_FRACTION_BITS) as usize);
            let knot = entry & INDEX_FRACTION_MASK;
            let at =
                (((t - self.t0) * self.bin_scale - plan.bucket as f64) * INDEX_FRACTIONS) as u32;
            // Without branches: before or after the knot is a coin toss.
            let (before, after) = (at < knot, at > knot);
            let g =
                ((entry >> INDEX_FRACTION_BITS) as usize + usize::from(after)).min(self.max_seg);
            let last = plan.bucket + 1 == self.bins.len();
            let settled = before | (after & (at < INDEX_FRACTIONS as u32) & (next == g) & !last);
            times.prefetch_start(g, settled, next > g);
            (g, settled)
        } else {
            let g = self.guess(t);
            times.prefetch(g);
            (g, false)
        };
        self.plans[k % PLANS] = Plan { k, bucket: 0, start: Some(g), settled };
    }

    /// Hands the start segment [`scan`] planned for the query at position `k`, if
    /// any, to its search.
    #[inline(always)]
    fn take_plan(&mut self, k: usize) {
        let plan = &self.plans[k % PLANS];
        (self.planned, self.settled) =
            if plan.k == k { (plan.start, plan.settled) } else { (None, false) };
    }

    /// The start segment for `t`: from the bucket index when there is one (at most
    /// a step or two from the answer whatever the spacing), else the segment `t`
    /// would be in if the keyframes were evenly spaced. NaN gives 0.
    #[inline(always)]
    fn guess(&self, t: f64) -> usize {
        if self.bins.is_empty() {
            (((t - self.t0) * self.scale) as usize).min(self.max_seg)
        } else {
            self.bucket_segment(self.bucket(t))
        }
    }

    #[inline(always)]
    fn start(&mut self, t: f64) -> usize {
        self.ascending &= t >= self.last;
        self.last = t;
        let planned = self.planned.take();
        if self.ascending {
            if self.bins.is_empty() {
                self.seg
            } else {
                self.seg.max(self.bucket_segment(self.bucket(t)))
            }
        } else {
            planned.unwrap_or_else(|| self.guess(t))
        }
    }

    /// scipy `Slerp`'s segment of `t` in `[t_0, t_last]`: `searchsorted(times, t) - 1`
    /// (left side), with `t_0` in segment 0. A segment the index settles
    /// ([`Cursor::prefetch_query`]) is taken without reading the times.
    #[inline(always)]
    pub(super) fn left<K: Knots + ?Sized>(&mut self, times: &K, t: f64) -> usize {
        let settled = std::mem::take(&mut self.settled);
        let g = self.start(t);
        if settled {
            self.seg = g;
            return g;
        }
        // One step forward without a branch (see the type's notes).
        let g = (g + usize::from(t > times.at(g + 1))).min(self.max_seg);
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
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(t > t0)` holds for NaN, on purpose
    pub(super) fn right<K: Knots + ?Sized>(&mut self, times: &K, t: f64) -> usize {
        self.settled = false; // settled segments are left ones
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

/// Segments ahead of the last one whose keyframe data [`scan`] prefetches while
/// queries ascend (measured 3-9% faster for 1M sorted queries over 1M keyframes).
const ASCENDING_AHEAD: usize = 32;

/// Queries ahead whose data [`scan`] prefetches once queries stop ascending (16
/// rather than 8 since a settled query reads one record and nothing else: 6% faster
/// for 1M random queries over 1M uneven keyframes, the same at 24).
const PREFETCH_AHEAD: usize = 16;

/// Queries per block of [`for_queries_staged`] (their staged numbers stay in L1).
const STAGE_BLOCK: usize = 256;

/// `f(k, ts[k], cursor)` for `k` in `range`, in order. While queries ascend, the
/// keyframe data [`ASCENDING_AHEAD`] segments past the last one is prefetched (a
/// hint beside the hardware's own sequential prefetch). For non-ascending queries the
/// keyframe data of the query [`PREFETCH_AHEAD`] places ahead (at its start
/// segment) is prefetched, and the bucket of the one twice as far: random queries
/// are otherwise bound by one memory latency each, as a query's work is too long
/// for the CPU to overlap the next one's misses by itself.
#[inline(always)]
fn scan<K: Knots + ?Sized>(
    times: &K,
    ts: &[f64],
    range: std::ops::Range<usize>,
    cur: &mut Cursor,
    mut f: impl FnMut(usize, f64, &mut Cursor) -> Result<()>,
) -> Result<()> {
    for k in range {
        if cur.ascending {
            // the keyframe data some segments on, where ascending queries go next
            times.prefetch((cur.seg + ASCENDING_AHEAD).min(cur.max_seg));
        } else {
            // two stages: the bucket of a query far ahead, then (its bucket now
            // cached) the keyframe data of a nearer one
            if let Some(&y) = ts.get(k + 2 * PREFETCH_AHEAD) {
                cur.prefetch_bucket(k + 2 * PREFETCH_AHEAD, y);
            }
            if let Some(&y) = ts.get(k + PREFETCH_AHEAD) {
                cur.prefetch_query(times, k + PREFETCH_AHEAD, y);
            }
            cur.take_plan(k);
        }
        f(k, ts[k], cur)?;
    }
    Ok(())
}

/// Runs `f(index, t, cursor)` for every query time, writing `O` numbers each, in
/// pieces of [`batch::CHUNK`] queries, in parallel above [`batch::PAR_THRESHOLD`]
/// ([`batch::for_pieces`]); returns the error of the lowest failing index. The
/// search state and prefetching are [`scan`]'s.
pub(super) fn for_queries<const O: usize, K: Knots + ?Sized, F>(
    times: &K,
    bins: &[u32],
    t: &[f64],
    out: &mut [f64],
    f: F,
) -> Result<()>
where
    F: Fn(usize, f64, &mut Cursor) -> Result<[f64; O]> + Sync,
{
    batch::check_out(out, O * t.len())?;
    let run = |start: usize, ts: &[f64], o: &mut [f64]| -> Result<()> {
        let mut cur = Cursor::new(times, bins);
        scan(times, ts, 0..ts.len(), &mut cur, |k, x, cur| {
            o[O * k..O * k + O].copy_from_slice(&f(start + k, x, cur)?);
            Ok(())
        })
    };
    batch::for_pieces(out, O, |start, o| run(start, &t[start..start + o.len() / O], o))
        .into_iter()
        .collect()
}

/// [`for_queries`] in two stages per block of [`STAGE_BLOCK`] queries: the search,
/// `gather(index, t, cursor)`, stages two rows per query, of `A` and of `B` numbers
/// (what the second stage needs of the query's segment), then `compute(a, b, out)`
/// turns the block's staged rows (`a`: its rows of `A`, `b`: of `B`) into its `O`
/// outputs per query. The search is sequential (each query starts from the last
/// one's segment) and bound by memory; `compute` is a vectorised map over the
/// staged rows (e.g. [`batch::map2_checked`]).
pub(super) fn for_queries_staged<const A: usize, const B: usize, const O: usize, K, F, G>(
    times: &K,
    bins: &[u32],
    t: &[f64],
    out: &mut [f64],
    gather: F,
    compute: G,
) -> Result<()>
where
    K: Knots + ?Sized,
    F: Fn(usize, f64, &mut Cursor) -> Result<([f64; A], [f64; B])> + Sync,
    G: Fn(&[f64], &[f64], &mut [f64]) -> Result<()> + Sync,
{
    batch::check_out(out, O * t.len())?;
    let run = |start: usize, ts: &[f64], o: &mut [f64]| -> Result<()> {
        let mut cur = Cursor::new(times, bins);
        let block = STAGE_BLOCK.min(ts.len());
        let (mut sa, mut sb) = (vec![0.0; A * block], vec![0.0; B * block]);
        for (b, ob) in o.chunks_mut(O * STAGE_BLOCK).enumerate() {
            let first = b * STAGE_BLOCK;
            let m = ob.len() / O;
            let (sa, sb) = (&mut sa[..A * m], &mut sb[..B * m]);
            scan(times, ts, first..first + m, &mut cur, |k, x, cur| {
                let j = k - first;
                let (ra, rb) = gather(start + k, x, cur)?;
                sa[A * j..A * j + A].copy_from_slice(&ra);
                sb[B * j..B * j + B].copy_from_slice(&rb);
                Ok(())
            })?;
            compute(sa, sb, ob)?;
        }
        Ok(())
    };
    batch::for_pieces(out, O, |start, o| run(start, &t[start..start + o.len() / O], o))
        .into_iter()
        .collect()
}

/// Bits of a [`segment_index`] entry that say where in the bucket its next knot is.
const INDEX_FRACTION_BITS: u32 = 6;
const INDEX_FRACTION_MASK: u32 = (1 << INDEX_FRACTION_BITS) - 1;
const INDEX_FRACTIONS: f64 = (1 << INDEX_FRACTION_BITS) as f64;

/// The bucket index over the knots `times` ([`Cursor`]'s `bins`): `n` buckets of
/// equal width `(t_last - t_0) / n`, bucket `b` holding the segment `i` with
/// `t_i <= edge_b < t_{i+1}` of its left edge `edge_b` (where a knot is within
/// rounding of an edge, possibly the segment before) as `i << 6 | f`, `f` the
/// 64th of the bucket that `t_{i+1}` is in (63 also when it is past the bucket, 0
/// when before). A hint for the search only: a query starts from its bucket's
/// segment and corrects from there; the fraction tells a random query's prefetch
/// which of two segments it will land in ([`Cursor::prefetch_query`]).
/// Empty for fewer than 2 knots or `2^26` or more.
///
/// Built without a merge's unpredictable branches: each knot `i` writes `i` into the
/// first bucket whose left edge is past it (the bucket after its own; a later knot
/// in the same bucket overwrites it), then a running maximum carries each segment
/// into the buckets after it that no knot wrote.
pub(super) fn segment_index<K: Knots + ?Sized>(times: &K) -> Vec<u32> {
    let n = times.count();
    if n < 2 || n > (u32::MAX >> INDEX_FRACTION_BITS) as usize {
        return Vec::new();
    }
    let (t0, scale) = (times.at(0), n as f64 / (times.at(n - 1) - times.at(0)));
    // The bucket after the one that holds t (nondecreasing in t; through i64, as a
    // conversion to u64 takes several instructions on x86_64).
    let after = |t: f64| ((t - t0) * scale).max(0.0) as i64 as usize + 1;
    // Each chunk of buckets takes the knots that write into it, found by galloping
    // from the knot there if the knots were even.
    let fill = |first: usize, out: &mut [u32]| {
        let end = first + out.len();
        let mut i = partition_from(times, first, |x| after(x) < first);
        // The last knot that writes before the chunk: the segment of its first bucket
        // unless a knot writes there.
        let mut seg = i.saturating_sub(1);
        while i < n {
            let b = after(times.at(i));
            if b >= end {
                break;
            }
            out[b - first] = i as u32;
            i += 1;
        }
        // Branch-free (a max compiled to a branch mispredicts on most written buckets):
        // the running maximum by masks, and `min(seg, n - 2)` as `seg - (seg == n - 1)`
        // (knot indices are below n); then where the segment's end is, in 64ths of
        // the bucket.
        let mut edge = first as f64; // bucket b's left edge, in buckets: b
        for o in out.iter_mut() {
            let x = *o as usize;
            seg ^= (seg ^ x) & usize::from(x > seg).wrapping_neg();
            let s = seg - usize::from(seg == n - 1);
            let at = ((times.at(s + 1) - t0) * scale - edge) * INDEX_FRACTIONS;
            let at = at.clamp(0.0, INDEX_FRACTIONS - 1.0) as i32 as u32;
            *o = ((s as u32) << INDEX_FRACTION_BITS) | at;
            edge += 1.0;
        }
    };
    let mut bins = vec![0u32; n];
    batch::for_pieces(&mut bins, 1, fill);
    bins
}

#[cfg(test)]
mod tests {
    use super::*;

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
                let s = Strided { data: &rec, stride: 3, offset: 1 };
                assert_eq!(partition_from(&s, g, |x| x < t), a.partition_point(|&x| x < t));
            }
        }
    }

    /// Knots from `t0` on, `gaps` apart.
    fn knots(t0: f64, gaps: &[f64]) -> Vec<f64> {
        std::iter::once(t0)
            .chain(gaps.iter().scan(t0, |t, g| {
                *t += g;
                Some(*t)
            }))
            .collect()
    }

    /// The segment of each bucket's left edge by `partition_point` (the exact
    /// merge the index stands for).
    fn edge_segments(times: &[f64]) -> Vec<usize> {
        let n = times.len();
        let (t0, span) = (times[0], times[n - 1] - times[0]);
        (0..n)
            .map(|b| {
                let e = t0 + span * (b as f64 / n as f64);
                (times.partition_point(|&x| x <= e).max(1) - 1).min(n - 2)
            })
            .collect()
    }

    proptest::proptest! {
        #[test]
        fn segment_index_is_the_edge_segment_within_one(
            gaps in proptest::collection::vec(1e-3f64..3.0, 1..3 * batch::CHUNK),
            t0 in -1e3f64..1e3,
            clusters in proptest::collection::vec(0usize..3 * batch::CHUNK, 0..4),
        ) {
            // Uneven gaps, with some clusters of 200 near-equal knots.
            let mut gaps = gaps;
            for c in clusters {
                for g in gaps.iter_mut().skip(c).take(200) {
                    *g *= 1e-6;
                }
            }
            let times = knots(t0, &gaps);
            let bins = segment_index(times.as_slice());
            let exact = edge_segments(&times);
            proptest::prop_assert_eq!(bins.len(), times.len());
            let segs: Vec<usize> = bins.iter().map(|&h| (h >> INDEX_FRACTION_BITS) as usize).collect();
            for (b, (&h, &e)) in segs.iter().zip(&exact).enumerate() {
                proptest::prop_assert!(h.abs_diff(e) <= 1, "bucket {}: {} vs {}", b, h, e);
            }
            let off = segs.iter().zip(&exact).filter(|&(&h, &e)| h != e).count();
            proptest::prop_assert!(off <= 2 + times.len() / 100, "{} of {} buckets off", off, times.len());
            // The fraction: where in the bucket the end of its segment is, in 64ths
            // (by exact rationals: within one 64th for rounding).
            let (t0, span, n) = (times[0], times[times.len() - 1] - times[0], times.len() as f64);
            for (b, &h) in bins.iter().enumerate() {
                let end = times[(h >> INDEX_FRACTION_BITS) as usize + 1];
                let want = (((end - t0) / span * n - b as f64) * 64.0).clamp(0.0, 63.0);
                let got = f64::from(h & INDEX_FRACTION_MASK);
                proptest::prop_assert!((got - want).abs() <= 1.0, "bucket {}: fraction {} vs {}", b, got, want);
            }
        }
    }

    proptest::proptest! {
        /// The searches of [`scan`] (with what it plans ahead for unsorted queries)
        /// against `partition_point`, for queries that ascend, then jump about, over
        /// uneven knots with and without the bucket index.
        #[test]
        fn scanned_searches_are_scipys_segments(
            gaps in proptest::collection::vec(1e-3f64..3.0, 2..600),
            ascending in 0usize..300,
            picks in proptest::collection::vec(0.0f64..1.0, 1..300),
            cluster in 0usize..600,
        ) {
            let mut gaps = gaps;
            for g in gaps.iter_mut().skip(cluster).take(50) {
                *g *= 1e-6;
            }
            let times = knots(0.0, &gaps);
            let (t0, t1) = (times[0], times[times.len() - 1]);
            // ascending queries, then arbitrary ones and the knots themselves
            let mut ts: Vec<f64> =
                (0..ascending).map(|k| t0 + (t1 - t0) * k as f64 / ascending as f64).collect();
            ts.extend(picks.iter().map(|p| t0 + (t1 - t0) * p));
            ts.extend(picks.iter().map(|p| times[(p * (times.len() - 1) as f64) as usize]));
            // next to the knots, where the index's 64ths of a bucket meet them
            for p in &picks {
                let x = times[(p * (times.len() - 1) as f64) as usize];
                ts.extend([x.next_up().min(t1), x.next_down().max(t0)]);
            }
            let bins = segment_index(times.as_slice());
            for index in [&bins[..], &[]] {
                let mut cur = Cursor::new(times.as_slice(), index);
                let mut got = Vec::new();
                scan(times.as_slice(), &ts, 0..ts.len(), &mut cur, |_, t, cur| {
                    got.push(cur.left(times.as_slice(), t));
                    Ok(())
                })
                .unwrap();
                for (&t, &i) in ts.iter().zip(&got) {
                    let want = times.partition_point(|&x| x < t).max(1) - 1;
                    proptest::prop_assert_eq!(i, want, "t {}", t);
                }
            }
        }
    }

    #[test]
    fn segment_index_of_even_and_edge_knots() {
        // Knots on the bucket edges (integers), and knots halfway between them.
        for n in [2, 3, 10, 3 * batch::CHUNK + 7] {
            for shift in [0.0, 0.5] {
                let times: Vec<f64> = (0..n)
                    .map(|i| if i == 0 || i == n - 1 { i as f64 } else { i as f64 + shift })
                    .collect();
                let bins = segment_index(times.as_slice());
                let exact = edge_segments(&times);
                let segs: Vec<usize> =
                    bins.iter().map(|&h| (h >> INDEX_FRACTION_BITS) as usize).collect();
                for (b, (&h, &e)) in segs.iter().zip(&exact).enumerate() {
                    assert!(h.abs_diff(e) <= 1, "n {n} shift {shift} bucket {b}: {h} vs {e}");
                }
                assert_eq!((segs[0], segs[n - 1]), (0, (n - 2).min(exact[n - 1])));
                // n = 10, shift 0.5: buckets of 0.9 from 0; bucket 1 ([0.9, 1.8)) is in
                // segment 0, which ends at 1.5, 42.7 64ths in; bucket 0 ends past it.
                if (n, shift) == (10, 0.5) {
                    assert_eq!(
                        (bins[1] >> INDEX_FRACTION_BITS, bins[1] & INDEX_FRACTION_MASK),
                        (0, 42)
                    );
                    assert_eq!(bins[0], 63);
                }
            }
        }
        assert!(segment_index([1.0].as_slice()).is_empty());
    }
}
