//! Inverse kinematics: the joint rotations that bring end effectors to targets.
//!
//! The skeleton is that of [`crate::skeleton`]: joints in topological order, local
//! rotations `L_j` and local translations `t_j`, and forward kinematics
//! `G_j = G_parent L_j`, `p_j = p_parent + G_parent t_j`. A [`Problem`] names
//!
//! - the end effectors, each with a position target and optionally an orientation
//!   target (weights per effector);
//! - the joints that may turn (their local rotations are the unknowns);
//! - optionally a fixed joint, whose global frame (position and orientation) stays
//!   where it is. Without one, the roots keep their translations. With one that is not
//!   a root, the chain runs through the root: turning a joint on the path from the root
//!   to the fixed joint swings the rest of the body about it, and the root's rotation
//!   and translation follow (re-rooting, as for a planted foot);
//! - optional joint limits: a hinge (rotation about one axis within an angle range) or
//!   a swing cone with a twist range, on the local rotation.
//!
//! Three solvers share this model ([`Method`]): cyclic coordinate descent, FABRIK
//! (on positions, turned back into joint rotations so that bone lengths stay exact),
//! and damped least squares (Levenberg-Marquardt on the analytic [`Problem::jacobian`]).
//! Every solver only ever composes rotations with the skeleton's offsets, so bone
//! lengths are those of the input to rounding. Unreachable targets are approached as
//! far as the chain allows and the miss is reported; a target on a pivot, a zero-length
//! bone or a chain that cannot move at all give a finite result and a report.

use crate::batch;
use crate::error::{Error, Result};
use crate::skeleton::check_parents;
use crate::{eigen, matrix, motion, quaternion, rotvec, vector, Quat, Vec3};

/// The solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Cyclic coordinate descent: each joint in turn, from the effectors towards the
    /// fixed side, takes the rotation that best aligns what it moves with the targets
    /// (the exact minimal rotation for one position target, Wahba's problem otherwise).
    Ccd,
    /// Forward and backward reaching on the joint positions of each effector's path,
    /// turned back into rotations joint by joint; orientation targets get one
    /// coordinate-descent sweep after each pass.
    Fabrik,
    /// Damped least squares (Levenberg-Marquardt with Nielsen's damping update) on the
    /// analytic Jacobian; quadratic convergence near the solution, and the
    /// least-squares pose for unreachable targets.
    Dls,
}

/// A limit on a joint's local rotation `L`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Limit {
    /// `L` is a rotation about `axis` (in the joint's frame) by an angle in
    /// `[min, max]` (radians, within `[-pi, pi]`).
    Hinge { axis: Vec3, min: f64, max: f64 },
    /// `L = swing * twist`: the twist about `axis` within `[twist_min, twist_max]`, the
    /// swing (a rotation about an axis perpendicular to `axis`) at most `swing` radians.
    Cone { axis: Vec3, swing: f64, twist_min: f64, twist_max: f64 },
}

/// An end effector: a joint and the weights of its position and orientation errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effector {
    pub joint: usize,
    pub position_weight: f64,
    pub orientation_weight: f64,
}

/// How to solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    pub method: Method,
    /// Converged when every position error is at most this (units of the offsets).
    pub tolerance: f64,
    /// ... and every orientation error at most this (radians).
    pub angle_tolerance: f64,
    /// Iterations at most: sweeps for CCD and FABRIK, steps for DLS.
    pub max_iterations: usize,
    /// In a batch, start each frame from the previous frame's solution (temporal
    /// coherence) rather than from its own input pose.
    pub from_previous: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::Dls,
            tolerance: 1e-6,
            angle_tolerance: 1e-6,
            max_iterations: 100,
            from_previous: false,
        }
    }
}

/// What a solve reached.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Per effector `|p_e - target_e|` (0 for effectors without a position weight).
    pub position_error: Vec<f64>,
    /// Per effector, the angle of `target_e^-1 G_e` in `[0, pi]` (0 without an
    /// orientation target).
    pub angle_error: Vec<f64>,
    pub iterations: usize,
    pub converged: bool,
}

/// A joint whose local rotation is an unknown.
#[derive(Clone, Copy, Debug)]
struct Dof {
    joint: usize,
    parent: Option<usize>,
    /// On the path from the root to the fixed joint: turning it moves the rest of its
    /// tree (everything outside its subtree) and keeps its own frame.
    reversed: bool,
    limit: Option<Limit>,
}

/// An inverse-kinematics problem over a skeleton (see the module docs); solve it for
/// any number of poses with [`Problem::solve_batch`].
#[derive(Clone, Debug)]
pub struct Problem {
    parents: Vec<i64>,
    fixed: Option<usize>,
    effectors: Vec<Effector>,
    dofs: Vec<Dof>,
    /// Joints whose global frames the solve needs, in topological order.
    relevant: Vec<usize>,
    /// `moves[d * E + e]`: turning dof `d` moves effector `e`.
    moves: Vec<bool>,
    /// Per effector, the dofs on its path from the fixed side, in order (FABRIK).
    paths: Vec<Vec<usize>>,
    tree_root: Vec<usize>,
    /// The root of the fixed joint's tree, when some moving joint swings it.
    moving_root: Option<usize>,
}

fn unit_axis(axis: &Vec3, joint: usize) -> Result<Vec3> {
    vector::normalize(axis).map_err(|_| Error::ZeroNorm { what: "limit axis", index: joint })
}

impl Problem {
    /// Builds a problem. `movable[j]` says whether joint `j` may turn (length `J`);
    /// `limits` is empty or has one entry per joint.
    pub fn new(
        parents: &[i64],
        movable: &[bool],
        fixed: Option<usize>,
        effectors: &[Effector],
        limits: &[Option<Limit>],
    ) -> Result<Problem> {
        check_parents(parents)?;
        let n = parents.len();
        if movable.len() != n {
            return Err(Error::Shape {
                what: "movable",
                expected: format!("({n},)"),
                got: format!("({},)", movable.len()),
            });
        }
        if !limits.is_empty() && limits.len() != n {
            return Err(Error::Shape {
                what: "limits",
                expected: format!("({n},)"),
                got: format!("({},)", limits.len()),
            });
        }
        if effectors.is_empty() {
            return Err(Error::InvalidArgument("IK needs at least one end effector".into()));
        }
        for (i, e) in effectors.iter().enumerate() {
            if e.joint >= n {
                return Err(Error::InvalidArgument(format!(
                    "effector {i}: joint index {} out of range for {n} joints",
                    e.joint
                )));
            }
            let ok = |w: f64| w.is_finite() && w >= 0.0;
            if !ok(e.position_weight) || !ok(e.orientation_weight) {
                return Err(Error::InvalidArgument(format!(
                    "effector {i}: weights must be finite and non-negative, got {} and {}",
                    e.position_weight, e.orientation_weight
                )));
            }
        }
        if let Some(f) = fixed {
            if f >= n {
                return Err(Error::InvalidArgument(format!(
                    "fixed joint index {f} out of range for {n} joints"
                )));
            }
        }
        let mut lims: Vec<Option<Limit>> = vec![None; n];
        for (j, l) in limits.iter().enumerate() {
            lims[j] = match *l {
                None => None,
                Some(Limit::Hinge { axis, min, max }) => {
                    if !(min <= max && min >= -std::f64::consts::PI && max <= std::f64::consts::PI)
                    {
                        return Err(Error::InvalidArgument(format!(
                            "joint {j}: hinge range must satisfy -pi <= min <= max <= pi, got [{min}, {max}]"
                        )));
                    }
                    Some(Limit::Hinge { axis: unit_axis(&axis, j)?, min, max })
                }
                Some(Limit::Cone { axis, swing, twist_min, twist_max }) => {
                    let pi = std::f64::consts::PI;
                    if !(swing >= 0.0
                        && twist_min <= twist_max
                        && twist_min >= -pi
                        && twist_max <= pi)
                    {
                        return Err(Error::InvalidArgument(format!(
                            "joint {j}: cone limit needs swing >= 0 and -pi <= twist_min <= twist_max <= pi, got swing {swing}, twist [{twist_min}, {twist_max}]"
                        )));
                    }
                    Some(Limit::Cone { axis: unit_axis(&axis, j)?, swing, twist_min, twist_max })
                }
            };
        }

        let parent = |j: usize| -> Option<usize> {
            let p = parents[j];
            (p >= 0).then_some(p as usize)
        };
        let mut tree_root = vec![0; n];
        for j in 0..n {
            tree_root[j] = parent(j).map_or(j, |p| tree_root[p]);
        }
        // `anc(a, b)`: a is an ancestor of b or b itself.
        let anc = |a: usize, b: usize| {
            let mut k = Some(b);
            while let Some(x) = k {
                if x == a {
                    return true;
                }
                if x < a {
                    return false;
                }
                k = parent(x);
            }
            false
        };
        let mut relevant = vec![false; n];
        let mark = |j: usize, relevant: &mut Vec<bool>| {
            let mut k = Some(j);
            while let Some(x) = k {
                if relevant[x] {
                    break;
                }
                relevant[x] = true;
                k = parent(x);
            }
        };
        for e in effectors {
            mark(e.joint, &mut relevant);
        }
        if let Some(f) = fixed {
            mark(f, &mut relevant);
        }
        let ne = effectors.len();
        let moved_by = |j: usize, reversed: bool, e: usize| -> bool {
            let ej = effectors[e].joint;
            if tree_root[ej] != tree_root[j] {
                return false;
            }
            if reversed {
                !anc(j, ej)
            } else {
                anc(j, ej)
            }
        };
        // Each effector's path from the fixed side: up from the fixed joint (or the
        // tree's root) to the common ancestor, then down to the effector.
        let mut dofs: Vec<Dof> = Vec::new();
        let mut dof_of = vec![usize::MAX; n];
        let mut paths = Vec::with_capacity(ne);
        for (ei, e) in effectors.iter().enumerate() {
            let mut down = Vec::new(); // effector .. common ancestor (exclusive)
            let mut k = Some(e.joint);
            let base = fixed.filter(|&f| tree_root[f] == tree_root[e.joint]);
            while let Some(x) = k {
                if base.is_some_and(|f| anc(x, f)) {
                    break;
                }
                down.push(x);
                k = parent(x);
            }
            let mut up = Vec::new(); // fixed joint .. common ancestor (inclusive)
            if let Some(f) = base {
                let mut k = Some(f);
                while let Some(x) = k {
                    up.push(x);
                    if anc(x, e.joint) {
                        break;
                    }
                    k = parent(x);
                }
            }
            let mut path = Vec::new();
            let order = up.iter().map(|&j| (j, true)).chain(down.iter().rev().map(|&j| (j, false)));
            for (j, reversed) in order {
                if !movable[j] || !moved_by(j, reversed, ei) {
                    continue;
                }
                if dof_of[j] == usize::MAX {
                    dof_of[j] = dofs.len();
                    dofs.push(Dof { joint: j, parent: parent(j), reversed, limit: lims[j] });
                }
                path.push(dof_of[j]);
            }
            paths.push(path);
        }
        let mut moves = vec![false; dofs.len() * ne];
        for (d, dof) in dofs.iter().enumerate() {
            for e in 0..ne {
                moves[d * ne + e] = moved_by(dof.joint, dof.reversed, e);
            }
        }
        let moving_root = fixed
            .filter(|_| dofs.iter().any(|d| d.reversed && d.parent.is_some()))
            .map(|f| tree_root[f]);
        Ok(Problem {
            moving_root,
            parents: parents.to_vec(),
            fixed,
            effectors: effectors.to_vec(),
            dofs,
            relevant: (0..n).filter(|&j| relevant[j]).collect(),
            moves,
            paths,
            tree_root,
        })
    }

    /// The joints whose rotations the solve may change, in the order of the
    /// Jacobian's column blocks.
    #[must_use]
    pub fn moving_joints(&self) -> Vec<usize> {
        self.dofs.iter().map(|d| d.joint).collect()
    }

    /// Columns of the Jacobian per moving joint: 1 for a hinge, 3 otherwise.
    fn width(&self, d: usize) -> usize {
        match self.dofs[d].limit {
            Some(Limit::Hinge { .. }) => 1,
            _ => 3,
        }
    }

    fn check_pose(&self, rotations: &[f64], translations: &[f64], frames: usize) -> Result<()> {
        let n = self.parents.len();
        if rotations.len() != frames * n * 4 {
            return Err(Error::Shape {
                what: "local_rotations",
                expected: format!("({frames}, {n}, 4)"),
                got: format!("{} numbers", rotations.len()),
            });
        }
        if translations.len() != frames * n * 3 {
            return Err(Error::Shape {
                what: "local_translations",
                expected: format!("({frames}, {n}, 3)"),
                got: format!("{} numbers", translations.len()),
            });
        }
        if let Some(i) = rotations.iter().chain(translations.iter()).position(|x| !x.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "IK needs a finite pose; found {} at position {i} of the pose",
                rotations.iter().chain(translations.iter()).nth(i).copied().unwrap_or(f64::NAN)
            )));
        }
        Ok(())
    }

    fn check_targets(
        &self,
        positions: &[f64],
        orientations: Option<&[f64]>,
        frames: usize,
    ) -> Result<()> {
        let ne = self.effectors.len();
        if positions.len() != frames * ne * 3 {
            return Err(Error::Shape {
                what: "target_positions",
                expected: format!("({frames}, {ne}, 3)"),
                got: format!("{} numbers", positions.len()),
            });
        }
        if let Some(o) = orientations {
            if o.len() != frames * ne * 4 {
                return Err(Error::Shape {
                    what: "target_orientations",
                    expected: format!("({frames}, {ne}, 4)"),
                    got: format!("{} numbers", o.len()),
                });
            }
            if o.iter().any(|x| !x.is_finite()) {
                return Err(Error::InvalidArgument(
                    "IK targets must be finite (target_orientations)".into(),
                ));
            }
            for (i, q) in o.chunks_exact(4).enumerate() {
                if q.iter().all(|&x| x == 0.0) {
                    return Err(Error::ZeroNormQuaternion { index: i });
                }
            }
        }
        if positions.iter().any(|x| !x.is_finite()) {
            return Err(Error::InvalidArgument(
                "IK targets must be finite (target_positions)".into(),
            ));
        }
        Ok(())
    }

    /// Solves `F` poses in place: `rotations` `F * J * 4` (unit `[x, y, z, w]`) and
    /// `translations` `F * J * 3` (the local translations; only the fixed joint's root
    /// changes, and only when a moving joint swings it), with targets `F * E * 3` and,
    /// optionally, `F * E * 4` (used where the effector's orientation weight is
    /// positive); one report per frame. Frames are solved in
    /// parallel; with [`Options::from_previous`] each frame starts from the previous
    /// frame's solution (re-anchored at its own fixed joint), so frames are split into
    /// one contiguous run per thread.
    pub fn solve_batch(
        &self,
        options: &Options,
        rotations: &mut [f64],
        translations: &mut [f64],
        target_positions: &[f64],
        target_orientations: Option<&[f64]>,
    ) -> Result<Vec<Report>> {
        let n = self.parents.len();
        let ne = self.effectors.len();
        let frames = if n == 0 { 0 } else { rotations.len() / (4 * n) };
        self.check_pose(rotations, translations, frames)?;
        self.check_targets(target_positions, target_orientations, frames)?;
        if frames == 0 {
            return Ok(Vec::new());
        }
        let per_task = if options.from_previous {
            frames.div_ceil(rayon::current_num_threads().max(1))
        } else {
            16
        };
        let mut reports: Vec<Option<Report>> = vec![None; frames];
        let run = |first: usize, rot: &mut [f64], tr: &mut [f64], rep: &mut [Option<Report>]| {
            let mut previous: Option<Vec<Quat>> = None;
            for (k, ((r, t), out)) in rot
                .chunks_exact_mut(4 * n)
                .zip(tr.chunks_exact_mut(3 * n))
                .zip(rep.iter_mut())
                .enumerate()
            {
                let f = first + k;
                let mut ws = Workspace::new(self, &*r, &*t);
                if let Some(prev) = &previous {
                    ws.warm_start(self, prev);
                }
                let targets = Targets::new(
                    self,
                    &target_positions[f * ne * 3..(f + 1) * ne * 3],
                    target_orientations.map(|o| &o[f * ne * 4..(f + 1) * ne * 4]),
                );
                *out = Some(ws.solve(self, options, &targets));
                ws.write(self, r, t);
                if options.from_previous {
                    previous = Some(ws.l.clone());
                }
            }
        };
        if frames * self.dofs.len().max(1) < 64 {
            run(0, rotations, translations, &mut reports);
        } else {
            let pieces = rotations
                .chunks_mut(4 * n * per_task)
                .zip(translations.chunks_mut(3 * n * per_task))
                .zip(reports.chunks_mut(per_task))
                .enumerate();
            batch::in_parallel(pieces, |(c, ((r, t), rep))| run(c * per_task, r, t, rep));
        }
        Ok(reports.into_iter().map(|r| r.expect("every frame solved")).collect())
    }

    /// The Jacobian of the effectors' positions (3 rows each) and, with
    /// `orientation`, their orientations (3 more rows each, as world-frame rotation
    /// vectors) with respect to the moving joints' local rotation increments
    /// `L_j <- L_j exp(delta_j)` (3 columns each, `delta_j` in the joint's frame; 1
    /// column for a hinge, along its axis), at one pose (`J * 4`, `J * 3`). Row-major,
    /// unweighted. Turning a joint on the path to the fixed joint moves the other
    /// side, so its columns have the opposite sign.
    pub fn jacobian(
        &self,
        rotations: &[f64],
        translations: &[f64],
        orientation: bool,
    ) -> Result<(usize, usize, Vec<f64>)> {
        self.check_pose(rotations, translations, 1)?;
        let (r, t) = (rotations.to_vec(), translations.to_vec());
        let ws = Workspace::new(self, &r, &t);
        let rows_per = if orientation { 6 } else { 3 };
        let rows = rows_per * self.effectors.len();
        let cols: usize = (0..self.dofs.len()).map(|d| self.width(d)).sum();
        let mut jac = vec![0.0; rows * cols];
        ws.jacobian_into(self, orientation, &mut jac, cols, None);
        Ok((rows, cols, jac))
    }
}

/// One frame's targets, resolved per effector.
struct Targets {
    positions: Vec<Vec3>,
    orientations: Vec<Option<Quat>>,
}

impl Targets {
    fn new(p: &Problem, positions: &[f64], orientations: Option<&[f64]>) -> Targets {
        let ne = p.effectors.len();
        let positions = (0..ne)
            .map(|e| [positions[3 * e], positions[3 * e + 1], positions[3 * e + 2]])
            .collect();
        let orientations = (0..ne)
            .map(|e| {
                let o = orientations?;
                if p.effectors[e].orientation_weight <= 0.0 {
                    return None;
                }
                let q = [o[4 * e], o[4 * e + 1], o[4 * e + 2], o[4 * e + 3]];
                quaternion::normalize(&q).ok()
            })
            .collect();
        Targets { positions, orientations }
    }
}

/// The local and global pose of one frame while it is solved.
struct Workspace {
    l: Vec<Quat>,
    t: Vec<Vec3>,
    g: Vec<Quat>,
    p: Vec<Vec3>,
    /// The fixed joint's global frame in the input pose.
    anchor: Option<(Quat, Vec3)>,
    /// Scratch: the proposed local rotation per dof during a DLS step.
    pending: Vec<Quat>,
}

/// The rotation angle in `[0, pi]` of `p^-1 q` (unit quaternions).
fn angle_between(p: &Quat, q: &Quat) -> f64 {
    let d = quaternion::mul(&quaternion::conj(p), q);
    2.0 * vector::norm(&[d[0], d[1], d[2]]).atan2(d[3].abs())
}

/// `q = swing * twist` with `twist` about the unit `axis` applied first (the
/// joint-limit convention): the twist of [`motion::swing_twist`], and
/// `swing = q twist*` (the same angle as that function's swing, which is applied first).
fn swing_twist(q: &Quat, axis: &Vec3) -> (Quat, Quat) {
    let (twist, _) = motion::swing_twist(q, axis);
    (quaternion::mul_normalized(q, &quaternion::conj(&twist)), twist)
}

/// The signed angle in `(-pi, pi]` of a rotation `q` about the unit `axis`, for `q`
/// already about that axis (or its twist part).
fn angle_about(q: &Quat, axis: &Vec3) -> f64 {
    let s = vector::dot(&[q[0], q[1], q[2]], axis);
    let (s, w) = if q[3] < 0.0 { (-s, -q[3]) } else { (s, q[3]) };
    2.0 * s.atan2(w)
}

fn about(axis: &Vec3, angle: f64) -> Quat {
    rotvec::to_quat(&vector::scale(axis, angle))
}

/// `q` projected onto the set `limit` allows (nearest in the swing and twist angles).
fn apply_limit(q: &Quat, limit: &Limit) -> Quat {
    match *limit {
        Limit::Hinge { axis, min, max } => {
            let (_, twist) = swing_twist(q, &axis);
            about(&axis, angle_about(&twist, &axis).clamp(min, max))
        }
        Limit::Cone { axis, swing, twist_min, twist_max } => {
            let (sw, tw) = swing_twist(q, &axis);
            let tw = about(&axis, angle_about(&tw, &axis).clamp(twist_min, twist_max));
            let v = [sw[0], sw[1], sw[2]];
            let vn = vector::norm(&v);
            let angle = 2.0 * vn.atan2(sw[3].abs());
            let sw = if angle > swing && vn > 0.0 {
                let s = if sw[3] < 0.0 { -1.0 / vn } else { 1.0 / vn };
                about(&vector::scale(&v, s), swing)
            } else {
                sw
            };
            quaternion::mul_normalized(&sw, &tw)
        }
    }
}

/// The rotation `W` minimising `sum w_k |W a_k - b_k|^2` (Wahba's problem; Kabsch by
/// SVD). Pairs with a zero vector carry no direction and are skipped; `None` when
/// nothing is left to align.
fn best_rotation(pairs: &[(Vec3, Vec3, f64)]) -> Option<Quat> {
    let useful: Vec<&(Vec3, Vec3, f64)> = pairs
        .iter()
        .filter(|(a, b, w)| *w > 0.0 && vector::norm(a) > 0.0 && vector::norm(b) > 0.0)
        .collect();
    match useful.as_slice() {
        [] => None,
        [(a, b, _)] => vector::rotation_between(a, b).ok(),
        _ => {
            // B = sum w b a^T; W = U diag(1, 1, det(U V^T)) V^T.
            let mut bm = [[0.0; 3]; 3];
            for (a, b, w) in &useful {
                for r in 0..3 {
                    for c in 0..3 {
                        bm[r][c] += w * b[r] * a[c];
                    }
                }
            }
            let (mut u, _, v) = eigen::svd3(&bm);
            if matrix::determinant(&u) * matrix::determinant(&v) < 0.0 {
                for row in u.iter_mut() {
                    row[2] = -row[2];
                }
            }
            let q = quaternion::from_matrix(&matrix::mul(&u, &matrix::transpose(&v)));
            q.iter().all(|x| x.is_finite()).then_some(q)
        }
    }
}

/// Solves `(A + mu I) x = g` for symmetric positive semi-definite `A` (`n x n`,
/// row-major) by Cholesky; `None` if it is not positive definite.
fn solve_damped(a: &[f64], mu: f64, g: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut c = a.to_vec();
    for i in 0..n {
        c[i * n + i] += mu;
    }
    for j in 0..n {
        let mut d = c[j * n + j];
        for k in 0..j {
            d -= c[j * n + k] * c[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        c[j * n + j] = d;
        for i in j + 1..n {
            let mut s = c[i * n + j];
            for k in 0..j {
                s -= c[i * n + k] * c[j * n + k];
            }
            c[i * n + j] = s / d;
        }
    }
    let mut y = g.to_vec();
    for i in 0..n {
        for k in 0..i {
            y[i] -= c[i * n + k] * y[k];
        }
        y[i] /= c[i * n + i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            y[i] -= c[k * n + i] * y[k];
        }
        y[i] /= c[i * n + i];
    }
    y.iter().all(|x| x.is_finite()).then_some(y)
}

impl Workspace {
    fn new(p: &Problem, rotations: &[f64], translations: &[f64]) -> Workspace {
        let n = p.parents.len();
        let l = (0..n)
            .map(|j| {
                let q = [
                    rotations[4 * j],
                    rotations[4 * j + 1],
                    rotations[4 * j + 2],
                    rotations[4 * j + 3],
                ];
                quaternion::normalize(&q).unwrap_or(quaternion::IDENTITY)
            })
            .collect();
        let t = (0..n)
            .map(|j| [translations[3 * j], translations[3 * j + 1], translations[3 * j + 2]])
            .collect();
        let mut ws = Workspace {
            l,
            t,
            g: vec![quaternion::IDENTITY; n],
            p: vec![[0.0; 3]; n],
            anchor: None,
            pending: vec![quaternion::IDENTITY; p.dofs.len()],
        };
        ws.fk(p);
        ws.anchor = p.fixed.map(|f| (ws.g[f], ws.p[f]));
        ws
    }

    /// Writes the solution back: the moving joints' rotations and the roots'
    /// translations (the rest is unchanged).
    fn write(&self, p: &Problem, rotations: &mut [f64], translations: &mut [f64]) {
        for d in &p.dofs {
            let j = d.joint;
            rotations[4 * j..4 * j + 4].copy_from_slice(&self.l[j]);
        }
        if let Some(r) = p.moving_root {
            rotations[4 * r..4 * r + 4].copy_from_slice(&self.l[r]);
            translations[3 * r..3 * r + 3].copy_from_slice(&self.t[r]);
        }
    }

    /// Forward kinematics over the joints the solve needs.
    fn fk(&mut self, p: &Problem) {
        for &j in &p.relevant {
            match p.parents[j] {
                k if k < 0 => {
                    self.g[j] = self.l[j];
                    self.p[j] = self.t[j];
                }
                k => {
                    let k = k as usize;
                    self.g[j] = quaternion::mul(&self.g[k], &self.l[j]);
                    let d = quaternion::rotate(&self.g[k], &self.t[j]);
                    self.p[j] = vector::add(&self.p[k], &d);
                }
            }
        }
    }

    /// Moves the fixed joint's tree rigidly (through its root) so that the fixed joint
    /// has its input frame again: removes rounding drift, and places a warm start.
    fn reanchor(&mut self, p: &Problem) {
        let (Some(f), Some(r), Some((g0, p0))) = (p.fixed, p.moving_root, self.anchor) else {
            return;
        };
        // T = G_f0 G_f^-1 as a rigid motion: x -> p0 + W (x - p_f).
        let w = quaternion::mul_normalized(&g0, &quaternion::conj(&self.g[f]));
        let pf = self.p[f];
        self.l[r] = quaternion::mul_normalized(&w, &self.l[r]);
        self.t[r] = vector::add(&p0, &quaternion::rotate(&w, &vector::sub(&self.t[r], &pf)));
        self.fk(p);
    }

    fn warm_start(&mut self, p: &Problem, previous: &[Quat]) {
        for d in &p.dofs {
            self.l[d.joint] = previous[d.joint];
        }
        self.fk(p);
        self.reanchor(p);
    }

    /// Sets the local rotation of dof `d` (projected on its limit); a reversed dof
    /// swings the rest of its tree about its pivot through the tree's root. Updates
    /// the global pose.
    fn set_local(&mut self, p: &Problem, d: usize, q: Quat) {
        let dof = &p.dofs[d];
        let q = match &dof.limit {
            Some(limit) => apply_limit(&q, limit),
            None => q,
        };
        let j = dof.joint;
        if dof.reversed {
            if let Some(par) = dof.parent {
                // The parent side turns by W = G_j q^-1 G_par^-1 about p_j.
                let w = quaternion::mul_normalized(
                    &quaternion::mul(&self.g[j], &quaternion::conj(&q)),
                    &quaternion::conj(&self.g[par]),
                );
                let r = p.tree_root[j];
                let pj = self.p[j];
                self.l[r] = quaternion::mul_normalized(&w, &self.l[r]);
                self.t[r] =
                    vector::add(&pj, &quaternion::rotate(&w, &vector::sub(&self.t[r], &pj)));
            }
        }
        self.l[j] = q;
        self.fk(p);
    }

    /// Turns what dof `d` moves by the world rotation `w` about its pivot.
    fn turn(&mut self, p: &Problem, d: usize, w: &Quat) {
        let dof = &p.dofs[d];
        let gpar_inv = dof.parent.map_or(quaternion::IDENTITY, |k| quaternion::conj(&self.g[k]));
        let gj = self.g[dof.joint];
        // Normal: G_j' = W G_j. Reversed: the parent side turns by W, G_j stays.
        let wd = if dof.reversed { quaternion::conj(w) } else { *w };
        let q = quaternion::mul_normalized(&quaternion::mul(&gpar_inv, &wd), &gj);
        self.set_local(p, d, q);
    }

    fn errors(&self, p: &Problem, targets: &Targets) -> (Vec<f64>, Vec<f64>) {
        let mut pos = Vec::with_capacity(p.effectors.len());
        let mut ang = Vec::with_capacity(p.effectors.len());
        for (e, eff) in p.effectors.iter().enumerate() {
            let j = eff.joint;
            pos.push(if eff.position_weight > 0.0 {
                vector::norm(&vector::sub(&self.p[j], &targets.positions[e]))
            } else {
                0.0
            });
            ang.push(match targets.orientations[e] {
                Some(q) => angle_between(&q, &self.g[j]),
                None => 0.0,
            });
        }
        (pos, ang)
    }

    /// `1/2 sum` of the weighted squared errors (position, and the rotation vector of
    /// the orientation error): DLS's cost.
    fn cost(&self, p: &Problem, targets: &Targets) -> f64 {
        let mut sum = 0.0;
        for (e, eff) in p.effectors.iter().enumerate() {
            let j = eff.joint;
            let d = vector::sub(&targets.positions[e], &self.p[j]);
            sum += eff.position_weight * vector::dot(&d, &d);
            if let Some(q) = targets.orientations[e] {
                let v = rotvec::from_quat(&quaternion::mul(&q, &quaternion::conj(&self.g[j])));
                sum += eff.orientation_weight * vector::dot(&v, &v);
            }
        }
        0.5 * sum
    }

    /// `L_j <- L_j exp(delta_j)` for every moving joint (`delta` along the hinge axis
    /// for a hinge), projected on the limits. The joints that move their subtree are
    /// set together; those on the path to the fixed joint one at a time, since each
    /// swings the root.
    fn apply_step(&mut self, p: &Problem, step: &[f64]) {
        let mut c0 = 0;
        let mut reversed = false;
        for (d, dof) in p.dofs.iter().enumerate() {
            let delta: Vec3 = match dof.limit {
                Some(Limit::Hinge { axis, .. }) => vector::scale(&axis, step[c0]),
                _ => [step[c0], step[c0 + 1], step[c0 + 2]],
            };
            c0 += p.width(d);
            let q = quaternion::mul_normalized(&self.l[dof.joint], &rotvec::to_quat(&delta));
            if dof.reversed {
                reversed = true;
                // kept for the second pass
                self.pending[d] = q;
            } else {
                self.l[dof.joint] = match &dof.limit {
                    Some(limit) => apply_limit(&q, limit),
                    None => q,
                };
            }
        }
        self.fk(p);
        if reversed {
            for (d, dof) in p.dofs.iter().enumerate() {
                if dof.reversed {
                    let q = self.pending[d];
                    self.set_local(p, d, q);
                }
            }
        }
    }

    fn converged(&self, p: &Problem, targets: &Targets, options: &Options) -> bool {
        self.report(p, targets, options, 0).converged
    }

    fn report(
        &self,
        p: &Problem,
        targets: &Targets,
        options: &Options,
        iterations: usize,
    ) -> Report {
        let (pos, ang) = self.errors(p, targets);
        let converged = pos.iter().all(|&e| e <= options.tolerance)
            && ang.iter().all(|&a| a <= options.angle_tolerance);
        Report { position_error: pos, angle_error: ang, iterations, converged }
    }

    fn solve(&mut self, p: &Problem, options: &Options, targets: &Targets) -> Report {
        let iterations = if p.dofs.is_empty() || self.converged(p, targets, options) {
            0
        } else {
            match options.method {
                Method::Ccd => self.ccd(p, options, targets),
                Method::Fabrik => self.fabrik(p, options, targets),
                Method::Dls => self.dls(p, options, targets),
            }
        };
        self.reanchor(p);
        self.report(p, targets, options, iterations)
    }

    /// The vector pairs dof `d` should align, about its pivot.
    fn pairs(&self, p: &Problem, d: usize, targets: &Targets, out: &mut Vec<(Vec3, Vec3, f64)>) {
        out.clear();
        let ne = p.effectors.len();
        let pivot = self.p[p.dofs[d].joint];
        for (e, eff) in p.effectors.iter().enumerate() {
            if !p.moves[d * ne + e] {
                continue;
            }
            let j = eff.joint;
            if eff.position_weight > 0.0 {
                out.push((
                    vector::sub(&self.p[j], &pivot),
                    vector::sub(&targets.positions[e], &pivot),
                    eff.position_weight,
                ));
            }
            if let Some(q) = targets.orientations[e] {
                let (mc, mt) = (quaternion::to_matrix(&self.g[j]), quaternion::to_matrix(&q));
                for k in 0..3 {
                    out.push((
                        [mc[0][k], mc[1][k], mc[2][k]],
                        [mt[0][k], mt[1][k], mt[2][k]],
                        eff.orientation_weight,
                    ));
                }
            }
        }
    }

    /// One coordinate-descent sweep, from the effectors' side towards the fixed side.
    fn ccd_sweep(&mut self, p: &Problem, targets: &Targets, pairs: &mut Vec<(Vec3, Vec3, f64)>) {
        for d in (0..p.dofs.len()).rev() {
            self.pairs(p, d, targets, pairs);
            if let Some(w) = best_rotation(pairs) {
                self.turn(p, d, &w);
            }
        }
    }

    /// What a coordinate-descent step minimises, summed over the effectors:
    /// `w_p |p_e - target|^2 + w_o sum_k |G_e e_k - target e_k|^2`. No CCD step
    /// increases it, so it measures the sweeping solvers' progress.
    fn progress(&self, p: &Problem, targets: &Targets) -> f64 {
        let mut sum = 0.0;
        for (e, eff) in p.effectors.iter().enumerate() {
            let j = eff.joint;
            if eff.position_weight > 0.0 {
                let d = vector::sub(&self.p[j], &targets.positions[e]);
                sum += eff.position_weight * vector::dot(&d, &d);
            }
            if let Some(q) = targets.orientations[e] {
                // sum_k |(R_e - R_t) e_k|^2 = |R_e - R_t|_F^2 = 4 (1 - (q_e.q_t)^2) * 2
                let c = quaternion::dot(&self.g[j], &q);
                sum += eff.orientation_weight * 8.0 * (1.0 - c * c).max(0.0);
            }
        }
        sum
    }

    /// Whether the sweeping solvers should stop after a sweep that took the progress
    /// measure from `last` to `now`: converged, or no decrease for `PATIENCE` sweeps.
    fn stalled(now: f64, last: &mut f64, idle: &mut usize) -> bool {
        const PATIENCE: usize = 8;
        if now < *last * (1.0 - 1e-12) {
            *last = now;
            *idle = 0;
        } else {
            *idle += 1;
        }
        *idle >= PATIENCE
    }

    fn ccd(&mut self, p: &Problem, options: &Options, targets: &Targets) -> usize {
        let mut pairs = Vec::new();
        let (mut last, mut idle) = (self.progress(p, targets), 0);
        for it in 1..=options.max_iterations {
            self.ccd_sweep(p, targets, &mut pairs);
            // Stalled: an unreachable target, or a limit in the way.
            if self.converged(p, targets, options)
                || Self::stalled(self.progress(p, targets), &mut last, &mut idle)
            {
                return it;
            }
        }
        options.max_iterations
    }

    fn fabrik(&mut self, p: &Problem, options: &Options, targets: &Targets) -> usize {
        let mut pairs = Vec::new();
        let (mut last, mut idle) = (self.progress(p, targets), 0);
        let any_orientation = targets.orientations.iter().any(|o| o.is_some());
        let mut x: Vec<Vec3> = Vec::new();
        for it in 1..=options.max_iterations {
            for (e, eff) in p.effectors.iter().enumerate() {
                let path = &p.paths[e];
                if eff.position_weight <= 0.0 || path.is_empty() {
                    continue;
                }
                // Nodes: the pivots along the path, then the effector.
                x.clear();
                x.extend(path.iter().map(|&d| self.p[p.dofs[d].joint]));
                x.push(self.p[eff.joint]);
                let m = x.len() - 1;
                let len: Vec<f64> =
                    (0..m).map(|k| vector::norm(&vector::sub(&x[k + 1], &x[k]))).collect();
                let base = x[0];
                let toward = |from: &Vec3, to: &Vec3, l: f64, fallback: &Vec3| -> Vec3 {
                    let d = vector::sub(to, from);
                    let n = vector::norm(&d);
                    let u = if n > 0.0 { vector::scale(&d, 1.0 / n) } else { *fallback };
                    vector::add(from, &vector::scale(&u, l))
                };
                // Backward from the target, forward from the base.
                let old = x.clone();
                x[m] = targets.positions[e];
                for k in (0..m).rev() {
                    let fb =
                        vector::normalize(&vector::sub(&old[k], &old[k + 1])).unwrap_or([0.0; 3]);
                    x[k] = toward(&x[k + 1], &x[k], len[k], &fb);
                }
                x[0] = base;
                for k in 0..m {
                    let fb =
                        vector::normalize(&vector::sub(&old[k + 1], &old[k])).unwrap_or([0.0; 3]);
                    x[k + 1] = toward(&x[k], &x[k + 1], len[k], &fb);
                }
                // Back to rotations: each pivot turns its next node onto the solved one.
                for (k, &d) in path.iter().enumerate() {
                    let pivot = self.p[p.dofs[d].joint];
                    let next = if k + 1 < path.len() {
                        self.p[p.dofs[path[k + 1]].joint]
                    } else {
                        self.p[eff.joint]
                    };
                    let (a, b) = (vector::sub(&next, &pivot), vector::sub(&x[k + 1], &pivot));
                    if vector::norm(&a) > 0.0 && vector::norm(&b) > 0.0 {
                        if let Ok(w) = vector::rotation_between(&a, &b) {
                            self.turn(p, d, &w);
                        }
                    }
                }
            }
            if any_orientation {
                self.ccd_sweep(p, targets, &mut pairs);
            }
            if self.converged(p, targets, options)
                || Self::stalled(self.progress(p, targets), &mut last, &mut idle)
            {
                return it;
            }
        }
        options.max_iterations
    }

    /// Weighted residual: per effector `sqrt(w_p) (target - p_e)` and
    /// `sqrt(w_o) log(target G_e^-1)` (world frame).
    fn residual(&self, p: &Problem, targets: &Targets, r: &mut Vec<f64>) {
        r.clear();
        for (e, eff) in p.effectors.iter().enumerate() {
            let j = eff.joint;
            let sp = eff.position_weight.sqrt();
            let d = vector::sub(&targets.positions[e], &self.p[j]);
            r.extend(d.iter().map(|x| sp * x));
            let so = eff.orientation_weight.sqrt();
            match targets.orientations[e] {
                Some(q) => {
                    let v = rotvec::from_quat(&quaternion::mul(&q, &quaternion::conj(&self.g[j])));
                    r.extend(v.iter().map(|x| so * x));
                }
                None => r.extend([0.0; 3]),
            }
        }
    }

    /// The Jacobian (6 rows per effector with `orientation`, else 3; `cols` columns)
    /// into `jac`; with `weights`, rows scaled by the square roots of the weights (and
    /// orientation rows zero where there is no orientation target).
    fn jacobian_into(
        &self,
        p: &Problem,
        orientation: bool,
        jac: &mut [f64],
        cols: usize,
        weights: Option<&Targets>,
    ) {
        jac.iter_mut().for_each(|x| *x = 0.0);
        let ne = p.effectors.len();
        let rows_per = if orientation { 6 } else { 3 };
        let mut c0 = 0;
        for (d, dof) in p.dofs.iter().enumerate() {
            let m = quaternion::to_matrix(&self.g[dof.joint]);
            let pivot = self.p[dof.joint];
            let sign = if dof.reversed { -1.0 } else { 1.0 };
            // World angular velocity per column: sign * G_j u.
            let columns = [
                [m[0][0], m[1][0], m[2][0]],
                [m[0][1], m[1][1], m[2][1]],
                [m[0][2], m[1][2], m[2][2]],
            ];
            let hinge: [Vec3; 1];
            let axes: &[Vec3] = match dof.limit {
                Some(Limit::Hinge { axis, .. }) => {
                    hinge = [matrix::mul_vec(&m, &axis)];
                    &hinge
                }
                _ => &columns,
            };
            for (e, eff) in p.effectors.iter().enumerate() {
                if !p.moves[d * ne + e] {
                    continue;
                }
                let (sp, so) = match weights {
                    Some(t) => (
                        eff.position_weight.sqrt(),
                        if t.orientations[e].is_some() {
                            eff.orientation_weight.sqrt()
                        } else {
                            0.0
                        },
                    ),
                    None => (1.0, 1.0),
                };
                let lever = vector::sub(&self.p[eff.joint], &pivot);
                for (k, a) in axes.iter().enumerate() {
                    let w = vector::scale(a, sign);
                    let dp = vector::cross(&w, &lever);
                    let col = c0 + k;
                    for r in 0..3 {
                        jac[(rows_per * e + r) * cols + col] = sp * dp[r];
                        if orientation {
                            jac[(rows_per * e + 3 + r) * cols + col] = so * w[r];
                        }
                    }
                }
            }
            c0 += axes.len();
        }
    }

    fn dls(&mut self, p: &Problem, options: &Options, targets: &Targets) -> usize {
        let cols: usize = (0..p.dofs.len()).map(|d| p.width(d)).sum();
        let rows = 6 * p.effectors.len();
        let mut jac = vec![0.0; rows * cols];
        let mut r = Vec::with_capacity(rows);
        let mut a = vec![0.0; cols * cols];
        let mut g = vec![0.0; cols];
        let mut cost = self.cost(p, targets);
        let mut mu = -1.0;
        let mut nu = 2.0;
        let mut fresh = true;
        for it in 1..=options.max_iterations {
            if fresh {
                self.jacobian_into(p, true, &mut jac, cols, Some(targets));
                self.residual(p, targets, &mut r);
                for i in 0..cols {
                    g[i] = (0..rows).map(|k| jac[k * cols + i] * r[k]).sum();
                    for j in 0..=i {
                        let s: f64 = (0..rows).map(|k| jac[k * cols + i] * jac[k * cols + j]).sum();
                        a[i * cols + j] = s;
                        a[j * cols + i] = s;
                    }
                }
                if mu < 0.0 {
                    let dmax = (0..cols).map(|i| a[i * cols + i]).fold(0.0, f64::max);
                    mu = 1e-3 * if dmax > 0.0 { dmax } else { 1.0 };
                }
                fresh = false;
            }
            let Some(step) = solve_damped(&a, mu, &g, cols) else {
                mu *= nu;
                nu *= 2.0;
                continue;
            };
            let step_norm = step.iter().map(|x| x * x).sum::<f64>().sqrt();
            if step_norm < 1e-15 {
                return it;
            }
            let before_l = self.l.clone();
            let before_t = self.t.clone();
            self.apply_step(p, &step);
            let new_cost = self.cost(p, targets);
            // Gain ratio against the model's predicted decrease 1/2 step.(mu step + g).
            let predicted: f64 =
                0.5 * step.iter().zip(&g).map(|(s, gi)| s * (mu * s + gi)).sum::<f64>();
            let rho = (cost - new_cost) / predicted;
            if new_cost.is_finite() && rho > 0.0 {
                let small_gain = cost - new_cost <= 1e-15 * cost.max(1e-300);
                cost = new_cost;
                mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                nu = 2.0;
                fresh = true;
                if self.converged(p, targets, options) || small_gain {
                    return it;
                }
            } else {
                self.l = before_l;
                self.t = before_t;
                self.fk(p);
                mu *= nu;
                nu *= 2.0;
                if !mu.is_finite() || mu > 1e30 {
                    return it;
                }
            }
        }
        options.max_iterations
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton;

    /// A planar arm of three unit bones along x from the origin, plus a hand.
    fn arm() -> (Vec<i64>, Vec<f64>) {
        (vec![-1, 0, 1, 2], vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    }

    fn identity_pose(n: usize) -> Vec<f64> {
        (0..n).flat_map(|_| [0.0, 0.0, 0.0, 1.0]).collect()
    }

    /// Global positions by the skeleton module's forward kinematics (an independent
    /// path from the solver's own).
    fn fk(parents: &[i64], rot: &[f64], tr: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = parents.len();
        let (mut p, mut g) = (vec![0.0; 3 * n], vec![0.0; 4 * n]);
        skeleton::forward_kinematics(parents, tr, rot, Some(tr), &mut p, &mut g).unwrap();
        (p, g)
    }

    fn dist(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
    }

    /// One frame through [`Problem::solve_batch`].
    fn solve1(
        p: &Problem,
        o: &Options,
        r: &mut [f64],
        t: &mut [f64],
        tp: &[f64],
        to: Option<&[f64]>,
    ) -> Result<Report> {
        p.solve_batch(o, r, t, tp, to).map(|mut v| v.remove(0))
    }

    fn effector(joint: usize) -> Effector {
        Effector { joint, position_weight: 1.0, orientation_weight: 0.0 }
    }

    #[test]
    fn every_method_reaches_a_reachable_target() {
        let (parents, offsets) = arm();
        let problem =
            Problem::new(&parents, &[true, true, true, false], None, &[effector(3)], &[]).unwrap();
        let target = [1.2, 1.9, 0.4];
        for (method, tol) in [(Method::Dls, 1e-10), (Method::Ccd, 1e-6), (Method::Fabrik, 1e-6)] {
            let mut rot = identity_pose(4);
            let mut tr = offsets.clone();
            let opts =
                Options { method, tolerance: tol, max_iterations: 500, ..Options::default() };
            let rep = solve1(&problem, &opts, &mut rot, &mut tr, &target, None).unwrap();
            let (p, _) = fk(&parents, &rot, &tr);
            assert!(rep.converged, "{method:?}: {rep:?}");
            assert!(dist(&p[9..12], &target) <= tol, "{method:?}");
            // bone lengths and the root are untouched
            assert_eq!(tr, offsets);
            for k in 1..4 {
                let l = dist(&p[3 * k..3 * k + 3], &p[3 * (k - 1)..3 * k]);
                assert!((l - 1.0).abs() < 1e-12, "{method:?} bone {k}: {l}");
            }
        }
    }

    #[test]
    fn unreachable_target_reports_the_miss() {
        let (parents, offsets) = arm();
        let problem =
            Problem::new(&parents, &[true, true, true, false], None, &[effector(3)], &[]).unwrap();
        let target = [0.0, 5.0, 0.0];
        for method in [Method::Dls, Method::Ccd, Method::Fabrik] {
            let mut rot = identity_pose(4);
            let mut tr = offsets.clone();
            let opts = Options { method, max_iterations: 200, ..Options::default() };
            let rep = solve1(&problem, &opts, &mut rot, &mut tr, &target, None).unwrap();
            assert!(!rep.converged);
            // stretched straight at it: the miss is 5 - 3
            assert!((rep.position_error[0] - 2.0).abs() < 1e-4, "{method:?}: {rep:?}");
            assert!(rot.iter().all(|x| x.is_finite()));
        }
    }

    #[test]
    fn target_on_a_pivot_and_zero_bones_stay_finite() {
        let parents = vec![-1, 0, 1];
        let offsets = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let problem =
            Problem::new(&parents, &[true, true, false], None, &[effector(2)], &[]).unwrap();
        for method in [Method::Dls, Method::Ccd, Method::Fabrik] {
            let mut rot = identity_pose(3);
            let mut tr = offsets.clone();
            let opts = Options { method, ..Options::default() };
            let rep = solve1(&problem, &opts, &mut rot, &mut tr, &[0.0, 0.0, 0.0], None).unwrap();
            assert!(rot.iter().all(|x| x.is_finite()), "{method:?}");
            assert!((rep.position_error[0] - 1.0).abs() < 1e-12, "{method:?}: {rep:?}");
        }
    }

    #[test]
    fn jacobian_matches_central_differences() {
        // A branching skeleton with a fixed foot: the chain runs through the root.
        let parents = vec![-1, 0, 1, 2, 0, 4, 5];
        let offsets = vec![
            0.3, 1.0, -0.2, // root
            0.1, -0.5, 0.0, // hip
            0.0, -0.45, 0.05, // knee
            0.0, -0.4, 0.1, // foot (fixed)
            0.0, 0.5, 0.0, // spine
            0.2, 0.3, 0.0, // shoulder
            0.3, 0.0, 0.1, // hand
        ];
        let rot: Vec<f64> = (0..7)
            .flat_map(|j| {
                let q = rotvec::to_quat(&[0.1 * j as f64, -0.2, 0.05 * (j as f64 - 3.0)]);
                q.to_vec()
            })
            .collect();
        let effectors =
            [Effector { joint: 6, position_weight: 1.0, orientation_weight: 1.0 }, effector(5)];
        let limits = vec![
            None,
            None,
            Some(Limit::Hinge { axis: [1.0, 0.0, 0.0], min: -3.0, max: 3.0 }),
            None,
            None,
            None,
            None,
        ];
        let problem = Problem::new(&parents, &[true; 7], Some(3), &effectors, &limits).unwrap();
        let (rows, cols, jac) = problem.jacobian(&rot, &offsets, true).unwrap();
        let joints = problem.moving_joints();
        // Independent differences: perturb L_j <- L_j exp(h u), run the skeleton's FK,
        // then move the whole body rigidly so that the fixed foot is where it was.
        let (p0, g0) = fk(&parents, &rot, &offsets);
        let foot = |p: &[f64], g: &[f64]| -> (Quat, Vec3) {
            ([g[12], g[13], g[14], g[15]], [p[9], p[10], p[11]])
        };
        let (gf0, pf0) = foot(&p0, &g0);
        let effector_state = |rot: &[f64]| -> Vec<f64> {
            let (p, g) = fk(&parents, rot, &offsets);
            let (gf, pf) = foot(&p, &g);
            let w = quaternion::mul(&gf0, &quaternion::conj(&gf));
            let place = |x: &[f64]| {
                vector::add(&pf0, &quaternion::rotate(&w, &vector::sub(&[x[0], x[1], x[2]], &pf)))
            };
            let mut out = Vec::new();
            for e in [6, 5] {
                out.extend(place(&p[3 * e..3 * e + 3]));
                let ge = quaternion::mul(&w, &[g[4 * e], g[4 * e + 1], g[4 * e + 2], g[4 * e + 3]]);
                out.extend(ge);
            }
            out
        };
        let h = 1e-6;
        let mut col = 0;
        for &j in &joints {
            let dirs: Vec<Vec3> = if j == 2 {
                vec![[1.0, 0.0, 0.0]]
            } else {
                vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            };
            for u in dirs {
                let mut plus = rot.clone();
                let mut minus = rot.clone();
                let lj = [rot[4 * j], rot[4 * j + 1], rot[4 * j + 2], rot[4 * j + 3]];
                plus[4 * j..4 * j + 4].copy_from_slice(&quaternion::mul(
                    &lj,
                    &rotvec::to_quat(&vector::scale(&u, h)),
                ));
                minus[4 * j..4 * j + 4].copy_from_slice(&quaternion::mul(
                    &lj,
                    &rotvec::to_quat(&vector::scale(&u, -h)),
                ));
                let (sp, sm) = (effector_state(&plus), effector_state(&minus));
                for e in 0..2 {
                    for r in 0..3 {
                        let fd = (sp[7 * e + r] - sm[7 * e + r]) / (2.0 * h);
                        let an = jac[(6 * e + r) * cols + col];
                        assert!(
                            (fd - an).abs() < 1e-7,
                            "joint {j} col {col} eff {e} row {r}: {fd} vs {an}"
                        );
                    }
                    // orientation: world rotation vector of G(+h) G(-h)^-1 over 2h
                    let qp: Quat = sp[7 * e + 3..7 * e + 7].try_into().unwrap();
                    let qm: Quat = sm[7 * e + 3..7 * e + 7].try_into().unwrap();
                    let v = rotvec::from_quat(&quaternion::mul(&qp, &quaternion::conj(&qm)));
                    for r in 0..3 {
                        let fd = v[r] / (2.0 * h);
                        let an = jac[(6 * e + 3 + r) * cols + col];
                        assert!(
                            (fd - an).abs() < 1e-7,
                            "joint {j} col {col} eff {e} ori {r}: {fd} vs {an}"
                        );
                    }
                }
                col += 1;
            }
        }
        assert_eq!(col, cols);
        assert_eq!(rows, 12);
    }

    #[test]
    fn fixed_foot_stays_and_the_root_follows() {
        let parents = vec![-1, 0, 1, 2, 0, 4, 5];
        let offsets = vec![
            0.0, 1.0, 0.0, 0.1, -0.5, 0.0, 0.0, -0.45, 0.0, 0.0, -0.4, 0.1, 0.0, 0.5, 0.0, 0.2,
            0.3, 0.0, 0.3, 0.0, 0.0,
        ];
        let problem = Problem::new(&parents, &[true; 7], Some(3), &[effector(6)], &[]).unwrap();
        let target = [0.6, 1.2, 0.3];
        for method in [Method::Dls, Method::Ccd, Method::Fabrik] {
            let mut rot = identity_pose(7);
            let mut tr = offsets.clone();
            let (p0, g0) = fk(&parents, &rot, &tr);
            let opts =
                Options { method, tolerance: 1e-7, max_iterations: 1000, ..Options::default() };
            let rep = solve1(&problem, &opts, &mut rot, &mut tr, &target, None).unwrap();
            assert!(rep.converged, "{method:?}: {rep:?}");
            let (p, g) = fk(&parents, &rot, &tr);
            assert!(dist(&p[9..12], &p0[9..12]) < 1e-12, "{method:?} foot moved");
            assert!(
                angle_between(&g[12..16].try_into().unwrap(), &g0[12..16].try_into().unwrap())
                    < 1e-12
            );
            assert!(dist(&p[18..21], &target) <= 1e-7, "{method:?}");
            assert_ne!(tr[0..3], offsets[0..3], "{method:?}: the root should have moved");
            for j in 1..7 {
                let k = parents[j] as usize;
                let want = dist(&offsets[3 * j..3 * j + 3], &[0.0; 3]);
                let l = dist(&p[3 * j..3 * j + 3], &p[3 * k..3 * k + 3]);
                assert!((l - want).abs() < 1e-12, "{method:?} bone {j}");
            }
        }
    }

    #[test]
    fn limits_are_respected() {
        let (parents, offsets) = arm();
        let limits = vec![
            Some(Limit::Hinge { axis: [0.0, 0.0, 1.0], min: -0.5, max: 0.5 }),
            Some(Limit::Cone {
                axis: [1.0, 0.0, 0.0],
                swing: 0.3,
                twist_min: -0.1,
                twist_max: 0.1,
            }),
            None,
            None,
        ];
        let problem =
            Problem::new(&parents, &[true, true, true, false], None, &[effector(3)], &limits)
                .unwrap();
        for method in [Method::Dls, Method::Ccd, Method::Fabrik] {
            let mut rot = identity_pose(4);
            let mut tr = offsets.clone();
            let opts = Options { method, ..Options::default() };
            solve1(&problem, &opts, &mut rot, &mut tr, &[-1.0, 1.5, 0.5], None).unwrap();
            let q0: Quat = rot[0..4].try_into().unwrap();
            // about z only, within the range
            assert!(q0[0].abs() < 1e-12 && q0[1].abs() < 1e-12, "{method:?} {q0:?}");
            assert!(angle_about(&q0, &[0.0, 0.0, 1.0]).abs() <= 0.5 + 1e-12);
            let q1: Quat = rot[4..8].try_into().unwrap();
            let (sw, tw) = swing_twist(&q1, &[1.0, 0.0, 0.0]);
            assert!(angle_about(&tw, &[1.0, 0.0, 0.0]).abs() <= 0.1 + 1e-12, "{method:?}");
            assert!(angle_between(&quaternion::IDENTITY, &sw) <= 0.3 + 1e-12, "{method:?}");
        }
    }

    #[test]
    fn orientation_targets_are_met() {
        let (parents, offsets) = arm();
        let eff = Effector { joint: 3, position_weight: 1.0, orientation_weight: 1.0 };
        let problem =
            Problem::new(&parents, &[true, true, true, false], None, &[eff], &[]).unwrap();
        // a pose the arm can take: FK of known rotations
        let known: Vec<f64> = [[0.1, 0.2, 0.3], [0.0, -0.4, 0.2], [0.3, 0.1, -0.2], [0.0; 3]]
            .iter()
            .flat_map(|r| rotvec::to_quat(r).to_vec())
            .collect();
        let (p, g) = fk(&parents, &known, &offsets);
        let (tp, to) = (&p[9..12], &g[8..12]); // the hand's frame is its parent's
        for method in [Method::Dls, Method::Ccd] {
            let mut rot = identity_pose(4);
            let mut tr = offsets.clone();
            let opts = Options {
                method,
                tolerance: 1e-8,
                angle_tolerance: 1e-8,
                max_iterations: 2000,
                ..Options::default()
            };
            let rep = solve1(&problem, &opts, &mut rot, &mut tr, tp, Some(to)).unwrap();
            assert!(rep.converged, "{method:?} {rep:?}");
        }
    }

    #[test]
    fn batch_matches_single_frames_and_warm_start_converges() {
        let (parents, offsets) = arm();
        let problem =
            Problem::new(&parents, &[true, true, true, false], None, &[effector(3)], &[]).unwrap();
        let frames = 300;
        let targets: Vec<f64> = (0..frames)
            .flat_map(|f| {
                let a = f as f64 * 0.01;
                [1.5 * a.cos(), 1.5 * a.sin(), 0.5]
            })
            .collect();
        for from_previous in [false, true] {
            let opts = Options {
                method: Method::Dls,
                tolerance: 1e-10,
                from_previous,
                ..Options::default()
            };
            let mut rot: Vec<f64> = (0..frames).flat_map(|_| identity_pose(4)).collect();
            let mut tr: Vec<f64> = (0..frames).flat_map(|_| offsets.clone()).collect();
            let reps = problem.solve_batch(&opts, &mut rot, &mut tr, &targets, None).unwrap();
            assert!(reps.iter().all(|r| r.converged));
            for f in (0..frames).step_by(37) {
                let (p, _) = fk(&parents, &rot[16 * f..16 * f + 16], &tr[12 * f..12 * f + 12]);
                assert!(dist(&p[9..12], &targets[3 * f..3 * f + 3]) <= 1e-10);
            }
        }
    }

    #[test]
    fn bad_problems_are_errors() {
        let (parents, offsets) = arm();
        assert!(Problem::new(&parents, &[true; 3], None, &[effector(3)], &[]).is_err());
        assert!(Problem::new(&parents, &[true; 4], None, &[], &[]).is_err());
        assert!(Problem::new(&parents, &[true; 4], None, &[effector(7)], &[]).is_err());
        assert!(Problem::new(&parents, &[true; 4], Some(9), &[effector(3)], &[]).is_err());
        let zero_axis =
            vec![Some(Limit::Hinge { axis: [0.0; 3], min: 0.0, max: 1.0 }), None, None, None];
        assert!(Problem::new(&parents, &[true; 4], None, &[effector(3)], &zero_axis).is_err());
        let problem = Problem::new(&parents, &[true; 4], None, &[effector(3)], &[]).unwrap();
        let mut rot = identity_pose(4);
        let mut tr = offsets.clone();
        let opts = Options::default();
        assert!(solve1(&problem, &opts, &mut rot, &mut tr, &[f64::NAN, 0.0, 0.0], None).is_err());
        assert!(solve1(&problem, &opts, &mut rot, &mut tr, &[0.0, 0.0], None).is_err());
        assert!(
            solve1(&problem, &opts, &mut rot, &mut tr, &[0.0, 0.0, 1.0], Some(&[0.0; 4])).is_err()
        );
    }
}
