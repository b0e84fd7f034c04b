"""kinemath.plot's motion in 3D: the camera, MotionAnimation and render() to GIF, MP4
and PNG contact sheets. Files are read back with Pillow (and ffmpeg for MP4); the
numbers are checked against hand-derived values. Small sizes and few frames keep
this fast."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import kinemath
from kinemath import plot

pytest.importorskip("matplotlib")
pytest.importorskip("PIL")
from image_checks import assert_not_blank, differ, gif_frames, png_pixels  # noqa: E402

WALK = kinemath.read_bvh(kinemath.sample_bvh("GAMES-105_lab1_walk60.bvh"))  # y-up, 182 frames at 59.9988 fps
ZUP = kinemath.read_bvh(kinemath.sample_bvh("pybvh_humanik_test3.bvh"))  # z-up: hips ~35 units above the floor
SMALL = (96, 80)


# ------------------------------------------------------------------------------------
# frame choice and GIF timing (hand-derived numbers)
# ------------------------------------------------------------------------------------


def test_frame_selection_default_rate_is_decimated_by_a_whole_step():
    frames, fps, step = plot.frame_selection(182, 60.0, max_fps=50)
    assert step == 2 and fps == 30.0 and frames.tolist() == list(range(0, 182, 2))
    frames, fps, step = plot.frame_selection(182, 120.0, max_fps=50)  # 120 / 3 = 40 <= 50
    assert step == 3 and fps == 40.0 and len(frames) == 61
    frames, fps, step = plot.frame_selection(100, 30.0, max_fps=50)
    assert step == 1 and fps == 30.0 and frames.tolist() == list(range(100))
    frames, fps, step = plot.frame_selection(182, 60.0, start=10, stop=20)
    assert step == 1 and frames.tolist() == list(range(10, 20))


def test_frame_selection_at_a_given_rate_takes_the_nearest_frames():
    # 182 frames at 60 fps last 181 / 60 = 3.0167 s: at 10 fps that is frames 0, 6, ..., 180
    frames, fps, step = plot.frame_selection(182, 60.0, 10.0)
    assert fps == 10.0 and step is None and frames.tolist() == list(range(0, 181, 6))
    # 24 fps from 60: frame k at k * 2.5, rounded half to even
    frames, _, _ = plot.frame_selection(11, 60.0, 24.0)
    assert frames.tolist() == [0, 2, 5, 8, 10]


@pytest.mark.parametrize("kwargs, message", [
    (dict(start=182), r"frame range 182:182 is not a non-empty range of a clip of 182 frames"),
    (dict(start=5, stop=5), r"frame range 5:5"),
    (dict(stop=183), r"frame range 0:183"),
    (dict(start=-1), r"frame range -1:182"),
    (dict(fps=0.0), r"`fps` must be a positive number, got 0.0"),
    (dict(fps=float("nan")), r"`fps` must be a positive number"),
    (dict(fps=60.0, max_fps=50), r"`fps` 60 is above the 50 frames per second"),
])
def test_frame_selection_errors(kwargs, message):
    with pytest.raises(ValueError, match=message):
        plot.frame_selection(182, 60.0, **kwargs)


@pytest.mark.parametrize("count, fps", [(6, 30.0), (91, 29.9994), (50, 24.0), (7, 50.0), (13, 7.0)])
def test_gif_durations_keep_the_timing(count, fps):
    d = plot.gif_durations(count, fps)
    assert len(d) == count and all(x % 10 == 0 and x >= 20 for x in d)
    starts = np.concatenate([[0], np.cumsum(d)])
    # every frame starts within 5 ms of k / fps
    np.testing.assert_allclose(starts, np.arange(count + 1) * 1000 / fps, atol=5.0 + 1e-9)
    assert plot.gif_durations(6, 30.0) == [30, 40, 30, 30, 40, 30]


def test_contact_sheet_layout():
    tiles = np.stack([np.full((4, 6, 4), i, np.uint8) for i in range(5)])
    sheet = plot.contact_sheet(tiles, gap=1)
    assert sheet.shape == (2 * 4 + 1, 3 * 6 + 2, 4)  # ceil(sqrt(5)) = 3 columns, 2 rows
    assert (sheet[0:4, 0:6] == 0).all() and (sheet[0:4, 7:13] == 1).all() and (sheet[5:9, 7:13] == 4).all()
    assert (sheet[5:9, 14:20] == 200).all()  # the empty sixth place is the gap colour
    with pytest.raises(ValueError, match=r"Expected `images` to have shape \(N, H, W, 4\)"):
        plot.contact_sheet(np.zeros((4, 6, 4), np.uint8))


def test_joint_sides():
    names = ["Hips", "LeftUpLeg", "lHip", "rKnee", "Bip01 L Thigh", "l_knee", "RIGHT_hand", "RightArm", "Spine",
             "LHipJoint", "Root", "Leg", "torso_head"]
    assert plot.joint_sides(names).tolist() == [0, -1, -1, 1, -1, -1, 1, 1, 0, -1, 0, 0, 0]


def test_guess_up():
    assert plot.guess_up(WALK) == "y"
    assert plot.guess_up(ZUP) == "z"
    assert plot.guess_up(kinemath.read_bvh(kinemath.sample_bvh("bvh_anim_parser_sword_attack.bvh"))) == "y"


# ------------------------------------------------------------------------------------
# the camera
# ------------------------------------------------------------------------------------


def test_camera_front_view_by_hand():
    # azimuth 0, elevation 0: the eye on +x looking back at the target; +y is to the
    # right and +z up (the right-handed frame of a camera that looks along -x)
    cam = plot.Camera(azim=0.0, elev=0.0, distance=1e12)
    xy, depth = cam.project(np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), np.zeros(3))
    np.testing.assert_allclose(xy, [[1, 0], [0, 1], [0, 0]], atol=1e-12)
    np.testing.assert_allclose(depth, [0, 0, 1], atol=1e-12)
    # from above (elevation 90), azimuth -90: the eye on +z; +x right and +y up
    cam = plot.Camera(azim=-90.0, elev=90.0, distance=1e12)
    xy, _ = cam.project(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), np.zeros(3))
    np.testing.assert_allclose(xy, [[1, 0], [0, 1]], atol=1e-12)


@pytest.mark.parametrize("azim, elev", [(-60, 15), (30, 45), (170, -20), (0, 89)])
def test_camera_is_never_mirrored_and_nearer_is_larger(azim, elev):
    cam = plot.Camera(azim, elev, distance=10.0)
    basis = cam._basis
    np.testing.assert_allclose(basis.T @ basis, np.eye(3), atol=1e-12)
    assert np.linalg.det(basis) == pytest.approx(1.0)
    # a unit step to the right, seen at the target, nearer and farther
    right = basis[:, 0]
    eye = basis[:, 2]
    for towards, expect in ((0.0, 1.0), (5.0, 2.0), (-10.0, 0.5)):
        xy, _ = cam.project(np.array([towards * eye, towards * eye + right]), np.zeros(3))
        assert xy[1, 0] - xy[0, 0] == pytest.approx(expect)  # distance / (distance - depth)


def test_camera_bad_angles():
    for bad in (float("nan"), float("inf"), "10", True):
        with pytest.raises(ValueError, match=r"`azim` must be a finite number"):
            plot.Camera(azim=bad)


# ------------------------------------------------------------------------------------
# MotionAnimation
# ------------------------------------------------------------------------------------


def _head_and_toes(motion, head, toes):
    sk = motion.skeleton
    return sk.index(head), [sk.index(t) for t in toes]


@pytest.mark.parametrize("motion, head, toes", [
    (WALK, "torso_head_end", ["lToeJoint_end", "rToeJoint_end"]),
    (ZUP, "Head", ["LeftFoot", "RightFoot"]),
], ids=["y-up", "z-up"])
@pytest.mark.parametrize("camera", ["follow", "fixed"])
def test_upright_with_the_guessed_up_axis(motion, head, toes, camera):
    anim = plot.MotionAnimation(motion, frames=[0, len(motion) // 2], camera=camera, size=SMALL)
    h, t = _head_and_toes(motion, head, toes)
    for k in range(len(anim)):
        xy = anim.picture(k)
        assert xy[h, 1] > xy[t, 1].max() + 0.5 * (xy[:, 1].max() - xy[:, 1].min())


def test_bones_join_each_joint_to_its_parent():
    anim = plot.MotionAnimation(WALK, frames=[40], size=SMALL)
    anim.update(0)
    xy = anim.picture(0)
    parents = WALK.skeleton.parents
    expected = {(tuple(xy[parents[c]].round(9)), tuple(xy[c].round(9))) for c in np.flatnonzero(parents >= 0)}
    drawn = {(tuple(s[0].round(9)), tuple(s[1].round(9))) for s in anim.bones.get_segments()}
    assert drawn == expected
    # left bones blue, right bones red (joint names start with l / r)
    colours = {tuple(c) for c in anim.bones.get_colors().round(3)}
    assert len(colours) == 3


def test_follow_camera_keeps_the_character_in_the_middle_and_fixed_sees_it_walk():
    frames = np.arange(0, 182, 20)
    follow = plot.MotionAnimation(WALK, frames=frames, camera="follow", size=SMALL)
    fixed = plot.MotionAnimation(WALK, frames=frames, camera="fixed", size=SMALL)
    root_follow = np.array([follow.picture(k)[0] for k in range(len(frames))])
    root_fixed = np.array([fixed.picture(k)[0] for k in range(len(frames))])
    # the walk covers 3.6 m along the floor: across the fixed picture, not the followed one
    assert np.ptp(root_fixed[:, 0]) > 2.0
    assert np.ptp(root_follow[:, 0]) < 0.3
    # the root stays inside the picture in both
    for anim, roots in ((follow, root_follow), (fixed, root_fixed)):
        (x0, x1), (y0, y1) = anim.ax.get_xlim(), anim.ax.get_ylim()
        assert ((roots[:, 0] > x0) & (roots[:, 0] < x1) & (roots[:, 1] > y0) & (roots[:, 1] < y1)).all()


def test_frames_differ_and_are_not_blank():
    anim = plot.MotionAnimation(WALK, frames=[0, 30, 60], size=SMALL)
    images = [anim.rgba(k) for k in range(3)]
    for image in images:
        assert image.shape == (SMALL[1], SMALL[0], 4) and image.dtype == np.uint8
        assert_not_blank(image[..., :3])
    assert differ(images[0], images[1]) and differ(images[1], images[2])


def test_labels_name_the_joints():
    anim = plot.MotionAnimation(WALK, frames=[0], labels=True, size=SMALL)
    names = [t.get_text().strip() for t in anim.labels]
    sk = WALK.skeleton
    assert names == [n for n, end in zip(sk.names, sk.end_site) if not end]
    xy = anim.picture(0)
    np.testing.assert_allclose([t.get_position() for t in anim.labels], xy[~sk.end_site])


def test_into_a_users_figure_with_funcanimation(tmp_path):
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2.0, 1.0), dpi=50)
    left, right = fig.subplots(1, 2)
    left.plot([0, 1], [0, 1])
    anim = plot.MotionAnimation(WALK, ax=right, frames=[0, 10, 20], camera="fixed", azim=30, elev=30)
    assert anim.fig is fig and anim.bones.axes is right
    assert anim.update(1)[0] is anim.bones
    out = tmp_path / "mine.gif"
    FuncAnimation(fig, anim.update, frames=len(anim)).save(out, writer=PillowWriter(fps=10))
    frames, _ = gif_frames(out)
    assert len(frames) == 3 and frames[0].shape == (50, 100, 3)
    assert differ(frames[0], frames[1])


def test_animation_bad_input():
    from matplotlib.figure import Figure

    with pytest.raises(ValueError, match=r"^`camera` must be one of follow, fixed, got 'orbit'$"):
        plot.MotionAnimation(WALK, camera="orbit")
    with pytest.raises(ValueError, match=r"^frame 182 is not an index of a clip of 182 frames \(0 to 181\)$"):
        plot.MotionAnimation(WALK, frames=[0, 182])
    with pytest.raises(ValueError, match=r"`frames` must be a non-empty sequence of frame indices"):
        plot.MotionAnimation(WALK, frames=[0.5])
    with pytest.raises(ValueError, match=r"`elev` must be a finite number"):
        plot.MotionAnimation(WALK, elev=float("nan"))
    with pytest.raises(ValueError, match=r"`up` must be one of 'x', 'y', 'z', got 'w'"):
        plot.MotionAnimation(WALK, up="w")
    with pytest.raises(ValueError, match=r"`size` must be between 16 and 4096 pixels each way, got 8x8"):
        plot.MotionAnimation(WALK, size=(8, 8))
    with pytest.raises(TypeError, match=r"`ax` must be a 2D axes"):
        plot.MotionAnimation(WALK, ax=Figure().add_subplot(projection="3d"))
    anim = plot.MotionAnimation(WALK, frames=[0, 1], size=SMALL)
    with pytest.raises(IndexError, match=r"frame number 2 out of range for 2 frames"):
        anim.update(2)


# ------------------------------------------------------------------------------------
# render()
# ------------------------------------------------------------------------------------


def test_render_gif(tmp_path):
    out = tmp_path / "walk.gif"
    info = plot.render(WALK, out, stop=40, size=SMALL)
    assert info.format == ".gif" and info.step == 2 and info.frames.tolist() == list(range(0, 40, 2))
    frames, durations = gif_frames(out)
    assert len(frames) == 20
    assert all(f.shape == (SMALL[1], SMALL[0], 3) for f in frames)
    assert all(differ(a, b) for a, b in zip(frames, frames[1:]))
    assert_not_blank(frames[0])
    # 20 frames at 59.9988 / 2 fps: 666.7 ms
    assert sum(durations) == pytest.approx(20 * 2 / WALK.fps * 1000, abs=5.0)
    assert "decimated for size" in info.describe() and info.bytes == out.stat().st_size


def test_render_gif_at_a_given_rate_and_range(tmp_path):
    out = tmp_path / "walk.gif"
    info = plot.render(WALK, out, start=30, stop=91, fps=10, size=SMALL, camera="fixed", azim=20, elev=40)
    # 60 frames span 1.0 s: 11 frames at 10 fps, every 6th from frame 30
    assert info.frames.tolist() == list(range(30, 91, 6)) and info.step is None
    frames, durations = gif_frames(out)
    assert len(frames) == 11 and durations == [100] * 11


def test_render_contact_sheet(tmp_path):
    out = tmp_path / "sheet.png"
    info = plot.render(WALK, out, size=(64, 48), tiles=5)
    assert info.frames.tolist() == [0, 45, 90, 136, 181]  # evenly spread, ends included
    pixels = png_pixels(out)
    assert pixels.shape == (2 * 48 + 2, 3 * 64 + 4, 3)  # 3 columns, 2 rows, 2-pixel gaps
    for r, c in ((0, 0), (0, 1), (0, 2), (1, 0), (1, 1)):
        assert_not_blank(pixels[r * 50:r * 50 + 48, c * 66:c * 66 + 64])
    assert differ(pixels[0:48, 0:64], pixels[0:48, 66:130])


def _mp4_frames(path, size):
    """The frames of an MP4 decoded by ffmpeg: ``(N, H, W, 3)`` uint8."""
    w, h = size
    decoded = subprocess.run([plot.mp4_encoder(), "-loglevel", "error", "-i", str(path), "-f", "rawvideo",
                              "-pix_fmt", "rgb24", "-"], capture_output=True, check=True, timeout=60).stdout
    return np.frombuffer(decoded, np.uint8).reshape(-1, h, w, 3)


@pytest.mark.skipif(plot.mp4_encoder() is None, reason="no ffmpeg (pip install imageio-ffmpeg)")
def test_render_mp4(tmp_path):
    out = tmp_path / "walk.mp4"
    info = plot.render(WALK, out, stop=25, size=(64, 48))
    assert info.fps == WALK.fps and info.step == 1 and len(info.frames) == 25
    data = out.read_bytes()
    assert data[4:8] == b"ftyp"
    frames = _mp4_frames(out, (64, 48))
    assert len(frames) == 25
    assert all(differ(a, b) for a, b in zip(frames, frames[1:]))
    # odd sizes are padded to even (yuv420p needs it)
    plot.render(WALK, tmp_path / "odd.mp4", stop=3, size=(33, 21))
    assert _mp4_frames(tmp_path / "odd.mp4", (34, 22)).shape == (3, 22, 34, 3)


def test_render_mp4_without_an_encoder(tmp_path, monkeypatch):
    monkeypatch.setattr(plot._animate, "mp4_encoder", lambda: None)
    with pytest.raises(ImportError, match=r"pip install imageio-ffmpeg"):
        plot.render(WALK, tmp_path / "x.mp4", stop=3, size=SMALL)
    assert not any(tmp_path.iterdir())


def test_render_errors_write_nothing(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match=r"unsupported output format '\.avi'; use one of \.gif, \.mp4, \.png$"):
        plot.render(WALK, tmp_path / "x.avi")
    with pytest.raises(ValueError, match=r"a GIF plays at most 50 frames per second"):
        plot.render(WALK, tmp_path / "x.gif", fps=60)
    with pytest.raises(ValueError, match=r"`tiles` must be a whole number from 1 to 400, got 0"):
        plot.render(WALK, tmp_path / "x.png", tiles=0)
    with pytest.raises(TypeError, match=r"^`fps` must be a real number, got str$"):
        plot.render(WALK, tmp_path / "x.gif", fps="10")
    with pytest.raises(ValueError, match=r"^`start` must be a whole number of at least 0, got 'a'$"):
        plot.render(WALK, tmp_path / "x.gif", start="a")
    with pytest.raises(ValueError, match=r"^`stop` must be a whole number of at least 0, got 2.5$"):
        plot.render(WALK, tmp_path / "x.gif", stop=2.5)
    assert not any(tmp_path.iterdir())
    # a failure half-way leaves neither the output nor its temporary file
    calls = []
    real = plot.MotionAnimation.rgba

    def failing(self, k):
        calls.append(k)
        if len(calls) == 4:
            raise RuntimeError("disk full")
        return real(self, k)

    monkeypatch.setattr(plot.MotionAnimation, "rgba", failing)
    for ext in (".gif", ".png"):
        calls.clear()
        with pytest.raises(RuntimeError, match="disk full"):
            plot.render(WALK, tmp_path / f"x{ext}", stop=20, size=SMALL)
        assert not any(tmp_path.iterdir())


def test_render_replaces_an_existing_file_only_when_done(tmp_path):
    out = tmp_path / "walk.gif"
    out.write_bytes(b"old")
    plot.render(WALK, out, stop=6, size=SMALL)
    assert len(gif_frames(out)[0]) == 3 and [p.name for p in tmp_path.iterdir()] == ["walk.gif"]


def test_render_progress():
    seen = []
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        plot.render(WALK, f"{d}/p.gif", stop=10, size=SMALL, progress=lambda done, total: seen.append((done, total)))
    assert seen == [(k, 5) for k in range(1, 6)]


def test_render_z_up_clip_is_upright(tmp_path):
    # the z-up clip drawn with its up axis given wrongly lies on its side: the picture is wider than tall
    def drawn_box(up):
        anim = plot.MotionAnimation(ZUP, frames=[0], up=up, size=SMALL)
        xy = anim.picture(0)
        return np.ptp(xy[:, 0]), np.ptp(xy[:, 1])

    w, h = drawn_box("z")
    assert h > 1.5 * w
    w, h = drawn_box("y")
    assert w > h


def test_missing_samples_and_tiny_clips_render(tmp_path):
    """NaN channel values (missing samples) draw what is known; no warnings, no huge grids."""
    import warnings

    values = WALK.values.copy()
    values[5:10, 10] = np.nan  # a joint's rotation missing for a while
    values[:, 0] = np.nan  # the root's x position missing throughout
    holes = kinemath.Motion(WALK.skeleton, values, WALK.frame_time)
    blank = kinemath.Motion(WALK.skeleton, np.full_like(values, np.nan), WALK.frame_time)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert plot.guess_up(holes) == "y" and plot.guess_up(blank) == "y"
        info = plot.render(holes, tmp_path / "holes.gif", stop=20, size=SMALL)
        assert len(gif_frames(tmp_path / "holes.gif")[0]) == len(info.frames) == 10
        plot.render(blank, tmp_path / "blank.png", stop=6, size=SMALL, tiles=2)
        one = plot.render(WALK[:1], tmp_path / "one.gif", size=SMALL)
        assert ": 1 frame at 30 fps" in one.describe()
        plot.render(WALK.scale(1e4), tmp_path / "huge.gif", stop=4, size=SMALL, camera="fixed")
    assert len(gif_frames(tmp_path / "one.gif")[0]) == 1
