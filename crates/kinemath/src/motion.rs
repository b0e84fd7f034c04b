//! Clip-level operations on poses: the math behind the editing methods of a motion
//! clip (swing-twist split, blending and resampling of poses, mirroring, scaling,
//! retargeting to another rest pose).
//!
//! A pose buffer is frame-major like those of [`crate::skeleton`]: local or global
//! rotations `F * J * 4` (`[x, y, z, w]`), translations or positions `F * J * 3`.
//! Every function writes fresh output buffers and never changes its inputs.

use crate::batch::{self, CHUNK, PAR_THRESHOLD};
use crate::error::{Error, Result};
use crate::skeleton::{self, check_output, check_parents, check_shape};
use crate::{interpolation, quaternion, rotation, vector, Quat, Vec3};

/// The element `i` of a flat buffer of `N`-vectors.
#[inline(always)]
fn get<const N: usize>(buf: &[f64], i: usize) -> [f64; N] {
    std::array::from_fn(|c| buf[N * i + c])
}

/// The swing-twist decomposition `q = twist * swing` about the unit `axis`: `twist`
/// is a rotation about `axis`, and `swing` a rotation about an axis perpendicular to
/// it (it moves `axis` along the great circle towards its image, without turning
/// about it).
///
/// `twist` is the projection `(axis (axis . v), w)` of `q = (v, w)` normalised
/// (scale-invariantly, so tiny projections keep full relative precision), and
/// `swing = twist* q` (renormalised). Cases:
/// - `q` and `-q` give `-twist` and the same `swing`, bit for bit.
/// - the identity gives two identities.
/// - a rotation by pi about an axis perpendicular to `axis` (projection exactly zero)
///   has no determined twist: `twist` is the identity and `swing = q` exactly. Close
///   to it the twist angle is ill-conditioned (inherently), but `twist * swing`
///   reproduces `q` to rounding.
///
/// NaN in `q` or `axis` propagates to both results. `axis` must be a unit vector
/// (see [`swing_twist_batch`], which normalises it).
#[inline]
#[must_use]
pub fn swing_twist(q: &Quat, axis: &Vec3) -> (Quat, Quat) {
    let p = q[0] * axis[0] + q[1] * axis[1] + q[2] * axis[2];
    let proj = [p * axis[0], p * axis[1], p * axis[2], q[3]];
    if proj == [0.0; 4] {
        return (quaternion::IDENTITY, *q);
    }
    let (twist, _) = quaternion::normalize_flagged(&proj);
    let swing = quaternion::mul_normalized(&quaternion::conj(&twist), q);
    (twist, swing)
}

/// [`swing_twist`] of every quaternion of `quats` (`N * 4`) about `axis`, written to
/// `twist` and `swing` (`N * 4` each), in parallel for large inputs. `axis` is
/// normalised first (scale-invariantly); a zero axis is [`Error::ZeroNorm`], a NaN
/// axis gives NaN results.
pub fn swing_twist_batch(
    quats: &[f64],
    axis: &Vec3,
    twist: &mut [f64],
    swing: &mut [f64],
) -> Result<()> {
    if !quats.len().is_multiple_of(4) {
        return Err(Error::Length { what: "quats", len: quats.len(), width: 4 });
    }
    for out in [&*twist, &*swing] {
        if out.len() != quats.len() {
            return Err(Error::OutputLength { expected: quats.len(), got: out.len() });
        }
    }
    let a = vector::normalize(axis).map_err(|_| Error::ZeroNorm { what: "axis", index: 0 })?;
    let run = |q: &[f64], t: &mut [f64], s: &mut [f64]| {
        for ((q, t), s) in q.chunks_exact(4).zip(t.chunks_exact_mut(4)).zip(s.chunks_exact_mut(4)) {
            let (tw, sw) = swing_twist(&[q[0], q[1], q[2], q[3]], &a);
            t.copy_from_slice(&tw);
            s.copy_from_slice(&sw);
        }
    };
    if quats.len() / 4 < PAR_THRESHOLD {
        run(quats, twist, swing);
    } else {
        let pieces = quats
            .chunks(4 * CHUNK)
            .zip(twist.chunks_mut(4 * CHUNK))
            .zip(swing.chunks_mut(4 * CHUNK));
        batch::in_parallel(pieces, |((q, t), s)| run(q, t, s));
    }
    Ok(())
}

/// One joint of the blend of two poses at weight `w`: the shortest-path slerp of the
/// rotations ([`interpolation::slerp`]) and the lerp of the translations
/// ([`interpolation::lerp`]). `w = 0` gives the first pose exactly, `w = 1` the second
/// (the rotation possibly negated). The pose kernels ([`blend`], [`resample`]) compute
/// this with the batch kernels [`interpolation::slerp_batch`] and
/// [`interpolation::lerp_batch`].
#[inline]
#[must_use]
pub fn interpolate_joint(q0: &Quat, t0: &Vec3, q1: &Quat, t1: &Vec3, w: f64) -> (Quat, Vec3) {
    (interpolation::slerp(q0, q1, w, true), interpolation::lerp(t0, t1, w))
}

/// Output frame `k` (of `q_out`: `F * J * 4`, `t_out`: `F * J * 3`) interpolates frame
/// `i` of pose `a` and frame `j` of pose `b` at weight `w`, for `(i, j, w) = at(k)`,
/// every joint as [`interpolate_joint`]. The frames of a block are gathered into
/// contiguous buffers (unless they are consecutive frames of both poses already, as
/// in a blend) and run through [`interpolation::slerp_batch`] and
/// [`interpolation::lerp_batch`]; blocks ([`batch::for_frame_blocks`]) run in
/// parallel for large outputs.
fn interpolate_frames<F>(
    a: (&[f64], &[f64]),
    b: (&[f64], &[f64]),
    joints: usize,
    q_out: &mut [f64],
    t_out: &mut [f64],
    at: F,
) where
    F: Fn(usize) -> (usize, usize, f64) + Sync,
{
    if joints == 0 {
        return;
    }
    batch::for_frame_blocks(
        joints,
        q_out.len() / 4,
        |bf| q_out.chunks_mut(4 * joints * bf).zip(t_out.chunks_mut(3 * joints * bf)),
        |first, (q, t): (&mut [f64], &mut [f64])| {
            let nf = q.len() / (4 * joints);
            let mut w = Vec::with_capacity(nf * joints);
            let (i0, j0, _) = at(first);
            let mut consecutive = true; // output frames k take frames i0 + k, j0 + k (a blend)
            for k in 0..nf {
                let (i, j, wk) = at(first + k);
                consecutive &= i == i0 + k && j == j0 + k;
                w.resize(w.len() + joints, wk);
            }
            // frames `first..first + count` of a pose buffer of `per_frame` numbers a frame
            fn frames(x: &[f64], per_frame: usize, first: usize, count: usize) -> &[f64] {
                &x[per_frame * first..per_frame * (first + count)]
            }
            let (jq, jt) = (4 * joints, 3 * joints);
            if consecutive {
                // the inputs as they are: no gathering
                let (qa, qb) = (frames(a.0, jq, i0, nf), frames(b.0, jq, j0, nf));
                let (ta, tb) = (frames(a.1, jt, i0, nf), frames(b.1, jt, j0, nf));
                interpolation::slerp_batch(qa, qb, &w, q, true).expect("block lengths match");
                interpolation::lerp_batch(ta, tb, &w, t).expect("block lengths match");
                return;
            }
            let (mut qa, mut qb) = (Vec::with_capacity(q.len()), Vec::with_capacity(q.len()));
            let (mut ta, mut tb) = (Vec::with_capacity(t.len()), Vec::with_capacity(t.len()));
            for k in first..first + nf {
                let (i, j, _) = at(k);
                qa.extend_from_slice(frames(a.0, jq, i, 1));
                ta.extend_from_slice(frames(a.1, jt, i, 1));
                qb.extend_from_slice(frames(b.0, jq, j, 1));
                tb.extend_from_slice(frames(b.1, jt, j, 1));
            }
            interpolation::slerp_batch(&qa, &qb, &w, q, true).expect("block lengths match");
            interpolation::lerp_batch(&ta, &tb, &w, t).expect("block lengths match");
        },
    );
}

/// Checks a pose of `frames` frames of `joints` joints: rotations `F * J * 4` and
/// translations `F * J * 3` ([`Error::Shape`] naming the buffer).
fn check_pose(
    names: (&'static str, &'static str),
    q: &[f64],
    t: &[f64],
    frames: usize,
    joints: usize,
) -> Result<()> {
    check_shape(names.0, q.len(), &[frames, joints, 4])?;
    check_shape(names.1, t.len(), &[frames, joints, 3])
}

/// Checks the output buffers of a pose kernel ([`Error::OutputLength`]).
fn check_outputs(q: &[f64], t: &[f64], frames: usize, joints: usize) -> Result<()> {
    check_output(q, 4 * frames * joints)?;
    check_output(t, 3 * frames * joints)
}

/// The per-frame blend `(1 - w_f) pose0 + w_f pose1` of two poses of `F = weights.len()`
/// frames (see [`interpolate_joint`]): rotations `q0`, `q1` (`F * J * 4`, unit) and
/// translations `t0`, `t1` (`F * J * 3`) to `q_out`, `t_out`.
pub fn blend(
    (q0, t0): (&[f64], &[f64]),
    (q1, t1): (&[f64], &[f64]),
    weights: &[f64],
    q_out: &mut [f64],
    t_out: &mut [f64],
) -> Result<()> {
    let frames = weights.len();
    if frames == 0 {
        return check_pose(("q0", "t0"), q0, t0, 0, 0)
            .and_then(|()| check_pose(("q1", "t1"), q1, t1, 0, 0))
            .and_then(|()| check_outputs(q_out, t_out, 0, 0));
    }
    let joints = q0.len() / (4 * frames);
    check_pose(("q0", "t0"), q0, t0, frames, joints)?;
    check_pose(("q1", "t1"), q1, t1, frames, joints)?;
    check_outputs(q_out, t_out, frames, joints)?;
    interpolate_frames((q0, t0), (q1, t1), joints, q_out, t_out, |f| (f, f, weights[f]));
    Ok(())
}

/// [`blend`] of two clips of one skeleton given by their channel values (`F * C`
/// each, the channels of `joints` in order; see [`crate::bvh::decode_pose`]), back
/// to channel values `out` (`F * C`): per block of frames the two local poses are
/// decoded, blended ([`blend`]) and encoded again ([`crate::bvh::encode_pose`]) while the block
/// is in the cache, which gives the same numbers, bit for bit (a NaN may differ in
/// sign), as the three steps over whole clips. Every joint must have none or three
/// rotation channels (the layout the encoder writes, so the skeleton is unchanged);
/// weights are per frame.
///
/// # Errors
/// [`Error::InvalidArgument`] for a joint with one or two rotation channels,
/// [`Error::InvalidSequence`] for three whose consecutive axes repeat,
/// [`Error::Length`] / [`Error::Shape`] for values that are not `weights.len()`
/// whole rows, [`Error::OutputLength`] for `out`.
pub fn blend_channels(
    joints: &[crate::bvh::Joint],
    (v0, v1): (&[f64], &[f64]),
    weights: &[f64],
    out: &mut [f64],
) -> Result<()> {
    let channels: Vec<Vec<crate::bvh::Channel>> =
        joints.iter().map(|j| j.channels.clone()).collect();
    // the encoder's checks of the rotation channels, on no frames
    crate::bvh::encode_pose(&channels, &[], &[], &mut [])?;
    let (nj, nch) = (joints.len(), channels.iter().map(Vec::len).sum::<usize>());
    let frames = weights.len();
    for (what, v) in [("v0", v0), ("v1", v1)] {
        check_shape(what, v.len(), &[frames, nch])?;
    }
    check_output(out, frames * nch)?;
    if nj == 0 || nch == 0 {
        return Ok(());
    }
    batch::for_frame_blocks(
        nj,
        frames * nj,
        |bf| out.chunks_mut(bf * nch),
        |first, out: &mut [f64]| {
            let nf = out.len() / nch;
            let pose = |v: &[f64]| {
                let (mut q, mut t) = (vec![0.0; 4 * nj * nf], vec![0.0; 3 * nj * nf]);
                let rows = &v[first * nch..(first + nf) * nch];
                crate::bvh::decode_pose(joints, rows, &mut q, &mut t).expect("block lengths");
                (q, t)
            };
            let (a, b) = (pose(v0), pose(v1));
            let (mut q, mut t) = (vec![0.0; 4 * nj * nf], vec![0.0; 3 * nj * nf]);
            // a block (4096 joint-frames, or one frame) is below the parallel threshold
            // for skeletons of fewer than 16,384 joints: `blend` runs it on this thread
            let w = &weights[first..first + nf];
            blend((&a.0, &a.1), (&b.0, &b.1), w, &mut q, &mut t).expect("block lengths");
            crate::bvh::encode_pose(&channels, &q, &t, out).expect("channels checked");
        },
    );
    Ok(())
}

/// The number of frames [`resample`] writes: the new frames cover `[0, duration]`,
/// `duration = (frames - 1) frame_time`, at spacing `1 / fps`, so there are
/// `floor(duration fps + 1e-9) + 1` of them (the `1e-9` keeps a last frame that
/// rounding puts just past the end); `frames` itself for fewer than two frames.
/// `fps` must be positive and finite (the caller checks it).
#[must_use]
pub fn resample_count(frames: usize, frame_time: f64, fps: f64) -> usize {
    if frames < 2 {
        return frames;
    }
    let duration = (frames - 1) as f64 * frame_time;
    (duration * fps + 1e-9).floor() as usize + 1
}

/// A pose of `frames = rotations.len() / (4 J)` frames spaced `frame_time` seconds
/// apart, resampled at `fps` frames per second: output frame `k` is at source time
/// `s = k / fps / frame_time` (in frames), between source frames `i = min(floor(s),
/// frames - 2)` and `i + 1`, interpolated at `s - i` ([`interpolate_joint`]). The
/// outputs hold [`resample_count`] frames. With fewer than two frames the pose is
/// copied.
pub fn resample(
    (rotations, translations): (&[f64], &[f64]),
    joints: usize,
    frame_time: f64,
    fps: f64,
    q_out: &mut [f64],
    t_out: &mut [f64],
) -> Result<()> {
    if joints == 0 {
        return Ok(());
    }
    let frames = rotations.len() / (4 * joints);
    check_pose(("rotations", "translations"), rotations, translations, frames, joints)?;
    let n = resample_count(frames, frame_time, fps);
    check_outputs(q_out, t_out, n, joints)?;
    if frames < 2 {
        q_out.copy_from_slice(rotations);
        t_out.copy_from_slice(translations);
        return Ok(());
    }
    let pose = (rotations, translations);
    interpolate_frames(pose, pose, joints, q_out, t_out, |k| {
        // frame 0 is source frame 0 even for a frame time of 0 (one output frame)
        let s = if k == 0 { 0.0 } else { k as f64 / fps / frame_time };
        let i = (s.floor() as usize).min(frames - 2);
        (i, i + 1, s - i as f64)
    });
    Ok(())
}

/// The mirror image of a local pose across the plane normal to the coordinate axis
/// `axis` (0, 1, 2), with the joints' data exchanged by `swap` (joint `i` takes the
/// data of joint `swap[i]`; a left/right pair swaps, other joints map to themselves).
///
/// With the reflection `M = I - 2 e_k e_k^T`, a rotation `R` becomes `M R M`, whose
/// quaternion is `q` with the two vector components other than `k` negated; a
/// translation `t` becomes `M t` (component `k` negated). Exact (sign changes only).
pub fn mirror(
    (rotations, translations): (&[f64], &[f64]),
    swap: &[usize],
    axis: usize,
    q_out: &mut [f64],
    t_out: &mut [f64],
) -> Result<()> {
    if axis > 2 {
        return Err(Error::InvalidArgument(format!("mirror axis must be 0, 1 or 2, got {axis}")));
    }
    let joints = swap.len();
    if let Some(i) = swap.iter().position(|&s| s >= joints) {
        return Err(Error::InvalidArgument(format!(
            "swap[{i}] = {}: not a joint index below {joints}",
            swap[i]
        )));
    }
    if joints == 0 {
        return Ok(());
    }
    let frames = rotations.len() / (4 * joints);
    check_pose(("rotations", "translations"), rotations, translations, frames, joints)?;
    check_outputs(q_out, t_out, frames, joints)?;
    batch::per_frame(joints, q_out, t_out, |f, q, t| {
        for (i, &s) in swap.iter().enumerate() {
            let mut r: Quat = get(rotations, f * joints + s);
            let mut p: Vec3 = get(translations, f * joints + s);
            for (c, x) in r[..3].iter_mut().enumerate() {
                if c != axis {
                    *x = -*x;
                }
            }
            p[axis] = -p[axis];
            q[4 * i..4 * i + 4].copy_from_slice(&r);
            t[3 * i..3 * i + 3].copy_from_slice(&p);
        }
    });
    Ok(())
}

/// Lengths scaled by `factor`: `offsets` (`J * 3`) all, and of the channel `values`
/// (`F * C`, row-major) the columns `c` with `is_position[c]` (`C` flags). Exact up
/// to the one rounding of each product.
pub fn scale(
    offsets: &[f64],
    values: &[f64],
    is_position: &[bool],
    factor: f64,
    offsets_out: &mut [f64],
    values_out: &mut [f64],
) -> Result<()> {
    check_output(offsets_out, offsets.len())?;
    check_output(values_out, values.len())?;
    let c = is_position.len();
    if c == 0 {
        check_shape("values", values.len(), &[0])?;
    } else if !values.len().is_multiple_of(c) {
        return Err(Error::Length { what: "values", len: values.len(), width: c });
    }
    for (o, &x) in offsets_out.iter_mut().zip(offsets) {
        *o = x * factor;
    }
    if c > 0 {
        for (row_out, row) in values_out.chunks_exact_mut(c).zip(values.chunks_exact(c)) {
            for ((o, &x), &p) in row_out.iter_mut().zip(row).zip(is_position) {
                *o = if p { x * factor } else { x };
            }
        }
    }
    Ok(())
}

/// Whether each joint's local rotation is the identity in every frame of a pose
/// (`F * joints * 4`): `||w| - 1| <= 1e-15` for all frames (so `q` and `-q` count,
/// and a joint of a pose without frames is an identity). NaN is not the identity.
/// Decides which joints need rotation channels when a pose is encoded.
///
/// # Errors
/// [`Error::Length`] when `rotations` is not a whole number of frames.
pub fn identity_joints(rotations: &[f64], joints: usize) -> Result<Vec<bool>> {
    let mut out = vec![true; joints];
    if joints == 0 {
        return Ok(out);
    }
    if !rotations.len().is_multiple_of(4 * joints) {
        return Err(Error::Length { what: "rotations", len: rotations.len(), width: 4 * joints });
    }
    for frame in rotations.chunks_exact(4 * joints) {
        for (o, q) in out.iter_mut().zip(frame.chunks_exact(4)) {
            *o &= (q[3].abs() - 1.0).abs() <= 1e-15;
        }
    }
    Ok(out)
}

/// A skeleton's rest pose as [`retarget`] needs it: `parents` (see
/// [`crate::skeleton`]) and `offsets` (`J * 3`).
#[derive(Debug, Clone, Copy)]
pub struct RestPose<'a> {
    /// Topological order, `-1` for roots.
    pub parents: &'a [i64],
    /// Each joint's translation from its parent, `J * 3`.
    pub offsets: &'a [f64],
}

/// How [`retarget`] turns the source's global rotations into the target's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RetargetMode {
    /// `G_t[i] = G_s[map[i]] D_i` with the rest-pose corrections `D_i` of
    /// [`retarget_corrections`]: the target's bones point where the source's do.
    #[default]
    Directions,
    /// `G_t[i] = G_s[map[i]]`: every target joint takes its source joint's global
    /// rotation exactly, twist included. The bones then point as the source's where
    /// the two rest poses have the same bone directions (rest poses that differ by
    /// bone lengths, or only by rotations that are to be carried over unchanged); a
    /// difference of rest directions is kept.
    Global,
}

/// The factor by which [`retarget`] scales root translations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RootScale {
    /// A given factor (positive, finite); `Factor(1.0)` copies the translations.
    Factor(f64),
    /// The ratio of the target's [`leg_length`] to the source's along the up axis
    /// `up` (any length, not zero).
    LegLength {
        /// The vertical direction of both skeletons.
        up: Vec3,
    },
}

/// The options of [`retarget`]; the default aligns bone directions and copies the
/// root translations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RetargetOptions {
    /// How global rotations are carried over.
    pub mode: RetargetMode,
    /// How root translations are scaled.
    pub scale: RootScale,
}

impl Default for RetargetOptions {
    fn default() -> Self {
        RetargetOptions { mode: RetargetMode::Directions, scale: RootScale::Factor(1.0) }
    }
}

/// Checks `map` (target joint -> source joint) against the two skeletons.
fn check_map(source: RestPose<'_>, target: RestPose<'_>, map: &[usize]) -> Result<()> {
    check_parents(source.parents)?;
    check_parents(target.parents)?;
    let (js, j) = (source.parents.len(), target.parents.len());
    check_shape("source_offsets", source.offsets.len(), &[js, 3])?;
    check_shape("target_offsets", target.offsets.len(), &[j, 3])?;
    if map.len() != j {
        return Err(Error::Shape {
            what: "map",
            expected: format!("({j},)"),
            got: format!("({},)", map.len()),
        });
    }
    if let Some(i) = map.iter().position(|&s| s >= js) {
        return Err(Error::InvalidArgument(format!(
            "map[{i}] = {}: not a source joint index below {js}",
            map[i]
        )));
    }
    Ok(())
}

/// The rest positions of a skeleton ([`skeleton::rest_positions`]) as a new buffer.
fn rest_of(rest: RestPose<'_>) -> Result<Vec<f64>> {
    let mut out = vec![0.0; rest.offsets.len()];
    skeleton::rest_positions(rest.parents, rest.offsets, &mut out)?;
    Ok(out)
}

/// The per-joint rest-pose corrections `D_i` of [`retarget`] (`J * 4` to `out`),
/// the rotations taking the target's rest bone directions onto the source's. For
/// target joint `i` and each of its children `c`, the target's bone is
/// `b_c = rest_t[c] - rest_t[i]` and the source's `a_c = rest_s[map[c]] -
/// rest_s[map[i]]` (rest positions by [`skeleton::rest_positions`]); bones of zero
/// (or NaN) length in either skeleton are left out. Then:
/// - one bone: the minimal rotation taking `b_c` onto `a_c`
///   ([`vector::rotation_between`]), exact for every angle;
/// - several bones: the best fit, Wahba's problem `min sum_c |a_c - D b_c|^2`
///   solved by [`rotation::align_vectors`] (Kabsch, SVD). Over the unit directions
///   this is `min sum_c w_c |u(a_c) - D u(b_c)|^2` with each bone weighted by
///   `w_c = |a_c| |b_c|`, the product of its two lengths. When the directions do not
///   determine `D` (all on one line in either skeleton: the fit is free to turn about
///   that line), the bone of largest weight is aligned exactly and the turn about it
///   fits the others ([`rotation::align_vectors`] with that bone's weight infinite);
/// - no bone (a leaf, such as an end site, or only zero-length bones): the parent's
///   correction, so that a joint that does not turn against its parent in the source
///   does not turn in the target either (the identity for a root).
///
/// When the target's rest pose is the source's with the bones below each joint turned
/// together by one rotation, `D_i` is that rotation's inverse to rounding for every
/// joint with two or more bones in different directions.
///
/// # Errors
/// [`Error::InvalidArgument`] for parents out of order or a `map` entry that is not a
/// source joint, [`Error::Shape`] for offsets or `map` of the wrong length.
pub fn retarget_corrections(
    source: RestPose<'_>,
    target: RestPose<'_>,
    map: &[usize],
    out: &mut [f64],
) -> Result<()> {
    check_map(source, target, map)?;
    let j = target.parents.len();
    check_output(out, 4 * j)?;
    let (rest_s, rest_t) = (rest_of(source)?, rest_of(target)?);
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); j];
    for (c, &p) in target.parents.iter().enumerate() {
        if p >= 0 {
            children[p as usize].push(c);
        }
    }
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for i in 0..j {
        a.clear();
        b.clear();
        for &c in &children[i] {
            let bt = vector::sub(&get(&rest_t, c), &get(&rest_t, i));
            let bs = vector::sub(&get(&rest_s, map[c]), &get(&rest_s, map[i]));
            if vector::norm(&bt) > 0.0 && vector::norm(&bs) > 0.0 {
                a.push(bs);
                b.push(bt);
            }
        }
        let d = match a.len() {
            0 => match target.parents[i] {
                p if p >= 0 => get(out, p as usize),
                _ => quaternion::IDENTITY,
            },
            1 => vector::rotation_between(&b[0], &a[0])?,
            n => {
                let mut w = vec![1.0; n];
                let fit = rotation::align_vectors(&a, &b, &w, false)?;
                if fit.unique {
                    fit.rotation
                } else {
                    let weight = |k: usize| vector::norm(&a[k]) * vector::norm(&b[k]);
                    let k = (0..n).fold(0, |m, k| if weight(k) > weight(m) { k } else { m });
                    w[k] = f64::INFINITY;
                    rotation::align_vectors(&a, &b, &w, false)?.rotation
                }
            }
        };
        out[4 * i..4 * i + 4].copy_from_slice(&d);
    }
    Ok(())
}

/// The leg length of a skeleton as [`RootScale::LegLength`] measures it: the rest
/// height of the first root (joint 0) above the lowest joint of its tree (end sites
/// included) along `up`, `max_j (rest[0] - rest[j]) . up / |up|` over the joints `j`
/// of joint 0's tree, rest positions by [`skeleton::rest_positions`]. It does not
/// depend on how the arms are posed (A- or T-pose) as long as the arms stay above
/// the feet. Zero for a skeleton whose root is its lowest point.
///
/// # Errors
/// [`Error::ZeroNorm`] for `up` zero; [`Error::InvalidArgument`] for parents out of
/// order or a skeleton without joints; [`Error::Shape`] for offsets of the wrong
/// length.
pub fn leg_length(rest: RestPose<'_>, up: &Vec3) -> Result<f64> {
    let u = vector::normalize(up).map_err(|_| Error::ZeroNorm { what: "up", index: 0 })?;
    let j = rest.parents.len();
    check_shape("offsets", rest.offsets.len(), &[j, 3])?;
    if j == 0 {
        return Err(Error::InvalidArgument("a skeleton without joints has no leg length".into()));
    }
    let pos = rest_of(rest)?;
    let root = vector::dot(&get(&pos, 0), &u);
    let mut in_tree = vec![false; j];
    in_tree[0] = true;
    let mut length = 0.0_f64;
    for i in 1..j {
        let p = rest.parents[i];
        in_tree[i] = p >= 0 && in_tree[p as usize];
        if in_tree[i] {
            length = length.max(root - vector::dot(&get(&pos, i), &u));
        }
    }
    Ok(length)
}

/// The factor [`retarget`] applies to root translations: `f` for
/// [`RootScale::Factor`]`(f)`, `leg_length(target) / leg_length(source)` for
/// [`RootScale::LegLength`].
///
/// # Errors
/// [`Error::InvalidArgument`] for a factor that is not positive and finite, or a
/// leg length that is not positive (naming the skeleton), and the errors of
/// [`leg_length`].
pub fn root_scale(source: RestPose<'_>, target: RestPose<'_>, scale: RootScale) -> Result<f64> {
    match scale {
        RootScale::Factor(f) if f > 0.0 && f.is_finite() => Ok(f),
        RootScale::Factor(f) => Err(Error::InvalidArgument(format!(
            "`scale` must be a positive finite factor, got {f}"
        ))),
        RootScale::LegLength { up } => {
            let mut lengths = [0.0; 2];
            for (l, (name, rest)) in
                lengths.iter_mut().zip([("source", source), ("target", target)])
            {
                *l = leg_length(rest, &up)?;
                if !(*l > 0.0 && l.is_finite()) {
                    return Err(Error::InvalidArgument(format!(
                        "the {name} skeleton ({} joints) has no leg length along `up` = {up:?}: its root \
                         is not above its lowest joint in the rest pose (height {l})",
                        rest.parents.len()
                    )));
                }
            }
            Ok(lengths[1] / lengths[0])
        }
    }
}

/// A clip on another rest pose: the local pose of the target skeleton that follows
/// the source clip in every frame.
///
/// From the source clip's global `positions` (`F * Js * 3`) and `rotations`
/// (`F * Js * 4`, unit), with `map[i]` the source joint of target joint `i`, the
/// target's global rotations are, by `options.mode`,
/// - [`RetargetMode::Directions`]: `G_t[i] = G_s[map[i]] D_i`
///   ([`quaternion::mul_normalized`]) with the corrections `D` of
///   [`retarget_corrections`], so that each target bone points as the source's
///   (exactly for a joint with one bone, best fit for several);
/// - [`RetargetMode::Global`]: `G_t[i] = G_s[map[i]]`, to the rounding of one
///   normalisation;
///
/// and its local rotations `G_t[parent]* G_t[i]` (a root's: `G_t[i]`), written to
/// `local_rotations` (`F * J * 4`). `local_translations` (`F * J * 3`) are the
/// target's offsets, except for roots, which take the source's global position of
/// their joint times the factor of [`root_scale`] (scaled about the origin, so a
/// ground plane through the origin stays in place).
///
/// # Errors
/// Those of [`retarget_corrections`] and [`root_scale`]; [`Error::Shape`] for a pose
/// whose buffers disagree, [`Error::OutputLength`] for outputs of the wrong length.
pub fn retarget(
    source: RestPose<'_>,
    target: RestPose<'_>,
    map: &[usize],
    (positions, rotations): (&[f64], &[f64]),
    options: RetargetOptions,
    local_rotations: &mut [f64],
    local_translations: &mut [f64],
) -> Result<()> {
    let (js, j) = (source.parents.len(), target.parents.len());
    let mut corr = vec![0.0; 4 * j];
    match options.mode {
        RetargetMode::Directions => retarget_corrections(source, target, map, &mut corr)?,
        RetargetMode::Global => {
            check_map(source, target, map)?;
            for d in corr.chunks_exact_mut(4) {
                d.copy_from_slice(&quaternion::IDENTITY);
            }
        }
    }
    let factor = root_scale(source, target, options.scale)?;
    if js == 0 || j == 0 {
        return Ok(());
    }
    let frames = rotations.len() / (4 * js);
    check_pose(("rotations", "positions"), rotations, positions, frames, js)?;
    check_outputs(local_rotations, local_translations, frames, j)?;
    let parents = target.parents;
    let offsets = target.offsets;
    let corr = &corr;
    batch::per_frame(j, local_rotations, local_translations, |f, lr, lt| {
        let global = |i: usize| -> Quat {
            quaternion::mul_normalized(&get(rotations, f * js + map[i]), &get(corr, i))
        };
        for i in 0..j {
            let g = global(i);
            let p = parents[i];
            let (r, t): (Quat, Vec3) = if p < 0 {
                (g, vector::scale(&get(positions, f * js + map[i]), factor))
            } else {
                let gp = global(p as usize);
                (quaternion::mul(&quaternion::conj(&gp), &g), get(offsets, i))
            };
            lr[4 * i..4 * i + 4].copy_from_slice(&r);
            lt[3 * i..3 * i + 3].copy_from_slice(&t);
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotvec;
    use crate::support::{close, rotation_angle};
    use std::f64::consts::{FRAC_PI_2, PI};

    fn rot(axis: [f64; 3], angle: f64) -> Quat {
        rotvec::to_quat(&vector::scale(&axis, angle))
    }

    #[test]
    fn swing_twist_of_yaw_times_tilt_by_hand() {
        // q = Ry(0.7) Rx(0.3): twist Ry(0.7), swing Rx(0.3) (hand-derived).
        let (ty, tx) = (rot([0.0, 1.0, 0.0], 0.7), rot([1.0, 0.0, 0.0], 0.3));
        let q = quaternion::mul(&ty, &tx);
        let (t, s) = swing_twist(&q, &[0.0, 1.0, 0.0]);
        assert!(close(&t, &ty, 1e-15), "{t:?} {ty:?}");
        assert!(close(&s, &tx, 1e-15), "{s:?} {tx:?}");
    }

    #[test]
    fn swing_twist_degenerate_cases() {
        let up = [0.0, 0.0, 1.0];
        // the identity: two identities, exactly
        let (t, s) = swing_twist(&quaternion::IDENTITY, &up);
        assert_eq!((t, s), (quaternion::IDENTITY, quaternion::IDENTITY));
        // pi about an axis perpendicular to `up`: twist undetermined -> identity, swing = q
        let q = [FRAC_PI_2.cos(), FRAC_PI_2.sin(), 0.0, 0.0];
        let (t, s) = swing_twist(&q, &up);
        assert_eq!((t, s), (quaternion::IDENTITY, q));
        // a pure twist by pi: twist = q, swing = identity
        let q = [0.0, 0.0, 1.0, 0.0];
        let (t, s) = swing_twist(&q, &up);
        assert_eq!(t, q);
        assert!(close(&[s[3].abs()], &[1.0], 1e-16) && s[..3].iter().all(|x| *x == 0.0));
        // q and -q: negated twist, identical swing
        let q = quaternion::mul(&rot([0.0, 0.0, 1.0], 2.0), &rot([0.6, 0.8, 0.0], 1.1));
        let n = quaternion::scale(&q, -1.0);
        let ((t1, s1), (t2, s2)) = (swing_twist(&q, &up), swing_twist(&n, &up));
        assert_eq!(t2, quaternion::scale(&t1, -1.0));
        assert_eq!(s1, s2);
        // near the degenerate case the product still reproduces q
        let q = quaternion::mul(&rot([0.0, 0.0, 1.0], 1e-300), &rot([1.0, 0.0, 0.0], PI));
        let (t, s) = swing_twist(&q, &up);
        let back = quaternion::mul(&t, &s);
        assert!(close(&back, &q, 1e-15));
        assert!(close(&[quaternion::norm(&t)], &[1.0], 1e-15));
    }

    #[test]
    fn swing_twist_batch_checks_axis_and_lengths() {
        let q = [0.0, 0.0, 0.0, 1.0];
        let (mut t, mut s) = ([0.0; 4], [0.0; 4]);
        assert!(matches!(
            swing_twist_batch(&q, &[0.0; 3], &mut t, &mut s),
            Err(Error::ZeroNorm { what: "axis", .. })
        ));
        assert!(matches!(
            swing_twist_batch(&q[..3], &[0.0, 2.0, 0.0], &mut t, &mut s),
            Err(Error::Length { .. })
        ));
        swing_twist_batch(&q, &[0.0, 2.0, 0.0], &mut t, &mut s).unwrap();
        assert_eq!((t, s), (q, q));
    }

    #[test]
    fn blend_endpoints_and_midpoint() {
        let q0 = rot([0.0, 0.0, 1.0], 0.2);
        let q1 = rot([0.0, 0.0, 1.0], 1.0);
        let (t0, t1) = ([0.0, 1.0, 2.0], [2.0, 3.0, 4.0]);
        let q = [q0, q0, q0].concat();
        let p = [q1, q1, q1].concat();
        let (a, b) = ([t0, t0, t0].concat(), [t1, t1, t1].concat());
        let (mut qo, mut to) = (vec![0.0; 12], vec![0.0; 9]);
        blend((&q, &a), (&p, &b), &[0.0, 0.5, 1.0], &mut qo, &mut to).unwrap();
        assert_eq!(&qo[..4], &q0);
        let mid = rot([0.0, 0.0, 1.0], 0.6);
        assert!(close(&qo[4..8], &mid, 1e-15));
        assert_eq!(&to[3..6], &[1.0, 2.0, 3.0]);
        assert_eq!(&to[6..], &t1);
    }

    /// Joints of a BVH head (`HIERARCHY ... MOTION`).
    fn bvh_joints(head: &str) -> Vec<crate::bvh::Joint> {
        crate::bvh::parse(format!("{head}Frames: 0\nFrame Time: 0.1\n").as_bytes()).unwrap().joints
    }

    #[test]
    fn blend_channels_is_decode_blend_encode() {
        // 6 channels at the root, two rotation orders, a joint with positions only and
        // an end site; frames on both sides of the parallel threshold
        let joints = bvh_joints("HIERARCHY\nROOT a\n{\nOFFSET 1 2 3\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\nJOINT b\n{\nOFFSET 0 1 0\nCHANNELS 3 Yrotation Xrotation Zrotation\nJOINT c\n{\nOFFSET 0 0 1\nCHANNELS 2 Zposition Xposition\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\n}\n}\nMOTION\n");
        let (nj, nch) = (joints.len(), 11);
        let channels: Vec<Vec<crate::bvh::Channel>> =
            joints.iter().map(|j| j.channels.clone()).collect();
        for frames in [1, 9, PAR_THRESHOLD / 3] {
            let value = |k: usize| ((k * 7919) % 3600) as f64 / 10.0 - 180.0;
            let v0: Vec<f64> = (0..frames * nch).map(value).collect();
            let mut v1: Vec<f64> = (0..frames * nch).map(|k| value(k + 17)).collect();
            v1[5] = f64::NAN;
            let w: Vec<f64> = (0..frames).map(|f| (f % 5) as f64 / 4.0).collect();
            let pose = |v: &[f64]| {
                let (mut q, mut t) = (vec![0.0; 4 * nj * frames], vec![0.0; 3 * nj * frames]);
                crate::bvh::decode_pose(&joints, v, &mut q, &mut t).unwrap();
                (q, t)
            };
            let ((q0, t0), (q1, t1)) = (pose(&v0), pose(&v1));
            let (mut q, mut t) = (vec![0.0; 4 * nj * frames], vec![0.0; 3 * nj * frames]);
            blend((&q0, &t0), (&q1, &t1), &w, &mut q, &mut t).unwrap();
            let mut want = vec![0.0; frames * nch];
            crate::bvh::encode_pose(&channels, &q, &t, &mut want).unwrap();
            let mut got = vec![f64::NAN; frames * nch];
            blend_channels(&joints, (&v0, &v1), &w, &mut got).unwrap();
            // bit for bit, NaN as NaN (the sign of a NaN depends on operand order)
            let bits = |v: &[f64]| {
                v.iter()
                    .map(|x| if x.is_nan() { u64::MAX } else { x.to_bits() })
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&got), bits(&want), "{frames} frames");
        }
        // by hand: halfway between 10 and 50 degrees about z is 30 degrees, and
        // between positions 0 and 2 is 1
        let one = bvh_joints("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 4 Xposition Zrotation Yrotation Xrotation\n}\nMOTION\n");
        let mut got = [0.0; 4];
        blend_channels(&one, (&[0.0, 10.0, 0.0, 0.0], &[2.0, 50.0, 0.0, 0.0]), &[0.5], &mut got)
            .unwrap();
        assert!((got[0] - 1.0).abs() < 1e-15 && (got[1] - 30.0).abs() < 1e-12, "{got:?}");
        assert!(got[2].abs() < 1e-12 && got[3].abs() < 1e-12, "{got:?}");
        // the encoder's layouts only, and whole rows
        let two = bvh_joints(
            "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 2 Zrotation Yrotation\n}\nMOTION\n",
        );
        let r = blend_channels(&two, (&[0.0, 0.0], &[0.0, 0.0]), &[0.5], &mut [0.0; 2]);
        assert!(matches!(r, Err(Error::InvalidArgument(_))), "{r:?}");
        let mut zzy = bvh_joints("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\nMOTION\n");
        zzy[0].channels[1] = crate::bvh::Channel::from_label("Zrotation").unwrap(); // Z Z Y
        let r = blend_channels(&zzy, (&[0.0; 3], &[0.0; 3]), &[0.5], &mut [0.0; 3]);
        assert!(matches!(r, Err(Error::InvalidSequence(_))), "{r:?}");
        let r = blend_channels(&one, (&[0.0; 4], &[0.0; 3]), &[0.5], &mut [0.0; 4]);
        assert!(matches!(r, Err(Error::Shape { what: "v1", .. })), "{r:?}");
        let r = blend_channels(&one, (&[0.0; 4], &[0.0; 4]), &[0.5], &mut [0.0; 3]);
        assert!(matches!(r, Err(Error::OutputLength { .. })), "{r:?}");
    }

    #[test]
    fn resample_halves_the_rate() {
        // 3 frames of one joint at 1 s; at 2 fps: 5 frames, the odd ones halfway.
        let q: Vec<f64> = (0..3).flat_map(|k| rot([1.0, 0.0, 0.0], k as f64)).collect();
        let t: Vec<f64> = (0..3).flat_map(|k| [k as f64, 0.0, 0.0]).collect();
        assert_eq!(resample_count(3, 1.0, 2.0), 5);
        let (mut qo, mut to) = (vec![0.0; 20], vec![0.0; 15]);
        resample((&q, &t), 1, 1.0, 2.0, &mut qo, &mut to).unwrap();
        for k in 0..5 {
            let want = rot([1.0, 0.0, 0.0], 0.5 * k as f64);
            assert!(close(&qo[4 * k..4 * k + 4], &want, 1e-15), "{k}");
            assert!(close(&to[3 * k..3 * k + 1], &[0.5 * k as f64], 1e-15));
        }
    }

    #[test]
    fn mirror_across_x_swaps_and_reflects() {
        let q = [[0.1, 0.2, 0.3, 0.9], [0.5, 0.5, 0.5, 0.5]].concat();
        let t = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]].concat();
        let (mut qo, mut to) = (vec![0.0; 8], vec![0.0; 6]);
        mirror((&q, &t), &[1, 0], 0, &mut qo, &mut to).unwrap();
        assert_eq!(qo, [0.5, -0.5, -0.5, 0.5, 0.1, -0.2, -0.3, 0.9]);
        assert_eq!(to, [-4.0, 5.0, 6.0, -1.0, 2.0, 3.0]);
        assert!(mirror((&q, &t), &[2, 0], 0, &mut qo, &mut to).is_err());
    }

    #[test]
    fn identity_joints_over_frames() {
        let i = quaternion::IDENTITY;
        let r = rot([0.0, 1.0, 0.0], 0.1);
        let q = [i, r, [0.0, 0.0, 0.0, -1.0], i, i, [f64::NAN; 4]].concat();
        assert_eq!(identity_joints(&q, 3).unwrap(), [true, false, false]);
        assert_eq!(identity_joints(&[], 2).unwrap(), [true, true]);
        assert!(identity_joints(&q[..8], 3).is_err());
    }

    #[test]
    fn scale_touches_positions_only() {
        let (mut o, mut v) = (vec![0.0; 3], vec![0.0; 4]);
        scale(&[1.0, 2.0, 3.0], &[1.0, 10.0, 2.0, 20.0], &[true, false], 0.5, &mut o, &mut v)
            .unwrap();
        assert_eq!(o, [0.5, 1.0, 1.5]);
        assert_eq!(v, [0.5, 10.0, 1.0, 20.0]);
    }

    #[test]
    fn retarget_t_pose_onto_a_pose() {
        // source: arm pointing down (-y); target: arm pointing along +x.
        let parents = [-1, 0, 1];
        let src = [0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, -1.0, 0.0];
        let tgt = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let (s, t) = (
            RestPose { parents: &parents, offsets: &src },
            RestPose { parents: &parents, offsets: &tgt },
        );
        let mut corr = vec![0.0; 12];
        retarget_corrections(s, t, &[0, 1, 2], &mut corr).unwrap();
        // joint 0's bone: +x onto -y, a rotation by -pi/2 about z
        let want = rot([0.0, 0.0, 1.0], -FRAC_PI_2);
        assert!(close(&corr[..4], &want, 1e-15));
        assert!(close(&corr[4..8], &want, 1e-15));
        // the leaf inherits its parent's correction
        assert_eq!(&corr[8..], &corr[4..8]);
        // one frame of the source at rest, root at (0, 5, 0): the target's bones
        // point down like the source's
        let grot = [quaternion::IDENTITY; 3].concat();
        let gpos = [0.0, 5.0, 0.0, 0.0, 4.0, 0.0, 0.0, 3.0, 0.0];
        let (mut lr, mut lt) = (vec![0.0; 12], vec![0.0; 9]);
        let opts = RetargetOptions::default();
        retarget(s, t, &[0, 1, 2], (&gpos, &grot), opts, &mut lr, &mut lt).unwrap();
        assert_eq!(&lt, &[0.0, 5.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let (mut p, mut g) = (vec![0.0; 9], vec![0.0; 12]);
        skeleton::forward_kinematics(&parents, &tgt, &lr, Some(&lt), &mut p, &mut g).unwrap();
        let want = [0.0, 5.0, 0.0, 0.0, 4.0, 0.0, 0.0, 3.0, 0.0];
        assert!(close(&p, &want, 1e-15), "{p:?}");
    }

    /// A skeleton with a root of three children (two legs of two bones, a spine of
    /// one), the kind of hips [`retarget_corrections`] fits by Kabsch.
    fn hips() -> (Vec<i64>, Vec<f64>) {
        let parents = vec![-1, 0, 1, 0, 3, 0];
        let offsets = [
            [0.0, 1.0, 0.0],
            [0.1, -0.05, 0.0],
            [0.0, -0.45, 0.0],
            [-0.1, -0.05, 0.0],
            [0.0, -0.45, 0.0],
            [0.0, 0.3, 0.02],
        ]
        .concat();
        (parents, offsets)
    }

    /// `offsets` with the bones below joint `i` (its children's offsets) turned by
    /// `turn[i]`.
    fn turn_children(parents: &[i64], offsets: &[f64], turn: &[Quat]) -> Vec<f64> {
        let mut out = offsets.to_vec();
        for (c, &p) in parents.iter().enumerate() {
            if p >= 0 {
                let o = quaternion::rotate(&turn[p as usize], &get(offsets, c));
                out[3 * c..3 * c + 3].copy_from_slice(&o);
            }
        }
        out
    }

    #[test]
    fn corrections_of_a_branching_joint_undo_its_turn() {
        let (parents, src) = hips();
        let turn = [
            rot([0.6, 0.0, 0.8], 0.9),
            rot([0.0, 0.0, 1.0], 0.4),
            quaternion::IDENTITY,
            rot([1.0, 0.0, 0.0], -0.3),
            quaternion::IDENTITY,
            quaternion::IDENTITY,
        ];
        let tgt = turn_children(&parents, &src, &turn);
        let (s, t) = (
            RestPose { parents: &parents, offsets: &src },
            RestPose { parents: &parents, offsets: &tgt },
        );
        let mut corr = vec![0.0; 24];
        retarget_corrections(s, t, &[0, 1, 2, 3, 4, 5], &mut corr).unwrap();
        // the root's three bones turned together: the correction is the turn undone,
        // twist about any single bone included
        let root = quaternion::conj(&turn[0]);
        assert!(rotation_angle(&get(&corr, 0), &root) < 2e-15, "{corr:?}");
        // one bone each: the minimal rotation, as for a single child
        for i in [1, 3] {
            let (a, b) = (get(&src, i + 1), get(&tgt, i + 1));
            let want = vector::rotation_between(&b, &a).unwrap();
            assert!(close(&get::<4>(&corr, i), &want, 1e-15), "{i}");
        }
        // the leaves (feet, head) take their parents' corrections
        assert_eq!(get::<4>(&corr, 2), get::<4>(&corr, 1));
        assert_eq!(get::<4>(&corr, 4), get::<4>(&corr, 3));
        assert_eq!(get::<4>(&corr, 5), get::<4>(&corr, 0));
    }

    #[test]
    fn corrections_of_collinear_bones_are_minimal() {
        // the target's two bones along +-x, the source's along +-y: the fit is free to
        // turn about the line; the minimal rotation Rz(pi/2) aligns both
        let parents = [-1, 0, 0];
        let src = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -2.0, 0.0];
        let root_correction = |tgt: &[f64]| {
            let mut corr = vec![0.0; 12];
            let (s, t) = (
                RestPose { parents: &parents, offsets: &src },
                RestPose { parents: &parents, offsets: tgt },
            );
            retarget_corrections(s, t, &[0, 1, 2], &mut corr).unwrap();
            get::<4>(&corr, 0)
        };
        let want = rot([0.0, 0.0, 1.0], FRAC_PI_2);
        let d = root_correction(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -2.0, 0.0, 0.0]);
        assert!(close(&d, &want, 1e-15), "{d:?}");
        // a zero-length bone is left out: the other one decides alone
        let d = root_correction(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(close(&d, &want, 1e-15), "{d:?}");
    }

    #[test]
    fn leg_length_and_root_scale_by_hand() {
        let (parents, src) = hips();
        let up = [0.0, 2.0, 0.0];
        let s = RestPose { parents: &parents, offsets: &src };
        // the feet are 0.05 + 0.45 below the root
        assert!(close(&[leg_length(s, &up).unwrap()], &[0.5], 1e-15));
        // along x, the right hip is 0.1 below the root
        assert!(close(&[leg_length(s, &[1.0, 0.0, 0.0]).unwrap()], &[0.1], 1e-15));
        assert!(matches!(leg_length(s, &[0.0; 3]), Err(Error::ZeroNorm { what: "up", .. })));
        let big: Vec<f64> = src.iter().map(|x| x * 1.7).collect();
        let t = RestPose { parents: &parents, offsets: &big };
        let f = root_scale(s, t, RootScale::LegLength { up }).unwrap();
        assert!((f - 1.7).abs() <= 4e-16, "{f}");
        assert_eq!(root_scale(s, t, RootScale::Factor(0.25)).unwrap(), 0.25);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                root_scale(s, t, RootScale::Factor(bad)),
                Err(Error::InvalidArgument(_))
            ));
        }
        // a skeleton that stands on its root has no leg length
        let flat = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        let f = RestPose { parents: &[-1, 0, 1], offsets: &flat };
        let e = root_scale(f, s, RootScale::LegLength { up }).unwrap_err();
        assert!(
            e.to_string().starts_with("the source skeleton (3 joints) has no leg length"),
            "{e}"
        );
    }

    #[test]
    fn global_mode_copies_global_rotations_and_scales_roots() {
        let (parents, src) = hips();
        let turn = [rot([0.0, 1.0, 0.0], 1.0); 6];
        let tgt = turn_children(&parents, &src, &turn);
        let (s, t) = (
            RestPose { parents: &parents, offsets: &src },
            RestPose { parents: &parents, offsets: &tgt },
        );
        let local: Vec<f64> =
            (0..6).flat_map(|i| rot([0.3, -0.4, 0.5 + i as f64], 0.2 * i as f64 + 0.1)).collect();
        let (mut gp, mut gr) = (vec![0.0; 18], vec![0.0; 24]);
        skeleton::forward_kinematics(&parents, &src, &local, None, &mut gp, &mut gr).unwrap();
        let opts = RetargetOptions { mode: RetargetMode::Global, scale: RootScale::Factor(2.0) };
        let (mut lr, mut lt) = (vec![0.0; 24], vec![0.0; 18]);
        retarget(s, t, &[0, 1, 2, 3, 4, 5], (&gp, &gr), opts, &mut lr, &mut lt).unwrap();
        // the local rotations are the source's, the root's translation doubled
        assert!(close(&lr, &local, 1e-15), "{lr:?}");
        assert_eq!(&lt[..3], &[0.0, 2.0, 0.0]);
        assert_eq!(&lt[3..], &tgt[3..]);
    }
}
