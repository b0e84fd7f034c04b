//! Bindings for forward kinematics (and, with it, the skeleton helpers).

use crate::{leading, new_array, py_shape, run, slice, to_py_err};
use numpy::{
    PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Pair<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>);

fn frames_joints(a: &Arr<'_>, name: &str, width: usize, joints: usize) -> PyResult<usize> {
    let lead = leading(a, name, &[width])?;
    if lead.len() != 2 || lead[1] != joints {
        return Err(PyValueError::new_err(format!(
            "Expected `{name}` to have shape (F, {joints}, {width}), got {}.",
            py_shape(a.shape())
        )));
    }
    Ok(lead[0])
}

/// `(positions (F, J, 3), rotations (F, J, 4))` of forward kinematics.
#[pyfunction]
#[pyo3(signature = (parents, offsets, local_rotations, local_translations=None))]
fn forward_kinematics<'py>(
    py: Python<'py>,
    parents: PyReadonlyArray1<'py, i64>,
    offsets: Arr<'py>,
    local_rotations: Arr<'py>,
    local_translations: Option<Arr<'py>>,
) -> PyResult<Pair<'py>> {
    let par = parents
        .as_slice()
        .map_err(|_| PyValueError::new_err("`parents` must be contiguous"))?;
    let j = par.len();
    let off_lead = leading(&offsets, "offsets", &[3])?;
    if off_lead != [j] {
        return Err(PyValueError::new_err(format!(
            "Expected `offsets` to have shape ({j}, 3), got {}.",
            py_shape(offsets.shape())
        )));
    }
    let f = frames_joints(&local_rotations, "local_rotations", 4, j)?;
    if let Some(t) = &local_translations {
        if frames_joints(t, "local_translations", 3, j)? != f {
            return Err(PyValueError::new_err(
                "`local_translations` must have as many frames as `local_rotations`",
            ));
        }
    }
    let (off, lr) = (
        slice(&offsets, "offsets")?,
        slice(&local_rotations, "local_rotations")?,
    );
    let lt = match &local_translations {
        Some(t) => Some(slice(t, "local_translations")?),
        None => None,
    };
    let pos = new_array(py, &[f, j, 3]);
    let rot = new_array(py, &[f, j, 4]);
    {
        let mut pg = pos.readwrite();
        let mut rg = rot.readwrite();
        let (p, r) = (
            pg.as_slice_mut().expect("fresh"),
            rg.as_slice_mut().expect("fresh"),
        );
        run(py, f * j, || {
            kinemath::skeleton::forward_kinematics(par, off, lr, lt, p, r)
        })
        .map_err(to_py_err)?;
    }
    Ok((pos, rot))
}

/// `(local_rotations (F, J, 4), local_translations (F, J, 3))` from global ones.
#[pyfunction]
fn local_from_global<'py>(
    py: Python<'py>,
    parents: PyReadonlyArray1<'py, i64>,
    rotations: Arr<'py>,
    positions: Arr<'py>,
) -> PyResult<Pair<'py>> {
    let par = parents
        .as_slice()
        .map_err(|_| PyValueError::new_err("`parents` must be contiguous"))?;
    let j = par.len();
    let f = frames_joints(&rotations, "rotations", 4, j)?;
    if frames_joints(&positions, "positions", 3, j)? != f {
        return Err(PyValueError::new_err(
            "`positions` must have as many frames as `rotations`",
        ));
    }
    let (gr, gp) = (
        slice(&rotations, "rotations")?,
        slice(&positions, "positions")?,
    );
    let lr = new_array(py, &[f, j, 4]);
    let lt = new_array(py, &[f, j, 3]);
    {
        let mut rg = lr.readwrite();
        let mut tg = lt.readwrite();
        let (r, t) = (
            rg.as_slice_mut().expect("fresh"),
            tg.as_slice_mut().expect("fresh"),
        );
        run(py, f * j, || {
            kinemath::skeleton::inverse_kinematics_local(par, gr, gp, r, t)
        })
        .map_err(to_py_err)?;
    }
    Ok((lr, lt))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(forward_kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(local_from_global, m)?)?;
    Ok(())
}
