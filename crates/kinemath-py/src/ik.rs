//! Bindings for inverse kinematics (`kinemath::ik`).

use crate::{new_array, run, slice, to_py_err};
use kinemath::ik::{Effector, Limit, Method, Options, Problem};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = Bound<'py, PyArrayDyn<f64>>;
type Solution<'py> =
    (Out<'py>, Out<'py>, Out<'py>, Out<'py>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<bool>>);

fn contiguous<'a, T: numpy::Element>(
    a: &'a PyReadonlyArray1<'_, T>,
    name: &str,
) -> PyResult<&'a [T]> {
    a.as_slice().map_err(|_| PyValueError::new_err(format!("`{name}` must be contiguous")))
}

/// Limits as rows of 7 numbers: `[kind, ax, ay, az, a, b, c]` with kind 0 (none),
/// 1 (hinge: min, max) or 2 (cone: swing, twist_min, twist_max).
fn limits_from(rows: &[f64]) -> PyResult<Vec<Option<Limit>>> {
    rows.chunks_exact(7)
        .map(|r| {
            let axis = [r[1], r[2], r[3]];
            match r[0] as i64 {
                0 => Ok(None),
                1 => Ok(Some(Limit::Hinge { axis, min: r[4], max: r[5] })),
                2 => Ok(Some(Limit::Cone { axis, swing: r[4], twist_min: r[5], twist_max: r[6] })),
                k => Err(PyValueError::new_err(format!("unknown limit kind {k}"))),
            }
        })
        .collect()
}

/// Solves every frame: returns new `(local_rotations (F, J, 4), local_translations
/// (F, J, 3), position_error (F, E), angle_error (F, E), iterations (F,),
/// converged (F,))`. The Python layer (`kinemath.ik`) checks the arguments' shapes.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (parents, movable, fixed, effectors, weights, limits, local_rotations,
    local_translations, target_positions, target_orientations, method, tolerance,
    angle_tolerance, max_iterations, from_previous))]
fn ik_solve<'py>(
    py: Python<'py>,
    parents: PyReadonlyArray1<'py, i64>,
    movable: PyReadonlyArray1<'py, bool>,
    fixed: i64,
    effectors: PyReadonlyArray1<'py, i64>,
    weights: Arr<'py>,
    limits: Arr<'py>,
    local_rotations: Arr<'py>,
    local_translations: Arr<'py>,
    target_positions: Arr<'py>,
    target_orientations: Option<Arr<'py>>,
    method: &str,
    tolerance: f64,
    angle_tolerance: f64,
    max_iterations: usize,
    from_previous: bool,
) -> PyResult<Solution<'py>> {
    let method = match method {
        "ccd" => Method::Ccd,
        "fabrik" => Method::Fabrik,
        "dls" => Method::Dls,
        other => {
            return Err(PyValueError::new_err(format!(
                "`method` must be 'ccd', 'fabrik' or 'dls', got {other:?}"
            )))
        }
    };
    let par = contiguous(&parents, "parents")?;
    let joints = contiguous(&effectors, "effectors")?;
    let w = slice(&weights, "weights")?;
    if w.len() != 2 * joints.len() {
        return Err(PyValueError::new_err("`weights` must have shape (E, 2)"));
    }
    let effs: Vec<Effector> = joints
        .iter()
        .zip(w.chunks_exact(2))
        .map(|(&j, w)| Effector {
            joint: usize::try_from(j).unwrap_or(usize::MAX),
            position_weight: w[0],
            orientation_weight: w[1],
        })
        .collect();
    let lims = limits_from(slice(&limits, "limits")?)?;
    let fixed = usize::try_from(fixed).ok();
    let problem = Problem::new(par, contiguous(&movable, "movable")?, fixed, &effs, &lims)
        .map_err(to_py_err)?;
    let options = Options { method, tolerance, angle_tolerance, max_iterations, from_previous };
    let (n, ne) = (par.len(), effs.len());
    let lr = slice(&local_rotations, "local_rotations")?;
    let frames = if n == 0 { 0 } else { lr.len() / (4 * n) };
    let rot = new_array(py, &[frames, n, 4]);
    let tr = new_array(py, &[frames, n, 3]);
    let (tp, to) = (
        slice(&target_positions, "target_positions")?,
        match &target_orientations {
            Some(o) => Some(slice(o, "target_orientations")?),
            None => None,
        },
    );
    let reports = {
        let mut rg = rot.readwrite();
        let mut tg = tr.readwrite();
        let (r, t) = (rg.as_slice_mut().expect("fresh"), tg.as_slice_mut().expect("fresh"));
        let lt = slice(&local_translations, "local_translations")?;
        if r.len() != lr.len() || t.len() != lt.len() {
            return Err(PyValueError::new_err(format!(
                "Expected `local_rotations` and `local_translations` of shapes (F, {n}, 4) and (F, {n}, 3)"
            )));
        }
        r.copy_from_slice(lr);
        t.copy_from_slice(lt);
        run(py, frames, || problem.solve_batch(&options, r, t, tp, to)).map_err(to_py_err)?
    };
    let pos_err = new_array(py, &[frames, ne]);
    let ang_err = new_array(py, &[frames, ne]);
    {
        let mut pg = pos_err.readwrite();
        let mut ag = ang_err.readwrite();
        let (p, a) = (pg.as_slice_mut().expect("fresh"), ag.as_slice_mut().expect("fresh"));
        for (f, rep) in reports.iter().enumerate() {
            p[f * ne..(f + 1) * ne].copy_from_slice(&rep.position_error);
            a[f * ne..(f + 1) * ne].copy_from_slice(&rep.angle_error);
        }
    }
    let iterations: Vec<i64> = reports.iter().map(|r| r.iterations as i64).collect();
    let converged: Vec<bool> = reports.iter().map(|r| r.converged).collect();
    Ok((
        rot,
        tr,
        pos_err,
        ang_err,
        PyArray1::from_vec(py, iterations),
        PyArray1::from_vec(py, converged),
    ))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(m: ik_solve)
}
