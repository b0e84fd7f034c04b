"""``show``: the browser viewer of :mod:`kinemath.viewer`, for a notebook or a file."""

from __future__ import annotations


def show(motions, **options):
    """The motion viewer of :mod:`kinemath.viewer` for a notebook (or a file).

    Parameters
    ----------
    motions : Motion or sequence of Motion
    **options
        Those of :class:`kinemath.viewer.View`: ``labels``, ``colors``, ``layout``
        (``"overlay"`` or ``"side"``), ``title``, ``up``, ``step``, ``height``.

    Returns
    -------
    kinemath.viewer.View
        Jupyter shows it inline (``_repr_html_``); ``.save(path)`` writes the page.
        Long clips keep every n-th frame (:func:`kinemath.viewer.inline_step`).

    Examples
    --------
    >>> import kinemath
    >>> from kinemath.plot import show
    >>> m = kinemath.read_bvh(kinemath.sample_bvh("fairmotion_sinusoidal.bvh"))
    >>> show([m, m.scale(1.5)], labels=["1x", "1.5x"], layout="side").step
    1
    """
    from kinemath.viewer import View

    return View(motions, **options)
