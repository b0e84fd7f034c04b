//! Bindings of `kinemath::skeleton`: forward kinematics, its inverse, rest poses, the
//! parent-order check and the joint walks (path, chain, subtree).

use crate::rotation::RotationBase;
use crate::{array_data, leading, new_array, py_shape, run, slice, to_py_err};
use kinemath::Error;
use numpy::{
    PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
/// Two new arrays, as the pose kernels return them.
pub(crate) type Pair<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>);

/// The frame count `F` of an array that must be `(F, joints, width)`.
pub(crate) fn frames_joints(
    a: &Arr<'_>,
    name: &'static str,
    width: usize,
    joints: usize,
) -> PyResult<usize> {
    let lead = leading(a, name, &[width])?;
    if lead.len() != 2 || lead[1] != joints {
        return Err(to_py_err(Error::Shape {
            what: name,
            expected: format!("(F, {joints}, {width})"),
            got: py_shape(a.shape()),
        }));
    }
    Ok(lead[0])
}

/// Checks that `a` is `(joints, 3)`.
pub(crate) fn joints_by_3(a: &Arr<'_>, name: &'static str, joints: usize) -> PyResult<()> {
    if leading(a, name, &[3])? != [joints] {
        return Err(to_py_err(Error::Shape {
            what: name,
            expected: format!("({joints}, 3)"),
            got: py_shape(a.shape()),
        }));
    }
    Ok(())
}

/// The parents as a slice (the Python layer passes a contiguous int64 array).
pub(crate) fn parents_slice<'a>(parents: &'a PyReadonlyArray1<'_, i64>) -> PyResult<&'a [i64]> {
    parents.as_slice().map_err(|_| PyValueError::new_err("`parents` must be contiguous"))
}

/// Two new arrays of shapes `a` and `b` filled by `kernel` (with the GIL released for
/// at least `elements` joint-frames, see `run`).
pub(crate) fn pair<'py, F>(
    py: Python<'py>,
    elements: usize,
    (a, b): (&[usize], &[usize]),
    kernel: F,
) -> PyResult<Pair<'py>>
where
    F: FnOnce(&mut [f64], &mut [f64]) -> kinemath::Result<()> + Send,
{
    let (x, y) = (new_array(py, a), new_array(py, b));
    // SAFETY: both arrays are new, C-contiguous and not yet seen by Python code or
    // other threads: these are the only references to their data (so the borrow
    // registry of `readwrite`, whose cost matters for one pose, is not needed).
    let (xs, ys) = unsafe { (x.as_slice_mut(), y.as_slice_mut()) };
    let (xs, ys) = (xs.expect("a new array is contiguous"), ys.expect("a new array is contiguous"));
    run(py, elements, || kernel(xs, ys)).map_err(to_py_err)?;
    Ok((x, y))
}

/// The frame count of a pose array `(F, joints, width)`, or `(1, true)` for a single
/// pose `(joints, width)`.
fn pose_frames(
    a: &Arr<'_>,
    name: &'static str,
    width: usize,
    joints: usize,
) -> PyResult<(usize, bool)> {
    if a.ndim() == 2 && a.shape() == [joints, width] {
        return Ok((1, true));
    }
    Ok((frames_joints(a, name, width, joints)?, false))
}

/// `(positions (F, J, 3), rotations (F, J, 4))` of forward kinematics; for a single
/// pose (`local_rotations (J, 4)`, `local_translations (J, 3)`) `(J, 3)` and `(J, 4)`.
#[pyfunction]
#[pyo3(signature = (parents, offsets, local_rotations, local_translations=None))]
fn skeleton_forward_kinematics<'py>(
    py: Python<'py>,
    parents: PyReadonlyArray1<'py, i64>,
    offsets: Arr<'py>,
    local_rotations: Arr<'py>,
    local_translations: Option<Arr<'py>>,
) -> PyResult<Pair<'py>> {
    let par = parents_slice(&parents)?;
    let j = par.len();
    joints_by_3(&offsets, "offsets", j)?;
    let (f, single) = pose_frames(&local_rotations, "local_rotations", 4, j)?;
    if let Some(t) = &local_translations {
        if pose_frames(t, "local_translations", 3, j)? != (f, single) {
            return Err(PyValueError::new_err(
                "`local_translations` must have as many frames as `local_rotations`",
            ));
        }
    }
    let (off, lr) = (slice(&offsets, "offsets")?, slice(&local_rotations, "local_rotations")?);
    let lt = match &local_translations {
        Some(t) => Some(slice(t, "local_translations")?),
        None => None,
    };
    let shapes: (&[usize], &[usize]) =
        if single { (&[j, 3], &[j, 4]) } else { (&[f, j, 3], &[f, j, 4]) };
    pair(py, f * j, shapes, |p, r| kinemath::skeleton::forward_kinematics(par, off, lr, lt, p, r))
}

/// Joints up to which [`skeleton_forward_kinematics_pose`] takes one pose: far fewer
/// than would release the GIL (its inputs are read in place, with the GIL held).
const POSE_MAX_JOINTS: usize = 1024;

/// Positions and a `Rotation`, as `forward_kinematics` returns them.
type PositionsAndRotation<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyAny>);

/// The one-pose path of `forward_kinematics`: `(positions (J, 3), Rotation (J,))` when
/// every argument already is what the kernel reads (`parents` a C-contiguous int64
/// array `(J,)`, `offsets` and `local_translations`, if given, C-contiguous float64
/// arrays `(J, 3)`, `local_rotations` a `Rotation` of shape `(J,)`), else None, and
/// the Python layer converts, checks and calls [`skeleton_forward_kinematics`]. Both
/// run the same kernel. The inputs are read in place, with the GIL held throughout.
#[pyfunction]
#[pyo3(signature = (parents, offsets, local_rotations, local_translations=None))]
fn skeleton_forward_kinematics_pose<'py>(
    py: Python<'py>,
    parents: &Bound<'py, PyAny>,
    offsets: &Bound<'py, PyAny>,
    local_rotations: &Bound<'py, PyAny>,
    local_translations: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<PositionsAndRotation<'py>>> {
    let Ok(rotations) = local_rotations.cast::<RotationBase>() else {
        return Ok(None);
    };
    let rotations = rotations.borrow();
    let Some(quat) = rotations.quat_array(py) else {
        return Ok(None);
    };
    // SAFETY (each `array_data`): read with the GIL held, and no Python code runs
    // until the kernel has returned.
    let Some(par) = (unsafe { array_data::<i64>(parents, |s| s.len() == 1) }) else {
        return Ok(None);
    };
    let j = par.len();
    if j > POSE_MAX_JOINTS {
        return Ok(None);
    }
    let by = |w: usize| move |s: &[usize]| s == [j, w];
    let (Some(off), Some(lr)) =
        (unsafe { (array_data::<f64>(offsets, by(3)), array_data::<f64>(quat, by(4))) })
    else {
        return Ok(None);
    };
    let lt = match local_translations {
        None => None,
        Some(t) => match unsafe { array_data::<f64>(t, by(3)) } {
            None => return Ok(None),
            t => t,
        },
    };
    let (pos, rot) = pair(py, j, (&[j, 3], &[j, 4]), |p, r| {
        kinemath::skeleton::forward_kinematics(par, off, lr, lt, p, r)
    })?;
    static ROTATION: PyOnceLock<Py<PyType>> = PyOnceLock::new();
    let class = ROTATION.import(py, "kinemath._rotation", "Rotation")?;
    Ok(Some((pos, RotationBase::_wrap(class, rot)?)))
}

/// `(local_rotations (F, J, 4), local_translations (F, J, 3))` from global positions
/// and rotations (the order forward kinematics returns them).
#[pyfunction]
fn skeleton_local_from_global<'py>(
    py: Python<'py>,
    parents: PyReadonlyArray1<'py, i64>,
    positions: Arr<'py>,
    rotations: Arr<'py>,
) -> PyResult<Pair<'py>> {
    let par = parents_slice(&parents)?;
    let j = par.len();
    let f = frames_joints(&rotations, "rotations", 4, j)?;
    if frames_joints(&positions, "positions", 3, j)? != f {
        return Err(PyValueError::new_err("`positions` must have as many frames as `rotations`"));
    }
    let (gp, gr) = (slice(&positions, "positions")?, slice(&rotations, "rotations")?);
    pair(py, f * j, (&[f, j, 4], &[f, j, 3]), |r, t| {
        kinemath::skeleton::local_from_global(par, gp, gr, r, t)
    })
}

/// Rest-pose positions `(J, 3)`: every rotation the identity, offsets summed along
/// each chain.
#[pyfunction]
fn skeleton_rest_positions<'py>(
    py: Python<'py>,
    parents: PyReadonlyArray1<'py, i64>,
    offsets: Arr<'py>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let par = parents_slice(&parents)?;
    let j = par.len();
    joints_by_3(&offsets, "offsets", j)?;
    let off = slice(&offsets, "offsets")?;
    let out = new_array(py, &[j, 3]);
    {
        let mut g = out.readwrite();
        let o = g.as_slice_mut().expect("fresh");
        kinemath::skeleton::rest_positions(par, off, o).map_err(to_py_err)?;
    }
    Ok(out)
}

/// Raises ValueError unless `parents` is in topological order, `-1` for roots.
#[pyfunction]
fn skeleton_check_parents(parents: PyReadonlyArray1<'_, i64>) -> PyResult<()> {
    kinemath::skeleton::check_parents(parents_slice(&parents)?).map_err(to_py_err)
}

/// The joints from `a` to `b` through their lowest common ancestor, inclusive;
/// `None` when they are in different trees.
#[pyfunction]
fn skeleton_path(
    parents: PyReadonlyArray1<'_, i64>,
    a: usize,
    b: usize,
) -> PyResult<Option<Vec<usize>>> {
    kinemath::skeleton::path(parents_slice(&parents)?, a, b).map_err(to_py_err)
}

/// The joints from `a` down to `b`, inclusive; `None` unless `a` is `b` or an
/// ancestor of it.
#[pyfunction]
fn skeleton_chain(
    parents: PyReadonlyArray1<'_, i64>,
    a: usize,
    b: usize,
) -> PyResult<Option<Vec<usize>>> {
    kinemath::skeleton::chain(parents_slice(&parents)?, a, b).map_err(to_py_err)
}

/// The mask `(J,)` of `joint` and its descendants.
#[pyfunction]
fn skeleton_subtree<'py>(
    py: Python<'py>,
    parents: PyReadonlyArray1<'py, i64>,
    joint: usize,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    let mask = kinemath::skeleton::subtree(parents_slice(&parents)?, joint).map_err(to_py_err)?;
    Ok(PyArray1::from_vec(py, mask))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(
        m:
        skeleton_forward_kinematics, skeleton_forward_kinematics_pose, skeleton_local_from_global,
        skeleton_rest_positions, skeleton_check_parents,
        skeleton_path, skeleton_chain, skeleton_subtree
    )
}
