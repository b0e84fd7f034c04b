//! Bindings for inverse kinematics (`kinemath::ik`): a problem built once, solved
//! for any number of poses.

use crate::{filled_array, new_array, py_shape, run, slice, to_py_err};
use kinemath::ik::{Effector, Limit, Method, Options, Problem};
use kinemath::Error;
use numpy::{
    PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;
use std::borrow::Cow;

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = Bound<'py, PyArrayDyn<f64>>;
type Solution<'py> = (Out<'py>, Out<'py>, Out<'py>, Out<'py>, Bound<'py, PyAny>, Bound<'py, PyAny>);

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

/// `None` for an array of shape `(rows, width)` (one frame), `Some(F)` for
/// `(F, rows, width)`; the shape error naming `name` otherwise.
fn frames_of(
    a: &Arr<'_>,
    name: &'static str,
    rows: usize,
    width: usize,
) -> PyResult<Option<usize>> {
    match *a.shape() {
        [r, w] if r == rows && w == width => Ok(None),
        [f, r, w] if r == rows && w == width => Ok(Some(f)),
        ref s => Err(to_py_err(Error::Shape {
            what: name,
            expected: format!("({rows}, {width}) or (F, {rows}, {width})"),
            got: py_shape(s),
        })),
    }
}

/// `a` (as many numbers as `out`, or `per` numbers to repeat) into `out`.
fn fill(out: &mut [f64], a: &[f64], per: usize) {
    if out.len() == a.len() {
        out.copy_from_slice(a);
    } else {
        for chunk in out.chunks_exact_mut(per) {
            chunk.copy_from_slice(&a[..per]);
        }
    }
}

/// The data of an array made by [`new_array`] in this call, to fill (without the
/// borrow registry of `readwrite`, whose cost matters for one-frame solves).
///
/// # Safety
/// `a` must not have been seen by Python code yet, and no other reference to its
/// data may exist while the returned slice lives: call it once per array.
#[allow(clippy::mut_from_ref)]
unsafe fn fresh<'a>(a: &'a Out<'_>) -> &'a mut [f64] {
    // SAFETY: the caller guarantees the slice is the only reference to the data.
    unsafe { a.as_slice_mut() }.expect("a new array is contiguous")
}

/// `a` (`frames` frames of `per` numbers, or one to repeat) as `frames` frames.
fn widen(a: &[f64], frames: usize, per: usize) -> Cow<'_, [f64]> {
    if a.len() == frames * per {
        a.into()
    } else {
        let mut v = vec![0.0; frames * per];
        fill(&mut v, a, per);
        v.into()
    }
}

/// An inverse-kinematics problem ([`Problem`]) with its solver options; `solve`
/// takes poses and targets, one frame or `F`.
#[pyclass(frozen, module = "kinemath._core", name = "IkProblem")]
struct PyIkProblem {
    problem: Problem,
    options: Options,
}

#[pymethods]
impl PyIkProblem {
    /// The Python layer (`kinemath.ik.Problem`) checks the arguments' types and
    /// shapes; the core checks the values.
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (parents, movable, fixed, effectors, weights, limits, method, tolerance,
        angle_tolerance, max_iterations, from_previous))]
    fn new(
        parents: PyReadonlyArray1<'_, i64>,
        movable: PyReadonlyArray1<'_, bool>,
        fixed: i64,
        effectors: PyReadonlyArray1<'_, i64>,
        weights: Arr<'_>,
        limits: Arr<'_>,
        method: &str,
        tolerance: f64,
        angle_tolerance: f64,
        max_iterations: usize,
        from_previous: bool,
    ) -> PyResult<Self> {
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
        Ok(PyIkProblem { problem, options })
    }

    /// Solves every frame: returns new `(local_rotations (F, J, 4), local_translations
    /// (F, J, 3), position_error (F, E), angle_error (F, E), iterations (F,),
    /// converged (F,))`. Each input is one frame (no leading axis) or `F` frames; a
    /// single frame (or a leading axis of 1) is used for every frame. Without a
    /// leading axis on `local_rotations` and one frame in all, the results have no
    /// leading axis either (`iterations` an int, `converged` a bool).
    #[pyo3(signature = (local_rotations, local_translations, target_positions, target_orientations=None))]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        local_rotations: Arr<'py>,
        local_translations: Arr<'py>,
        target_positions: Arr<'py>,
        target_orientations: Option<Arr<'py>>,
    ) -> PyResult<Solution<'py>> {
        let (n, ne) = (self.problem.joints(), self.problem.effectors());
        let fr = frames_of(&local_rotations, "local_rotations", n, 4)?;
        let ft = frames_of(&local_translations, "local_translations", n, 3)?;
        let fp = frames_of(&target_positions, "target_positions", ne, 3)?;
        let fo = match &target_orientations {
            Some(o) => frames_of(o, "target_orientations", ne, 4)?,
            None => None,
        };
        let counts = [fr, ft, fp, fo];
        let mut frames = 1;
        for c in counts.iter().flatten().filter(|&&c| c != 1) {
            if frames != 1 && frames != *c {
                let c = |k: Option<usize>| k.unwrap_or(1);
                let orientations = match target_orientations {
                    Some(_) => format!(", target_orientations {}", c(fo)),
                    None => String::new(),
                };
                return Err(PyValueError::new_err(format!(
                    "Frame counts differ: local_rotations {}, local_translations {}, target_positions {}{orientations}.",
                    c(fr),
                    c(ft),
                    c(fp)
                )));
            }
            frames = *c;
        }
        let single = fr.is_none() && frames == 1;
        let (lr, lt) = (
            slice(&local_rotations, "local_rotations")?,
            slice(&local_translations, "local_translations")?,
        );
        let tp = slice(&target_positions, "target_positions")?;
        let to = match &target_orientations {
            Some(o) => Some(slice(o, "target_orientations")?),
            None => None,
        };
        let tp = widen(tp, frames, 3 * ne);
        let to = to.map(|o| widen(o, frames, 4 * ne));
        let lead: &[usize] = if single { &[] } else { &[frames] };
        let shape = |tail: &[usize]| [lead, tail].concat();
        let rot = new_array(py, &shape(&[n, 4]));
        let tr = new_array(py, &shape(&[n, 3]));
        let reports = {
            // SAFETY: `rot` and `tr` were just made by `new_array` and not yet
            // returned to Python; these are the only slices of their data.
            let (r, t) = unsafe { (fresh(&rot), fresh(&tr)) };
            fill(r, lr, 4 * n);
            fill(t, lt, 3 * n);
            let (tp, to) = (&*tp, to.as_deref());
            run(py, frames * n, || self.problem.solve_batch(&self.options, r, t, tp, to))
                .map_err(to_py_err)?
        };
        let errors = |v: &[f64]| -> Out<'py> { filled_array(py, &shape(&[ne]), v) };
        let (pos_err, ang_err) = (errors(&reports.position_error), errors(&reports.angle_error));
        let (iterations, converged) = if single {
            (
                reports.iterations[0].into_bound_py_any(py)?,
                reports.converged[0].into_bound_py_any(py)?,
            )
        } else {
            let its: Vec<i64> = reports.iterations.iter().map(|&i| i as i64).collect();
            (
                PyArray1::from_vec(py, its).into_any(),
                PyArray1::from_slice(py, &reports.converged).into_any(),
            )
        };
        Ok((rot, tr, pos_err, ang_err, iterations, converged))
    }

    /// The number of joints of the skeleton.
    #[getter]
    fn joints(&self) -> usize {
        self.problem.joints()
    }

    /// The number of end effectors.
    #[getter]
    fn effectors(&self) -> usize {
        self.problem.effectors()
    }

    /// The joints the solve may turn.
    #[getter]
    fn moving_joints(&self) -> Vec<usize> {
        self.problem.moving_joints()
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyIkProblem>()
}
