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
use crate::{Quat, Vec3};

/// Checks that `parents` is in topological order with roots marked `-1`: the one
/// check of a parent list (the Python layer calls it through the bindings too).
///
/// # Errors
/// [`Error::InvalidArgument`] naming the first joint whose parent is neither `-1`
/// nor the index of an earlier joint.
pub fn check_parents(parents: &[i64]) -> Result<()> {
    for (j, &p) in parents.iter().enumerate() {
        if p < -1 || p >= j as i64 {
            return Err(Error::InvalidArgument(format!(
                "`parents[{j}]` = {p}: parents must be -1 (root) or the index of an earlier joint."
            )));
        }
    }
    Ok(())
}

/// Checks a joint index against a skeleton of `n` joints.
fn check_joint(what: &str, j: usize, n: usize) -> Result<()> {
    if j < n {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!("{what}: joint index {j} out of range for {n} joints")))
    }
}

/// The parent of joint `j`, `None` for a root (and for an entry that breaks the
/// topological order, so that walks on unchecked lists still end).
fn parent_of(parents: &[i64], j: usize) -> Option<usize> {
    let p = parents[j];
    (p >= 0 && (p as usize) < j).then_some(p as usize)
}

/// Whether joint `a` is joint `b` or one of its ancestors: the walk up from `b`,
/// which stops early below `a` (ancestors have smaller indices). `false` for indices
/// out of range.
#[must_use]
pub fn is_ancestor(parents: &[i64], a: usize, b: usize) -> bool {
    if b >= parents.len() {
        return false;
    }
    let mut k = b;
    loop {
        if k == a {
            return true;
        }
        match parent_of(parents, k) {
            Some(p) if p >= a => k = p,
            _ => return false,
        }
    }
}

/// The joints from `a` to `b` through their lowest common ancestor, both included:
/// up from `a` to the common ancestor, then down to `b` (`[a]` when `a == b`).
/// `None` when they are in different trees. Walks up from whichever of the two has
/// the larger index (it cannot be the other's ancestor), so it takes the two depths'
/// worth of steps.
///
/// # Errors
/// [`Error::InvalidArgument`] for parents out of order or an index out of range.
///
/// # Examples
/// ```
/// use kinemath::skeleton::path;
/// // 0 is the root, 1 -> 2 one branch, 3 another
/// let parents = [-1, 0, 1, 0];
/// assert_eq!(path(&parents, 2, 3).unwrap(), Some(vec![2, 1, 0, 3]));
/// assert_eq!(path(&[-1, -1], 0, 1).unwrap(), None);
/// ```
pub fn path(parents: &[i64], a: usize, b: usize) -> Result<Option<Vec<usize>>> {
    check_parents(parents)?;
    check_joint("path", a, parents.len())?;
    check_joint("path", b, parents.len())?;
    let (mut i, mut k) = (a, b);
    let (mut up, mut down) = (Vec::new(), Vec::new());
    while i != k {
        let (j, side) = if i > k { (&mut i, &mut up) } else { (&mut k, &mut down) };
        side.push(*j);
        match parent_of(parents, *j) {
            Some(p) => *j = p,
            None => return Ok(None),
        }
    }
    up.push(i);
    up.extend(down.iter().rev());
    Ok(Some(up))
}

/// The joints from `a` down to `b`, both included, when `a` is `b` or an ancestor of
/// it; `None` otherwise ([`path`] joins any two joints of a tree).
///
/// # Errors
/// [`Error::InvalidArgument`] for parents out of order or an index out of range.
pub fn chain(parents: &[i64], a: usize, b: usize) -> Result<Option<Vec<usize>>> {
    check_parents(parents)?;
    check_joint("chain", a, parents.len())?;
    check_joint("chain", b, parents.len())?;
    let (mut out, mut k) = (vec![b], b);
    while k != a {
        match parent_of(parents, k) {
            Some(p) if p >= a => k = p,
            _ => return Ok(None),
        }
        out.push(k);
    }
    out.reverse();
    Ok(Some(out))
}

/// The subtree of joint `j` as a mask over the joints: `j` and its descendants (one
/// pass in topological order: a joint is in it when its parent is).
///
/// # Errors
/// [`Error::InvalidArgument`] for parents out of order or an index out of range.
pub fn subtree(parents: &[i64], j: usize) -> Result<Vec<bool>> {
    check_parents(parents)?;
    check_joint("subtree", j, parents.len())?;
    let mut mask = vec![false; parents.len()];
    mask[j] = true;
    for i in j + 1..parents.len() {
        mask[i] = parent_of(parents, i).is_some_and(|p| mask[p]);
    }
    Ok(mask)
}

/// Checks that a flat buffer of `len` numbers holds an array of `shape`; otherwise
/// [`Error::Shape`] with the shape as Python prints it and the count received.
pub(crate) fn check_shape(what: &'static str, len: usize, shape: &[usize]) -> Result<()> {
    if len == shape.iter().product::<usize>() {
        return Ok(());
    }
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    Err(Error::Shape {
        what,
        expected: format!("({})", dims.join(", ")),
        got: format!("{len} numbers"),
    })
}

/// Checks that an output buffer holds `expected` numbers ([`Error::OutputLength`]).
pub(crate) fn check_output(out: &[f64], expected: usize) -> Result<()> {
    if out.len() == expected {
        Ok(())
    } else {
        Err(Error::OutputLength { expected, got: out.len() })
    }
}

/// Forward kinematics over `F` frames of a `J`-joint skeleton.
///
/// `local_rotations` is `F * J * 4`; `local_translations` is `F * J * 3`, or `None` to
/// use `offsets` (`J * 3`) in every frame. Writes global positions (`F * J * 3`) and
/// global rotations (`F * J * 4`). The result is exactly the chain of products above
/// ([`quaternion::mul`], no normalisation other than that of the inputs: unit local
/// rotations give global ones of unit norm to a few ulps per level), in parallel
/// over blocks of frames ([`crate::batch::per_frame`]). NaN in a joint's input propagates to it and its descendants only.
///
/// # Errors
/// [`Error::InvalidArgument`] for parents out of order ([`check_parents`]);
/// [`Error::Shape`] for buffers of the wrong length (the bindings check numpy shapes
/// first, so these are a Rust caller's errors); [`Error::Length`] when
/// `local_rotations` is not a whole number of frames.
///
/// # Examples
/// ```
/// use kinemath::skeleton::forward_kinematics;
/// // a root rotated 90 degrees about z, a child one unit along x from it
/// let h = std::f64::consts::FRAC_PI_4;
/// let rz90 = [0.0, 0.0, h.sin(), h.cos()];
/// let local = [rz90, [0.0, 0.0, 0.0, 1.0]].concat();
/// let (mut pos, mut rot) = (vec![0.0; 6], vec![0.0; 8]);
/// forward_kinematics(&[-1, 0], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0], &local, None, &mut pos, &mut rot)
///     .unwrap();
/// // the child is at (0, 1, 0)
/// assert!(pos[3].abs() < 1e-15 && (pos[4] - 1.0).abs() < 1e-15 && pos[5].abs() < 1e-15);
/// ```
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
    check_shape("offsets", offsets.len(), &[j, 3])?;
    if j == 0 {
        return Ok(());
    }
    if !local_rotations.len().is_multiple_of(4 * j) {
        return Err(Error::Length {
            what: "local_rotations",
            len: local_rotations.len(),
            width: 4 * j,
        });
    }
    let f = local_rotations.len() / (4 * j);
    if let Some(t) = local_translations {
        check_shape("local_translations", t.len(), &[f, j, 3])?;
    }
    check_output(positions, 3 * j * f)?;
    check_output(rotations, 4 * j * f)?;
    let offsets = offsets.as_chunks::<3>().0;
    let frame = |k: usize, pos: &mut [f64], rot: &mut [f64]| {
        // Whole records: one bounds check per joint and record, not per number.
        let lr = local_rotations[4 * j * k..4 * j * (k + 1)].as_chunks::<4>().0;
        let lt = local_translations
            .map_or(offsets, |t| t[3 * j * k..3 * j * (k + 1)].as_chunks::<3>().0);
        let (rot, pos) = (rot.as_chunks_mut::<4>().0, pos.as_chunks_mut::<3>().0);
        for (i, ((r, t), &p)) in lr.iter().zip(lt).zip(parents).enumerate() {
            if p < 0 {
                rot[i] = *r;
                pos[i] = *t;
            } else {
                let p = p as usize;
                (rot[i], pos[i]) = chain_step(&rot[p], &pos[p], r, t);
            }
        }
    };
    crate::batch::per_frame(j, rotations, positions, |k, rot, pos| frame(k, pos, rot));
    Ok(())
}

/// One link of [`forward_kinematics`]: the global rotation `G = G_p R` and position
/// `p = p_p + G_p t` of a joint whose parent is at `(G_p, p_p)` = `(parent_rotation,
/// parent_position)`, from its local rotation `R` and translation `t`. Every forward
/// kinematics kernel goes through it, so they agree bit for bit.
#[inline(always)]
pub(crate) fn chain_step(
    parent_rotation: &Quat,
    parent_position: &Vec3,
    rotation: &Quat,
    translation: &Vec3,
) -> (Quat, Vec3) {
    let d = quaternion::rotate(parent_rotation, translation);
    let p = parent_position;
    (quaternion::mul(parent_rotation, rotation), [p[0] + d[0], p[1] + d[1], p[2] + d[2]])
}

/// The inverse of [`forward_kinematics`]: local rotations `R_j = G_parent* G_j` and
/// local translations `t_j = G_parent* (p_j - p_parent)` (a root's are its global
/// ones), from global positions (`F * J * 3`) and rotations (`F * J * 4`, unit: the
/// conjugate is the inverse), in the argument order of forward kinematics' outputs.
/// Exact to rounding (one product per joint, no accumulation over the chain).
///
/// # Errors
/// [`Error::InvalidArgument`] for parents out of order; [`Error::Length`] when
/// `rotations` is not a whole number of frames, [`Error::Shape`] when `positions`
/// does not match it, [`Error::OutputLength`] for outputs of the wrong length.
pub fn local_from_global(
    parents: &[i64],
    positions: &[f64],
    rotations: &[f64],
    local_rotations: &mut [f64],
    local_translations: &mut [f64],
) -> Result<()> {
    check_parents(parents)?;
    let j = parents.len();
    if j == 0 {
        return Ok(());
    }
    if !rotations.len().is_multiple_of(4 * j) {
        return Err(Error::Length { what: "rotations", len: rotations.len(), width: 4 * j });
    }
    let f = rotations.len() / (4 * j);
    check_shape("positions", positions.len(), &[f, j, 3])?;
    check_output(local_rotations, 4 * j * f)?;
    check_output(local_translations, 3 * j * f)?;
    let frame = |k: usize, lr: &mut [f64], lt: &mut [f64]| {
        let gr = &rotations[4 * j * k..4 * j * (k + 1)];
        let gp = &positions[3 * j * k..3 * j * (k + 1)];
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
    crate::batch::per_frame(j, local_rotations, local_translations, frame);
    Ok(())
}

/// The rest-pose positions of a skeleton (every local rotation the identity, the
/// offsets as translations): `p_j = p_parent + offset_j`, a root's `offset_j`, as
/// `J * 3` numbers to `out`. Forward kinematics of one identity frame, summed
/// along each chain (one rounding per joint).
///
/// # Errors
/// [`Error::InvalidArgument`] for parents out of order; [`Error::Shape`] for
/// `offsets` not `J * 3` numbers, [`Error::OutputLength`] for `out`.
pub fn rest_positions(parents: &[i64], offsets: &[f64], out: &mut [f64]) -> Result<()> {
    check_parents(parents)?;
    let j = parents.len();
    check_shape("offsets", offsets.len(), &[j, 3])?;
    check_output(out, 3 * j)?;
    for (i, &p) in parents.iter().enumerate() {
        for c in 0..3 {
            let base = if p < 0 { 0.0 } else { out[3 * p as usize + c] };
            out[3 * i + c] = offsets[3 * i + c] + base;
        }
    }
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
        local_from_global(&parents, &pos, &rot, &mut lr, &mut lt).unwrap();
        for k in 0..9 {
            assert!((lt[k] - offsets[k]).abs() < 1e-15);
        }
        for k in 0..12 {
            assert!((lr[k] - rots[k]).abs() < 1e-15);
        }
    }

    #[test]
    fn rest_positions_sum_offsets_along_chains() {
        // two roots; joint 2 hangs from 1, joint 3 from root 0
        let parents = [-1, -1, 1, 0];
        let offsets = [1.0, 2.0, 3.0, 0.5, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0];
        let mut out = vec![0.0; 12];
        rest_positions(&parents, &offsets, &mut out).unwrap();
        let want = [1.0, 2.0, 3.0, 0.5, 0.0, 0.0, 0.5, 1.0, 0.0, 1.0, 2.0, 2.0];
        assert_eq!(out, want);
        assert_eq!(
            rest_positions(&parents, &offsets[..9], &mut out),
            Err(Error::Shape {
                what: "offsets",
                expected: "(4, 3)".into(),
                got: "9 numbers".into()
            })
        );
    }

    #[test]
    fn paths_chains_and_subtrees_by_hand() {
        // 0 root; 1 -> 2 -> 3 one branch; 4 -> 5 another; 6 a second root
        let parents = [-1, 0, 1, 2, 0, 4, -1];
        assert_eq!(path(&parents, 3, 5).unwrap(), Some(vec![3, 2, 1, 0, 4, 5]));
        assert_eq!(path(&parents, 5, 3).unwrap(), Some(vec![5, 4, 0, 1, 2, 3]));
        assert_eq!(path(&parents, 1, 3).unwrap(), Some(vec![1, 2, 3]));
        assert_eq!(path(&parents, 3, 1).unwrap(), Some(vec![3, 2, 1]));
        assert_eq!(path(&parents, 2, 2).unwrap(), Some(vec![2]));
        assert_eq!(path(&parents, 3, 6).unwrap(), None);
        assert!(path(&parents, 0, 7).is_err());
        assert!(path(&[-1, 2, 0], 0, 1).is_err());
        assert_eq!(chain(&parents, 0, 3).unwrap(), Some(vec![0, 1, 2, 3]));
        assert_eq!(chain(&parents, 4, 4).unwrap(), Some(vec![4]));
        assert_eq!(chain(&parents, 3, 0).unwrap(), None);
        assert_eq!(chain(&parents, 1, 5).unwrap(), None);
        assert_eq!(chain(&parents, 6, 3).unwrap(), None);
        assert!(is_ancestor(&parents, 0, 5) && is_ancestor(&parents, 5, 5));
        assert!(!is_ancestor(&parents, 1, 5) && !is_ancestor(&parents, 5, 0));
        assert!(!is_ancestor(&parents, 0, 9));
        let f =
            |m: Vec<bool>| m.iter().enumerate().filter(|x| *x.1).map(|x| x.0).collect::<Vec<_>>();
        assert_eq!(f(subtree(&parents, 1).unwrap()), vec![1, 2, 3]);
        assert_eq!(f(subtree(&parents, 0).unwrap()), vec![0, 1, 2, 3, 4, 5]);
        assert_eq!(f(subtree(&parents, 6).unwrap()), vec![6]);
        assert!(subtree(&parents, 7).is_err());
    }

    #[test]
    fn rejects_unordered_parents() {
        assert_eq!(
            check_parents(&[-1, 2, 0]).unwrap_err().to_string(),
            "`parents[1]` = 2: parents must be -1 (root) or the index of an earlier joint."
        );
        assert!(check_parents(&[-1, 2, 0]).is_err());
        assert!(check_parents(&[0]).is_err());
        assert!(check_parents(&[-1, -1, 1]).is_ok());
    }
}
