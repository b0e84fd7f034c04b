//! Skeletons and forward kinematics.
//!
//! A skeleton is a list of joints in topological order: `parents[j] < j`, or `-1`
//! for a root (several roots are allowed). Each joint has a local rotation `R_j`
//! and a local translation `t_j` (its OFFSET, or per-frame position channels)
//! relative to its parent. Forward kinematics is
//!
//! ```text
//! G_j = G_parent * R_j            p_j = p_parent + G_parent t_j
//! ```
//!
//! and a root's global transform is its local one (`G = R`, `p = t`). Buffers are
//! frame-major: rotations `F * J * 4` (`[x, y, z, w]`), translations and positions
//! `F * J * 3`.

use crate::error::{Error, Result};
use crate::quaternion;
use crate::Quat;
use rayon::prelude::*;

/// Checks that `parents` is in topological order with roots marked `-1`.
pub fn check_parents(parents: &[i64]) -> Result<()> {
    for (j, &p) in parents.iter().enumerate() {
        if p < -1 || p >= j as i64 {
            return Err(Error::InvalidArgument(format!(
                "parents[{j}] = {p}: parents must be -1 (root) or the index of an earlier joint"
            )));
        }
    }
    Ok(())
}

/// Frames per parallel task: frames are independent, joints within one are not.
const FRAMES_PER_TASK: usize = 64;

/// Forward kinematics over `F` frames of a `J`-joint skeleton.
///
/// `local_rotations` is `F * J * 4`; `local_translations` is `F * J * 3`, or `None` to
/// use `offsets` (`J * 3`) in every frame. Writes global positions (`F * J * 3`) and
/// global rotations (`F * J * 4`). The result is exactly the chain of products above
/// (no normalisation other than that of the inputs), in parallel over frames.
pub fn forward_kinematics(
    parents: &[i64],
    offsets: &[f64],
    local_rotations: &[f64],
    local_translations: Option<&[f64]>,
    positions: &mut [f64],
    rotations: &mut [f64],
) -> Result<()> {
    check_parents(parents)?;
    let j = parents.len();
    if offsets.len() != 3 * j {
        return Err(Error::InvalidArgument(format!(
            "offsets: expected {} numbers, got {}",
            3 * j,
            offsets.len()
        )));
    }
    if j == 0 {
        return Ok(());
    }
    if local_rotations.len() % (4 * j) != 0 {
        return Err(Error::InvalidArgument(
            "local rotations: length is not a multiple of 4 * joints".into(),
        ));
    }
    let f = local_rotations.len() / (4 * j);
    if local_translations.is_some_and(|t| t.len() != 3 * j * f) {
        return Err(Error::InvalidArgument(
            "local translations: expected frames * joints * 3 numbers".into(),
        ));
    }
    if positions.len() != 3 * j * f || rotations.len() != 4 * j * f {
        return Err(Error::InvalidArgument("outputs: length mismatch".into()));
    }
    let frame = |k: usize, pos: &mut [f64], rot: &mut [f64]| {
        let lr = &local_rotations[4 * j * k..4 * j * (k + 1)];
        let lt = local_translations.map_or(offsets, |t| &t[3 * j * k..3 * j * (k + 1)]);
        for i in 0..j {
            let r: Quat = [lr[4 * i], lr[4 * i + 1], lr[4 * i + 2], lr[4 * i + 3]];
            let t = [lt[3 * i], lt[3 * i + 1], lt[3 * i + 2]];
            let p = parents[i];
            if p < 0 {
                rot[4 * i..4 * i + 4].copy_from_slice(&r);
                pos[3 * i..3 * i + 3].copy_from_slice(&t);
            } else {
                let p = p as usize;
                let gp: Quat = [rot[4 * p], rot[4 * p + 1], rot[4 * p + 2], rot[4 * p + 3]];
                let g = quaternion::mul(&gp, &r);
                let d = quaternion::rotate(&gp, &t);
                rot[4 * i..4 * i + 4].copy_from_slice(&g);
                for c in 0..3 {
                    pos[3 * i + c] = pos[3 * p + c] + d[c];
                }
            }
        }
    };
    let run = |first: usize, pos: &mut [f64], rot: &mut [f64]| {
        for (n, (p, r)) in pos
            .chunks_exact_mut(3 * j)
            .zip(rot.chunks_exact_mut(4 * j))
            .enumerate()
        {
            frame(first + n, p, r);
        }
    };
    if f * j < crate::batch::PAR_THRESHOLD {
        run(0, positions, rotations);
    } else {
        positions
            .par_chunks_mut(3 * j * FRAMES_PER_TASK)
            .zip(rotations.par_chunks_mut(4 * j * FRAMES_PER_TASK))
            .enumerate()
            .for_each(|(c, (p, r))| run(c * FRAMES_PER_TASK, p, r));
    }
    Ok(())
}

/// The inverse of [`forward_kinematics`]: local rotations `R_j = G_parent^-1 G_j` and
/// local translations `t_j = G_parent^-1 (p_j - p_parent)` (a root's are its global
/// ones), from global rotations (`F * J * 4`, unit) and positions (`F * J * 3`).
pub fn inverse_kinematics_local(
    parents: &[i64],
    rotations: &[f64],
    positions: &[f64],
    local_rotations: &mut [f64],
    local_translations: &mut [f64],
) -> Result<()> {
    check_parents(parents)?;
    let j = parents.len();
    if j == 0 {
        return Ok(());
    }
    let f = rotations.len() / (4 * j);
    if rotations.len() != 4 * j * f
        || positions.len() != 3 * j * f
        || local_rotations.len() != 4 * j * f
        || local_translations.len() != 3 * j * f
    {
        return Err(Error::InvalidArgument(
            "global rotations and positions must be frames * joints * 4 and * 3".into(),
        ));
    }
    let frame = |gr: &[f64], gp: &[f64], lr: &mut [f64], lt: &mut [f64]| {
        for i in 0..j {
            let g: Quat = [gr[4 * i], gr[4 * i + 1], gr[4 * i + 2], gr[4 * i + 3]];
            let p = parents[i];
            if p < 0 {
                lr[4 * i..4 * i + 4].copy_from_slice(&g);
                lt[3 * i..3 * i + 3].copy_from_slice(&gp[3 * i..3 * i + 3]);
            } else {
                let p = p as usize;
                let gpar: Quat = [gr[4 * p], gr[4 * p + 1], gr[4 * p + 2], gr[4 * p + 3]];
                let l = quaternion::mul(&quaternion::conj(&gpar), &g);
                let d = [
                    gp[3 * i] - gp[3 * p],
                    gp[3 * i + 1] - gp[3 * p + 1],
                    gp[3 * i + 2] - gp[3 * p + 2],
                ];
                lr[4 * i..4 * i + 4].copy_from_slice(&l);
                lt[3 * i..3 * i + 3].copy_from_slice(&quaternion::rotate_inverse(&gpar, &d));
            }
        }
    };
    rotations
        .par_chunks(4 * j)
        .zip(positions.par_chunks(3 * j))
        .zip(
            local_rotations
                .par_chunks_mut(4 * j)
                .zip(local_translations.par_chunks_mut(3 * j)),
        )
        .with_min_len(FRAMES_PER_TASK)
        .for_each(|((gr, gp), (lr, lt))| frame(gr, gp, lr, lt));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotvec;

    #[test]
    fn two_bone_arm() {
        // root at (1, 0, 0) rotated 90 deg about z; child offset (1, 0, 0); grandchild
        // offset (0, 2, 0) with the child rotated 90 deg about z too.
        let parents = [-1, 0, 1];
        let offsets = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0, 0.0];
        let qz = rotvec::to_quat(&[0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let rots = [qz, qz, quaternion::IDENTITY].concat();
        let mut pos = vec![0.0; 9];
        let mut rot = vec![0.0; 12];
        forward_kinematics(&parents, &offsets, &rots, None, &mut pos, &mut rot).unwrap();
        // child: (1,0,0) + Rz90 (1,0,0) = (1,1,0); grandchild: + Rz180 (0,2,0) = (1,-1,0)
        let want = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0, -1.0, 0.0];
        for k in 0..9 {
            assert!((pos[k] - want[k]).abs() < 1e-15, "{pos:?}");
        }
        let mut lr = vec![0.0; 12];
        let mut lt = vec![0.0; 9];
        inverse_kinematics_local(&parents, &rot, &pos, &mut lr, &mut lt).unwrap();
        for k in 0..9 {
            assert!((lt[k] - offsets[k]).abs() < 1e-15);
        }
        for k in 0..12 {
            assert!((lr[k] - rots[k]).abs() < 1e-15);
        }
    }

    #[test]
    fn rejects_unordered_parents() {
        assert!(check_parents(&[-1, 2, 0]).is_err());
        assert!(check_parents(&[0]).is_err());
        assert!(check_parents(&[-1, -1, 1]).is_ok());
    }
}
