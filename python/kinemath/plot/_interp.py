"""The interpolation figure: the numbers (speeds, the determinant of matrix lerp) and
their drawing, apart, so that the numbers can be checked without a figure."""

from __future__ import annotations

import numpy as np

from kinemath._arrays import whole_number
from kinemath.plot._base import _matplotlib

# The methods in the order they are drawn; the Euler lerp is the lecture's XYZ one.
_METHODS = ("slerp", "rotvec offset  a·exp(t log(a⁻¹b))", "nlerp", "rotation-vector lerp", "Euler XYZ lerp")


def _pair(a, b):
    """``a`` and ``b``, by default 150 deg about x and 150 deg about (-0.6, 0.8, 0)."""
    from kinemath import Rotation

    if a is None:
        a = Rotation.from_rotvec(np.radians(150) * np.array([1.0, 0.0, 0.0]))
    if b is None:
        b = Rotation.from_rotvec(np.radians(150) * np.array([-0.6, 0.8, 0.0]))
    for r, name in ((a, "a"), (b, "b")):
        if not isinstance(r, Rotation) or r.single is False:
            raise TypeError(f"`{name}` must be a single Rotation, got {type(r).__name__}"
                            + ("" if not isinstance(r, Rotation) else f" of shape {r.shape}"))
    return a, b


def _samples(samples) -> np.ndarray:
    return np.linspace(0.0, 1.0, whole_number(samples, "samples", 2))


def interpolation_speeds(a=None, b=None, *, samples: int = 201):
    """Angular speed of each interpolation method from ``a`` (t = 0) to ``b`` (t = 1).

    The methods are :func:`kinemath.interp.slerp`, :func:`~kinemath.interp.rotvec_offset`,
    :func:`~kinemath.interp.nlerp`, :func:`~kinemath.interp.rotvec_lerp` and the lerp of
    intrinsic XYZ Euler angles. The speed between two samples is the angle between
    their rotations over the step in ``t`` (:func:`kinemath.interp.angular_speed`), so
    slerp's is the angle from ``a`` to ``b`` at every ``t``, and the others vary.

    Parameters
    ----------
    a, b : Rotation, optional
        Single rotations; defaults 150 deg about x and 150 deg about (-0.6, 0.8, 0), a
        pair where every difference is visible.
    samples : int, optional
        Number of values of ``t`` in ``[0, 1]``, at least 2.

    Returns
    -------
    t : ndarray, shape (samples - 1,)
        Midpoints of the steps.
    speeds : dict of str to ndarray, shape (samples - 1,)
        Radians per unit ``t``, by method name.

    Examples
    --------
    >>> t, speeds = interpolation_speeds(samples=11)
    >>> t.shape, sorted(speeds)[:2]
    ((10,), ['Euler XYZ lerp', 'nlerp'])
    >>> bool(np.ptp(speeds["slerp"]) < 1e-9 < np.ptp(speeds["nlerp"]))
    True
    """
    from kinemath import Rotation, interp

    a, b = _pair(a, b)
    t = _samples(samples)
    ea, eb = a.as_euler("XYZ"), b.as_euler("XYZ")
    rotations = (
        interp.slerp(a, b, t),
        interp.rotvec_offset(a, b, t),
        interp.nlerp(a, b, t),
        interp.rotvec_lerp(a, b, t),
        Rotation.from_euler("XYZ", (1 - t)[:, None] * ea + t[:, None] * eb),
    )
    dt = t[1] - t[0]
    speeds = {name: interp.angular_speed(r, dt) for name, r in zip(_METHODS, rotations)}
    return 0.5 * (t[1:] + t[:-1]), speeds


def matrix_lerp_determinant(a, b, t) -> np.ndarray:
    """``det`` of the entry-wise matrix lerp ``(1 - t) A + t B``, which is 1 only for
    rotations: the lerp leaves SO(3) in between.

    Parameters
    ----------
    a, b : Rotation or array_like, shape (3, 3)
    t : float or array_like, shape (N,)

    Returns
    -------
    float or ndarray, shape of ``t``

    Examples
    --------
    Halfway between R_y(-90 deg) and R_y(+90 deg) the lerp is ``diag(0, 1, 0)``:

    >>> from kinemath import Rotation
    >>> ry = Rotation.from_euler("y", [[-90], [90]], degrees=True)
    >>> abs(float(matrix_lerp_determinant(ry[0], ry[1], 0.5))) < 1e-15
    True
    """
    from kinemath import interp

    m = interp.matrix_lerp(a, b, t)
    return np.linalg.det(m)


def plot_interpolation_comparison(a=None, b=None, *, samples: int = 201, fig=None):
    """The lecture's interpolation methods side by side, from rotation ``a`` to ``b``.

    Left: the angular speed of each method over ``t`` in ``[0, 1]``
    (:func:`interpolation_speeds`): slerp and the offset method are flat at the
    angle between ``a`` and ``b``; nlerp and Euler-angle lerp vary; rotation-vector
    lerp takes a longer, non-geodesic path. Right: ``det`` of the entry-wise matrix
    lerp (:func:`matrix_lerp_determinant`), which leaves the rotations (``det = 1``).

    Parameters
    ----------
    a, b : Rotation, optional
        Defaults: 150 deg about x and 150 deg about (-0.6, 0.8, 0), a pair where every
        difference is visible.
    samples : int, optional
        Values of ``t``, at least 2.
    fig : matplotlib Figure, optional
        Draw into this (empty) figure; by default a new one (11 x 4.2 in).

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: the speeds, the determinant.

    Examples
    --------
    >>> fig = plot_interpolation_comparison(samples=21)
    >>> [ax.get_title() for ax in fig.axes]
    ['speed along the interpolation', 'entry-wise matrix lerp leaves SO(3)']
    """
    _matplotlib()
    from matplotlib.figure import Figure

    a, b = _pair(a, b)
    mid, speeds = interpolation_speeds(a, b, samples=samples)
    t = _samples(samples)
    fig = fig or Figure(figsize=(11, 4.2), layout="constrained")
    ax_speed, ax_det = fig.subplots(1, 2, width_ratios=[1.6, 1])
    styles = ["-", "--", "-.", ":", (0, (5, 1, 1, 1))]
    for (label, speed), style in zip(speeds.items(), styles):
        ax_speed.plot(mid, np.degrees(speed), linestyle=style, lw=2, label=label)
    ax_speed.set_xlabel("t")
    ax_speed.set_ylabel("angular speed (deg per unit t)")
    ax_speed.set_title("speed along the interpolation")
    ax_speed.legend(loc="best", fontsize=8)
    ax_speed.grid(alpha=0.3)
    ax_det.plot(t, matrix_lerp_determinant(a, b, t), lw=2, color="crimson", label="matrix lerp")
    ax_det.axhline(1.0, color="grey", lw=1, ls="--", label="rotations (det = 1)")
    ax_det.set_xlabel("t")
    ax_det.set_ylabel("det")
    ax_det.set_title("entry-wise matrix lerp leaves SO(3)")
    ax_det.legend(loc="best", fontsize=8)
    ax_det.grid(alpha=0.3)
    return fig
