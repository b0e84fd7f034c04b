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
use crate::skeleton::{self, check_parents, check_shape, is_ancestor};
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
    /// Damped least squares (Levenberg-Marquardt) on the analytic Jacobian, with a
    /// damping `mu = lambda |r|^2` that falls with the residual `r` and `lambda` set by
    /// Nielsen's gain-ratio update; quadratic convergence near the solution, and the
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

/// What a batch solve reached: the [`Report`]s of `F` frames, frame-major, in flat
/// buffers (`F * E` errors).
#[derive(Clone, Debug, PartialEq)]
pub struct Reports {
    pub effectors: usize,
    pub position_error: Vec<f64>,
    pub angle_error: Vec<f64>,
    pub iterations: Vec<usize>,
    pub converged: Vec<bool>,
}

impl Reports {
    fn new(frames: usize, effectors: usize) -> Reports {
        Reports {
            effectors,
            position_error: vec![0.0; frames * effectors],
            angle_error: vec![0.0; frames * effectors],
            iterations: vec![0; frames],
            converged: vec![false; frames],
        }
    }

    /// The number of frames.
    #[must_use]
    pub fn len(&self) -> usize {
        self.iterations.len()
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.iterations.is_empty()
    }

    /// The report of frame `f`.
    #[must_use]
    pub fn frame(&self, f: usize) -> Report {
        let e = self.effectors;
        Report {
            position_error: self.position_error[f * e..(f + 1) * e].to_vec(),
            angle_error: self.angle_error[f * e..(f + 1) * e].to_vec(),
            iterations: self.iterations[f],
            converged: self.converged[f],
        }
    }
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
    /// Its first column in the Jacobian.
    col: usize,
}

/// An inverse-kinematics problem over a skeleton (see the module docs); solve it for
/// any number of poses with [`Problem::solve_batch`].
#[derive(Clone, Debug)]
pub struct Problem {
    parents: Vec<i64>,
    fixed: Option<usize>,
    effectors: Vec<Effector>,
    dofs: Vec<Dof>,
    /// Columns of the Jacobian: 1 per hinge, 3 per other moving joint.
    cols: usize,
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

/// A limit with its axis made unit, after checking its ranges.
fn checked_limit(limit: &Limit, j: usize) -> Result<Limit> {
    let pi = std::f64::consts::PI;
    match *limit {
        Limit::Hinge { axis, min, max } => {
            if !(min <= max && min >= -pi && max <= pi) {
                return Err(Error::InvalidArgument(format!(
                    "joint {j}: hinge range must satisfy -pi <= min <= max <= pi, got [{min}, {max}]"
                )));
            }
            Ok(Limit::Hinge { axis: unit_axis(&axis, j)?, min, max })
        }
        Limit::Cone { axis, swing, twist_min, twist_max } => {
            if !(swing >= 0.0 && twist_min <= twist_max && twist_min >= -pi && twist_max <= pi) {
                return Err(Error::InvalidArgument(format!(
                    "joint {j}: cone limit needs swing >= 0 and -pi <= twist_min <= twist_max <= pi, got swing {swing}, twist [{twist_min}, {twist_max}]"
                )));
            }
            Ok(Limit::Cone { axis: unit_axis(&axis, j)?, swing, twist_min, twist_max })
        }
    }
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
        check_shape("movable", movable.len(), &[n])?;
        if !limits.is_empty() {
            check_shape("limits", limits.len(), &[n])?;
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
            lims[j] = l.as_ref().map(|l| checked_limit(l, j)).transpose()?;
        }

        let parent = |j: usize| -> Option<usize> {
            let p = parents[j];
            (p >= 0).then_some(p as usize)
        };
        let mut tree_root = vec![0; n];
        for j in 0..n {
            tree_root[j] = parent(j).map_or(j, |p| tree_root[p]);
        }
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
        // Normal dofs move their subtree, reversed ones the rest of their tree.
        let moved_by = |j: usize, reversed: bool, e: usize| -> bool {
            let ej = effectors[e].joint;
            tree_root[ej] == tree_root[j] && reversed != is_ancestor(parents, j, ej)
        };
        // Each effector's path from the fixed side: from the fixed joint (or, without
        // one in its tree, the tree's root) through the common ancestor to the
        // effector. The joints up to the common ancestor are the fixed joint's
        // ancestors: they turn reversed.
        let mut dofs: Vec<Dof> = Vec::new();
        let mut dof_of = vec![usize::MAX; n];
        let mut paths = Vec::with_capacity(ne);
        let mut cols = 0;
        for (ei, e) in effectors.iter().enumerate() {
            let base = fixed.filter(|&f| tree_root[f] == tree_root[e.joint]);
            let walk = skeleton::path(parents, base.unwrap_or(tree_root[e.joint]), e.joint)?;
            let mut path = Vec::new();
            for j in walk.unwrap_or_default() {
                let reversed = base.is_some_and(|f| is_ancestor(parents, j, f));
                if !movable[j] || !moved_by(j, reversed, ei) {
                    continue;
                }
                if dof_of[j] == usize::MAX {
                    dof_of[j] = dofs.len();
                    let limit = lims[j];
                    dofs.push(Dof { joint: j, parent: parent(j), reversed, limit, col: cols });
                    cols += if matches!(limit, Some(Limit::Hinge { .. })) { 1 } else { 3 };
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
            cols,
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

    /// The number of joints of the skeleton.
    #[must_use]
    pub fn joints(&self) -> usize {
        self.parents.len()
    }

    /// The number of end effectors.
    #[must_use]
    pub fn effectors(&self) -> usize {
        self.effectors.len()
    }

    fn check_pose(&self, rotations: &[f64], translations: &[f64], frames: usize) -> Result<()> {
        let n = self.parents.len();
        check_shape("local_rotations", rotations.len(), &[frames, n, 4])?;
        check_shape("local_translations", translations.len(), &[frames, n, 3])?;
        let pose = || rotations.iter().chain(translations.iter());
        if let Some(i) = pose().position(|x| !x.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "IK needs a finite pose; found {} at position {i} of the pose",
                pose().nth(i).copied().unwrap_or(f64::NAN)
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
        check_shape("target_positions", positions.len(), &[frames, ne, 3])?;
        if let Some(o) = orientations {
            check_shape("target_orientations", o.len(), &[frames, ne, 4])?;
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
    /// positive); one report per frame. Frames are solved in parallel in pieces of
    /// 16 frames (one piece on the calling thread when the frames times the moving
    /// joints are fewer than 64), each piece with one workspace it allocates and
    /// reuses for its frames (nothing is allocated per iteration); with
    /// [`Options::from_previous`] each frame starts from the previous frame's
    /// solution (re-anchored at its own fixed joint), so frames are split into one
    /// contiguous piece per thread.
    pub fn solve_batch(
        &self,
        options: &Options,
        rotations: &mut [f64],
        translations: &mut [f64],
        target_positions: &[f64],
        target_orientations: Option<&[f64]>,
    ) -> Result<Reports> {
        let n = self.parents.len();
        let ne = self.effectors.len();
        let frames = if n == 0 { 0 } else { rotations.len() / (4 * n) };
        self.check_pose(rotations, translations, frames)?;
        self.check_targets(target_positions, target_orientations, frames)?;
        let mut reports = Reports::new(frames, ne);
        if frames == 0 {
            return Ok(reports);
        }
        let per_task = if options.from_previous {
            frames.div_ceil(rayon::current_num_threads().max(1))
        } else {
            16
        };
        let run = |first: usize, rot: &mut [f64], tr: &mut [f64], out: ReportsMut<'_>| {
            let mut ws = Workspace::new(self, options.method, options.from_previous);
            let mut targets = Targets::new(self);
            let ReportsMut { position_error, angle_error, iterations, converged } = out;
            let frames = rot
                .chunks_exact_mut(4 * n)
                .zip(tr.chunks_exact_mut(3 * n))
                .zip(position_error.chunks_exact_mut(ne).zip(angle_error.chunks_exact_mut(ne)))
                .zip(iterations.iter_mut().zip(converged.iter_mut()));
            for (k, (((r, t), (pe, ae)), (it, conv))) in frames.enumerate() {
                let f = first + k;
                ws.load(self, r, t, options.from_previous && k > 0);
                targets.load(
                    self,
                    &target_positions[f * ne * 3..(f + 1) * ne * 3],
                    target_orientations.map(|o| &o[f * ne * 4..(f + 1) * ne * 4]),
                );
                (*it, *conv) = ws.solve(self, options, &targets, pe, ae);
                ws.write(self, r, t);
            }
        };
        let Reports { position_error, angle_error, iterations, converged, .. } = &mut reports;
        if frames * self.dofs.len().max(1) < 64 {
            run(
                0,
                rotations,
                translations,
                ReportsMut { position_error, angle_error, iterations, converged },
            );
        } else {
            let pieces = rotations
                .chunks_mut(4 * n * per_task)
                .zip(translations.chunks_mut(3 * n * per_task))
                .zip(
                    position_error
                        .chunks_mut(ne * per_task)
                        .zip(angle_error.chunks_mut(ne * per_task)),
                )
                .zip(iterations.chunks_mut(per_task).zip(converged.chunks_mut(per_task)))
                .enumerate();
            batch::in_parallel(pieces, |(c, (((r, t), (pe, ae)), (it, conv)))| {
                let out = ReportsMut {
                    position_error: pe,
                    angle_error: ae,
                    iterations: it,
                    converged: conv,
                };
                run(c * per_task, r, t, out);
            });
        }
        Ok(reports)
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
        // the pose only: the smallest set of buffers
        let mut ws = Workspace::new(self, Method::Ccd, false);
        ws.load(self, rotations, translations, false);
        let rows_per = if orientation { 6 } else { 3 };
        let rows = rows_per * self.effectors.len();
        let blocks: Vec<Rows> = (0..self.effectors.len())
            .map(|e| Rows {
                position: Some(rows_per * e),
                orientation: orientation.then_some(rows_per * e + 3),
                position_scale: 1.0,
                orientation_scale: 1.0,
            })
            .collect();
        let mut jac = vec![0.0; rows * self.cols];
        ws.jacobian_into(self, &blocks, &mut jac);
        Ok((rows, self.cols, jac))
    }
}

/// The report buffers of a run of frames.
struct ReportsMut<'a> {
    position_error: &'a mut [f64],
    angle_error: &'a mut [f64],
    iterations: &'a mut [usize],
    converged: &'a mut [bool],
}

/// One frame's targets, resolved per effector (refilled frame by frame).
struct Targets {
    positions: Vec<Vec3>,
    orientations: Vec<Option<Quat>>,
}

impl Targets {
    fn new(p: &Problem) -> Targets {
        let ne = p.effectors.len();
        Targets { positions: vec![[0.0; 3]; ne], orientations: vec![None; ne] }
    }

    fn load(&mut self, p: &Problem, positions: &[f64], orientations: Option<&[f64]>) {
        for (e, eff) in p.effectors.iter().enumerate() {
            self.positions[e] = [positions[3 * e], positions[3 * e + 1], positions[3 * e + 2]];
            self.orientations[e] =
                orientations.filter(|_| eff.orientation_weight > 0.0).and_then(|o| {
                    quaternion::normalize(&[o[4 * e], o[4 * e + 1], o[4 * e + 2], o[4 * e + 3]])
                        .ok()
                });
        }
    }
}

/// Where an effector's rows sit in a (weighted) residual and Jacobian.
#[derive(Clone, Copy, Debug)]
struct Rows {
    position: Option<usize>,
    orientation: Option<usize>,
    position_scale: f64,
    orientation_scale: f64,
}

/// A copy of a frame's pose.
struct Pose {
    l: Vec<Quat>,
    t: Vec<Vec3>,
    g: Vec<Quat>,
    p: Vec<Vec3>,
}

/// The buffers of the damped least-squares solver, sized once per problem.
#[derive(Default)]
struct Dense {
    rows: Vec<Rows>,
    jac: Vec<f64>,
    residual: Vec<f64>,
    trial: Vec<f64>,
    gradient: Vec<f64>,
    normal: Vec<f64>,
    factor: Vec<f64>,
    solution: Vec<f64>,
    step: Vec<f64>,
}

/// Everything one thread needs to solve frame after frame: the pose being solved,
/// the previous frame's solution, and the solvers' scratch buffers.
struct Workspace {
    l: Vec<Quat>,
    t: Vec<Vec3>,
    g: Vec<Quat>,
    p: Vec<Vec3>,
    /// The fixed joint's global frame in the input pose.
    anchor: Option<(Quat, Vec3)>,
    /// The pose before a DLS step, restored when the step is rejected.
    saved: Pose,
    /// The last solution's local rotations (read with [`Options::from_previous`]).
    previous: Vec<Quat>,
    /// The proposed local rotation per dof during a DLS step.
    pending: Vec<Quat>,
    pairs: Vec<(Vec3, Vec3, f64)>,
    /// FABRIK: the nodes of a path, as they were, and the distances between them.
    nodes: Vec<Vec3>,
    old_nodes: Vec<Vec3>,
    lengths: Vec<f64>,
    dense: Dense,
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
    let useful =
        |(a, b, w): &&(Vec3, Vec3, f64)| *w > 0.0 && vector::norm(a) > 0.0 && vector::norm(b) > 0.0;
    let mut kept = pairs.iter().filter(useful);
    let first = kept.next()?;
    if kept.next().is_none() {
        return vector::rotation_between(&first.0, &first.1).ok();
    }
    // B = sum w b a^T; W = U diag(1, 1, det(U V^T)) V^T.
    let mut bm = [[0.0; 3]; 3];
    for (a, b, w) in pairs.iter().filter(useful) {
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

/// Solves `(A + mu I) x = b` for symmetric positive semi-definite `A` (`k x k`,
/// row-major) by Cholesky, with `factor` (`k * k`) as scratch and the solution in
/// `x`; `false` if `A + mu I` is not numerically positive definite.
fn solve_damped(
    a: &[f64],
    mu: f64,
    b: &[f64],
    k: usize,
    factor: &mut [f64],
    x: &mut [f64],
) -> bool {
    let c = &mut factor[..k * k];
    c.copy_from_slice(&a[..k * k]);
    for j in 0..k {
        c[j * k + j] += mu;
        let mut d = c[j * k + j];
        for m in 0..j {
            d -= c[j * k + m] * c[j * k + m];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        c[j * k + j] = d;
        for i in j + 1..k {
            let mut s = c[i * k + j];
            for m in 0..j {
                s -= c[i * k + m] * c[j * k + m];
            }
            c[i * k + j] = s / d;
        }
    }
    let y = &mut x[..k];
    y.copy_from_slice(&b[..k]);
    for i in 0..k {
        for m in 0..i {
            y[i] -= c[i * k + m] * y[m];
        }
        y[i] /= c[i * k + i];
    }
    for i in (0..k).rev() {
        for m in i + 1..k {
            y[i] -= c[m * k + i] * y[m];
        }
        y[i] /= c[i * k + i];
    }
    y.iter().all(|v| v.is_finite())
}

impl Workspace {
    /// A workspace for `p`, with the buffers of `method` (and of a warm start with
    /// `from_previous`) allocated once.
    fn new(p: &Problem, method: Method, from_previous: bool) -> Workspace {
        let n = p.parents.len();
        let ne = p.effectors.len();
        let pose = |n: usize| Pose {
            l: vec![quaternion::IDENTITY; n],
            t: vec![[0.0; 3]; n],
            g: vec![quaternion::IDENTITY; n],
            p: vec![[0.0; 3]; n],
        };
        let Pose { l, t, g, p: pos } = pose(n);
        let dls = method == Method::Dls;
        // The DLS system is the smaller of J^T J (cols) and J J^T (rows).
        let (rows, cols) = if dls { (6 * ne, p.cols) } else { (0, 0) };
        let k = rows.min(cols);
        let nodes = match method {
            Method::Fabrik => p.paths.iter().map(Vec::len).max().unwrap_or(0) + 1,
            _ => 0,
        };
        Workspace {
            l,
            t,
            g,
            p: pos,
            anchor: None,
            saved: pose(if dls { n } else { 0 }),
            previous: vec![quaternion::IDENTITY; if from_previous { n } else { 0 }],
            pending: vec![quaternion::IDENTITY; if dls { p.dofs.len() } else { 0 }],
            pairs: Vec::with_capacity(if dls { 0 } else { 4 * ne }),
            nodes: Vec::with_capacity(nodes),
            old_nodes: Vec::with_capacity(nodes),
            lengths: Vec::with_capacity(nodes),
            dense: Dense {
                rows: Vec::with_capacity(if dls { ne } else { 0 }),
                jac: vec![0.0; rows * cols],
                residual: vec![0.0; rows],
                trial: vec![0.0; rows],
                gradient: vec![0.0; cols],
                normal: vec![0.0; k * k],
                factor: vec![0.0; k * k],
                solution: vec![0.0; k],
                step: vec![0.0; cols],
            },
        }
    }

    /// Takes a frame's input pose (`J * 4`, `J * 3`): the joints the solve needs,
    /// rotations normalised; with `warm`, the moving joints start from the last
    /// solution instead, placed at this frame's fixed joint.
    fn load(&mut self, p: &Problem, rotations: &[f64], translations: &[f64], warm: bool) {
        for &j in &p.relevant {
            let q = [
                rotations[4 * j],
                rotations[4 * j + 1],
                rotations[4 * j + 2],
                rotations[4 * j + 3],
            ];
            self.l[j] = quaternion::normalize(&q).unwrap_or(quaternion::IDENTITY);
            self.t[j] = [translations[3 * j], translations[3 * j + 1], translations[3 * j + 2]];
        }
        self.fk(p);
        self.anchor = p.fixed.map(|f| (self.g[f], self.p[f]));
        if warm {
            for d in &p.dofs {
                self.l[d.joint] = self.previous[d.joint];
            }
            self.fk(p);
            self.reanchor(p);
        }
    }

    /// Writes the solution back: the moving joints' rotations and the roots'
    /// translations (the rest is unchanged); keeps the rotations for a warm start.
    fn write(&mut self, p: &Problem, rotations: &mut [f64], translations: &mut [f64]) {
        let keep = !self.previous.is_empty();
        for d in &p.dofs {
            let j = d.joint;
            rotations[4 * j..4 * j + 4].copy_from_slice(&self.l[j]);
            if keep {
                self.previous[j] = self.l[j];
            }
        }
        if let Some(r) = p.moving_root {
            rotations[4 * r..4 * r + 4].copy_from_slice(&self.l[r]);
            translations[3 * r..3 * r + 3].copy_from_slice(&self.t[r]);
        }
    }

    fn save(&mut self) {
        let s = &mut self.saved;
        s.l.copy_from_slice(&self.l);
        s.t.copy_from_slice(&self.t);
        s.g.copy_from_slice(&self.g);
        s.p.copy_from_slice(&self.p);
    }

    fn restore(&mut self) {
        let s = &self.saved;
        self.l.copy_from_slice(&s.l);
        self.t.copy_from_slice(&s.t);
        self.g.copy_from_slice(&s.g);
        self.p.copy_from_slice(&s.p);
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

    /// Effector `e`'s position error (0 without a position weight) and angle error
    /// (0 without an orientation target).
    fn error(&self, p: &Problem, targets: &Targets, e: usize) -> (f64, f64) {
        let eff = &p.effectors[e];
        let j = eff.joint;
        let pos = if eff.position_weight > 0.0 {
            vector::norm(&vector::sub(&self.p[j], &targets.positions[e]))
        } else {
            0.0
        };
        let ang = targets.orientations[e].map_or(0.0, |q| angle_between(&q, &self.g[j]));
        (pos, ang)
    }

    fn converged(&self, p: &Problem, targets: &Targets, options: &Options) -> bool {
        (0..p.effectors.len()).all(|e| {
            let (pos, ang) = self.error(p, targets, e);
            pos <= options.tolerance && ang <= options.angle_tolerance
        })
    }

    /// `L_j <- L_j exp(delta_j)` for every moving joint (`delta` along the hinge axis
    /// for a hinge), projected on the limits. The joints that move their subtree are
    /// set together; those on the path to the fixed joint one at a time, since each
    /// swings the root.
    fn apply_step(&mut self, p: &Problem, step: &[f64]) {
        let mut reversed = false;
        for (d, dof) in p.dofs.iter().enumerate() {
            let c = dof.col;
            let delta: Vec3 = match dof.limit {
                Some(Limit::Hinge { axis, .. }) => vector::scale(&axis, step[c]),
                _ => [step[c], step[c + 1], step[c + 2]],
            };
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

    /// Solves the frame from its loaded pose; writes each effector's final errors to
    /// `position_error` and `angle_error` and returns the iterations and whether it
    /// converged.
    fn solve(
        &mut self,
        p: &Problem,
        options: &Options,
        targets: &Targets,
        position_error: &mut [f64],
        angle_error: &mut [f64],
    ) -> (usize, bool) {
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
        let mut converged = true;
        for e in 0..p.effectors.len() {
            let (pos, ang) = self.error(p, targets, e);
            (position_error[e], angle_error[e]) = (pos, ang);
            converged &= pos <= options.tolerance && ang <= options.angle_tolerance;
        }
        (iterations, converged)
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
    fn ccd_sweep(&mut self, p: &Problem, targets: &Targets) {
        let mut pairs = std::mem::take(&mut self.pairs);
        for d in (0..p.dofs.len()).rev() {
            self.pairs(p, d, targets, &mut pairs);
            if let Some(w) = best_rotation(&pairs) {
                self.turn(p, d, &w);
            }
        }
        self.pairs = pairs;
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
        let (mut last, mut idle) = (self.progress(p, targets), 0);
        for it in 1..=options.max_iterations {
            self.ccd_sweep(p, targets);
            // Stalled: an unreachable target, or a limit in the way.
            if self.converged(p, targets, options)
                || Self::stalled(self.progress(p, targets), &mut last, &mut idle)
            {
                return it;
            }
        }
        options.max_iterations
    }

    /// One backward and forward reaching pass along effector `e`'s path, turned back
    /// into rotations joint by joint.
    fn fabrik_pass(&mut self, p: &Problem, targets: &Targets, e: usize) {
        let path = &p.paths[e];
        let eff = &p.effectors[e];
        let (mut x, mut old, mut len) = (
            std::mem::take(&mut self.nodes),
            std::mem::take(&mut self.old_nodes),
            std::mem::take(&mut self.lengths),
        );
        // Nodes: the pivots along the path, then the effector.
        x.clear();
        x.extend(path.iter().map(|&d| self.p[p.dofs[d].joint]));
        x.push(self.p[eff.joint]);
        let m = x.len() - 1;
        len.clear();
        len.extend((0..m).map(|k| vector::norm(&vector::sub(&x[k + 1], &x[k]))));
        old.clear();
        old.extend_from_slice(&x);
        let base = x[0];
        let toward = |from: &Vec3, to: &Vec3, l: f64, fallback: &Vec3| -> Vec3 {
            let d = vector::sub(to, from);
            let n = vector::norm(&d);
            let u = if n > 0.0 { vector::scale(&d, 1.0 / n) } else { *fallback };
            vector::add(from, &vector::scale(&u, l))
        };
        // Backward from the target, forward from the base.
        x[m] = targets.positions[e];
        for k in (0..m).rev() {
            let fb = vector::normalize(&vector::sub(&old[k], &old[k + 1])).unwrap_or([0.0; 3]);
            x[k] = toward(&x[k + 1], &x[k], len[k], &fb);
        }
        x[0] = base;
        for k in 0..m {
            let fb = vector::normalize(&vector::sub(&old[k + 1], &old[k])).unwrap_or([0.0; 3]);
            x[k + 1] = toward(&x[k], &x[k + 1], len[k], &fb);
        }
        // Back to rotations: each pivot turns its next node onto the solved one.
        for (k, &d) in path.iter().enumerate() {
            let pivot = self.p[p.dofs[d].joint];
            let next = match path.get(k + 1) {
                Some(&dn) => self.p[p.dofs[dn].joint],
                None => self.p[eff.joint],
            };
            let (a, b) = (vector::sub(&next, &pivot), vector::sub(&x[k + 1], &pivot));
            if vector::norm(&a) > 0.0 && vector::norm(&b) > 0.0 {
                if let Ok(w) = vector::rotation_between(&a, &b) {
                    self.turn(p, d, &w);
                }
            }
        }
        (self.nodes, self.old_nodes, self.lengths) = (x, old, len);
    }

    fn fabrik(&mut self, p: &Problem, options: &Options, targets: &Targets) -> usize {
        let (mut last, mut idle) = (self.progress(p, targets), 0);
        let any_orientation = targets.orientations.iter().any(|o| o.is_some());
        for it in 1..=options.max_iterations {
            for (e, eff) in p.effectors.iter().enumerate() {
                if eff.position_weight > 0.0 && !p.paths[e].is_empty() {
                    self.fabrik_pass(p, targets, e);
                }
            }
            if any_orientation {
                self.ccd_sweep(p, targets);
            }
            if self.converged(p, targets, options)
                || Self::stalled(self.progress(p, targets), &mut last, &mut idle)
            {
                return it;
            }
        }
        options.max_iterations
    }

    /// The weighted residual in the layout `rows`: per effector
    /// `sqrt(w_p) (target - p_e)` and `sqrt(w_o) log(target G_e^-1)` (world frame).
    fn residual_into(&self, p: &Problem, targets: &Targets, rows: &[Rows], r: &mut [f64]) {
        for (e, b) in rows.iter().enumerate() {
            let j = p.effectors[e].joint;
            if let Some(r0) = b.position {
                let d = vector::sub(&targets.positions[e], &self.p[j]);
                for k in 0..3 {
                    r[r0 + k] = b.position_scale * d[k];
                }
            }
            if let (Some(r0), Some(q)) = (b.orientation, targets.orientations[e]) {
                let v = rotvec::from_quat(&quaternion::mul(&q, &quaternion::conj(&self.g[j])));
                for k in 0..3 {
                    r[r0 + k] = b.orientation_scale * v[k];
                }
            }
        }
    }

    /// The Jacobian in the layout `rows` (`p.cols` columns, row-major) into `jac`,
    /// each effector's rows scaled by its block's scales.
    fn jacobian_into(&self, p: &Problem, rows: &[Rows], jac: &mut [f64]) {
        jac.fill(0.0);
        let (ne, cols) = (p.effectors.len(), p.cols);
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
            for (e, b) in rows.iter().enumerate() {
                if !p.moves[d * ne + e] {
                    continue;
                }
                let lever = vector::sub(&self.p[p.effectors[e].joint], &pivot);
                for (k, a) in axes.iter().enumerate() {
                    let w = vector::scale(a, sign);
                    let col = dof.col + k;
                    if let Some(r0) = b.position {
                        let dp = vector::cross(&w, &lever);
                        for r in 0..3 {
                            jac[(r0 + r) * cols + col] = b.position_scale * dp[r];
                        }
                    }
                    if let Some(r0) = b.orientation {
                        for r in 0..3 {
                            jac[(r0 + r) * cols + col] = b.orientation_scale * w[r];
                        }
                    }
                }
            }
        }
    }

    /// Damped least squares: Levenberg-Marquardt steps `(J^T J + mu I) delta = J^T r`
    /// on the weighted residual, solved in the smaller of the two equivalent forms
    /// (`delta = J^T (J J^T + mu I)^-1 r` when there are fewer residuals than
    /// unknowns, as for position targets on a chain: a 3 x 3 system for one position
    /// target, whatever the chain's length), with `mu = lambda |r|^2`.
    fn dls(&mut self, p: &Problem, options: &Options, targets: &Targets) -> usize {
        let cols = p.cols;
        // The residual's rows: 3 per position target, 3 per orientation target.
        let mut dense = std::mem::take(&mut self.dense);
        dense.rows.clear();
        let mut m = 0;
        for (e, eff) in p.effectors.iter().enumerate() {
            let mut take = |on: bool| {
                let r0 = on.then_some(m);
                m += if on { 3 } else { 0 };
                r0
            };
            let position = take(eff.position_weight > 0.0);
            let orientation = take(targets.orientations[e].is_some());
            dense.rows.push(Rows {
                position,
                orientation,
                position_scale: eff.position_weight.sqrt(),
                orientation_scale: eff.orientation_weight.sqrt(),
            });
        }
        let iterations =
            if m == 0 { 0 } else { self.dls_run(p, options, targets, &mut dense, m, cols) };
        self.dense = dense;
        iterations
    }

    fn dls_run(
        &mut self,
        p: &Problem,
        options: &Options,
        targets: &Targets,
        s: &mut Dense,
        m: usize,
        cols: usize,
    ) -> usize {
        let dual = m < cols;
        let k = if dual { m } else { cols };
        let jac = &mut s.jac[..m * cols];
        self.residual_into(p, targets, &s.rows, &mut s.residual[..m]);
        let mut cost = 0.5 * s.residual[..m].iter().map(|x| x * x).sum::<f64>();
        // mu = lambda |r|^2: the damping falls with the residual (so steps become
        // Gauss-Newton steps and converge quadratically near a solution), and lambda
        // follows Nielsen's update from the gain ratio.
        let mut lambda = 0.1;
        let mut nu = 2.0;
        let mut fresh = true;
        for it in 1..=options.max_iterations {
            let r = &s.residual[..m];
            if fresh {
                self.jacobian_into(p, &s.rows, jac);
                for (i, g) in s.gradient[..cols].iter_mut().enumerate() {
                    *g = (0..m).map(|row| jac[row * cols + i] * r[row]).sum();
                }
                // The Gram matrix of J's rows (dual) or of its columns.
                let a = &mut s.normal[..k * k];
                for i in 0..k {
                    for j in 0..=i {
                        let v: f64 = if dual {
                            (0..cols).map(|c| jac[i * cols + c] * jac[j * cols + c]).sum()
                        } else {
                            (0..m).map(|row| jac[row * cols + i] * jac[row * cols + j]).sum()
                        };
                        a[i * k + j] = v;
                        a[j * k + i] = v;
                    }
                }
                fresh = false;
            }
            let mu = lambda * (2.0 * cost).max(1e-300);
            let rhs = if dual { r } else { &s.gradient[..cols] };
            if !solve_damped(&s.normal, mu, rhs, k, &mut s.factor, &mut s.solution) {
                lambda *= nu;
                nu *= 2.0;
                continue;
            }
            let step = &mut s.step[..cols];
            if dual {
                for (c, st) in step.iter_mut().enumerate() {
                    *st = (0..m).map(|row| jac[row * cols + c] * s.solution[row]).sum();
                }
            } else {
                step.copy_from_slice(&s.solution[..cols]);
            }
            let step_norm = step.iter().map(|x| x * x).sum::<f64>().sqrt();
            if step_norm < 1e-15 {
                return it;
            }
            self.save();
            self.apply_step(p, step);
            self.residual_into(p, targets, &s.rows, &mut s.trial[..m]);
            let new_cost = 0.5 * s.trial[..m].iter().map(|x| x * x).sum::<f64>();
            // Gain ratio against the model's predicted decrease 1/2 step.(mu step + g).
            let predicted: f64 =
                0.5 * step.iter().zip(&s.gradient).map(|(st, g)| st * (mu * st + g)).sum::<f64>();
            let rho = (cost - new_cost) / predicted;
            if new_cost.is_finite() && rho > 0.0 {
                let small_gain = cost - new_cost <= 1e-15 * cost.max(1e-300);
                cost = new_cost;
                std::mem::swap(&mut s.residual, &mut s.trial);
                lambda *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                nu = 2.0;
                fresh = true;
                if self.converged(p, targets, options) || small_gain {
                    return it;
                }
            } else {
                self.restore();
                lambda *= nu;
                nu *= 2.0;
                if !(lambda * cost).is_finite() || lambda * cost > 1e30 {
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
        p.solve_batch(o, r, t, tp, to).map(|v| v.frame(0))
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
    fn dls_with_as_many_residuals_as_unknowns() {
        // Three hinges about z: 3 columns for 3 position rows, so DLS solves the
        // n x n system (J^T J + mu I) rather than J J^T's; a planar target it reaches.
        let (parents, offsets) = arm();
        let hinge = Some(Limit::Hinge { axis: [0.0, 0.0, 1.0], min: -3.0, max: 3.0 });
        let limits = vec![hinge, hinge, hinge, None];
        let problem =
            Problem::new(&parents, &[true, true, true, false], None, &[effector(3)], &limits)
                .unwrap();
        let target = [1.1, 1.7, 0.0];
        let mut rot = identity_pose(4);
        let mut tr = offsets.clone();
        let opts = Options { tolerance: 1e-12, ..Options::default() };
        let rep = solve1(&problem, &opts, &mut rot, &mut tr, &target, None).unwrap();
        assert!(rep.converged, "{rep:?}");
        let (p, _) = fk(&parents, &rot, &tr);
        assert!(dist(&p[9..12], &target) <= 1e-12);
        for j in 0..3 {
            // rotations about z only
            assert!(rot[4 * j].abs() < 1e-15 && rot[4 * j + 1].abs() < 1e-15, "{rot:?}");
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
            assert!(reps.converged.iter().all(|&c| c));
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
