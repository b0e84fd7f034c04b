"""kinemath.plot: stick figures and motion pictures (matplotlib, Agg, no display)."""

from __future__ import annotations

import struct
import sys

import numpy as np
import pytest

import kinemath
from kinemath import plot

pytest.importorskip("matplotlib")
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection  # noqa: E402

WALK = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))  # y-up, metres, walks along +z
BVHIO = kinemath.read_bvh(kinemath.sample_bvh("bvhio_example.bvh"))  # centimetres


def _axes(fig):
    """(3D axes, top-down axes) of a plot_motion figure."""
    ax3 = next(a for a in fig.axes if a.name == "3d")
    top = next(a for a in fig.axes if a.name != "3d" and a.get_title().startswith("root trajectory"))
    return ax3, top


@pytest.mark.parametrize("up", ["x", "y", "z"])
def test_view_axes_are_a_rotation(up):
    h1, h2, v = plot.view_axes(up)
    assert v == "xyz".index(up)
    m = np.eye(3)[[h1, h2, v]]
    assert np.linalg.det(m) == pytest.approx(1.0)  # no mirror image


def test_view_axes_rejects_bad_up():
    with pytest.raises(ValueError, match=r"^`up` must be one of 'x', 'y', 'z', got 'w'$"):
        plot.view_axes("w")


def test_default_frames():
    assert plot.default_frames(182) == [0, 36, 72, 109, 145, 181]
    assert plot.default_frames(3) == [0, 1, 2]
    assert plot.default_frames(1) == [0]


def test_guess_units():
    assert plot.guess_units(WALK.skeleton) == "m"
    assert plot.guess_units(BVHIO.skeleton) == "cm"
    assert plot.guess_units(WALK.scale(100).skeleton) == "cm"
    assert plot.guess_units(WALK.scale(1000).skeleton) == "units"


def test_plot_skeleton_2d_segments():
    fig = Figure()
    ax = fig.add_subplot()
    pos = WALK.fk()[0][10]
    parents = WALK.skeleton.parents
    side = plot.plot_skeleton(ax, pos, parents, up="y", color="red")
    top = plot.plot_skeleton(ax, pos, parents, up="y", view="top")
    assert isinstance(side, LineCollection)
    child = np.flatnonzero(parents >= 0)
    seg = np.array(side.get_segments())
    assert seg.shape == (len(child), 2, 2)
    # side view of a y-up clip: horizontal z, vertical y; each bone from parent to child
    np.testing.assert_allclose(seg[:, 0], pos[parents[child]][:, [2, 1]])
    np.testing.assert_allclose(seg[:, 1], pos[child][:, [2, 1]])
    np.testing.assert_allclose(np.array(top.get_segments())[:, 1], pos[child][:, [2, 0]])
    np.testing.assert_allclose(side.get_colors()[0], [1, 0, 0, 1])


def test_plot_skeleton_3d_is_upright():
    fig = Figure()
    ax = fig.add_subplot(projection="3d")
    pos = WALK.fk()[0][0]
    plot.plot_skeleton(ax, pos, WALK.skeleton.parents, up="y")
    low, high = ax.get_zlim()
    # the vertical plot axis spans the clip's heights (feet near 0, head near 1.6 m)
    assert low <= pos[:, 1].min() and high >= pos[:, 1].max()
    assert high - low < 2.0


def test_plot_skeleton_bad_input():
    fig = Figure()
    ax = fig.add_subplot()
    with pytest.raises(ValueError, match=r"^Expected `positions_frame` to have shape \(J, 3\), got \(4, 2\)\.$"):
        plot.plot_skeleton(ax, np.zeros((4, 2)), [-1, 0, 1, 2])
    with pytest.raises(ValueError, match=r"^Expected `parents` to have shape \(4,\), got \(2,\)\.$"):
        plot.plot_skeleton(ax, np.zeros((4, 3)), [-1, 0])
    with pytest.raises(ValueError, match=r"^`view` must be one of side, front, top, got 'back'$"):
        plot.plot_skeleton(ax, np.zeros((2, 3)), [-1, 0], view="back")


def test_plot_motion_layout_labels_and_equal_scales():
    fig = plot.plot_motion(WALK)
    assert isinstance(fig, Figure)
    ax3, top = _axes(fig)
    assert len(fig.axes) == 3  # 3D, top-down, colour bar
    assert (ax3.get_xlabel(), ax3.get_ylabel(), ax3.get_zlabel()) == ("z (m)", "x (m)", "y (m)")
    assert (top.get_xlabel(), top.get_ylabel()) == ("z (m)", "x (m)")
    # 3D: the box has the proportions of the data ranges, so one metre is one metre on every axis
    spans = np.array([np.ptp(ax3.get_xlim()), np.ptp(ax3.get_ylim()), np.ptp(ax3.get_zlim())])
    box = np.array(ax3.get_box_aspect())
    np.testing.assert_allclose(box / box.max(), spans / spans.max(), rtol=1e-9)
    # the whole walk (4.5 m along z) and the body height fit, and the figure is upright
    pos = WALK.fk()[0]
    assert ax3.get_xlim()[0] <= pos[:, 0, 2].min() and ax3.get_xlim()[1] >= pos[:, 0, 2].max()
    assert ax3.get_zlim()[0] <= 0.0 and ax3.get_zlim()[1] >= 1.5
    assert top.get_aspect() == 1.0
    # six poses in 3D, coloured from the start to the end of the colour ramp
    poses = [c for c in ax3.collections if isinstance(c, Line3DCollection)]
    assert len(poses) == 6
    assert not np.allclose(poses[0].get_colors()[0], poses[-1].get_colors()[0])


def test_plot_motion_frames_units_up_and_title():
    fig = plot.plot_motion(BVHIO, frames=[1], up="z", units="inch", title="hello")
    ax3, top = _axes(fig)
    assert ax3.get_zlabel() == "z (inch)" and top.get_xlabel() == "x (inch)"
    assert ax3.get_title() == "1 of 2 frames"
    assert fig.get_suptitle() == "hello"


def test_plot_motion_into_a_given_figure_and_single_frame(tmp_path):
    fig = Figure(figsize=(6, 4))
    assert plot.plot_motion(WALK[5:6], fig=fig) is fig
    path = tmp_path / "one.png"
    fig.savefig(path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("frames", [[182], [-1], [0.5], []])
def test_plot_motion_bad_frames(frames):
    message = (rf"^frame {frames[0]} is not an index of a clip of 182 frames \(0 to 181\)$" if frames
               else r"^`frames` is empty$")
    with pytest.raises(ValueError, match=message):
        plot.plot_motion(WALK, frames=frames)


def test_saved_png(tmp_path):
    path = tmp_path / "walk.png"
    plot.plot_motion(WALK).savefig(path, dpi=80)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert width > 600 and height > 400 and len(data) > 20_000


def test_missing_matplotlib_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ImportError, match=r"pip install 'kinemath\[plot\]'"):
        plot.plot_motion(WALK)
    with pytest.raises(ImportError, match=r"^kinemath's plotting needs matplotlib, which is not installed: pip install"):
        plot.plot_skeleton(None, np.zeros((1, 3)), [-1])


def test_interpolation_comparison_shows_the_lecture_facts(tmp_path):
    """Slerp's speed line is flat, nlerp's is not, and the matrix lerp's det dips
    below 1 (values from the plotted data, checked by hand-derived properties)."""
    from kinemath.plot import plot_interpolation_comparison

    fig = plot_interpolation_comparison(samples=101)
    speed, det = fig.axes[0], fig.axes[1]
    lines = {ln.get_label(): ln.get_ydata() for ln in speed.get_lines()}
    slerp, nlerp = lines["slerp"], lines["nlerp"]
    assert np.ptp(slerp) < 1e-9 * slerp.mean()
    assert np.ptp(nlerp) > 0.1 * nlerp.mean()
    # slerp's speed is the angle between the endpoints: 150 deg about x vs 150 deg
    # about (-0.6, 0.8, 0) differ by the angle of their relative rotation
    from scipy.spatial.transform import Rotation as S

    rel = S.from_rotvec(np.radians(150) * np.array([1.0, 0, 0])).inv() * S.from_rotvec(
        np.radians(150) * np.array([-0.6, 0.8, 0]))
    np.testing.assert_allclose(slerp, np.degrees(rel.magnitude()), rtol=1e-9)
    d = det.get_lines()[0].get_ydata()
    assert d.min() < 0.5 and abs(d[0] - 1) < 1e-12 and abs(d[-1] - 1) < 1e-12
    out = tmp_path / "interp.png"
    fig.savefig(out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
