r"""Gimbal lock: the rotation axes of an Euler sequence, and the one-parameter family
of angle triples that give one rotation when the middle angle is singular.

The family, derived
-------------------
Write ``R_n(t)`` for the rotation by ``t`` about the unit axis ``n``, and ``e_A`` for
the coordinate axis of letter ``A``. For any rotation ``Q``,
``Q R_n(t) Q^T = R_{Q n}(t)`` (conjugation turns the axis).

*Intrinsic* ``"ABC"`` with angles ``(a, b, c)`` is ``R = R_A(a) R_B(b) R_C(c)``.
Moving ``R_C(c)`` to the left of ``R_B(b)``,

    ``R = R_A(a) R_{R_B(b) e_C}(c) R_B(b)``.

At a singular middle angle, ``R_B(b) e_C = tau e_A`` with ``tau = +-1``, so
``R = R_A(a) R_A(tau c) R_B(b) = R_A(a + tau c) R_B(b)``: only ``a + tau c`` matters,
and ``(a + s, b, c - tau s)`` is the same rotation for every ``s``.

*Extrinsic* ``"abc"`` is ``R = R_C(c) R_B(b) R_A(a) = R_C(c) R_{R_B(b) e_A}(a) R_B(b)``;
with ``R_B(b) e_A = tau' e_C`` only ``c + tau' a`` matters, and the family is
``(a + s, b, c - tau' s)``.

The signs: ``R_j(t) e_k = cos(t) e_k + sin(t) e_j x e_k``.

- Tait-Bryan sequences (three different axes) lock at ``b = +-pi/2``. With
  ``eps = +1`` when ``ABC`` is a cyclic order of ``xyz`` (``XYZ``, ``YZX``, ``ZXY``)
  and ``-1`` otherwise, ``e_B x e_C = eps e_A`` and ``e_B x e_A = -eps e_C``, so
  ``tau = sign(b) eps`` (intrinsic) and ``tau' = -sign(b) eps`` (extrinsic).
- Proper Euler sequences (first axis = third axis) lock at ``b = 0`` and ``b = pi``,
  where ``R_B(b) e_A = cos(b) e_A``: ``tau = tau' = cos(b)``.

So intrinsic ``XYZ`` at ``b = +90 deg`` has the family ``(a + s, 90, c - s)``, and
extrinsic ``xyz`` at ``+90 deg`` has ``(a + s, 90, c + s)``.
"""

from __future__ import annotations

import numpy as np

from kinemath.plot._base import _matplotlib

_CYCLIC = ("XYZ", "YZX", "ZXY")


def _sequence(seq) -> str:
    if (not isinstance(seq, str) or len(seq) != 3 or not (seq.isupper() or seq.islower())
            or any(ch not in "XYZ" for ch in seq.upper()) or seq[0] == seq[1] or seq[1] == seq[2]):
        raise ValueError(f"`seq` must be 3 axes from xyz, all uppercase (intrinsic) or all lowercase (extrinsic), "
                         f"without two equal neighbours, e.g. 'XYZ' or 'zxz'; got {seq!r}")
    return seq


def gimbal_lock_angles(seq: str, *, degrees: bool = False) -> tuple[float, float]:
    """The two middle angles at which ``seq`` is in gimbal lock.

    ``(-pi/2, pi/2)`` for Tait-Bryan sequences (three different axes), ``(0, pi)`` for
    proper Euler sequences (first axis = third axis).

    Examples
    --------
    >>> gimbal_lock_angles("XYZ", degrees=True), gimbal_lock_angles("zxz", degrees=True)
    ((-90.0, 90.0), (0.0, 180.0))
    """
    seq = _sequence(seq)
    lock = (0.0, 180.0) if seq[0] == seq[2] else (-90.0, 90.0)
    return lock if degrees else (float(np.radians(lock[0])), float(np.radians(lock[1])))


def _locked_middle(seq: str, middle, degrees: bool) -> tuple[float, float]:
    """``(middle in degrees, tau)`` for a singular middle angle, else a ValueError."""
    lock = gimbal_lock_angles(seq, degrees=True)
    if middle is None:
        middle_deg = lock[1] if seq[0] != seq[2] else lock[0]
    else:
        middle_deg = float(middle) if degrees else float(np.degrees(middle))
    near = [m for m in lock if abs(middle_deg - m) < 1e-9]
    if not near:
        unit = "deg" if degrees else "rad"
        shown = lock if degrees else gimbal_lock_angles(seq)
        raise ValueError(f"`middle` must be a gimbal-lock angle of {seq!r}, {shown[0]:.6g} or {shown[1]:.6g} {unit}; "
                         f"got {middle!r}")
    m = near[0]
    if seq[0] == seq[2]:
        tau = 1.0 if m == 0.0 else -1.0
    else:
        eps = 1.0 if seq.upper() in _CYCLIC else -1.0
        tau = np.sign(m) * eps * (1.0 if seq.isupper() else -1.0)
    return m, float(tau)


def gimbal_family_sign(seq: str, middle=None, *, degrees: bool = False) -> int:
    """``k`` such that ``(a + s, middle, c + k s)`` is one rotation for every ``s``.

    ``middle`` must be a gimbal-lock angle of ``seq`` (default ``+pi/2`` for Tait-Bryan
    sequences, ``0`` for proper Euler ones). The derivation is in this module's
    docstring: ``k = -tau``.

    Examples
    --------
    >>> gimbal_family_sign("XYZ", 90, degrees=True), gimbal_family_sign("xyz", 90, degrees=True)
    (-1, 1)
    >>> gimbal_family_sign("XYZ", -90, degrees=True), gimbal_family_sign("ZXZ", 180, degrees=True)
    (1, 1)
    """
    _, tau = _locked_middle(_sequence(seq), middle, degrees)
    return int(-tau)


def gimbal_family(seq: str, first: float, third: float, s, *, middle=None, degrees: bool = False) -> np.ndarray:
    """Angle triples ``(first + s, middle, third + k s)`` of sequence ``seq``, all
    describing one rotation (``k`` from :func:`gimbal_family_sign`).

    Parameters
    ----------
    seq : str
        Three axes, uppercase intrinsic or lowercase extrinsic (as
        :meth:`kinemath.Rotation.from_euler`).
    first, third : float
        The first and third angles of the member with ``s = 0``.
    s : float or array_like, shape (N,)
        The family parameter, in the unit of the angles.
    middle : float, optional
        A gimbal-lock angle of ``seq`` (see :func:`gimbal_lock_angles`); default
        ``+90 deg`` for Tait-Bryan sequences, ``0`` for proper Euler ones.
    degrees : bool
        Angles (and ``s``) in degrees.

    Returns
    -------
    ndarray, shape (N, 3) (or (3,) for a scalar ``s``)

    Examples
    --------
    >>> gimbal_family("XYZ", 20, 35, [0, 30], degrees=True)
    array([[20., 90., 35.],
           [50., 90.,  5.]])
    >>> r = Rotation.from_euler("XYZ", gimbal_family("XYZ", 20, 35, [0, 30], degrees=True), degrees=True)
    >>> bool(np.abs(r[0].as_matrix() - r[1].as_matrix()).max() < 1e-12)
    True
    """
    seq = _sequence(seq)
    m, tau = _locked_middle(seq, middle, degrees)
    mid = m if degrees else float(np.radians(m))
    s_arr = np.asarray(s, dtype=float)
    if s_arr.ndim > 1:
        raise ValueError(f"Expected `s` to have shape (N,) or (), got {s_arr.shape}.")
    out = np.stack(np.broadcast_arrays(float(first) + s_arr, np.full_like(s_arr, mid), float(third) - tau * s_arr),
                   axis=-1)
    return out


def gimbal_axes(seq: str, angles, *, degrees: bool = False) -> np.ndarray:
    """The three rotation axes of an Euler sequence at ``angles``, in world coordinates.

    Row ``i`` is the axis of the ``i``-th letter of ``seq`` as it stands once the
    rotations applied after it in the gimbal (nearer the world) have turned it:
    intrinsic ``"ABC"`` gives ``e_A``, ``R_A(a) e_B``, ``R_A(a) R_B(b) e_C``; extrinsic
    ``"abc"`` gives ``R_C(c) R_B(b) e_A``, ``R_C(c) e_B``, ``e_C``. In gimbal lock the
    first and third rows are parallel.

    Parameters
    ----------
    seq : str
    angles : array_like, shape (3,)
    degrees : bool

    Returns
    -------
    ndarray, shape (3, 3)

    Examples
    --------
    >>> gimbal_axes("XYZ", [0, 90, 0], degrees=True).round(12) + 0.0
    array([[1., 0., 0.],
           [0., 1., 0.],
           [1., 0., 0.]])
    """
    from kinemath import Rotation

    seq = _sequence(seq)
    a = np.asarray(angles, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"Expected `angles` to have shape (3,), got {a.shape}.")
    letters = seq.upper()
    unit = np.eye(3)
    steps = [Rotation.from_euler(ch, ang, degrees=degrees) for ch, ang in zip(letters, a)]
    order = range(3) if seq.isupper() else range(2, -1, -1)  # from the world inwards
    axes = np.empty((3, 3))
    turn = Rotation.identity()
    for i in order:
        axes[i] = turn.apply(unit["XYZ".index(letters[i])])
        turn = turn * steps[i]
    return axes


def _ring(axis: np.ndarray, radius: float, n: int = 73) -> np.ndarray:
    """Points ``(n, 3)`` of the circle of ``radius`` about ``axis`` (the gimbal ring)."""
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    t = np.linspace(0, 2 * np.pi, n)
    return radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)


def _matrix_text(m: np.ndarray) -> str:
    m = np.round(m, 6) + 0.0  # no "-0.000000"
    return "\n".join("  [" + " ".join(f"{x:+.6f}" for x in row) + "]" for row in m)


def plot_gimbal_lock(seq: str = "XYZ", first: float = 20.0, third: float = 35.0, *, middles=(0.0, 45.0, 90.0),
                     shift: float = 30.0, fig=None):
    """Gimbal lock in pictures: the rotation axes of ``seq`` as the middle angle goes
    to its singular value, and the family of angle triples that give one rotation.

    One 3D panel per middle angle in ``middles`` shows the three rotation axes
    (:func:`gimbal_axes`) with their gimbal rings; at the lock the first and third
    axes coincide. The last panel draws the family (:func:`gimbal_family`) as a line
    in the plane of the first and third angles and prints the matrix of two of its
    members (``s = 0`` and ``s = shift``), which are equal.

    Parameters
    ----------
    seq : str
        An Euler sequence (as :meth:`kinemath.Rotation.from_euler`).
    first, third : float
        Degrees; the first and third angles in every panel.
    middles : sequence of float
        Degrees; the last one must be a gimbal-lock angle of ``seq``.
    shift : float
        Degrees; the parameter ``s`` of the second printed member.
    fig : matplotlib Figure, optional
        Draw into this (empty) figure; by default a new one, 4 in wide per panel.

    Returns
    -------
    matplotlib.figure.Figure
        The 3D panels, then the family's plot and the matrices' text.

    Examples
    --------
    >>> fig = plot_gimbal_lock("XYZ")
    >>> [ax.get_title().splitlines()[0] for ax in fig.axes[:3]]
    ['XYZ, middle angle 0°', 'XYZ, middle angle 45°', 'XYZ, middle angle 90°']
    """
    _matplotlib()
    from matplotlib.figure import Figure

    from kinemath import Rotation

    seq = _sequence(seq)
    middles = [float(m) for m in np.atleast_1d(np.asarray(middles, dtype=float))]
    if not middles:
        raise ValueError("`middles` is empty")
    lock = middles[-1]
    k = gimbal_family_sign(seq, lock, degrees=True)
    fig = fig or Figure(figsize=(4.0 * len(middles) + 5.5, 5.0))
    # fixed margins: a layout engine would measure every 3D tick label, which takes longer than drawing
    grid = fig.add_gridspec(2, len(middles) + 1, width_ratios=[1.0] * len(middles) + [1.45], height_ratios=[1.0, 0.9],
                            left=0.01, right=0.99, bottom=0.04, top=0.84, wspace=0.2, hspace=0.35)
    names = ["first", "second", "third"]
    colours = ["C3", "C2", "C0"]
    for col, mid in enumerate(middles):
        ax = fig.add_subplot(grid[:, col], projection="3d")
        axes = gimbal_axes(seq, [first, mid, third], degrees=True)
        for i, (axis, radius) in enumerate(zip(axes, (1.0, 0.82, 0.64))):
            ring = _ring(axis, radius)
            ax.plot(ring[:, 0], ring[:, 1], ring[:, 2], color=colours[i], lw=1.5, alpha=0.7)
            tip = 1.25 * axis
            ax.plot([-tip[0], tip[0]], [-tip[1], tip[1]], [-tip[2], tip[2]], color=colours[i],
                    lw=3.0 - 0.7 * i, ls=("-", "-", "--")[i], label=f"{names[i]} axis ({seq[i]})")
            ax.text(*(1.38 * axis), seq[i], color=colours[i], fontsize=11, fontweight="bold")
        between = float(np.degrees(np.arccos(np.clip(abs(axes[0] @ axes[2]), 0.0, 1.0))))
        note = ("first and third axes coincide:\none degree of freedom lost" if between < 1e-6
                else f"angle between first and third axes {between:.3g}°")
        ax.set_title(f"{seq}, middle angle {mid:g}°\n{note}", fontsize=10)
        for setter in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
            setter(-1.3, 1.3)
        ax.set_box_aspect((1, 1, 1), zoom=1.1)
        for axis, name in zip((ax.xaxis, ax.yaxis, ax.zaxis), "xyz"):
            axis.set_ticks([-1.0, 0.0, 1.0])
            axis.set_label_text(name)
        ax.tick_params(labelsize=7, pad=0)
        ax.view_init(elev=22, azim=35)
        if col == 0:
            ax.legend(loc="upper left", fontsize=8)
    ax = fig.add_subplot(grid[0, -1])
    s = np.linspace(-180.0, 180.0, 361)
    fam = gimbal_family(seq, first, third, s, middle=lock, degrees=True)
    ax.plot(fam[:, 0], fam[:, 2], color="k", lw=1.5)
    members = gimbal_family(seq, first, third, [0.0, shift], middle=lock, degrees=True)
    ax.plot(members[:, 0], members[:, 2], "o", color="C1", ms=7)
    for m in members:
        ax.annotate(f"({m[0]:g}, {m[1]:g}, {m[2]:g})", (m[0], m[2]), textcoords="offset points", xytext=(8, 4),
                    fontsize=9)
    sign = "-" if k < 0 else "+"
    ax.set_title(f"one rotation: ({seq[0]} + s, {lock:g}°, {seq[2]} {sign} s)", fontsize=10)
    ax.set_xlabel(f"first angle {seq[0]} (deg)")
    ax.set_ylabel(f"third angle {seq[2]} (deg)")
    ax.grid(alpha=0.3)
    text = fig.add_subplot(grid[1, -1])
    text.set_axis_off()
    lines = []
    for m in members:
        lines.append(f"{seq}({m[0]:g}°, {m[1]:g}°, {m[2]:g}°) =")
        lines.append(_matrix_text(Rotation.from_euler(seq, m, degrees=True).as_matrix()))
    text.text(0.0, 1.0, "\n".join(lines), family="monospace", fontsize=9, va="top", transform=text.transAxes)
    fig.suptitle(f"Gimbal lock of the {'intrinsic' if seq.isupper() else 'extrinsic'} sequence {seq}")
    return fig
