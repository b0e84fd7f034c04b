//! The machinery of the batch kernels over flat, contiguous `f64` buffers (`n`
//! quaternions are `4n` numbers, `n` matrices `9n`, ...): the maps, the
//! instruction-set dispatch and the thread split. The kernels themselves live beside
//! their per-element functions (`rotation::compose_batch`, `rigid::sclerp_batch`,
//! ...) and are one call of a map each.
//!
//! No allocation per element; above [`PAR_THRESHOLD`] elements the work is split in
//! chunks of [`CHUNK`] elements over the calling thread and rayon's thread pool
//! ([`for_pieces`]). The maps of two and three operands ([`map2`], [`map3`]) share
//! one broadcasting rule: each operand holds one element or the common count `n`.
//! Every fallible kernel reports the index of the first failing element.
//!
//! The generic maps compile their inner loops for the widest instruction set the CPU
//! has (AVX-512 or AVX2 on x86-64, chosen at run time: [`simd_level`]), and the
//! element functions are branch-free ([`crate::fastmath`] instead of libm's `atan2`
//! and `sin_cos`), so the loops vectorize. Results are bit-identical on every path.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Mutex;

/// Element count from which kernels run in parallel. Measured with
/// `bench/threshold.py` on an idle 2-core machine (one thread against two, best of 3
/// rounds): at 16,384 elements two threads break even on the cheapest kernel
/// (`from_quat`'s normalisation, 1.00x) and gain 1.07-1.5x on `as_matrix`, compose
/// and `as_euler`; from 20,480 on every kernel gains 1.4x or more. Below 16,384
/// waking the pool costs more than it saves for the cheap kernels.
pub const PAR_THRESHOLD: usize = 16_384;
/// Elements per parallel task.
pub const CHUNK: usize = 4_096;

#[inline(always)]
pub(crate) fn arr<const N: usize>(s: &[f64]) -> &[f64; N] {
    // Callers pass slices of exactly N numbers, so this never fails.
    s.try_into().expect("chunk length")
}

/// `s` as `N`-number elements (callers have checked that `N` divides the length).
/// Loops over these, unlike over `chunks_exact`, have a trip count and strides that
/// the vectorizer understands.
#[inline(always)]
fn elems<const N: usize>(s: &[f64]) -> &[[f64; N]] {
    s.as_chunks::<N>().0
}

#[inline(always)]
fn elems_mut<const N: usize>(s: &mut [f64]) -> &mut [[f64; N]] {
    s.as_chunks_mut::<N>().0
}

/// The number of `width`-number elements in a buffer of `len` numbers, or
/// [`Error::Length`] naming `what`.
pub(crate) fn check_len(what: &'static str, len: usize, width: usize) -> Result<usize> {
    if !len.is_multiple_of(width) {
        return Err(Error::Length { what, len, width });
    }
    Ok(len / width)
}

/// [`Error::OutputLength`] unless the output buffer holds `expected` numbers.
pub(crate) fn check_out(out: &[f64], expected: usize) -> Result<()> {
    if out.len() != expected {
        return Err(Error::OutputLength { expected, got: out.len() });
    }
    Ok(())
}

/// The common element count of broadcast operands of `counts` elements: each holds
/// the common count or a single element (numpy broadcasting of one leading
/// dimension); an operand of zero elements makes the count 0 and broadcasts only
/// against single elements. [`Error::Broadcast`] otherwise.
pub(crate) fn broadcast_count(counts: &[usize]) -> Result<usize> {
    let n = if counts.contains(&0) { 0 } else { counts.iter().copied().max().unwrap_or(0) };
    if counts.iter().any(|&k| k != n && k != 1) {
        return Err(Error::Broadcast { counts: counts.to_vec() });
    }
    Ok(n)
}

/// A row-major 3x3 matrix from its 9 numbers.
#[inline(always)]
pub(crate) fn mat3(m: &[f64; 9]) -> crate::Mat3 {
    [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
}

// ------------------------------------------------------ instruction-set dispatch

/// The instruction sets the loops of the maps are compiled for (see [`simd`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    /// The baseline target (SSE2 on x86-64).
    Baseline = 1,
    /// AVX2 and FMA.
    Avx2 = 2,
    /// AVX-512 F, DQ and VL.
    Avx512 = 3,
}

static SIMD: AtomicU8 = AtomicU8::new(0);

/// The instruction sets the batch kernels use: the widest the CPU supports, capped
/// by the environment variable `KINEMATH_SIMD` (`baseline`, `avx2` or `avx512`;
/// for comparisons). Detected on first use, then cached.
pub fn simd_level() -> Simd {
    match SIMD.load(Ordering::Relaxed) {
        1 => Simd::Baseline,
        2 => Simd::Avx2,
        3 => Simd::Avx512,
        _ => {
            let level = detect_simd().min(match std::env::var("KINEMATH_SIMD").as_deref() {
                Ok("baseline") => Simd::Baseline,
                Ok("avx2") => Simd::Avx2,
                _ => Simd::Avx512,
            });
            SIMD.store(level as u8, Ordering::Relaxed);
            level
        }
    }
}

fn detect_simd() -> Simd {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        if has!("avx512f") && has!("avx512dq") && has!("avx512vl") && has!("avx2") && has!("fma") {
            return Simd::Avx512;
        }
        if has!("avx2") && has!("fma") {
            return Simd::Avx2;
        }
    }
    Simd::Baseline
}

/// Runs `f` compiled for the instruction sets of [`simd_level`], but at most `MAX`:
/// AVX-512 (F, DQ, VL), AVX2 and FMA, or the baseline target. Pass an
/// `#[inline(always)]` closure: its body, with everything it inlines, is then
/// compiled into each wrapper, so the loops in it vectorize eight, four or two lanes
/// wide from one source. All give the same bits: no fused multiply-add is ever formed
/// (Rust does not contract `a * b + c`) and vectorizing does not reorder
/// floating-point operations.
///
/// The maps use AVX-512 only for the compute-bound kernels ([`map_checked`],
/// [`map2_checked`], [`quat_to_euler`]): for the memory-bound ones it gains little,
/// and for some shapes (9 outputs, permuted copies, rows of 8) the compiler turns the
/// 8-lane loops into slow scatters and gathers (as_matrix took twice as long).
#[inline(always)]
fn simd<const MAX: u8, R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        // `MAX` is a constant, so a wrapper above it is not even compiled.
        let level = simd_level() as u8;
        if MAX >= Simd::Avx512 as u8 && level >= Simd::Avx512 as u8 {
            // SAFETY: simd_level() only reports instruction sets the CPU supports.
            return unsafe { with_avx512(f) };
        }
        if MAX >= Simd::Avx2 as u8 && level >= Simd::Avx2 as u8 {
            // SAFETY: as above.
            return unsafe { with_avx2_fma(f) };
        }
    }
    f()
}

/// The `MAX` of [`simd`] for the memory-bound loops.
pub(crate) const UP_TO_AVX2: u8 = Simd::Avx2 as u8;
/// The `MAX` of [`simd`] for the compute-bound loops.
pub(crate) const UP_TO_AVX512: u8 = Simd::Avx512 as u8;

/// `f()` compiled with AVX2 and FMA enabled. Safety: the CPU must support both.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn with_avx2_fma<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// `f()` compiled with AVX-512 F, DQ and VL (and AVX2, FMA) enabled. Safety: the CPU
/// must support them.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn with_avx512<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// Splits `n` elements of `I` input and `O` output numbers over the thread pool
/// (serially below [`PAR_THRESHOLD`]) and sums what `run` returns for the pieces.
fn split<const I: usize, const O: usize>(
    input: &[f64],
    out: &mut [f64],
    run: impl Fn(&[f64], &mut [f64]) -> usize + Sync,
) -> Result<usize> {
    let n = check_len("input", input.len(), I)?;
    check_out(out, n * O)?;
    Ok(for_pieces(out, O, |start, o| {
        let m = o.len() / O;
        run(&input[start * I..(start + m) * I], o)
    })
    .into_iter()
    .sum())
}

/// The thread split: `run(first, piece)` over `out` cut into pieces of [`CHUNK`]
/// elements of `width` items (`first` is the index of the piece's first element),
/// as one piece on the calling thread below [`PAR_THRESHOLD`] elements and in
/// parallel ([`in_parallel`]) above; the results in piece order.
pub(crate) fn for_pieces<T: Send, R: Send>(
    out: &mut [T],
    width: usize,
    run: impl Fn(usize, &mut [T]) -> R + Sync,
) -> Vec<R> {
    if out.len() < width * PAR_THRESHOLD {
        return vec![run(0, out)];
    }
    in_parallel(out.chunks_mut(width * CHUNK).enumerate(), |(c, o)| run(c * CHUNK, o))
}

/// [`for_pieces`] without an output: `run(start, end)` over `0..n` cut into ranges
/// of [`CHUNK`] indices (one range below [`PAR_THRESHOLD`]); the results in order.
pub(crate) fn for_ranges<R: Send>(n: usize, run: impl Fn(usize, usize) -> R + Sync) -> Vec<R> {
    if n < PAR_THRESHOLD {
        return vec![run(0, n)];
    }
    in_parallel((0..n).step_by(CHUNK), |a| run(a, (a + CHUNK).min(n)))
}

/// Joint-frames per block of [`for_frame_blocks`]: the data a pose kernel gathers for
/// a block stay in the cache.
const JOINT_FRAMES_PER_BLOCK: usize = 4096;

/// The block split of the pose kernels that gather a block of frames into contiguous
/// buffers (`motion`'s interpolation, the BVH channel codecs): `cut(bf)` cuts the
/// outputs into blocks of `bf` frames (about [`JOINT_FRAMES_PER_BLOCK`] joint-frames
/// of `joints` joints, at least one frame), and `run(first_frame, block)` runs on each,
/// on the calling thread below [`PAR_THRESHOLD`] joint-frames in all (`joint_frames`)
/// and in parallel ([`in_parallel`]) above.
pub(crate) fn for_frame_blocks<I, B>(
    joints: usize,
    joint_frames: usize,
    cut: impl FnOnce(usize) -> I,
    run: impl Fn(usize, B) + Sync,
) where
    I: Iterator<Item = B> + Send,
    B: Send,
{
    let bf = (JOINT_FRAMES_PER_BLOCK / joints.max(1)).max(1);
    let blocks = cut(bf).enumerate();
    let run = |(b, block): (usize, B)| run(b * bf, block);
    if joint_frames < PAR_THRESHOLD {
        blocks.for_each(run);
    } else {
        in_parallel(blocks, run);
    }
}

/// Frame `k` of a pose kernel, written by `frame(k, a, b)` into the `k`-th frames of
/// two outputs of `joints` joints (`a`: 4, `b`: 3 numbers per joint, e.g. rotations
/// and translations), over the blocks of frames of [`for_frame_blocks`]. Frames are
/// independent; joints within one are not.
pub(crate) fn per_frame<F>(joints: usize, a: &mut [f64], b: &mut [f64], frame: F)
where
    F: Fn(usize, &mut [f64], &mut [f64]) + Sync,
{
    if joints == 0 {
        return;
    }
    for_frame_blocks(
        joints,
        a.len() / 4,
        |bf| a.chunks_mut(4 * joints * bf).zip(b.chunks_mut(3 * joints * bf)),
        |first, (a, b): (&mut [f64], &mut [f64])| {
            let frames = a.chunks_exact_mut(4 * joints).zip(b.chunks_exact_mut(3 * joints));
            for (n, (a, b)) in frames.enumerate() {
                frame(first + n, a, b);
            }
        },
    );
}

/// `run` on every item of `pieces`, in parallel; the results in item order. The
/// calling thread takes items too, alongside the pool's threads: a rayon parallel
/// iterator would park it (it is usually not a pool thread) and leave its CPU idle,
/// while the scheduler may have woken the pool's threads on one CPU together (seen
/// after a few milliseconds of single-threaded work: the kernels then ran at the speed
/// of one core). Kernels whose elements are expensive (an IK solve per frame) call
/// it with their own piece size; the others go through [`for_pieces`]. A single
/// piece runs on the calling thread without waking the pool (a mean of one group, a
/// short file: starting the pool costs microseconds).
pub(crate) fn in_parallel<P: Send, R: Send>(
    pieces: impl Iterator<Item = P> + Send,
    run: impl Fn(P) -> R + Sync,
) -> Vec<R> {
    let mut pieces = pieces.peekable();
    let Some(first) = pieces.next() else {
        return Vec::new();
    };
    if pieces.peek().is_none() {
        return vec![run(first)];
    }
    let pieces = Mutex::new(std::iter::once(first).chain(pieces).enumerate());
    let results = Mutex::new(Vec::new());
    let work = || {
        let mut mine = Vec::new();
        loop {
            let next = pieces.lock().unwrap_or_else(|e| e.into_inner()).next();
            match next {
                Some((i, p)) => mine.push((i, run(p))),
                None => break,
            }
        }
        results.lock().unwrap_or_else(|e| e.into_inner()).append(&mut mine);
    };
    rayon::in_place_scope(|s| {
        for _ in 1..rayon::current_num_threads() {
            s.spawn(|_| work());
        }
        work();
    });
    let mut results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    results.sort_unstable_by_key(|&(i, _)| i);
    results.into_iter().map(|(_, r)| r).collect()
}

/// `out[i] = f(input[i])` for every element.
///
/// For the loop to vectorize, `f` should be a branch-free `#[inline(always)]`
/// closure that captures values only (`move`): a load through a captured reference
/// might alias `out` as far as the compiler knows, which stops vectorization. The same
/// holds for the other maps.
pub fn map<const I: usize, const O: usize, F>(input: &[f64], out: &mut [f64], f: F) -> Result<()>
where
    F: Fn(&[f64; I]) -> [f64; O] + Sync,
{
    map_count::<I, O, _>(
        input,
        out,
        #[inline(always)]
        move |x| (f(x), false),
    )
    .map(|_| ())
}

/// A call of a map of this module with the element function `f` (a path) wrapped in
/// an `#[inline(always)]` closure, `|x| f(x)` for one operand ([`map`],
/// [`map_scalar`]) or `|x, y| f(x, y)` for two ([`map2`]): the closure, unlike `f`
/// passed by name, gets `f` inlined into the vectorised loop (passing
/// `quaternion::rotate` by name measured 2x slower at N = 1,000,000).
///
/// `inline_map!(map2::<4, 3, 3>(q, v, out, f))` is
/// `map2::<4, 3, 3, _>(q, v, out, #[inline(always)] |x, y| f(x, y))`.
macro_rules! inline_map {
    ($map:ident::<$($n:literal),+>($input:expr, $out:expr, $f:path)) => {
        $crate::batch::$map::<$($n,)+ _>($input, $out, #[inline(always)] |x| $f(x))
    };
    ($map:ident::<$($n:literal),+>($p:expr, $q:expr, $out:expr, $f:path)) => {
        $crate::batch::$map::<$($n,)+ _>($p, $q, $out, #[inline(always)] |x, y| $f(x, y))
    };
}
pub(crate) use inline_map;

#[inline(always)]
fn has_nan<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().fold(false, |acc, x| acc | x.is_nan())
}

/// Like [`map`] for an element function with a branch-free `fast` form that is exact
/// except on rare inputs, where it returns NaN (the [`crate::fastmath::Fast`]
/// flavour, e.g. beyond [`crate::fastmath::SIN_COS_MAX`]): the elements with NaN in
/// their output are recomputed with `exact` (the [`crate::fastmath::Full`] flavour),
/// which must give the same result as `fast` wherever that one has no NaN. (A NaN
/// input is recomputed too, to the same NaN.) Meant for compute-bound element
/// functions: the loop is compiled up to AVX-512 (see [`simd`]).
pub fn map_checked<const I: usize, const O: usize, F, G>(
    input: &[f64],
    out: &mut [f64],
    fast: F,
    exact: G,
) -> Result<()>
where
    F: Fn(&[f64; I]) -> [f64; O] + Sync,
    G: Fn(&[f64; I]) -> [f64; O] + Sync,
{
    split::<I, O>(input, out, |inp, o| {
        let bad = simd::<UP_TO_AVX512, _>(
            #[inline(always)]
            || {
                let mut bad = 0;
                for (a, b) in elems::<I>(inp).iter().zip(elems_mut::<O>(o)) {
                    *b = fast(a);
                    bad += has_nan(b) as usize;
                }
                bad
            },
        );
        if bad > 0 {
            for (a, b) in elems::<I>(inp).iter().zip(elems_mut::<O>(o)) {
                if has_nan(b) {
                    *b = exact(a);
                }
            }
        }
        0
    })
    .map(|_| ())
}

/// [`map_checked`] over two operands of `n` elements each (no broadcasting):
/// `out[i] = fast(a[i], b[i])`, redone with `exact` where that has NaN. For
/// operands that would be one row of more than 4 numbers, which the 8-lane loop
/// would load by gathers (the slerp query stage: `[q, v]` as rows of 4 and 3 took
/// 20% less time than as rows of 8 on AVX2). Its loop is written out as
/// [`map_checked`]'s is: one generic loop for both kept some of `map_checked`'s
/// kernels from vectorising (`from_rotvec`, `as_rotvec`: 5x slower).
pub fn map2_checked<const A: usize, const B: usize, const O: usize, F, G>(
    a: &[f64],
    b: &[f64],
    out: &mut [f64],
    fast: F,
    exact: G,
) -> Result<()>
where
    F: Fn(&[f64; A], &[f64; B]) -> [f64; O] + Sync,
    G: Fn(&[f64; A], &[f64; B]) -> [f64; O] + Sync,
{
    let (n, nb) =
        (check_len("first operand", a.len(), A)?, check_len("second operand", b.len(), B)?);
    if nb != n {
        return Err(Error::Broadcast { counts: vec![n, nb] });
    }
    check_out(out, n * O)?;
    for_pieces(out, O, |start, o| {
        let m = o.len() / O;
        let (a, b) = (
            elems::<A>(&a[start * A..(start + m) * A]),
            elems::<B>(&b[start * B..(start + m) * B]),
        );
        let bad = simd::<UP_TO_AVX512, _>(
            #[inline(always)]
            || {
                let mut bad = 0;
                for ((x, y), r) in a.iter().zip(b).zip(elems_mut::<O>(o)) {
                    *r = fast(x, y);
                    bad += has_nan(r) as usize;
                }
                bad
            },
        );
        if bad > 0 {
            for ((x, y), r) in a.iter().zip(b).zip(elems_mut::<O>(o)) {
                if has_nan(r) {
                    *r = exact(x, y);
                }
            }
        }
    });
    Ok(())
}

/// Permission for [`write_rows`] to use non-temporal stores, held over a piece of
/// work. Dropping it fences them (`sfence`), which orders them before every later
/// store, such as the one that tells another thread that the piece is done. One
/// fence per piece rather than per call: a fence waits for the stores before it to
/// reach memory.
pub(crate) struct StreamingStores(());

impl StreamingStores {
    pub(crate) fn new() -> Self {
        StreamingStores(())
    }
}

impl Drop for StreamingStores {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `sfence` only orders stores; SSE2 is part of the x86_64 baseline.
        unsafe {
            core::arch::x86_64::_mm_sfence()
        };
    }
}

/// Fills `out` with `rows`, `W` numbers each (as many as both have). With
/// `streaming` (on x86_64, `W` even and `out` 16-byte aligned) by non-temporal
/// stores, which write whole lines to memory without first reading them into the
/// cache, nor keeping them there: for a large output that is not read again soon.
/// Results are the same either way, once `streaming` is dropped.
pub(crate) fn write_rows<const W: usize>(
    out: &mut [f64],
    streaming: Option<&StreamingStores>,
    rows: impl Iterator<Item = [f64; W]>,
) {
    let aligned = (out.as_ptr() as usize).is_multiple_of(16);
    let slots = out.chunks_exact_mut(W);
    #[cfg(target_arch = "x86_64")]
    if streaming.is_some() && W.is_multiple_of(2) && aligned {
        use core::arch::x86_64::{_mm_loadu_pd, _mm_stream_pd};
        for (o, x) in slots.zip(rows) {
            for j in (0..W).step_by(2) {
                // SAFETY: numbers `j` and `j + 1 < W` of the row `o` of `out` and of
                // `x`; `o`'s are 16-byte aligned, as `_mm_stream_pd` requires (`out`'s
                // start is, and `W` and `j` are even); `x`'s are loaded unaligned.
                // SSE2 is part of the x86_64 baseline.
                unsafe { _mm_stream_pd(o.as_mut_ptr().add(j), _mm_loadu_pd(x.as_ptr().add(j))) };
            }
        }
        return;
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (streaming, aligned);
    for (o, x) in slots.zip(rows) {
        o.copy_from_slice(&x);
    }
}

/// Like [`map`] for a fallible `f`; returns the error of the lowest failing index.
pub fn try_map<const I: usize, const O: usize, F>(
    input: &[f64],
    out: &mut [f64],
    f: F,
) -> Result<()>
where
    F: Fn(&[f64; I]) -> Result<[f64; O]> + Sync,
{
    let n = check_len("input", input.len(), I)?;
    check_out(out, n * O)?;
    for_pieces(out, O, |base, o| -> Result<()> {
        let inp = &input[base * I..(base + o.len() / O) * I];
        simd::<UP_TO_AVX2, _>(
            #[inline(always)]
            || {
                for (k, (a, b)) in elems::<I>(inp).iter().zip(elems_mut::<O>(o)).enumerate() {
                    match f(a) {
                        Ok(v) => *b = v,
                        Err(e) => return Err(e.at(base + k)),
                    }
                }
                Ok(())
            },
        )
    })
    .into_iter()
    .collect()
}

/// The broadcasting core of [`map2`] and [`map3`]: checks the operands (`(buffer,
/// width)`, named first, second, third operand in errors) against the rule of
/// [`broadcast_count`] and the output against `O` numbers per element, then runs
/// `run(operands, piece)` over pieces of the output ([`for_pieces`]). Each operand
/// slice given to `run` is either the operand's single element (its whole buffer)
/// or the elements of the piece; a slice of exactly one element may be either,
/// which gives the same result.
fn broadcast<const K: usize, const O: usize>(
    operands: [(&[f64], usize); K],
    out: &mut [f64],
    run: impl Fn([&[f64]; K], &mut [f64]) + Sync,
) -> Result<()> {
    const NAMES: [&str; 3] = ["first operand", "second operand", "third operand"];
    let mut counts = [0; K];
    for (k, &(x, w)) in operands.iter().enumerate() {
        counts[k] = check_len(NAMES[k], x.len(), w)?;
    }
    let n = broadcast_count(&counts)?;
    check_out(out, n * O)?;
    for_pieces(out, O, |start, o| {
        let m = o.len() / O;
        let slices = std::array::from_fn(|k| {
            let (x, w) = operands[k];
            if counts[k] == 1 {
                x
            } else {
                &x[start * w..(start + m) * w]
            }
        });
        run(slices, o)
    });
    Ok(())
}

/// `out[i] = f(a[i or 0], b[i or 0])`: each operand holds one element or `n`
/// ([`broadcast_count`]). The loop is compiled up to AVX2 (see [`simd`]).
pub fn map2<const A: usize, const B: usize, const O: usize, F>(
    a: &[f64],
    b: &[f64],
    out: &mut [f64],
    f: F,
) -> Result<()>
where
    F: Fn(&[f64; A], &[f64; B]) -> [f64; O] + Sync,
{
    broadcast::<2, O>([(a, A), (b, B)], out, |[a, b], o| {
        // Three loops so that each inner loop is a plain zip without index arithmetic.
        simd::<UP_TO_AVX2, _>(
            #[inline(always)]
            || {
                let o = elems_mut::<O>(o);
                if a.len() == A && o.len() != 1 {
                    let x = arr::<A>(a);
                    for (r, y) in o.iter_mut().zip(elems::<B>(b)) {
                        *r = f(x, y);
                    }
                } else if b.len() == B && o.len() != 1 {
                    let y = arr::<B>(b);
                    for (r, x) in o.iter_mut().zip(elems::<A>(a)) {
                        *r = f(x, y);
                    }
                } else {
                    for ((r, x), y) in o.iter_mut().zip(elems::<A>(a)).zip(elems::<B>(b)) {
                        *r = f(x, y);
                    }
                }
            },
        )
    })
}

/// `out[i] = f(a[i or 0], b[i or 0], c[i or 0])`: each operand holds one element or
/// `n`, as in [`map2`] ([`broadcast_count`]); same thread split, loop compiled up to
/// AVX2.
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
    broadcast::<3, O>([(a, A), (b, B), (c, C)], out, |[a, b, c], o| {
        simd::<UP_TO_AVX2, _>(
            #[inline(always)]
            || {
                let (xs, ys, zs) = (elems::<A>(a), elems::<B>(b), elems::<C>(c));
                let o = elems_mut::<O>(o);
                if xs.len() == o.len() && ys.len() == o.len() && zs.len() == o.len() {
                    // a plain zip, which vectorises like map2's loops
                    for (((r, x), y), z) in o.iter_mut().zip(xs).zip(ys).zip(zs) {
                        *r = f(x, y, z);
                    }
                    return;
                }
                // Stride 0 for a single element, 1 for one element per output.
                let (sa, sb, sc) =
                    ((xs.len() != 1) as usize, (ys.len() != 1) as usize, (zs.len() != 1) as usize);
                for (k, r) in o.iter_mut().enumerate() {
                    *r = f(&xs[k * sa], &ys[k * sb], &zs[k * sc]);
                }
            },
        )
    })
}

/// `out[i] = f(input[i])` for a scalar-valued `f`.
pub fn map_scalar<const I: usize, F>(input: &[f64], out: &mut [f64], f: F) -> Result<()>
where
    F: Fn(&[f64; I]) -> f64 + Sync,
{
    map::<I, 1, _>(
        input,
        out,
        #[inline(always)]
        move |x| [f(x)],
    )
}

/// Like [`map`] for an `f` that also flags elements; returns how many were flagged.
pub fn map_count<const I: usize, const O: usize, F>(
    input: &[f64],
    out: &mut [f64],
    f: F,
) -> Result<usize>
where
    F: Fn(&[f64; I]) -> ([f64; O], bool) + Sync,
{
    map_count_up_to::<UP_TO_AVX2, I, O, F>(input, out, f)
}

/// [`map_count`] with its loop compiled for at most `MAX` (see [`simd`]).
pub(crate) fn map_count_up_to<const MAX: u8, const I: usize, const O: usize, F>(
    input: &[f64],
    out: &mut [f64],
    f: F,
) -> Result<usize>
where
    F: Fn(&[f64; I]) -> ([f64; O], bool) + Sync,
{
    split::<I, O>(input, out, |inp, o| {
        simd::<MAX, _>(
            #[inline(always)]
            || {
                let mut count = 0;
                for (a, b) in elems::<I>(inp).iter().zip(elems_mut::<O>(o)) {
                    let (v, flag) = f(a);
                    *b = v;
                    count += flag as usize;
                }
                count
            },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::euler::{self, EulerSeq};
    use crate::support::same_bits;
    use crate::{quaternion, rotation, rotvec};

    #[test]
    fn parallel_and_serial_agree() {
        let n = PAR_THRESHOLD * 3 + 17;
        let q: Vec<f64> =
            (0..4 * n).map(|i| ((i * 7919) % 1000) as f64 / 500.0 - 1.0 + 1e-3).collect();
        let mut a = vec![0.0; 4 * n];
        crate::rotation::from_quat_batch(&q, &mut a, false).unwrap();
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
        match crate::rotation::from_quat_batch(&q, &mut out, false) {
            Err(Error::ZeroNormQuaternion { index }) => assert_eq!(index, n - 5),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn broadcasting_mismatch_is_error() {
        let mut out = vec![0.0; 8];
        assert!(crate::rotation::compose_batch(&[0.0; 8], &[0.0; 12], &mut out).is_err());
    }

    /// The three-operand map broadcasts a single element of any operand, splits over
    /// threads like the others, and gives exactly the per-element results.
    #[test]
    fn map3_broadcasts_and_splits() {
        let n = PAR_THRESHOLD * 2 + 5;
        let a = inputs(n, 3, 2.0);
        let b = inputs(n, 3, 5.0);
        let t: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let f = |x: &[f64; 3], y: &[f64; 3], s: &[f64; 1]| -> [f64; 3] {
            std::array::from_fn(|k| x[k] * s[0] - y[k])
        };
        let mut out = vec![0.0; 3 * n];
        map3::<3, 3, 1, 3, _>(&a, &b[..3], &t, &mut out, f).unwrap();
        for i in (0..n).step_by(101) {
            let want = f(arr(&a[3 * i..3 * i + 3]), arr(&b[..3]), &[t[i]]);
            assert!(same_bits(&out[3 * i..3 * i + 3], &want), "{i}");
        }
        map3::<3, 3, 1, 3, _>(&a[..3], &b, &t[..1], &mut out, f).unwrap();
        let want = f(arr(&a[..3]), arr(&b[3 * (n - 1)..]), &[t[0]]);
        assert!(same_bits(&out[3 * (n - 1)..], &want));
        // the counts name all three operands; an empty operand broadcasts only against one
        match map3::<3, 3, 1, 3, _>(&a, &b[..6], &t, &mut out, f) {
            Err(e @ Error::Broadcast { .. }) => assert_eq!(
                e.to_string(),
                format!("cannot broadcast {n}, 2 and {n} elements together")
            ),
            other => panic!("{other:?}"),
        }
        let mut none: Vec<f64> = Vec::new();
        map3::<3, 3, 1, 3, _>(&[], &b[..3], &t[..1], &mut none, f).unwrap();
        assert!(map3::<3, 3, 1, 3, _>(&[], &b[..6], &t[..1], &mut none, f).is_err());
        assert!(matches!(
            map3::<3, 3, 1, 3, _>(&a[..3], &b[..3], &t[..1], &mut out, f),
            Err(Error::OutputLength { expected: 3, .. })
        ));
    }

    /// Inputs with the special values the kernels must handle alike on every path.
    fn inputs(n: usize, width: usize, scale: f64) -> Vec<f64> {
        let mut x: u64 = 0x243f6a8885a308d3;
        let mut v: Vec<f64> = (0..n * width)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                ((x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * scale
            })
            .collect();
        let specials = [0.0, -0.0, f64::NAN, 1e-300, -1e-170, 1e5, -3e4, f64::INFINITY, 1.0, -1.0];
        for (i, &sv) in specials.iter().enumerate() {
            for k in 0..width {
                v[(37 * i + 5) * width + k] = if k == 0 { sv } else { 0.0 };
                v[(37 * i + 11) * width + k] = sv;
            }
        }
        v
    }

    /// Every instruction-set path gives the same bits, including the fallback of
    /// `map_checked` (huge angles, NaN) and the remainder loops (odd lengths).
    #[test]
    fn simd_levels_agree_bitwise() {
        let n = 4_093;
        let q = inputs(n, 4, 1.0);
        let r = inputs(n, 3, 4.0);
        let seqs = ["XYZ", "zyx", "ZYZ", "xyx", "YXZ", "xzy", "zxz", "Y", "xy", "ZX"];
        let run = || {
            let mut res: Vec<Vec<f64>> = Vec::new();
            let mut out = vec![0.0; 4 * n];
            crate::rotation::magnitude_batch(&q, &mut out[..n]).unwrap();
            res.push(out[..n].to_vec());
            crate::rotation::to_rotvec_batch(&q, &mut out[..3 * n], 1.0).unwrap();
            res.push(out[..3 * n].to_vec());
            crate::rotation::from_rotvec_batch(&r, &mut out, 1.0).unwrap();
            res.push(out.clone());
            // Slerp's table build and query stage (map2_checked), random queries
            let times: Vec<f64> = (0..n).map(|i| 0.75 * i as f64).collect();
            let table = crate::interpolation::SlerpTable::new(&times, &q).unwrap();
            let ts: Vec<f64> =
                (0..n).map(|k| (times[(k * 7919) % n] - 0.3 * (k % 2) as f64).max(0.0)).collect();
            table.eval(&ts, &mut out).unwrap();
            res.push(out.clone());
            for s in seqs {
                let seq = EulerSeq::parse(s).unwrap();
                if seq.len == 3 {
                    let locked =
                        crate::rotation::to_euler_batch(&seq, &q, &mut out[..3 * n], 1.0).unwrap();
                    res.push(out[..3 * n].to_vec());
                    res.push(vec![locked as f64]);
                }
                crate::rotation::from_euler_batch(&seq, &inputs(n, seq.len, 4.0), &mut out, 2.0)
                    .unwrap();
                res.push(out.clone());
            }
            res
        };
        let best = detect_simd();
        let mut results = Vec::new();
        for level in [Simd::Baseline, Simd::Avx2, Simd::Avx512].into_iter().filter(|&l| l <= best) {
            SIMD.store(level as u8, Ordering::Relaxed);
            results.push((level, run()));
        }
        SIMD.store(0, Ordering::Relaxed);
        let (_, base) = &results[0];
        for (level, res) in &results[1..] {
            for (k, (a, b)) in base.iter().zip(res).enumerate() {
                assert!(same_bits(a, b), "{level:?} differs from the baseline in result {k}");
            }
        }
    }

    #[test]
    fn write_rows_streaming_or_not_writes_the_rows() {
        #[repr(align(64))]
        struct Lines([f64; 8 * 5 + 8]);
        let row = |k: usize| std::array::from_fn(|j| (8 * k + j) as f64 - 0.5);
        let want: Vec<f64> = (0..5).flat_map(row).collect();
        let mut buf = Lines([f64::NAN; 48]);
        // aligned (streaming stores), then misaligned by one number (plain stores)
        for (first, streaming) in [(0, true), (1, true), (0, false)] {
            buf.0.fill(f64::NAN);
            let fence = streaming.then(StreamingStores::new);
            write_rows::<8>(&mut buf.0[first..first + 40], fence.as_ref(), (0..5).map(row));
            drop(fence);
            assert_eq!(&buf.0[first..first + 40], want.as_slice(), "{first} {streaming}");
            assert!(buf.0[..first].iter().chain(&buf.0[first + 40..]).all(|x| x.is_nan()));
        }
    }

    #[test]
    fn map2_checked_redoes_nan_and_checks_counts() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let b = [10.0, f64::NAN, 30.0];
        let fast = |x: &[f64; 2], y: &[f64; 1]| [if y[0] > 20.0 { f64::NAN } else { x[0] + y[0] }];
        let exact = |x: &[f64; 2], y: &[f64; 1]| [100.0 * x[1] + y[0]];
        let mut out = [0.0; 3];
        map2_checked::<2, 1, 1, _, _>(&a, &b, &mut out, fast, exact).unwrap();
        // fast where it has no NaN; a NaN input stays NaN; a NaN of fast redone
        assert_eq!(out[0], 11.0);
        assert!(out[1].is_nan());
        assert_eq!(out[2], 630.0);
        let r = map2_checked::<2, 1, 1, _, _>(&a, &b[..2], &mut out[..2], fast, exact);
        assert!(matches!(r, Err(Error::Broadcast { .. })), "{r:?}");
        let r = map2_checked::<2, 1, 1, _, _>(&a, &b, &mut out[..2], fast, exact);
        assert!(matches!(r, Err(Error::OutputLength { expected: 3, got: 2 })), "{r:?}");
    }

    /// The vectorized kernels give exactly the per-element functions' results.
    #[test]
    fn kernels_match_element_functions() {
        let n = PAR_THRESHOLD + 1_001;
        let q = inputs(n, 4, 1.0);
        let r = inputs(n, 3, 30.0);
        let mut out = vec![0.0; 4 * n];
        crate::rotation::from_rotvec_batch(&r, &mut out, 0.5).unwrap();
        for (i, (a, b)) in r.chunks_exact(3).zip(out.chunks_exact(4)).enumerate() {
            assert!(
                same_bits(b, &rotvec::to_quat(&[a[0] * 0.5, a[1] * 0.5, a[2] * 0.5])),
                "rotvec {i}: {a:?}"
            );
        }
        crate::rotation::magnitude_batch(&q, &mut out[..n]).unwrap();
        for (i, a) in q.chunks_exact(4).enumerate() {
            assert!(
                same_bits(&out[i..i + 1], &[rotation::magnitude(arr::<4>(a))]),
                "magnitude {i}"
            );
        }
        crate::rotation::to_rotvec_batch(&q, &mut out[..3 * n], 1.0).unwrap();
        for (i, (a, b)) in q.chunks_exact(4).zip(out.chunks_exact(3)).enumerate() {
            assert!(same_bits(b, &rotvec::from_quat(arr::<4>(a))), "rotvec {i}");
        }
        for s in ["XYZ", "zxz", "yxz", "YZY"] {
            let seq = EulerSeq::parse(s).unwrap();
            crate::rotation::to_euler_batch(&seq, &q, &mut out[..3 * n], 1.0).unwrap();
            for (i, (a, b)) in q.chunks_exact(4).zip(out.chunks_exact(3)).enumerate() {
                assert!(same_bits(b, &euler::from_quat(&seq, arr::<4>(a)).0), "{s} {i}");
            }
            crate::rotation::from_euler_batch(&seq, &r, &mut out, 1.0).unwrap();
            for (i, (a, b)) in r.chunks_exact(3).zip(out.chunks_exact(4)).enumerate() {
                assert!(same_bits(b, &euler::to_quat(&seq, a)), "{s} {i}: {a:?}");
            }
        }
    }
}
