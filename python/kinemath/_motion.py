"""``Motion``: a skeleton plus per-frame channel values, as in a BVH file.

The raw channel values (degrees for rotations, file units for positions) are the
source of truth, so reading and writing a file is exact. Local rotations and
translations are derived from them; every editing method returns a new Motion and
never changes its input.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from kinemath import _core
from kinemath._arrays import as_float_array, axis_index, real_scalar
from kinemath._rotation import Rotation, _raw
from kinemath._skeleton import Skeleton, local_from_global

__all__ = ["Motion"]


class Motion:
    """A motion clip: a :class:`Skeleton` and channel values for every frame.

    Parameters
    ----------
    skeleton : Skeleton
    values : array_like, shape (F, C)
        Channel values in skeleton order (joint by joint, each joint's channels in
        its file order); rotations in degrees.
    frame_time : float
        Seconds per frame.

    Notes
    -----
    ``values`` is the only state: local rotations and translations are decoded from it
    on every call and never cached, so an in-place edit of ``values`` is seen by the
    next call (CONVENTIONS.md, "Motion clips").

    Examples
    --------
    >>> import kinemath
    >>> m = kinemath.read_bvh(kinemath.sample_bvh("bvhio_example.bvh"))
    >>> len(m), m.skeleton.names[0]
    (2, 'Hips')
    """

    def __init__(self, skeleton: Skeleton, values, frame_time: float):
        if not isinstance(skeleton, Skeleton):
            raise TypeError(f"`skeleton` must be a Skeleton, got {type(skeleton).__name__}")
        v = np.array(as_float_array(values, "values"), copy=True)
        c = sum(len(ch) for ch in skeleton.channels)
        if v.ndim != 2 or v.shape[1] != c:
            per_joint = [len(ch) for ch in skeleton.channels]
            raise ValueError(
                f"Expected `values` to have shape (F, {c}), got {v.shape}. The skeleton's channels per joint are"
                f" {per_joint}, {c} in total; set them with Skeleton(names, parents, offsets, channels=[...]),"
                " one tuple of labels such as ('Zrotation', 'Xrotation', 'Yrotation') per joint."
            )
        self.skeleton = skeleton
        self.values = v
        self.frame_time = _frame_time(frame_time)

    @classmethod
    def _wrap(cls, skeleton: Skeleton, values: np.ndarray, frame_time: float) -> Motion:
        """A Motion owning ``values``, a fresh C-contiguous float64 ``(F, C)`` array that
        matches ``skeleton`` (made by the core or by numpy for this Motion), without the
        checks and the copy of the constructor."""
        m = object.__new__(cls)
        m.skeleton, m.values, m.frame_time = skeleton, values, frame_time
        return m

    # ---------------------------------------------------------------- basics

    def __len__(self) -> int:
        return self.values.shape[0]

    @property
    def fps(self) -> float:
        """Frames per second, ``1 / frame_time`` (infinite for a frame time of 0, which
        some files use for a single pose)."""
        return 1.0 / self.frame_time if self.frame_time > 0 else float("inf")

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return max(len(self) - 1, 0) * self.frame_time

    def __repr__(self) -> str:
        return f"Motion({len(self.skeleton)} joints, {len(self)} frames at {self.fps:g} fps)"

    def _repr_html_(self) -> str:
        """The clip in the browser viewer of :mod:`kinemath.viewer`, for Jupyter: a
        sandboxed inline frame, every n-th frame of a long clip (the page says so)."""
        from kinemath.viewer import View

        return View(self)._repr_html_()

    def _decode(self):
        """Local rotations ``(F, J, 4)`` and translations ``(F, J, 3)`` from the channel
        values, decoded in the core on every call (nothing is cached, so edits of
        ``values`` are always seen; see CONVENTIONS.md, "Motion clips")."""
        sk = self.skeleton
        return _core.bvh_local_pose(sk.channels, sk.offsets, self.values)

    @property
    def local_rotations(self) -> Rotation:
        """Each joint's rotation relative to its parent, a Rotation of shape (F, J)."""
        return _raw(self._decode()[0])

    @property
    def local_translations(self) -> np.ndarray:
        """Each joint's translation from its parent, shape (F, J, 3): the position
        channels where the joint has them, else its offset (no rotation is decoded)."""
        sk = self.skeleton
        return _core.bvh_local_translations(sk.channels, sk.offsets, self.values)

    def write_bvh(self, path, *, decimals: int | None = None) -> None:
        """Write this motion as a BVH file; read -> write -> read is exact by default."""
        from kinemath.bvh import write_bvh

        write_bvh(self, path, decimals=decimals)

    def to_bvh(self, *, decimals: int | None = None) -> str:
        """This motion as BVH text."""
        from kinemath.bvh import format_bvh

        return format_bvh(self, decimals=decimals)

    def fk(self, frames=None):
        """Forward kinematics: global joint positions and rotations.

        Parameters
        ----------
        frames : int, slice or array_like of int or bool, optional
            The frames to compute; default all.

        Returns
        -------
        positions : ndarray, shape (F, J, 3); (k, J, 3) for a slice or index array;
            (J, 3) for an int
        rotations : Rotation, shape (F, J), (k, J) or (J,) likewise

        Examples
        --------
        >>> import kinemath
        >>> m = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))
        >>> pos, rot = m.fk(3)
        >>> pos.shape, rot.shape, m.fk(slice(0, 4))[0].shape
        ((25, 3), (25,), (4, 25, 3))
        """
        sk = self.skeleton
        if frames is None:
            v, single = self.values, False
        else:
            if isinstance(frames, (bool, np.bool_)):
                raise TypeError("`frames` must be an int, a slice or an index array, got bool")
            if not isinstance(frames, (int, np.integer, slice)):
                frames = np.asarray(frames)
                if frames.ndim != 1:
                    raise ValueError(f"`frames` as an array must be 1-D, got shape {frames.shape}")
            try:
                v = self.values[frames]
            except IndexError as e:
                raise ValueError(f"`frames` {frames!r} does not index {len(self)} frames: {e}") from None
            single = v.ndim == 1
            v = np.ascontiguousarray(np.atleast_2d(v))
        # decoding and forward kinematics in one core call, block by block
        p, r = _core.bvh_forward_kinematics(sk.channels, sk.offsets, sk.parents, v)
        return (p[0], _raw(r[0])) if single else (p, _raw(r))

    # -------------------------------------------------- inverse kinematics

    def ik(self, targets, *, fixed=None, method: str = "dls", joints=None, chain=None, orientations=None,
           limits=None, weights=None, tolerance: float = 1e-6, angle_tolerance: float = 1e-6,
           max_iterations: int | None = None, from_previous: bool = False, return_report: bool = False):
        """Inverse kinematics on every frame: a new Motion whose effectors reach targets.

        Solved by :func:`kinemath.ik.solve` on this clip's local rotations and
        translations; the result is encoded back into channels with
        :meth:`from_local` (so the root's position channels carry its translation).
        The channels of a joint in a frame the solve leaves unchanged keep their
        values exactly.

        Parameters
        ----------
        targets : dict of str to array_like, shape (F, 3) or (3,)
            Joint name -> global target position, per frame or one for all frames.
        fixed : str, optional
            A joint whose global frame stays in place (see :mod:`kinemath.ik`).
        method : {"dls", "ccd", "fabrik"}
        joints : iterable of str, optional
            The joints that may turn; default all. Not with ``chain``.
        chain : (str, str), optional
            The joints that may turn, from the first to the second inclusive: the
            first must be an ancestor of the second (:meth:`Skeleton.chain`); with
            ``fixed`` any two joints, joined through their common ancestor
            (:meth:`Skeleton.path`).
        orientations : dict of str to Rotation, shape (F,) or single, optional
            Joint name -> global target orientation; such a joint needs no position
            target.
        limits : dict of str to ik.Hinge or ik.Cone, optional
        weights : dict of str to float, optional
            Weights of the effectors' position errors (default 1).
        tolerance, angle_tolerance, max_iterations, from_previous
            As in :func:`kinemath.ik.solve`.
        return_report : bool
            Also return the :class:`kinemath.ik.Report`.

        Returns
        -------
        motion : Motion
        report : ik.Report, only with ``return_report``

        Raises
        ------
        ValueError
            For unknown joint names (all listed), targets of the wrong shape, and the
            errors of :func:`kinemath.ik.solve`.

        Examples
        --------
        >>> import numpy as np, kinemath
        >>> m = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))[:2]
        >>> goal = m.fk(0)[0][m.skeleton["lShoulder"]] + [0.25, -0.2, 0.3]
        >>> out, report = m.ik({"lWrist_end": goal}, fixed="RootJoint", chain=("lShoulder", "lWrist"),
        ...                    return_report=True)
        >>> report.all_converged, bool(np.abs(out.fk()[0][:, m.skeleton["lWrist_end"]] - goal).max() < 1e-5)
        (True, True)
        """
        from kinemath import ik as _ik

        sk = self.skeleton
        f = len(self)
        targets = {} if targets is None else dict(targets)
        orientations = {} if orientations is None else dict(orientations)
        limits = {} if limits is None else dict(limits)
        weights = {} if weights is None else dict(weights)
        joints = None if joints is None else [joints] if isinstance(joints, str) else list(joints)
        if chain is not None and joints is not None:
            raise ValueError("give `joints` or `chain`, not both")
        if chain is not None and (isinstance(chain, str) or len(chain) != 2):
            raise ValueError(f"`chain` must be a pair of joint names (first, last), got {chain!r}")
        named = [*targets, *orientations, *limits, *weights, *(() if fixed is None else (fixed,)),
                 *(joints or ()), *(chain or ())]
        unknown = []
        for n in named:
            if (not isinstance(n, str) or n not in sk.names) and n not in unknown:
                unknown.append(n)
        if unknown:
            raise ValueError(f"unknown joint names: {', '.join(map(repr, unknown))}")
        if not targets and not orientations:
            raise ValueError("`targets` (or `orientations`) must name at least one joint")
        effectors = list(dict.fromkeys([*targets, *orientations]))
        eff = [sk.index(n) for n in effectors]
        stray = [n for n in weights if n not in targets]
        if stray:
            raise ValueError(f"`weights` names joints without a position target: {', '.join(map(repr, stray))}")

        tp = np.zeros((f, len(eff), 3))
        for k, n in enumerate(effectors):
            if n not in targets:
                continue
            a = as_float_array(targets[n], f"targets[{n!r}]")
            if a.shape not in ((3,), (f, 3)):
                raise ValueError(f"Expected `targets[{n!r}]` to have shape (3,) or ({f}, 3), got {a.shape}.")
            tp[:, k] = a
        w = [float(weights.get(n, 1.0)) if n in targets else 0.0 for n in effectors]
        to = None
        ow = None
        if orientations:
            to = np.zeros((f, len(eff), 4))
            to[..., 3] = 1.0
            for k, n in enumerate(effectors):
                if n not in orientations:
                    continue
                r = orientations[n]
                if not isinstance(r, Rotation):
                    raise TypeError(f"`orientations[{n!r}]` must be a kinemath.Rotation, got {type(r).__name__}")
                qn = r._quat
                if qn.shape not in ((4,), (f, 4)):
                    raise ValueError(
                        f"Expected `orientations[{n!r}]` to be a single Rotation or of shape ({f},), got {r.shape}."
                    )
                to[:, k] = qn
            ow = [1.0 if n in orientations else 0.0 for n in effectors]
            to = _raw(to)

        if chain is not None:
            movable = sk.chain(*chain) if fixed is None else sk.path(*chain)
        elif joints is not None:
            movable = [sk.index(n) for n in joints]
        else:
            movable = None
        q, t = self._decode()
        rot, tr, report = _ik.solve(
            sk.parents, _raw(q), t, eff, tp, target_orientations=to, movable=movable,
            fixed=None if fixed is None else sk.index(fixed), method=method, weights=w, orientation_weights=ow,
            limits={sk.index(n): lim for n, lim in limits.items()}, tolerance=tolerance,
            angle_tolerance=angle_tolerance, max_iterations=max_iterations, from_previous=from_previous,
        )
        out = Motion.from_local(sk, rot, tr, self.frame_time)
        if out.skeleton.channels == sk.channels:
            # joints the solve left as they were keep their channel values bit for bit
            same = np.all(rot._quat == q, axis=-1) & np.all(tr == t, axis=-1)
            owner = np.repeat(np.arange(len(sk)), [len(c) for c in sk.channels])
            keep = same[:, owner]
            out.values[keep] = self.values[keep]
        return (out, report) if return_report else out

    # ------------------------------------------------------------- encoding

    @classmethod
    def from_local(cls, skeleton: Skeleton, local_rotations: Rotation, local_translations, frame_time: float,
                   *, default_order: str | None = None) -> Motion:
        """A Motion whose channels encode the given local rotations and translations.

        Each joint's rotation channels take the joint's Euler order (intrinsic, in
        degrees); position channels take the translation components. A joint whose
        channels cannot express its rotation (no rotation channels but a rotation
        that is not the identity, or fewer than three rotation channels) gets three
        rotation channels in ``default_order`` (the skeleton's most common order).
        """
        q = np.ascontiguousarray(local_rotations._quat)
        t = as_float_array(local_translations, "local_translations")
        f, j = q.shape[0], len(skeleton)
        if q.shape != (f, j, 4) or t.shape != (f, j, 3):
            raise ValueError(
                f"Expected rotations (F, {j}) and translations (F, {j}, 3), got {q.shape[:-1]} and {t.shape}."
            )
        sk = skeleton.copy()
        orders = [sk.rotation_order(i) for i in range(j)]
        if default_order is None:
            full = [o for o in orders if len(o) == 3]
            default_order = max(set(full), key=full.count) if full else "ZXY"
        identity = _core.motion_identity_joints(q)
        for i in range(j):
            if sk.end_site[i]:
                continue
            if (not orders[i] and not identity[i]) or 0 < len(orders[i]) < 3:
                pos = tuple(c for c in sk.channels[i] if c.endswith("position"))
                sk.channels[i] = pos + tuple(a + "rotation" for a in default_order)
        values = _core.bvh_encode_pose(sk.channels, q, t)
        return cls._wrap(sk, values, _frame_time(frame_time))

    @classmethod
    def from_global(cls, skeleton: Skeleton, positions, rotations: Rotation, frame_time: float) -> Motion:
        """A Motion from global joint positions (F, J, 3) and rotations (Rotation (F, J)),
        in the order :meth:`fk` returns them: ``Motion.from_global(sk, *m.fk(), dt)``."""
        lr, lt = local_from_global(skeleton.parents, positions, rotations)
        return cls.from_local(skeleton, lr, lt, frame_time)

    def _with_local(self, q: np.ndarray, t: np.ndarray, frame_time: float | None = None,
                    skeleton: Skeleton | None = None) -> Motion:
        return Motion.from_local(skeleton or self.skeleton, _raw(np.ascontiguousarray(q)), t,
                                 self.frame_time if frame_time is None else frame_time)

    # -------------------------------------------------------------- editing

    def __getitem__(self, frames) -> Motion:
        """Frames by index, slice, integer array or boolean mask: a new Motion."""
        v = self.values[frames]
        if v.ndim == 1:
            v = v[None]
        return Motion(self.skeleton.copy(), v, self.frame_time)

    @staticmethod
    def concatenate(motions) -> Motion:
        """Join motions of the same skeleton and frame time end to end."""
        motions = list(motions)
        if not motions or not all(isinstance(m, Motion) for m in motions):
            raise TypeError("concatenate needs a non-empty sequence of Motion objects")
        first = motions[0]
        for m in motions[1:]:
            if m.skeleton != first.skeleton:
                raise ValueError("cannot concatenate motions of different skeletons")
            if m.frame_time != first.frame_time:
                raise ValueError(f"cannot concatenate frame times {first.frame_time} and {m.frame_time}")
        return Motion._wrap(first.skeleton.copy(), np.concatenate([m.values for m in motions]), first.frame_time)

    def resample(self, fps: float) -> Motion:
        """The motion at a new frame rate: slerp for rotations, lerp for translations.

        The new frames cover ``[0, duration]`` at spacing ``1 / fps``.
        """
        fps = float(fps)
        if not fps > 0:
            raise ValueError(f"`fps` must be positive, got {fps}")
        if len(self) < 2:
            return self[:]
        q, t = self._decode()
        qn, tn = _core.motion_resample(q, t, self.frame_time, fps)
        return self._with_local(qn, tn, frame_time=1.0 / fps)

    def blend(self, other: Motion, weight) -> Motion:
        """Per-frame blend ``(1 - w) self + w other`` (slerp / lerp), ``w`` scalar or (F,)."""
        if not isinstance(other, Motion) or other.skeleton.names != self.skeleton.names:
            raise ValueError("blend needs a Motion of the same skeleton")
        if len(other) != len(self):
            raise ValueError(f"blend needs the same number of frames, got {len(self)} and {len(other)}")
        w = np.ascontiguousarray(np.broadcast_to(as_float_array(weight, "weight"), (len(self),)))
        sk = self.skeleton
        if other.skeleton.channels == sk.channels and all(len(sk.rotation_order(i)) in (0, 3) for i in range(len(sk))):
            # the encoder's own layout: decoded, blended and encoded block by block in
            # the core (the numbers of the three steps below, bit for bit)
            values = _core.motion_blend_channels(sk.channels, sk.offsets, self.values, other.values, w)
            return Motion._wrap(sk.copy(), values, self.frame_time)
        q0, t0 = self._decode()
        q1, t1 = other._decode()
        return self._with_local(*_core.motion_blend(q0, t0, q1, t1, w))

    def reorder(self, order: str) -> Motion:
        """The same motion with every joint's rotation channels in Euler ``order``
        (e.g. ``"ZXY"``, intrinsic); position channels stay first."""
        if not isinstance(order, str) or sorted(order) != ["X", "Y", "Z"]:
            raise ValueError(f"`order` must be a permutation of 'XYZ', got {order!r}")
        sk = self.skeleton.copy()
        for i, ch in enumerate(sk.channels):
            if any(c.endswith("rotation") for c in ch):
                sk.channels[i] = tuple(c for c in ch if c.endswith("position")) + tuple(a + "rotation" for a in order)
        q, t = self._decode()
        return self._with_local(q, t, skeleton=sk)

    def scale(self, factor: float) -> Motion:
        """Lengths scaled by ``factor`` (offsets and position channels), e.g. cm to m."""
        factor = float(factor)
        sk = self.skeleton.copy()
        is_position = [label.endswith("position") for ch in sk.channels for label in ch]
        sk.offsets, v = _core.motion_scale(as_float_array(sk.offsets, "offsets"), self.values, is_position, factor)
        return Motion._wrap(sk, v, self.frame_time)

    def split_facing(self, up: str = "y", joint: int | str = 0):
        """Split a joint's global rotation (the joint by index or name) ``R = facing * rest`` with ``facing`` about the
        vertical axis ``up`` (the character's heading) and ``rest`` its tilt.

        Returns
        -------
        facing, rest : Rotation, shape (F,)
        """
        axis = [0.0, 0.0, 0.0]
        axis["xyz".index(up.lower())] = 1.0
        _, rot = self.fk()
        return swing_twist_facing(rot[:, self.skeleton.joint(joint)], axis)

    def mirror(self, pairs: dict[str, str], axis: str = "x") -> Motion:
        """Mirror left and right: reflect across the plane normal to ``axis`` and swap
        the data of each joint pair in ``pairs`` (``{"LeftArm": "RightArm", ...}``, by
        name or index; either direction is enough)."""
        k = "xyz".index(axis.lower())
        names = self.skeleton.names
        swap = np.arange(len(names))
        for a, b in pairs.items():
            ia, ib = self.skeleton.joint(a), self.skeleton.joint(b)
            swap[ia], swap[ib] = ib, ia
        q, t = self._decode()
        return self._with_local(*_core.motion_mirror(q, t, swap.tolist(), k))

    def retarget(self, target: Skeleton, *, names=None, mode: str = "directions", scale=None,
                 up: str = "y") -> Motion:
        """This motion on another skeleton, e.g. an A-pose clip onto a T-pose skeleton.

        Each target joint follows one source joint (see ``names``). With the source's
        global rotations ``G_s`` (from :meth:`fk`) the target's global rotations are,
        by ``mode``:

        - ``"directions"`` (default): ``G_t = G_s D`` with a fixed rest-pose correction
          ``D`` per joint that turns the target's rest bones onto the source's, so the
          target's bones point where the source's do in every frame (exactly for a
          joint with one child, as a best fit for several). For a joint with one
          child, ``D`` is the minimal rotation between the two rest bone
          directions; with several children, the best fit over all of them (Wahba's
          problem, solved by Kabsch's SVD as in :meth:`Rotation.align_vectors` on the
          unnormalised bones: each direction weighted by the product of its two bone
          lengths), which also fixes the twist; when the children lie on one line, the
          longest bone is aligned exactly and the turn about it fits the others. A
          leaf (an end site) takes its parent's correction, so it does not turn
          against its parent unless the source's does.
        - ``"global"``: ``G_t = G_s``: every joint carries its source joint's global
          rotation exactly, twist included (local rotations are the source's for the
          same hierarchy). Meant for rest poses that differ only by rotations the
          target should not undo, such as the same rest directions with other bone
          lengths; a difference of rest bone directions is kept (an A-pose clip played
          on a T-pose skeleton in this mode keeps the arms 45 degrees higher).

        Non-root joints keep the target's offsets; each root's translation is its
        source joint's global position times the ``scale`` factor (about the origin).
        Computed in the core (``kinemath::motion::retarget``).

        Parameters
        ----------
        target : Skeleton
        names : dict of str to str, optional
            Source joint name -> target joint name. The rule: a target joint named as a
            value takes the source joint of its key; every other target joint takes the
            source joint of the same name, unless that source joint is a key of
            ``names`` (it then drives only the joint it is mapped to). Every target
            joint needs a source joint; source joints that no target joint takes (e.g.
            fingers the target lacks) are left out.
        mode : {"directions", "global"}
        scale : None, "auto" or float
            Factor of the root translations: ``None`` (default) copies them;
            ``"auto"`` takes the ratio of the target's leg length to the source's, each
            the rest-pose height of the skeleton's first root above its lowest joint
            (end sites included) along ``up``; a float is the factor itself.
        up : {"x", "y", "z"}
            The vertical axis of both skeletons, for ``scale="auto"``.

        Returns
        -------
        Motion
            On a copy of ``target``, with as many frames as this motion.

        Raises
        ------
        ValueError
            When joints cannot be matched: one error naming the skeleton (``source`` or
            ``target``, with its joint count) and listing every missing joint; for a
            name that a skeleton repeats (see :meth:`Skeleton.index`); for a bad
            ``mode``, ``scale`` or ``up``, and for ``scale="auto"`` on a skeleton whose
            root is not above its lowest joint.

        Examples
        --------
        >>> import numpy as np, kinemath
        >>> m = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))[:5]
        >>> big = m.scale(1.7).skeleton                  # the same character, 1.7 times larger
        >>> big.names[0] = "Hips"
        >>> out = m.retarget(big, names={"RootJoint": "Hips"}, scale="auto")
        >>> bool(np.allclose(out.fk()[0], 1.7 * m.fk()[0], rtol=0, atol=1e-12))
        True
        >>> m.retarget(big)
        Traceback (most recent call last):
        ...
        ValueError: cannot retarget: the source skeleton (25 joints) has no joint named 'Hips'. Match joints by name with names={source_name: target_name}.
        """
        if not isinstance(target, Skeleton):
            raise TypeError(f"`target` must be a Skeleton, got {type(target).__name__}")
        if mode not in ("directions", "global"):
            raise ValueError(f"`mode` must be 'directions' or 'global', got {mode!r}")
        axis = [0.0, 0.0, 0.0]
        axis[axis_index(up)] = 1.0
        if scale is None:
            factor = 1.0
        elif isinstance(scale, str):
            if scale != "auto":
                raise ValueError(f"`scale` must be None, 'auto' or a number, got {scale!r}")
            factor = None  # the core's leg-length ratio
        elif isinstance(scale, (bool, np.bool_)):
            raise TypeError(f"`scale` must be None, 'auto' or a number, got {scale!r}")
        else:
            factor = real_scalar(scale, "scale")  # the core checks it is positive and finite
        idx = _retarget_map(self.skeleton, target, names)
        src = self.skeleton
        pos, rot = self.fk()
        lr, lt = _core.motion_retarget(
            src.parents, as_float_array(src.offsets, "offsets"), target.parents,
            as_float_array(target.offsets, "offsets"), idx, pos, rot._quat, mode == "global", factor, axis,
        )
        return Motion.from_local(target, _raw(lr), lt, self.frame_time)


def _frame_time(frame_time) -> float:
    """``frame_time`` as a float, checked to be finite and non-negative."""
    frame_time = float(frame_time)
    if not frame_time >= 0 or not np.isfinite(frame_time):
        raise ValueError(f"`frame_time` must be a finite non-negative number, got {frame_time}")
    return frame_time


def _retarget_map(source: Skeleton, target: Skeleton, names) -> list[int]:
    """The source joint of each target joint by the rule of :meth:`Motion.retarget`;
    one ValueError listing every joint that cannot be matched."""
    if names is not None and not isinstance(names, Mapping):
        raise TypeError(f"`names` must be a mapping of source joint names to target joint names, "
                        f"got {type(names).__name__}")
    names = {} if names is None else dict(names)
    for k, v in names.items():
        if not isinstance(k, str) or not isinstance(v, str):
            raise TypeError(f"`names` maps source joint names to target joint names (str), got {k!r}: {v!r}")
    by_target: dict[str, str] = {}
    repeated = []
    for k, v in names.items():
        if v in by_target and v not in repeated:
            repeated.append(v)
        by_target[v] = k
    src_missing = [k for k in names if k not in source.names]
    tgt_missing = [v for v in by_target if v not in target.names]
    idx, taken = [], []
    for t in target.names:
        target.index(t)  # raises for a name the target repeats
        s = by_target.get(t, None if t in names else t)
        if s is None:
            taken.append(t)
        elif s in source.names:
            idx.append(source.index(s))
        elif s not in src_missing:
            src_missing.append(s)
    problems = []
    for which, sk, missing in (("source", source, src_missing), ("target", target, tgt_missing)):
        if missing:
            problems.append(
                f"the {which} skeleton ({len(sk)} joints) has no joint{'s' if len(missing) > 1 else ''} named"
                f" {_listed(missing)}"
            )
    if taken:
        problems.append(
            f"target joint{'s' if len(taken) > 1 else ''} {_listed(taken)} {'have' if len(taken) > 1 else 'has'} no"
            " source joint (the source joint of that name is mapped elsewhere in `names`)"
        )
    if repeated:
        problems.append(f"`names` maps several source joints to {_listed(repeated)}")
    if problems:
        raise ValueError(
            "cannot retarget: " + "; ".join(problems) + ". Match joints by name with names={source_name: target_name}."
        )
    return idx


def _listed(names: list[str]) -> str:
    return ", ".join(map(repr, names))


def swing_twist_facing(r: Rotation, axis) -> tuple[Rotation, Rotation]:
    """Split ``r = twist * rest`` where ``twist`` is about ``axis`` (normalised; a
    zero axis raises ValueError) and ``rest`` has no rotation about it (the swing).

    ``twist`` is the normalised projection of the quaternion onto ``axis``. At ``r`` a
    rotation by pi about an axis perpendicular to ``axis`` the twist is undetermined:
    it is the identity and ``rest`` is ``r``. Computed in one core kernel
    (``kinemath::motion::swing_twist``).

    Parameters
    ----------
    r : Rotation, any shape
    axis : array_like, shape (3,)

    Returns
    -------
    twist, rest : Rotation, the shape of ``r``

    Examples
    --------
    >>> r = Rotation.from_euler("YX", [40, 30], degrees=True)
    >>> twist, rest = swing_twist_facing(r, [0, 1, 0])
    >>> twist.as_euler("YXZ", degrees=True).round(12) + 0.0, rest.as_euler("YXZ", degrees=True).round(12) + 0.0
    (array([40.,  0.,  0.]), array([ 0., 30.,  0.]))
    """
    a = as_float_array(axis, "axis")
    if a.shape != (3,):
        raise ValueError(f"Expected `axis` to have shape (3,), got {a.shape}.")
    twist, rest = _core.motion_swing_twist(r._quat, a.tolist())
    return _raw(twist), _raw(rest)
