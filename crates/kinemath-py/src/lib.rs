//! `kinemath._core`: thin PyO3 bindings over the `kinemath` core.
//!
//! Each function converts (contiguous float64 numpy arrays in, new arrays out),
//! validates shapes, calls one core kernel with the GIL released for large inputs,
//! and maps the core's [`kinemath::Error`] to a Python exception in [`to_py_err`].
//! Argument semantics (defaults, dtype promotion, scipy compatibility) live in the
//! Python package.

use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

mod algebra;
mod bvh;
mod errors;
mod ik;
mod motion;
mod rotations;
mod skeleton;

pub(crate) use errors::{to_py_err, ShapeMismatch};

/// A flag argument: any Python object, taken by its truth value as Python's `if`
/// would (so `1`, `numpy.True_` and `True` all work, as they do in scipy).
#[derive(Clone, Copy)]
pub(crate) struct Flag(pub bool);

impl<'a, 'py> FromPyObject<'a, 'py> for Flag {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(Flag(obj.is_truthy()?))
    }
}

/// Calls of at least this many elements (rotations, vectors, transforms, joint-frames:
/// not numbers) run with the GIL released.
const DETACH_AT: usize = 2048;

/// Runs `f` with the GIL released when `elements` is at least [`DETACH_AT`].
pub(crate) fn run<T: Send, F: FnOnce() -> T + Send>(py: Python<'_>, elements: usize, f: F) -> T {
    if elements >= DETACH_AT {
        py.detach(f)
    } else {
        f()
    }
}

/// A shape as Python prints a tuple: `()`, `(4,)`, `(2, 3)`.
pub(crate) fn py_shape(s: &[usize]) -> String {
    match s {
        [] => "()".into(),
        [a] => format!("({a},)"),
        _ => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The leading shape of `a` after checking that its trailing shape is `trailing`.
pub(crate) fn leading(
    a: &PyReadonlyArrayDyn<'_, f64>,
    name: &str,
    trailing: &[usize],
) -> PyResult<Vec<usize>> {
    let shape = a.shape();
    let k = trailing.len();
    if shape.len() < k || &shape[shape.len() - k..] != trailing {
        let want: Vec<String> = trailing.iter().map(|d| d.to_string()).collect();
        return Err(PyValueError::new_err(format!(
            "Expected `{name}` to have shape (..., {}), got {}.",
            want.join(", "),
            py_shape(shape)
        )));
    }
    Ok(shape[..shape.len() - k].to_vec())
}

/// A contiguous view of the array's data. A non-contiguous array raises TypeError,
/// like an array of another dtype: the Python layer converts and calls again.
pub(crate) fn slice<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>, name: &str) -> PyResult<&'a [f64]> {
    // `as_slice` also accepts Fortran order, whose memory the kernels would misread.
    if !a.is_c_contiguous() {
        return Err(PyTypeError::new_err(format!(
            "`{name}` must be C-contiguous"
        )));
    }
    a.as_slice()
        .map_err(|_| PyTypeError::new_err(format!("`{name}` must be C-contiguous")))
}

/// A new uninitialised float64 array of `shape` and a mutable slice of its data.
/// Every kernel writes every element before the array is handed to Python.
pub(crate) fn new_array<'py>(py: Python<'py>, shape: &[usize]) -> Bound<'py, PyArrayDyn<f64>> {
    // SAFETY: the array is freshly allocated, C-contiguous, and fully written by the
    // kernel before any Python code can observe it.
    unsafe { PyArrayDyn::<f64>::new(py, shape, false) }
}

pub(crate) fn with_trailing(lead: &[usize], trailing: &[usize]) -> Vec<usize> {
    let mut s = lead.to_vec();
    s.extend_from_slice(trailing);
    s
}

/// Applies an element-wise kernel: input `(..., *tin)` to output `(..., *tout)`.
pub(crate) fn unary<'py, F>(
    py: Python<'py>,
    x: &PyReadonlyArrayDyn<'py, f64>,
    name: &str,
    tin: &[usize],
    tout: &[usize],
    kernel: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: FnOnce(&[f64], &mut [f64]) -> kinemath::Result<()> + Send,
{
    let lead = leading(x, name, tin)?;
    let input = slice(x, name)?;
    let out = new_array(py, &with_trailing(&lead, tout));
    {
        let mut guard = out.readwrite();
        let o = guard.as_slice_mut().expect("fresh array is contiguous");
        let n = lead.iter().product();
        run(py, n, || kernel(input, o)).map_err(to_py_err)?;
    }
    Ok(out)
}

/// numpy's broadcasting rule for two shapes, or None when they are incompatible.
fn broadcast_shape(a: &[usize], b: &[usize]) -> Option<Vec<usize>> {
    let n = a.len().max(b.len());
    let mut out = vec![0; n];
    for i in 0..n {
        let da = if i + a.len() >= n {
            a[i + a.len() - n]
        } else {
            1
        };
        let db = if i + b.len() >= n {
            b[i + b.len() - n]
        } else {
            1
        };
        out[i] = match (da, db) {
            (x, y) if x == y => x,
            (1, y) => y,
            (x, 1) => x,
            _ => return None,
        };
    }
    Some(out)
}

/// Applies a broadcasting binary kernel. Each operand is `(..., *ta)` / `(..., *tb)`;
/// one of them may hold a single element, otherwise their leading shapes must match.
#[allow(clippy::too_many_arguments)]
pub(crate) fn binary<'py, F>(
    py: Python<'py>,
    a: &PyReadonlyArrayDyn<'py, f64>,
    b: &PyReadonlyArrayDyn<'py, f64>,
    names: (&str, &str),
    ta: &[usize],
    tb: &[usize],
    tout: &[usize],
    kernel: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: FnOnce(&[f64], &[f64], &mut [f64]) -> kinemath::Result<()> + Send,
{
    let la = leading(a, names.0, ta)?;
    let lb = leading(b, names.1, tb)?;
    let (na, nb): (usize, usize) = (la.iter().product(), lb.iter().product());
    let lead = match broadcast_shape(&la, &lb) {
        Some(s) if la == lb || na == 1 || nb == 1 => s,
        _ => {
            return Err(ShapeMismatch::new_err(format!(
                "Cannot broadcast `{}` of leading shape {} against `{}` of leading shape {}.",
                names.0,
                py_shape(&la),
                names.1,
                py_shape(&lb)
            )))
        }
    };
    let (sa, sb) = (slice(a, names.0)?, slice(b, names.1)?);
    let out = new_array(py, &with_trailing(&lead, tout));
    {
        let mut guard = out.readwrite();
        let o = guard.as_slice_mut().expect("fresh array is contiguous");
        run(py, lead.iter().product(), || kernel(sa, sb, o)).map_err(to_py_err)?;
    }
    Ok(out)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add("PAR_THRESHOLD", kinemath::batch::PAR_THRESHOLD)?;
    rotations::register(m)?;
    algebra::register(m)?;
    motion::register(m)?;
    skeleton::register(m)?;
    ik::register(m)?;
    bvh::register(m)?;
    Ok(())
}
