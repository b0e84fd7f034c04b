//! Bindings of `kinemath::motion`: the clip-level kernels behind `Motion`'s editing
//! methods (swing-twist split, blend, resample, mirror, scale, retarget).

use crate::bvh::{filled, pose_joints, ChannelLabels};
use crate::skeleton::{frames_joints, joints_by_3, pair, parents_slice, Pair};
use crate::{leading, py_shape, slice, to_py_err};
use kinemath::motion::{self, RestPose, RetargetMode, RetargetOptions, RootScale};
use kinemath::Error;
use numpy::{PyArrayDyn, PyReadonlyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;

/// `(twist, swing)` of quaternions `(..., 4)` about `axis` `(3,)`: `q = twist * swing`
/// with `twist` about `axis` (see `kinemath::motion::swing_twist`).
#[pyfunction]
fn motion_swing_twist<'py>(py: Python<'py>, quat: Arr<'py>, axis: [f64; 3]) -> PyResult<Pair<'py>> {
    let lead = leading(&quat, "quat", &[4])?;
    let q = slice(&quat, "quat")?;
    let mut shape = lead.clone();
    shape.push(4);
    let n = lead.iter().product();
    pair(py, n, (&shape, &shape), |t, s| motion::swing_twist_batch(q, &axis, t, s))
}

/// Checks that `t` is `(frames, joints, 3)` like the rotations `(frames, joints, 4)`.
fn same_frames(t: &Arr<'_>, name: &'static str, frames: usize, joints: usize) -> PyResult<()> {
    if frames_joints(t, name, 3, joints)? != frames {
        return Err(to_py_err(Error::Shape {
            what: name,
            expected: format!("({frames}, {joints}, 3)"),
            got: py_shape(t.shape()),
        }));
    }
    Ok(())
}

/// The joint count of a pose: rotations `(F, J, 4)`.
fn joints_of(q: &Arr<'_>, name: &'static str) -> PyResult<usize> {
    let s = q.shape();
    match s {
        [_, j, 4] => Ok(*j),
        _ => Err(to_py_err(Error::Shape {
            what: name,
            expected: "(F, J, 4)".into(),
            got: py_shape(s),
        })),
    }
}

/// The per-frame blend of two poses (`q0`, `t0`) and (`q1`, `t1`), rotations
/// `(F, J, 4)` and translations `(F, J, 3)`, at `weights` `(F,)`: slerp and lerp.
#[pyfunction]
fn motion_blend<'py>(
    py: Python<'py>,
    q0: Arr<'py>,
    t0: Arr<'py>,
    q1: Arr<'py>,
    t1: Arr<'py>,
    weights: PyReadonlyArray1<'py, f64>,
) -> PyResult<Pair<'py>> {
    let j = joints_of(&q0, "q0")?;
    let f = frames_joints(&q0, "q0", 4, j)?;
    same_frames(&t0, "t0", f, j)?;
    if frames_joints(&q1, "q1", 4, j)? != f {
        return Err(to_py_err(Error::Shape {
            what: "q1",
            expected: py_shape(q0.shape()),
            got: py_shape(q1.shape()),
        }));
    }
    same_frames(&t1, "t1", f, j)?;
    let w = frame_weights(&weights, f)?;
    let (a, b) = ((slice(&q0, "q0")?, slice(&t0, "t0")?), (slice(&q1, "q1")?, slice(&t1, "t1")?));
    pair(py, f * j, (&[f, j, 4], &[f, j, 3]), |q, t| motion::blend(a, b, w, q, t))
}

/// The blend weights `(F,)` of `f` frames, C-contiguous.
fn frame_weights<'a>(weights: &'a PyReadonlyArray1<'_, f64>, f: usize) -> PyResult<&'a [f64]> {
    let w = weights
        .as_slice()
        .map_err(|_| pyo3::exceptions::PyTypeError::new_err("`weights` must be C-contiguous"))?;
    if w.len() != f {
        return Err(to_py_err(Error::Shape {
            what: "weights",
            expected: format!("({f},)"),
            got: format!("({},)", w.len()),
        }));
    }
    Ok(w)
}

/// Channel values `(F, C)` of the per-frame blend (slerp / lerp at `weights (F,)`) of
/// two clips' channel values `(F, C)` of one skeleton whose joints have none or three
/// rotation channels, decoded, blended and encoded block by block (see
/// `motion::blend_channels`).
#[pyfunction]
fn motion_blend_channels<'py>(
    py: Python<'py>,
    channels: ChannelLabels,
    offsets: Arr<'py>,
    values0: Arr<'py>,
    values1: Arr<'py>,
    weights: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (joints, f) = pose_joints(channels, &offsets, &values0)?;
    if values1.shape() != values0.shape() {
        return Err(to_py_err(Error::Shape {
            what: "values1",
            expected: py_shape(values0.shape()),
            got: py_shape(values1.shape()),
        }));
    }
    let w = frame_weights(&weights, f)?;
    let (v0, v1) = (slice(&values0, "values0")?, slice(&values1, "values1")?);
    let c = v0.len().checked_div(f).unwrap_or(0);
    filled(py, f * joints.len(), &[f, c], |v| motion::blend_channels(&joints, (v0, v1), w, v))
}

/// A pose `(F, J, 4)`, `(F, J, 3)` of frames `frame_time` apart resampled at `fps`
/// (positive, finite: the Python layer checks it).
#[pyfunction]
fn motion_resample<'py>(
    py: Python<'py>,
    rotations: Arr<'py>,
    translations: Arr<'py>,
    frame_time: f64,
    fps: f64,
) -> PyResult<Pair<'py>> {
    let j = joints_of(&rotations, "rotations")?;
    let f = frames_joints(&rotations, "rotations", 4, j)?;
    same_frames(&translations, "translations", f, j)?;
    let pose = (slice(&rotations, "rotations")?, slice(&translations, "translations")?);
    let n = motion::resample_count(f, frame_time, fps);
    pair(py, n * j, (&[n, j, 4], &[n, j, 3]), |q, t| {
        motion::resample(pose, j, frame_time, fps, q, t)
    })
}

/// The mirror image of a pose across the plane normal to coordinate `axis`, joint
/// `i` taking the data of joint `swap[i]`.
#[pyfunction]
fn motion_mirror<'py>(
    py: Python<'py>,
    rotations: Arr<'py>,
    translations: Arr<'py>,
    swap: Vec<usize>,
    axis: usize,
) -> PyResult<Pair<'py>> {
    let j = swap.len();
    let f = frames_joints(&rotations, "rotations", 4, j)?;
    same_frames(&translations, "translations", f, j)?;
    let pose = (slice(&rotations, "rotations")?, slice(&translations, "translations")?);
    pair(py, f * j, (&[f, j, 4], &[f, j, 3]), |q, t| motion::mirror(pose, &swap, axis, q, t))
}

/// `(offsets * factor, values)` with the columns `c` of `values` `(F, C)` where
/// `is_position[c]` scaled by `factor`.
#[pyfunction]
fn motion_scale<'py>(
    py: Python<'py>,
    offsets: Arr<'py>,
    values: Arr<'py>,
    is_position: Vec<bool>,
    factor: f64,
) -> PyResult<Pair<'py>> {
    let off_shape = offsets.shape().to_vec();
    let joints: usize = leading(&offsets, "offsets", &[3])?.iter().product();
    let lead = leading(&values, "values", &[is_position.len()])?;
    if lead.len() != 1 {
        return Err(to_py_err(Error::Shape {
            what: "values",
            expected: format!("(F, {})", is_position.len()),
            got: py_shape(values.shape()),
        }));
    }
    let (o, v) = (slice(&offsets, "offsets")?, slice(&values, "values")?);
    pair(py, lead[0] * joints, (&off_shape, values.shape()), |oo, vo| {
        motion::scale(o, v, &is_position, factor, oo, vo)
    })
}

/// `(local_rotations (F, J, 4), local_translations (F, J, 3))` of a clip retargeted
/// from the source skeleton (parents, offsets; its global `positions` `(F, Js, 3)`
/// and `rotations` `(F, Js, 4)`) onto the target skeleton; `map[i]` is the source
/// joint of target joint `i`. `global_rotations` selects `RetargetMode::Global`;
/// root translations are scaled by `scale`, or, for `None`, by the ratio of leg
/// lengths along `up` (see `kinemath::motion::retarget`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn motion_retarget<'py>(
    py: Python<'py>,
    source_parents: PyReadonlyArray1<'py, i64>,
    source_offsets: Arr<'py>,
    target_parents: PyReadonlyArray1<'py, i64>,
    target_offsets: Arr<'py>,
    map: Vec<usize>,
    positions: Arr<'py>,
    rotations: Arr<'py>,
    global_rotations: bool,
    scale: Option<f64>,
    up: [f64; 3],
) -> PyResult<Pair<'py>> {
    let (sp, tp) = (parents_slice(&source_parents)?, parents_slice(&target_parents)?);
    let (js, j) = (sp.len(), tp.len());
    joints_by_3(&source_offsets, "source_offsets", js)?;
    joints_by_3(&target_offsets, "target_offsets", j)?;
    let f = frames_joints(&rotations, "rotations", 4, js)?;
    same_frames(&positions, "positions", f, js)?;
    let source = RestPose { parents: sp, offsets: slice(&source_offsets, "source_offsets")? };
    let target = RestPose { parents: tp, offsets: slice(&target_offsets, "target_offsets")? };
    let pose = (slice(&positions, "positions")?, slice(&rotations, "rotations")?);
    let options = RetargetOptions {
        mode: if global_rotations { RetargetMode::Global } else { RetargetMode::Directions },
        scale: scale.map_or(RootScale::LegLength { up }, RootScale::Factor),
    };
    pair(py, f * j, (&[f, j, 4], &[f, j, 3]), |lr, lt| {
        motion::retarget(source, target, &map, pose, options, lr, lt)
    })
}

/// Per joint, whether its rotation `(F, J, 4)` is the identity in every frame.
#[pyfunction]
fn motion_identity_joints(rotations: Arr<'_>) -> PyResult<Vec<bool>> {
    let j = joints_of(&rotations, "rotations")?;
    motion::identity_joints(slice(&rotations, "rotations")?, j).map_err(to_py_err)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(
        m:
        motion_identity_joints, motion_swing_twist, motion_blend, motion_blend_channels, motion_resample,
        motion_mirror, motion_scale, motion_retarget
    )
}
