"""Robustness of every public entry point against arbitrary arrays.

Each entry point is called with one argument drawn by hypothesis (leading shapes
including empty ones, NaN, infinities, subnormals, huge values) and passed in every
memory layout and dtype a caller may use: a list, float32, int, bool, a strided view,
a reversed view (negative strides), Fortran order, a read-only array and a broadcast
view. Each call must give exactly the result of the same call on a plain C-contiguous
float64 copy, or raise the same ValueError / TypeError; complex, object and string
arrays must raise ValueError or TypeError naming the argument. No call may change its
input.
"""

from __future__ import annotations

import pickle
import re
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kinemath as km
from kinemath import RigidTransform, Rotation, RotationSpline, Slerp, frames, interp, quat, vec

ROBUST = settings(
    max_examples=10,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# ------------------------------------------------------------------ fixed operands

_R1 = Rotation.from_rotvec([0.3, -0.2, 0.9])
_R3 = Rotation.from_rotvec([[0.3, -0.2, 0.9], [1.0, 2.0, -0.5], [0.0, 0.0, 3.0]])
_RB = Rotation.from_rotvec([-1.1, 0.4, 0.2])
_Q1 = np.array([0.1, -0.7, 0.3, 0.6])
_V1 = np.array([1.5, -2.0, 0.25])
_V2 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
_M1 = _RB.as_matrix()
_T1 = RigidTransform.from_components([1.0, -2.0, 0.5], _R1)
_TB = RigidTransform.from_components([0.0, 3.0, -1.0], _RB)
_T3 = RigidTransform.from_components(np.arange(9.0).reshape(3, 3), _R3)
_TIMES3 = np.array([0.0, 0.5, 2.0])
_SLERP = Slerp(_TIMES3, _R3)
_SPLINE = RotationSpline(_TIMES3, _R3)
_PARENTS = np.array([-1, 0, 1])
_OFFSETS = np.array([[0.0, 1.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 2.0]])
_LOCAL = Rotation.from_rotvec(np.linspace(-1.0, 1.0, 18).reshape(2, 3, 3))


def _increasing(x: np.ndarray) -> np.ndarray:
    """Strictly increasing times from arbitrary numbers (finite ones)."""
    steps = np.abs(np.nan_to_num(x, nan=1.0, posinf=1.0, neginf=1.0)) % 7.0 + 0.25
    return np.cumsum(steps)


def _rotation_methods(r: Rotation):
    """Every array-producing method of a Rotation, for comparing two of them."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = [r.as_quat(), r.as_quat(canonical=True), r.as_quat(scalar_first=True), r.as_matrix(), r.as_rotvec(),
               r.as_rotvec(degrees=True), r.as_mrp(), r.as_euler("ZXY"), r.as_euler("xzx", degrees=True),
               r.as_davenport(np.eye(3), "extrinsic"), r.magnitude(), r.inv().as_quat(), (r * _R1).as_quat(),
               (r**0.5).as_quat(), r.apply(_V1), r.approx_equal(_R1)]
        if r.as_quat().size:  # the mean of none: see test_mean_of_no_rotations_names_the_problem
            out.append(r.mean().as_quat())
        if not r.single and len(r) > 0:
            out.append(r[::-1].as_quat())
        if r.single or len(r) > 0:
            out.append(r.reduce(Rotation.create_group("O")).as_quat())
    return out


def _rigid_methods(t: RigidTransform):
    out = [t.as_matrix(), t.as_exp_coords(), t.as_dual_quat(), t.as_dual_quat(scalar_first=True), t.translation,
           t.rotation.as_quat(), t.inv().as_matrix(), (t * _T1).as_matrix(), (t**0.5).as_matrix(), t.apply(_V1)]
    if t.as_matrix().size:
        out.append(t.mean().as_matrix())
    return out


# (id, argument name, core shape, lead: "any" | "none" | fixed tuple, function of the
# argument, optional map applied to the drawn float64 values first)
SPECS = [
    # Rotation constructors, each followed by every output method
    ("Rotation.from_quat", "quat", (4,), "any", lambda x: _rotation_methods(Rotation.from_quat(x))),
    ("Rotation.from_quat_scalar_first", "quat", (4,), "any", lambda x: Rotation.from_quat(x, scalar_first=True)),
    ("Rotation", "quat", (4,), "any", lambda x: Rotation(x)),
    ("Rotation.from_matrix", "matrix", (3, 3), "any", lambda x: _rotation_methods(Rotation.from_matrix(x))),
    ("Rotation.from_matrix_valid", "matrix", (3, 3), "any", lambda x: Rotation.from_matrix(x, assume_valid=True)),
    ("Rotation.from_rotvec", "rot_vec", (3,), "any", lambda x: _rotation_methods(Rotation.from_rotvec(x))),
    ("Rotation.from_rotvec_degrees", "rot_vec", (3,), "any", lambda x: Rotation.from_rotvec(x, degrees=True)),
    ("Rotation.from_mrp", "mrp", (3,), "any", lambda x: _rotation_methods(Rotation.from_mrp(x))),
    ("Rotation.from_euler", "angles", (3,), "any", lambda x: _rotation_methods(Rotation.from_euler("xyz", x))),
    ("Rotation.from_euler_2", "angles", (2,), "any", lambda x: Rotation.from_euler("ZX", x, degrees=True)),
    ("Rotation.from_euler_1", "angles", (), "any", lambda x: Rotation.from_euler("y", x)),
    ("Rotation.from_davenport_axes", "axes", (3, 3), "none", lambda x: Rotation.from_davenport(x, "extrinsic", [0.1, 0.2, 0.3])),
    ("Rotation.from_davenport_angles", "angles", (3,), "any", lambda x: Rotation.from_davenport(np.eye(3), "intrinsic", x)),
    ("Rotation.align_vectors_a", "a", (3,), (2,), lambda x: Rotation.align_vectors(x, _V2)),
    ("Rotation.align_vectors_b", "b", (3,), (2,), lambda x: Rotation.align_vectors(_V2, x, return_sensitivity=False)),
    ("Rotation.align_vectors_weights", "weights", (), (2,), lambda x: Rotation.align_vectors(_V2, _V2[::-1], weights=x)),
    # Rotation methods with an array argument
    # scipy's shape error for `vectors` calls it "input" ("Expected input of shape (..., 3)").
    ("Rotation.apply", "input", (3,), "any", lambda x: _R1.apply(x)),
    ("Rotation.apply_inverse", "input", (3,), "any", lambda x: _R1.apply(x, inverse=True)),
    ("Rotation.apply_many", "input", (3,), (3,), lambda x: _R3.apply(x)),
    ("Rotation.mean_weights", "weights", (), (3,), lambda x: _R3.mean(weights=x), np.abs),
    ("Rotation.pow_array", "n", (), (1,), lambda x: _R3**x),
    # RigidTransform
    ("RigidTransform.from_matrix", "matrix", (4, 4), "any", lambda x: _rigid_methods(RigidTransform.from_matrix(x))),
    ("RigidTransform.from_translation", "translation", (3,), "any", lambda x: _rigid_methods(RigidTransform.from_translation(x))),
    ("RigidTransform.from_components", "translation", (3,), "none", lambda x: RigidTransform.from_components(x, _R1)),
    ("RigidTransform.from_exp_coords", "exp_coords", (6,), "any", lambda x: _rigid_methods(RigidTransform.from_exp_coords(x))),
    ("RigidTransform.from_dual_quat", "dual_quat", (8,), "any", lambda x: _rigid_methods(RigidTransform.from_dual_quat(x))),
    ("RigidTransform.from_dual_quat_sf", "dual_quat", (8,), "any", lambda x: RigidTransform.from_dual_quat(x, scalar_first=True)),
    ("RigidTransform.apply", "vector", (3,), "any", lambda x: _T1.apply(x)),
    ("RigidTransform.apply_inverse", "vector", (3,), "any", lambda x: _T1.apply(x, inverse=True)),
    ("RigidTransform.mean_weights", "weights", (), (3,), lambda x: _T3.mean(weights=x), np.abs),
    # Slerp and RotationSpline
    ("Slerp.times", "times", (), (3,), lambda x: (lambda s: (s.times, s.rotvecs, s(s.times).as_quat()))(Slerp(x, _R3)), _increasing),
    ("Slerp.call", "times", (), "any1", lambda x: _SLERP(x)),
    ("RotationSpline.times", "times", (), (3,), lambda x: (lambda s: s(s.times).as_quat())(RotationSpline(x, _R3)), _increasing),
    ("RotationSpline.call", "times", (), "any1", lambda x: _SPLINE(x)),
    ("RotationSpline.call_rate", "times", (), "any1", lambda x: _SPLINE(x, 1)),
    ("RotationSpline.call_accel", "times", (), "any1", lambda x: _SPLINE(x, 2)),
    # kinemath.quat
    ("quat.mul_p", "p", (4,), "any", lambda x: quat.mul(x, _Q1)),
    ("quat.mul_q", "q", (4,), "any", lambda x: quat.mul(_Q1, x, scalar_first=True)),
    ("quat.conj", "q", (4,), "any", lambda x: quat.conj(x)),
    ("quat.inv", "q", (4,), "any", lambda x: quat.inv(x)),
    ("quat.norm", "q", (4,), "any", lambda x: quat.norm(x)),
    ("quat.normalize", "q", (4,), "any", lambda x: quat.normalize(x, scalar_first=True)),
    ("quat.dot", "p", (4,), "any", lambda x: quat.dot(x, _Q1)),
    ("quat.exp", "q", (4,), "any", lambda x: quat.exp(x)),
    ("quat.log", "q", (4,), "any", lambda x: quat.log(x)),
    ("quat.pow_q", "q", (4,), "any", lambda x: quat.pow(x, 0.5)),
    ("quat.pow_t", "t", (), "any", lambda x: quat.pow(_Q1, x)),
    ("quat.rotate_q", "q", (4,), "any", lambda x: quat.rotate(x, _V1)),
    ("quat.rotate_v", "v", (3,), "any", lambda x: quat.rotate(_Q1, x)),
    # kinemath.vec
    ("vec.skew", "a", (3,), "any", lambda x: vec.skew(x)),
    ("vec.vee", "m", (3, 3), "any", lambda x: vec.vee(x)),
    ("vec.rotation_between_a", "a", (3,), "any", lambda x: vec.rotation_between(x, _V1)),
    ("vec.rotation_between_b", "b", (3,), "any", lambda x: vec.rotation_between(_V1, x)),
    ("vec.rodrigues_axis", "axis", (3,), "any", lambda x: vec.rodrigues(x, 0.7, _V1)),
    ("vec.rodrigues_angle", "angle", (), "any", lambda x: vec.rodrigues(_V1, x, _V1[::-1])),
    ("vec.rodrigues_v", "v", (3,), "any", lambda x: vec.rodrigues(_V1, 0.7, x)),
    # kinemath.interp
    ("interp.lerp_a", "a", (3,), "any", lambda x: interp.lerp(x, _V1, 0.25)),
    ("interp.lerp_t", "t", (), "any", lambda x: interp.lerp(_V1, -_V1, x)),
    ("interp.nlerp", "t", (), "any", lambda x: interp.nlerp(_R1, _RB, x)),
    ("interp.slerp", "t", (), "any", lambda x: interp.slerp(_R1, _RB, x, shortest=False)),
    ("interp.rotvec_lerp", "t", (), "any", lambda x: interp.rotvec_lerp(_R1, _RB, x)),
    ("interp.rotvec_offset", "t", (), "any", lambda x: interp.rotvec_offset(_R1, _RB, x)),
    ("interp.matrix_lerp_a", "a", (3, 3), "any", lambda x: interp.matrix_lerp(x, _M1, 0.5)),
    ("interp.matrix_lerp_t", "t", (), "any", lambda x: interp.matrix_lerp(np.eye(3), _M1, x)),
    ("interp.sclerp", "t", (), "any", lambda x: interp.sclerp(_T1, _TB, x)),
    ("interp.decoupled_lerp", "t", (), "any", lambda x: interp.decoupled_lerp(_T1, _TB, x)),
    ("interp.angular_speed", "dt", (), "none", lambda x: interp.angular_speed(_R3, x)),
    # kinemath.frames
    ("frames.to_global", "points", (3,), "any", lambda x: frames.to_global(_T1, x)),
    ("frames.to_object", "points", (3,), "any", lambda x: frames.to_object(_T1, x)),
    ("frames.direction_to_global", "directions", (3,), "any", lambda x: frames.direction_to_global(_T1, x)),
    ("frames.direction_to_object", "directions", (3,), "any", lambda x: frames.direction_to_object(_T1, x)),
    # forward kinematics
    ("forward_kinematics.offsets", "offsets", (3,), (3,), lambda x: km.forward_kinematics(_PARENTS, x, _LOCAL)),
    ("forward_kinematics.local_translations", "local_translations", (3,), (2, 3),
     lambda x: km.forward_kinematics(_PARENTS, _OFFSETS, _LOCAL, x)),
    ("local_from_global.positions", "positions", (3,), (2, 3),
     lambda x: km.local_from_global(_PARENTS, x, km.forward_kinematics(_PARENTS, _OFFSETS, _LOCAL)[1])),
]

# Integer-valued arguments: the same layouts with integer dtypes as the reference.
INT_SPECS = [
    ("forward_kinematics.parents", "parents", lambda p: km.forward_kinematics(p, _OFFSETS, _LOCAL)),
    ("local_from_global.parents", "parents",
     lambda p: km.local_from_global(p, *km.forward_kinematics(_PARENTS, _OFFSETS, _LOCAL))),
    ("frames.chain", "parents", lambda p: frames.chain(_T3, p)),
]

# --------------------------------------------------------------------- strategies

_SPECIAL = [0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, -2.2e-308, 1e-200, 1e200, 1e308, -1.7e308]
_values = st.one_of(
    st.floats(-4.0, 4.0, width=64),
    st.floats(-4.0, 4.0, width=64),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from(_SPECIAL),
)


@st.composite
def _arrays(draw, core, lead):
    if lead == "any":
        lead = tuple(draw(st.lists(st.integers(0, 3), max_size=2)))
    elif lead == "any1":
        lead = tuple(draw(st.lists(st.integers(0, 5), max_size=1)))
    elif lead == "none":
        lead = ()
    shape = lead + tuple(core)
    # Sometimes a wrong core size: then both calls must raise the same error.
    if core and draw(st.integers(0, 9)) == 0:
        shape = shape[:-1] + (draw(st.sampled_from([0, 1, 2, 5])),)
    n = int(np.prod(shape))
    vals = draw(st.lists(_values, min_size=n, max_size=n))
    return np.array(vals, dtype=np.float64).reshape(shape)


def _layouts(x: np.ndarray):
    """(name, argument, its C-contiguous float64 equivalent) for every layout."""
    # A nested list keeps the shape only if no axis but the last is empty.
    out = [("list", x.tolist(), x)] if x.size or x.ndim <= 1 else []
    with np.errstate(over="ignore"):
        f32 = x.astype(np.float32)
    out.append(("float32", f32, f32.astype(np.float64)))
    ints = np.clip(np.nan_to_num(x, nan=0.0, posinf=3.0, neginf=-3.0), -3, 3).round().astype(np.int64)
    out.append(("int", ints, ints.astype(np.float64)))
    out.append(("bool", x > 0, (x > 0).astype(np.float64)))
    if x.ndim:
        big = np.zeros(x.shape[:-1] + (2 * x.shape[-1],))
        big[..., ::2] = x
        out.append(("strided", big[..., ::2], x))
        out.append(("reversed", x[::-1].copy()[::-1], x))
        out.append(("fortran", np.asfortranarray(x), x))
    ro = x.copy()
    ro.flags.writeable = False
    out.append(("readonly", ro, x))
    b = np.broadcast_to(x, (2,) + x.shape)
    out.append(("broadcast", b, np.ascontiguousarray(b)))
    return out


def _canon(res):
    """Results as a flat list of arrays (Rotation -> quaternions, ...)."""
    if isinstance(res, Rotation):
        return [np.asarray(res.as_quat())]
    if isinstance(res, RigidTransform):
        return [np.asarray(res.as_matrix())]
    if isinstance(res, (tuple, list)):
        return [a for r in res for a in _canon(r)]
    return [np.asarray(res)]


def _outcome(fn, arg):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return "ok", _canon(fn(arg))
        except (ValueError, TypeError, ZeroDivisionError) as e:  # ZeroDivisionError: zero weights, as scipy
            return "error", (type(e), str(e))


def _same(a, b) -> bool:
    """Equal results, or errors of the same type (messages: see _check_messages)."""
    if a[0] != b[0]:
        return False
    if a[0] == "error":
        return a[1][0] == b[1][0]
    return len(a[1]) == len(b[1]) and all(
        x.shape == y.shape and x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind in "fc")
        for x, y in zip(a[1], b[1])
    )


def _check_layouts(fn, x, layouts, name, messages=False):
    """Every layout gives the reference outcome and leaves its input as it was; with
    ``messages``, errors also have the reference's message, which names ``name``."""
    for layout, arg, ref in layouts:
        before = pickle.dumps(arg)
        expected = _outcome(fn, ref)
        got = _outcome(fn, arg)
        assert pickle.dumps(arg) == before, f"{layout} input modified"
        assert _same(got, expected), f"{layout}: {got} != {expected} (input {x!r})"
        if messages and got[0] == "error":
            message = got[1][1]
            assert message == expected[1][1], f"{layout}: message {message!r} != {expected[1][1]!r} (input {x!r})"
            named = name.lower() in message.lower() or (name == "axes" and "axis" in message)
            assert named, f"{layout}: the message does not name `{name}`: {message}"


#: Argument names where the spec's ``name`` is scipy's name in its shape messages.
_ARGUMENT_OF = {"rot_vec": "rotvec", "input": "vectors"}


def _check_rejected(fn, x, name):
    arg = _ARGUMENT_OF.get(name, name)
    for bad in (x.astype(np.complex128), x.astype(object), x.astype(str)):
        before = pickle.dumps(bad)
        if name == "dt":  # a scalar argument
            error, message = TypeError, r"^`dt` must be a real number, got ndarray$"
        else:
            error, message = ValueError, rf"^`{arg}` must be an array of real numbers, got dtype {re.escape(str(bad.dtype))}$"
        with pytest.raises(error, match=message):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                fn(bad)
        assert pickle.dumps(bad) == before


# ------------------------------------------------------------------------- tests


def _draw(spec, data):
    _, name, core, lead, fn, *prep = spec
    x = data.draw(_arrays(core, lead))
    return (prep[0](x) if prep else x), name, fn


# Complex, object and string exponents: scipy's rules (see test_pow_follows_scipy_for_non_real_exponents).
_ACCEPTS_NON_REAL = {"Rotation.pow_array"}


@pytest.mark.parametrize("spec", SPECS, ids=[s[0] for s in SPECS])
@ROBUST
@given(data=st.data())
def test_every_layout_gives_the_float64_result(spec, data):
    x, name, fn = _draw(spec, data)
    _check_layouts(fn, x, _layouts(x), name)
    if spec[0] not in _ACCEPTS_NON_REAL:  # see test_non_real_scalars_are_rejected
        _check_rejected(fn, x, name)


@pytest.mark.parametrize("spec", SPECS, ids=[s[0] for s in SPECS])
@ROBUST
@given(data=st.data())
def test_errors_name_the_argument_in_every_layout(spec, data):
    x, name, fn = _draw(spec, data)
    _check_layouts(fn, x, _layouts(x), name, messages=True)


@pytest.mark.parametrize("spec", INT_SPECS, ids=[s[0] for s in INT_SPECS])
@ROBUST
@given(parents=st.lists(st.integers(-1, 2), min_size=3, max_size=3) | st.lists(st.integers(-3, 5), min_size=0, max_size=4))
def test_integer_arguments_in_every_layout(spec, parents):
    _, name, fn = spec
    p = np.array(parents, dtype=np.int64)
    layouts = [("list", list(parents), p), ("int32", p.astype(np.int32), p), ("reversed", p[::-1].copy()[::-1], p)]
    if p.size:
        layouts.append(("strided", np.repeat(p, 2)[::2], p))
    ro = p.copy()
    ro.flags.writeable = False
    layouts.append(("readonly", ro, p))
    _check_layouts(fn, p.astype(np.float64), layouts, name)


@pytest.mark.parametrize(
    "quat",
    [
        pytest.param([5e-324, 0.0, 0.0, 0.0], id="subnormal_x"),
        pytest.param([1e-310, 0.0, 0.0, 1e-310], id="subnormal_xw"),
        pytest.param([0.0, 0.0, 0.0, 1e-309], id="subnormal_w"),
        pytest.param([1.7976931348623157e308, 1e-300, 1e300, 1.7976931348623157e308], id="overflowing_norm"),
    ],
)
def test_from_quat_of_tiny_quaternion_is_unit(quat):
    # scipy divides by the norm: 5e-324 / 5e-324 = 1, so the result is exactly unit;
    # the reference divides by the largest component first (exact), then normalises.
    q = Rotation.from_quat(quat).as_quat()
    expected = np.asarray(quat) / np.max(np.abs(quat))
    np.testing.assert_allclose(q, expected / np.linalg.norm(expected), rtol=0, atol=1e-15)


def test_from_quat_of_a_subnormal_quaternion_is_the_half_turn_about_x():
    # By hand: [1, 0, 0, 0] is the rotation by pi about x.
    r = Rotation.from_quat([5e-324, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(r.as_rotvec(), [np.pi, 0.0, 0.0], rtol=0, atol=1e-15)


def test_pow_accepts_a_list():
    # scipy 1.17 takes a one-element list like a one-element array (checked against scipy).
    spatial = pytest.importorskip("scipy.spatial.transform")
    r = Rotation.from_rotvec([0.3, 0.0, 0.0])
    ref = spatial.Rotation.from_rotvec([0.3, 0.0, 0.0]) ** [0.5]
    np.testing.assert_allclose((r ** [0.5]).as_quat(), ref.as_quat(), rtol=0, atol=1e-15)
    np.testing.assert_array_equal((r ** [0.5]).as_quat(), (r ** np.array([0.5])).as_quat())


@pytest.mark.parametrize("a, b", [(np.zeros((0, 3)), [1.0, 0, 0]), ([1.0, 0, 0], np.zeros((2, 0, 3)))])
def test_rotation_between_of_no_vectors_is_empty(a, b):
    # numpy broadcasting: (0, 3) against (3,) is (0,); (3,) against (2, 0, 3) is (2, 0).
    r = vec.rotation_between(a, b)
    assert r.as_quat().shape == np.broadcast_shapes(np.shape(a), np.shape(b))[:-1] + (4,)


@pytest.mark.parametrize(
    "call, error, match",
    [
        pytest.param(lambda: Rotation.from_rotvec([0.3, 0, 0]) ** "2", TypeError, "unsupported operand", id="pow_str"),
        pytest.param(lambda: Rotation.from_rotvec([0.3, 0, 0]) ** np.array(["0.5"]), TypeError, "unsupported operand",
                     id="pow_str_array"),
        pytest.param(lambda: interp.angular_speed(_R3, np.array([0.5 + 1j])[0]), TypeError, "`dt` must be a real number",
                     id="angular_speed_complex"),
        pytest.param(lambda: interp.angular_speed(_R3, 0.5 + 0j), TypeError, "`dt` must be a real number",
                     id="angular_speed_python_complex"),
        pytest.param(lambda: interp.angular_speed(_R3, "0.5"), TypeError, "`dt` must be a real number",
                     id="angular_speed_str"),
        pytest.param(lambda: interp.angular_speed(_R3, np.array([0.5, 0.5])), ValueError,
                     r"`dt` must be a scalar, got an array of shape \(2,\)", id="angular_speed_array"),
    ],
)
def test_non_real_scalars_are_rejected(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_angular_speed_takes_numpy_real_scalars():
    # By hand: 10 and 20 degrees between successive rotations, over dt = 0.5.
    r = Rotation.from_euler("z", [[0], [10], [30]], degrees=True)
    for dt in (np.float32(0.5), np.array(0.5), np.int64(1) / 2):
        np.testing.assert_allclose(np.degrees(interp.angular_speed(r, dt)), [20.0, 40.0], rtol=1e-12)


def test_pow_follows_scipy_for_non_real_exponents():
    # scipy 1.17.1 casts a complex exponent to its real part with numpy's ComplexWarning
    # (Rotation.__pow__ is a drop-in), and rejects strings with a TypeError.
    spatial = pytest.importorskip("scipy.spatial.transform")
    r = Rotation.from_rotvec([0.3, 0, 0])
    ref = spatial.Rotation.from_rotvec([0.3, 0, 0])
    for n in (0.5 + 1j, np.array([0.5 + 1j])):
        with pytest.warns(np.exceptions.ComplexWarning):
            got = r**n
        with pytest.warns(np.exceptions.ComplexWarning):
            want = ref**n
        np.testing.assert_allclose(got.as_quat(), want.as_quat(), rtol=0, atol=1e-15)
    with pytest.raises(TypeError):
        ref ** "2"


@pytest.mark.parametrize("cls", [Rotation, RigidTransform], ids=["Rotation", "RigidTransform"])
@pytest.mark.parametrize("shape", [(2, 0), (0,), (0, 2)])
def test_mean_of_no_rotations_names_the_problem(cls, shape):
    # scipy 1.17.1: "Mean of an empty rotation set is undefined." / "... transform set ..."
    # for a (0,) object (and a LinAlgError, a ValueError, for (2, 0)).
    what = "rotation" if cls is Rotation else "transform"
    zeros = np.zeros(shape + (3,))
    empty = Rotation.from_rotvec(zeros) if cls is Rotation else RigidTransform.from_translation(zeros)
    with pytest.raises(ValueError, match=rf"^Mean of an empty {what} set is undefined\.$"):
        empty.mean()


def test_mean_over_a_non_empty_axis_of_an_empty_object_is_empty():
    # Shape (2, 0) averaged over axis 0: no groups, so an empty (0,) result.
    assert Rotation.from_rotvec(np.zeros((2, 0, 3))).mean(axis=0).as_quat().shape == (0, 4)


def test_rotation_spline_with_diverging_rates_raises_as_scipy():
    # scipy 1.17.1 raises ValueError("array must not contain infs or NaNs") here (its banded
    # solve gets the overflowed rates); kinemath used to return a spline that is NaN everywhere.
    times = [-4.0, 0.0, 1e5, 2e5]
    q = np.array([
        [0.5773502690631801, 0.5773502690631801, 2.092894725354028e-5, 0.5773502690631801],
        [0.5, 0.5, 0.5, 0.5],
        [0.5773502691894754, 0.5773502691894754, 7.216878364868442e-7, 0.5773502691894754],
        [0.9999999982766299, 1.5707963240878333e-5, -3.9999999931065196e-5, -3.9999999931065196e-5],
    ])
    with pytest.raises(ValueError, match="array must not contain infs or NaNs"):
        RotationSpline(times, Rotation.from_quat(q))


def test_decoupled_lerp_of_rotations_a_subnormal_angle_apart_is_the_first():
    # By hand: the rotations differ by about 1e-323 rad, so every t gives p to rounding.
    p = RigidTransform.from_translation([0.0, 0.0, 0.0])
    q = RigidTransform.from_rotation(Rotation.from_quat([5e-324, 5e-324, 5e-324, -1.0]))
    for t in (-4.0, 0.5, 2.0):
        np.testing.assert_allclose(interp.decoupled_lerp(p, q, t).as_matrix(), np.eye(4), rtol=0, atol=1e-300)
        got = interp.slerp(p.rotation, q.rotation, t).as_quat()
        np.testing.assert_allclose(np.abs(got), [0, 0, 0, 1], rtol=0, atol=1e-300)
