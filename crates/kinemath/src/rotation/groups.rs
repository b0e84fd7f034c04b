//! The finite rotation groups of `Rotation.create_group`: icosahedral, octahedral,
//! tetrahedral, dihedral and cyclic, their elements listed in scipy's order.

use crate::error::{Error, Result};
use crate::quaternion;
use crate::rotvec;
use crate::Quat;
use std::f64::consts::PI;

/// The kind of a finite rotation group.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// The icosahedral group `I` (60 rotations).
    Icosahedral,
    /// The octahedral group `O` (24 rotations).
    Octahedral,
    /// The tetrahedral group `T` (12 rotations).
    Tetrahedral,
    /// The dihedral group `Dn` (`2n` rotations).
    Dihedral,
    /// The cyclic group `Cn` (`n` rotations).
    Cyclic,
}

/// The elements of a finite rotation group as unit quaternions, in scipy's order:
/// `I`, `O`, `T` about the coordinate axes (the `[x, y, z, w]` quaternions with
/// components `0`, `1/2`, `1/sqrt 2`, `1/(2 phi)`, `phi/2` of Conway and Smith; `order`
/// and `axis` are ignored), `Cn` the rotations by `2 pi k / n` about `axis` (0, 1, 2
/// for x, y, z), `Dn` those and the `n` half turns about the axes at angles
/// `pi k / n` in the plane perpendicular to `axis`. An order of 0 is an error
/// (`Dn`, `Cn`).
///
/// # Examples
///
/// ```
/// use kinemath::rotation::{group, Group};
/// assert_eq!(group(Group::Octahedral, 1, 2).unwrap().len(), 24);
/// let c4 = group(Group::Cyclic, 4, 2).unwrap();
/// assert!((c4[1][2] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
/// ```
pub fn group(kind: Group, order: usize, axis: usize) -> Result<Vec<Quat>> {
    let raw = match kind {
        Group::Icosahedral => [tetrahedral(), icosahedral_rest()].concat(),
        Group::Octahedral => [tetrahedral(), octahedral_rest()].concat(),
        Group::Tetrahedral => tetrahedral(),
        Group::Dihedral | Group::Cyclic => {
            if order == 0 {
                return Err(Error::InvalidArgument("Group order must be positive".into()));
            }
            if axis > 2 {
                return Err(Error::InvalidArgument(format!("axis must be 0, 1 or 2, got {axis}")));
            }
            return Ok(if kind == Group::Cyclic {
                cyclic(order, axis)
            } else {
                dihedral(order, axis)
            });
        }
    };
    Ok(raw.iter().map(|q| quaternion::normalize_flagged(q).0).collect())
}

/// The identity, the half turns about the axes, and the eight thirds of a turn about
/// the cube diagonals `(+-1/2, +-1/2, +-1/2, +-1/2)`.
fn tetrahedral() -> Vec<Quat> {
    let mut q = vec![
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    let c = 0.5;
    for sw in [1.0, -1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                q.push([c, sy * c, sz * c, sw * c]);
            }
        }
    }
    q
}

/// The quarter turns about the coordinate axes and the half turns about the face
/// diagonals.
fn octahedral_rest() -> Vec<Quat> {
    let c = 2f64.sqrt() / 2.0;
    vec![
        [c, 0.0, 0.0, c],
        [0.0, c, 0.0, c],
        [0.0, 0.0, c, c],
        [0.0, 0.0, -c, c],
        [0.0, -c, 0.0, c],
        [-c, 0.0, 0.0, c],
        [0.0, c, c, 0.0],
        [0.0, -c, c, 0.0],
        [c, 0.0, c, 0.0],
        [-c, 0.0, c, 0.0],
        [c, c, 0.0, 0.0],
        [-c, c, 0.0, 0.0],
    ]
}

/// The 48 even permutations of `(1/2, 1/(2 phi), phi/2, 0)` with signs, first
/// component positive, in scipy's order: each template fixes the positions and the
/// signs but that of its last non-zero entry, which takes both.
fn icosahedral_rest() -> Vec<Quat> {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let (a, b, c) = (0.5, 0.5 / phi, phi / 2.0);
    // Each entry: 0 for zero, +-1 for a, +-2 for b, +-3 for c.
    const T: [[i8; 4]; 24] = [
        [1, 2, 3, 0],
        [1, 3, 0, 2],
        [1, -2, 3, 0],
        [1, -3, 0, 2],
        [1, 0, 2, 3],
        [1, 0, -2, 3],
        [2, 1, 0, 3],
        [2, 3, 1, 0],
        [2, -1, 0, 3],
        [2, -3, 1, 0],
        [2, 0, 3, 1],
        [2, 0, -3, 1],
        [3, 1, 2, 0],
        [3, 2, 0, 1],
        [3, -1, 2, 0],
        [3, -2, 0, 1],
        [3, 0, 1, 2],
        [3, 0, -1, 2],
        [0, 1, 3, 2],
        [0, 1, -3, 2],
        [0, 2, 1, 3],
        [0, 2, -1, 3],
        [0, 3, 2, 1],
        [0, 3, -2, 1],
    ];
    let value = |e: i8| {
        let v = [0.0, a, b, c][e.unsigned_abs() as usize];
        if e < 0 {
            -v
        } else {
            v
        }
    };
    let mut out = Vec::with_capacity(48);
    for t in T {
        let last = (0..4).rev().find(|&i| t[i] != 0).unwrap_or(0);
        for sign in [1.0, -1.0] {
            let mut q = [0.0; 4];
            for i in 0..4 {
                q[i] = if i == last { value(t[i]) * sign } else { value(t[i]) };
            }
            out.push(q);
        }
    }
    out
}

/// The rotations by `2 pi k / n`, `k = 0 .. n`, about coordinate axis `axis`.
fn cyclic(n: usize, axis: usize) -> Vec<Quat> {
    let step = 2.0 * PI / n as f64;
    (0..n)
        .map(|k| {
            let mut r = [0.0; 3];
            r[axis] = k as f64 * step;
            rotvec::to_quat(&r)
        })
        .collect()
}

/// [`cyclic`] and the half turns about the axes at angles `pi k / n` in the plane
/// perpendicular to `axis` (from the next axis towards the one after).
fn dihedral(n: usize, axis: usize) -> Vec<Quat> {
    let step = PI / n as f64;
    let mut q = cyclic(n, axis);
    q.extend((0..n).map(|k| {
        let (s, c) = (k as f64 * step).sin_cos();
        let mut r = [0.0; 3];
        r[(axis + 1) % 3] = PI * c;
        r[(axis + 2) % 3] = PI * s;
        rotvec::to_quat(&r)
    }));
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::support::rotation_angle;

    /// Every product of two elements is an element (to 1e-14 rad).
    fn closed(g: &[Quat]) -> bool {
        g.iter().all(|p| {
            g.iter().all(|q| {
                let r = quaternion::mul(p, q);
                g.iter().any(|e| rotation_angle(e, &r) < 1e-14)
            })
        })
    }

    #[test]
    fn groups_have_their_orders_and_are_closed() {
        for (kind, order, len) in [
            (Group::Icosahedral, 1, 60),
            (Group::Octahedral, 1, 24),
            (Group::Tetrahedral, 1, 12),
            (Group::Dihedral, 5, 10),
            (Group::Cyclic, 7, 7),
        ] {
            for axis in 0..3 {
                let g = group(kind, order, axis).unwrap();
                assert_eq!(g.len(), len, "{kind:?}");
                assert!(closed(&g), "{kind:?} about {axis}");
            }
        }
        assert!(group(Group::Cyclic, 0, 2).is_err());
    }
}
