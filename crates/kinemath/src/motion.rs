//! Clip-level operations on poses: the math behind the editing methods of a motion
//! clip (swing-twist split, blending and resampling of poses, mirroring, scaling,
//! retargeting to another rest pose).
//!
//! A pose buffer is frame-major like those of [`crate::skeleton`]: local or global
//! rotations `F * J * 4` (`[x, y, z, w]`), translations or positions `F * J * 3`.
//! Every function writes fresh output buffers and never changes its inputs.

use crate::batch::{CHUNK, PAR_THRESHOLD};
use crate::error::{Error, Result};
use crate::skeleton::{self, check_output, check_parents, check_shape};
use crate::{interpolation, quaternion, vector, Quat, Vec3};
use rayon::prelude::*;

/// Frames per parallel task of the per-frame kernels.
const FRAMES_PER_TASK: usize = 64;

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
        quats
            .par_chunks(4 * CHUNK)
            .zip(twist.par_chunks_mut(4 * CHUNK))
            .zip(swing.par_chunks_mut(4 * CHUNK))
            .for_each(|((q, t), s)| run(q, t, s));
    }
    Ok(())
}

/// One joint of the blend of two poses at weight `w`: the shortest-path slerp of the
/// rotations ([`interpolation::slerp`]) and the lerp of the translations. `w = 0`
/// gives the first pose exactly, `w = 1` the second (the rotation possibly negated).
#[inline]
#[must_use]
pub fn interpolate_joint(q0: &Quat, t0: &Vec3, q1: &Quat, t1: &Vec3, w: f64) -> (Quat, Vec3) {
    let q = interpolation::slerp(q0, q1, w, true);
    let t = std::array::from_fn(|c| t0[c] + (t1[c] - t0[c]) * w);
    (q, t)
}

/// Output frame `k` of a pose kernel, written by `frame(k, rotations, translations)`
/// over all frames (`J * 4` and `J * 3` numbers per frame), in parallel over frames
/// for large inputs.
fn per_frame<F>(joints: usize, q_out: &mut [f64], t_out: &mut [f64], frame: F)
where
    F: Fn(usize, &mut [f64], &mut [f64]) + Sync,
{
    if joints == 0 {
        return;
    }
    let frames = q_out.len() / (4 * joints);
    let run = |first: usize, q: &mut [f64], t: &mut [f64]| {
        for (n, (q, t)) in
            q.chunks_exact_mut(4 * joints).zip(t.chunks_exact_mut(3 * joints)).enumerate()
        {
            frame(first + n, q, t);
        }
    };
    if frames * joints < PAR_THRESHOLD {
        run(0, q_out, t_out);
    } else {
        q_out
            .par_chunks_mut(4 * joints * FRAMES_PER_TASK)
            .zip(t_out.par_chunks_mut(3 * joints * FRAMES_PER_TASK))
            .enumerate()
            .for_each(|(c, (q, t))| run(c * FRAMES_PER_TASK, q, t));
    }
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
    per_frame(joints, q_out, t_out, |f, q, t| {
        for i in 0..joints {
            let k = f * joints + i;
            let (r, p) =
                interpolate_joint(&get(q0, k), &get(t0, k), &get(q1, k), &get(t1, k), weights[f]);
            q[4 * i..4 * i + 4].copy_from_slice(&r);
            t[3 * i..3 * i + 3].copy_from_slice(&p);
        }
    });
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
    per_frame(joints, q_out, t_out, |k, q, t| {
        // frame 0 is source frame 0 even for a frame time of 0 (one output frame)
        let s = if k == 0 { 0.0 } else { k as f64 / fps / frame_time };
        let i = (s.floor() as usize).min(frames - 2);
        let w = s - i as f64;
        for j in 0..joints {
            let (a, b) = (i * joints + j, (i + 1) * joints + j);
            let (r, p) = interpolate_joint(
                &get(rotations, a),
                &get(translations, a),
                &get(rotations, b),
                &get(translations, b),
                w,
            );
            q[4 * j..4 * j + 4].copy_from_slice(&r);
            t[3 * j..3 * j + 3].copy_from_slice(&p);
        }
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
    per_frame(joints, q_out, t_out, |f, q, t| {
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

/// The per-joint rest-pose corrections `D_i` of [`retarget`] (`J * 4` to `out`): for a
/// target joint `i` with children, `D_i` is the minimal rotation
/// ([`vector::rotation_between`]) taking the target's rest bone direction (towards
/// its first child `c`: `rest_t[c] - rest_t[i]`) onto the source's
/// (`rest_s[map[c]] - rest_s[map[i]]`), rest positions by
/// [`skeleton::rest_positions`]. The identity for a joint without children or with a
/// bone of zero (or NaN) length in either skeleton. `map[i]` is the source joint of
/// target joint `i`.
pub fn retarget_corrections(
    source: RestPose<'_>,
    target: RestPose<'_>,
    map: &[usize],
    out: &mut [f64],
) -> Result<()> {
    let j = target.parents.len();
    check_parents(source.parents)?;
    check_parents(target.parents)?;
    if map.len() != j {
        return Err(Error::Shape {
            what: "map",
            expected: format!("({j},)"),
            got: format!("({},)", map.len()),
        });
    }
    if let Some(i) = map.iter().position(|&s| s >= source.parents.len()) {
        return Err(Error::InvalidArgument(format!(
            "map[{i}] = {}: not a source joint index below {}",
            map[i],
            source.parents.len()
        )));
    }
    check_output(out, 4 * j)?;
    let mut rest_s = vec![0.0; source.offsets.len()];
    let mut rest_t = vec![0.0; target.offsets.len()];
    skeleton::rest_positions(source.parents, source.offsets, &mut rest_s)?;
    skeleton::rest_positions(target.parents, target.offsets, &mut rest_t)?;
    let mut first_child = vec![None; j];
    for (c, &p) in target.parents.iter().enumerate().rev() {
        if p >= 0 {
            first_child[p as usize] = Some(c);
        }
    }
    for i in 0..j {
        let mut d = quaternion::IDENTITY;
        if let Some(c) = first_child[i] {
            let dt = vector::sub(&get(&rest_t, c), &get(&rest_t, i));
            let ds = vector::sub(&get(&rest_s, map[c]), &get(&rest_s, map[i]));
            if vector::norm(&dt) > 0.0 && vector::norm(&ds) > 0.0 {
                d = vector::rotation_between(&dt, &ds)?;
            }
        }
        out[4 * i..4 * i + 4].copy_from_slice(&d);
    }
    Ok(())
}

/// A clip on another rest pose with the same joints: the local pose of the target
/// skeleton whose global bone directions match the source's in every frame.
///
/// From the source clip's global `positions` (`F * Js * 3`) and `rotations`
/// (`F * Js * 4`, unit), with `map[i]` the source joint of target joint `i` and the
/// corrections `D` of [`retarget_corrections`], the target's global rotations are
/// `G_t[i] = G_s[map[i]] D_i` ([`quaternion::mul_normalized`]) and its local ones
/// `G_t[parent]* G_t[i]` (a root's: `G_t[i]`), written to `local_rotations`
/// (`F * J * 4`). `local_translations` (`F * J * 3`) are the target's offsets, except
/// for roots, which take the source's global position of their joint.
pub fn retarget(
    source: RestPose<'_>,
    target: RestPose<'_>,
    map: &[usize],
    (positions, rotations): (&[f64], &[f64]),
    local_rotations: &mut [f64],
    local_translations: &mut [f64],
) -> Result<()> {
    let (js, j) = (source.parents.len(), target.parents.len());
    check_shape("source_offsets", source.offsets.len(), &[js, 3])?;
    check_shape("target_offsets", target.offsets.len(), &[j, 3])?;
    let mut corr = vec![0.0; 4 * j];
    retarget_corrections(source, target, map, &mut corr)?;
    if js == 0 || j == 0 {
        return Ok(());
    }
    let frames = rotations.len() / (4 * js);
    check_pose(("rotations", "positions"), rotations, positions, frames, js)?;
    check_outputs(local_rotations, local_translations, frames, j)?;
    let parents = target.parents;
    let offsets = target.offsets;
    let corr = &corr;
    per_frame(j, local_rotations, local_translations, |f, lr, lt| {
        let global = |i: usize| -> Quat {
            quaternion::mul_normalized(&get(rotations, f * js + map[i]), &get(corr, i))
        };
        for i in 0..j {
            let g = global(i);
            let p = parents[i];
            let (r, t): (Quat, Vec3) = if p < 0 {
                (g, get(positions, f * js + map[i]))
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
    use crate::support::close;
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
        assert_eq!(&corr[8..], &quaternion::IDENTITY);
        // one frame of the source at rest, root at (0, 5, 0): the target's bones
        // point down like the source's
        let grot = [quaternion::IDENTITY; 3].concat();
        let gpos = [0.0, 5.0, 0.0, 0.0, 4.0, 0.0, 0.0, 3.0, 0.0];
        let (mut lr, mut lt) = (vec![0.0; 12], vec![0.0; 9]);
        retarget(s, t, &[0, 1, 2], (&gpos, &grot), &mut lr, &mut lt).unwrap();
        assert_eq!(&lt, &[0.0, 5.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let (mut p, mut g) = (vec![0.0; 9], vec![0.0; 12]);
        skeleton::forward_kinematics(&parents, &tgt, &lr, Some(&lt), &mut p, &mut g).unwrap();
        let want = [0.0, 5.0, 0.0, 0.0, 4.0, 0.0, 0.0, 3.0, 0.0];
        assert!(close(&p, &want, 1e-15), "{p:?}");
    }
}
