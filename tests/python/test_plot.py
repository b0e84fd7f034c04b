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


# ------------------------------------------------------------------------------------
# the numbers of the lecture's figures
# ------------------------------------------------------------------------------------


def test_interpolation_speeds_slerp_constant_nlerp_not():
    from scipy.spatial.transform import Rotation as S

    t, speeds = plot.interpolation_speeds(samples=201)
    assert t.shape == (200,) and set(speeds) == {"slerp", "rotvec offset  a·exp(t log(a⁻¹b))", "nlerp",
                                                  "rotation-vector lerp", "Euler XYZ lerp"}
    # slerp (and the offset method, which is slerp) move at the angle between the
    # endpoints per unit t, to 1e-9 rad; scipy gives that angle
    angle = (S.from_rotvec(np.radians(150) * np.array([1.0, 0, 0])).inv()
             * S.from_rotvec(np.radians(150) * np.array([-0.6, 0.8, 0]))).magnitude()
    for name in ("slerp", "rotvec offset  a·exp(t log(a⁻¹b))"):
        np.testing.assert_allclose(speeds[name], angle, rtol=0, atol=1e-9)
    # nlerp is fastest in the middle and slowest at the ends
    nlerp = speeds["nlerp"]
    assert np.ptp(nlerp) > 0.1 * angle and nlerp[100] > nlerp[0] and nlerp[100] > nlerp[-1]
    assert np.ptp(speeds["Euler XYZ lerp"]) > 0.01 * angle


def test_interpolation_speeds_of_other_rotations_and_bad_input():
    from scipy.spatial.transform import Rotation as S

    a = kinemath.Rotation.from_euler("ZYX", [10, 70, -40], degrees=True)
    b = kinemath.Rotation.from_euler("ZYX", [-100, 5, 60], degrees=True)
    _, speeds = plot.interpolation_speeds(a, b, samples=51)
    angle = (S.from_euler("ZYX", [10, 70, -40], degrees=True).inv()
             * S.from_euler("ZYX", [-100, 5, 60], degrees=True)).magnitude()
    np.testing.assert_allclose(speeds["slerp"], angle, rtol=0, atol=1e-9)
    assert np.ptp(speeds["nlerp"]) > 1e-3
    with pytest.raises(TypeError, match=r"`a` must be a single Rotation"):
        plot.interpolation_speeds(kinemath.Rotation.identity(2), b)
    with pytest.raises(TypeError, match=r"`b` must be a single Rotation, got ndarray"):
        plot.interpolation_speeds(a, np.eye(3))
    with pytest.raises(ValueError, match=r"`samples` must be a whole number of at least 2, got 1"):
        plot.interpolation_speeds(samples=1)


def test_matrix_lerp_determinant_vanishes_halfway_between_opposite_y_turns():
    from scipy.spatial.transform import Rotation as S

    ry = S.from_euler("y", [[-90], [90]], degrees=True).as_matrix()
    # hand: (R_y(-90) + R_y(90)) / 2 = diag(0, 1, 0), whose determinant is 0
    assert abs(float(plot.matrix_lerp_determinant(ry[0], ry[1], 0.5))) < 1e-15
    t = np.linspace(0, 1, 11)
    det = plot.matrix_lerp_determinant(ry[0], ry[1], t)
    # entries: cos = 0 everywhere, sin(angle) lerps from -1 to 1: det = (1 - 2 t)^2 * 1
    np.testing.assert_allclose(det, (1 - 2 * t) ** 2, atol=1e-15)
    r = kinemath.Rotation.from_euler("y", [[-90], [90]], degrees=True)
    assert abs(float(plot.matrix_lerp_determinant(r[0], r[1], 0.5))) < 1e-15


# ------------------------------------------------------------------------------------
# gimbal lock
# ------------------------------------------------------------------------------------

SEQUENCES = [a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c]
SEQUENCES += [s.upper() for s in SEQUENCES]


def _locks(seq):
    return (0.0, 180.0) if seq[0] == seq[2] else (-90.0, 90.0)


@pytest.mark.parametrize("seq", SEQUENCES)
def test_gimbal_family_is_one_rotation_for_every_sequence(seq):
    """Every member (a + s, lock, c + k s) has the same scipy matrix to 1e-12, for both
    lock angles of all 24 sequences; the other sign gives other rotations."""
    from scipy.spatial.transform import Rotation as S

    s = np.linspace(-170.0, 170.0, 35)
    for lock in _locks(seq):
        family = plot.gimbal_family(seq, 20.0, 35.0, s, middle=lock, degrees=True)
        assert family.shape == (35, 3)
        np.testing.assert_array_equal(family[:, 1], lock)
        np.testing.assert_allclose(family[:, 0], 20.0 + s)
        k = plot.gimbal_family_sign(seq, lock, degrees=True)
        np.testing.assert_allclose(family[:, 2], 35.0 + k * s)
        m = S.from_euler(seq, family, degrees=True).as_matrix()
        np.testing.assert_allclose(m, np.broadcast_to(m[17], m.shape), rtol=0, atol=1e-12)  # s = 0 is row 17
        # kinemath agrees
        km = kinemath.Rotation.from_euler(seq, family, degrees=True).as_matrix()
        np.testing.assert_allclose(km, m, rtol=0, atol=1e-12)
        # with the other sign the invariant first + tau third moves by 2 s: each member is
        # the family's rotation turned by 2 s (wrapped to [0, 180] deg)
        wrong = family.copy()
        wrong[:, 2] = 35.0 - k * s
        angles = (S.from_euler(seq, wrong, degrees=True).inv() * S.from_euler(seq, family, degrees=True)).magnitude()
        np.testing.assert_allclose(angles, np.abs(np.angle(np.exp(2j * np.radians(s)))), atol=1e-9)


def test_gimbal_family_signs_by_hand():
    # XYZ at +90: R_y(90) z = x, so R_x(a) R_y(90) R_z(c) = R_x(a + c) R_y(90): (a + s, 90, c - s)
    assert plot.gimbal_family_sign("XYZ", 90, degrees=True) == -1
    assert plot.gimbal_family_sign("XYZ", -90, degrees=True) == 1
    # extrinsic xyz = R_z(c) R_y(b) R_x(a); R_y(90) x = -z: R_z(c - a) R_y(90): (a + s, 90, c + s)
    assert plot.gimbal_family_sign("xyz", 90, degrees=True) == 1
    # ZYX (anticyclic) at +90: R_y(90) x = -z: R_z(a - c): (a + s, 90, c + s)
    assert plot.gimbal_family_sign("ZYX", 90, degrees=True) == 1
    # proper Euler: at 0 the axes are the same (c - s), at 180 opposite (c + s)
    assert plot.gimbal_family_sign("ZXZ", 0, degrees=True) == -1
    assert plot.gimbal_family_sign("ZXZ", 180, degrees=True) == 1
    assert plot.gimbal_family_sign("XYZ", np.pi / 2) == -1  # radians
    np.testing.assert_allclose(plot.gimbal_family("XYZ", 0.1, 0.2, 0.3), [0.4, np.pi / 2, -0.1])


def test_gimbal_family_bad_input():
    with pytest.raises(ValueError, match=r"`middle` must be a gimbal-lock angle of 'XYZ', -90 or 90 deg; got 45"):
        plot.gimbal_family("XYZ", 0, 0, 1, middle=45, degrees=True)
    with pytest.raises(ValueError, match=r"`middle` must be a gimbal-lock angle of 'ZXZ', 0 or 3.14159 rad"):
        plot.gimbal_family_sign("ZXZ", 1.0)
    for bad in ("XYZx", "XxZ", "XXZ", "abc", "XyZ", 3):
        with pytest.raises(ValueError, match=r"`seq` must be 3 axes from xyz"):
            plot.gimbal_family(bad, 0, 0, 1)
    with pytest.raises(ValueError, match=r"Expected `s` to have shape \(N,\) or \(\), got \(2, 2\)\."):
        plot.gimbal_family("XYZ", 0, 0, np.zeros((2, 2)))


@pytest.mark.parametrize("middle", [0.0, 45.0, 90.0, -30.0])
def test_gimbal_axes_of_xyz_by_hand(middle):
    from scipy.spatial.transform import Rotation as S

    a, c = 20.0, 35.0
    axes = plot.gimbal_axes("XYZ", [a, middle, c], degrees=True)
    # intrinsic XYZ: x; R_x(a) y; R_x(a) R_y(b) z (scipy's elementary rotations)
    np.testing.assert_allclose(axes[0], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(axes[1], S.from_euler("x", a, degrees=True).apply([0, 1, 0]), atol=1e-15)
    np.testing.assert_allclose(axes[2], S.from_euler("XY", [a, middle], degrees=True).apply([0, 0, 1]), atol=1e-15)
    # the first and third axes meet at the angle 90 - b: x . R_x(a) (sin b, 0, cos b) = sin b
    assert axes[0] @ axes[2] == pytest.approx(np.sin(np.radians(middle)), abs=1e-15)


def test_gimbal_axes_extrinsic_and_locked():
    from scipy.spatial.transform import Rotation as S

    axes = plot.gimbal_axes("xyz", [20, 30, 35], degrees=True)
    # extrinsic xyz = R_z(c) R_y(b) R_x(a): z; R_z(c) y; R_z(c) R_y(b) x
    np.testing.assert_allclose(axes[2], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(axes[1], S.from_euler("z", 35, degrees=True).apply([0, 1, 0]), atol=1e-15)
    np.testing.assert_allclose(axes[0], S.from_euler("ZY", [35, 30], degrees=True).apply([1, 0, 0]), atol=1e-15)
    for seq in SEQUENCES:
        for lock in _locks(seq):
            axes = plot.gimbal_axes(seq, [20, lock, 35], degrees=True)
            assert abs(axes[0] @ axes[2]) == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(ValueError, match=r"Expected `angles` to have shape \(3,\), got \(2,\)\."):
        plot.gimbal_axes("XYZ", [1, 2])


def test_gimbal_lock_figure(tmp_path):
    from scipy.spatial.transform import Rotation as S

    fig = plot.plot_gimbal_lock("XYZ", 20, 35, shift=30)
    titles = [ax.get_title() for ax in fig.axes]
    assert titles[0].startswith("XYZ, middle angle 0°\nangle between first and third axes 90°")
    assert titles[1].startswith("XYZ, middle angle 45°\nangle between first and third axes 45°")
    assert "first and third axes coincide" in titles[2]
    assert titles[3] == "one rotation: (X + s, 90°, Z - s)"
    # the printed matrices are scipy's for both members
    text = next(t.get_text() for t in fig.axes[4].texts)
    assert "XYZ(20°, 90°, 35°) =" in text and "XYZ(50°, 90°, 5°) =" in text
    printed = np.array([float(x) for x in text.replace("[", " ").replace("]", " ").split()
                        if x[0] in "+-" and "." in x]).reshape(2, 3, 3)
    for m, angles in zip(printed, ([20, 90, 35], [50, 90, 5])):
        np.testing.assert_allclose(m, S.from_euler("XYZ", angles, degrees=True).as_matrix(), atol=5e-7)
    np.testing.assert_array_equal(printed[0], printed[1])
    out = tmp_path / "gimbal.png"
    fig.savefig(out, dpi=50)
    from image_checks import assert_not_blank, png_pixels

    pixels = png_pixels(out)
    assert pixels.shape == (250, 875, 3)  # (17.5 x 5 in) at 50 dpi
    assert_not_blank(pixels)
    with pytest.raises(ValueError, match=r"`middle` must be a gimbal-lock angle of 'XYZ'"):
        plot.plot_gimbal_lock("XYZ", middles=(0, 45))
