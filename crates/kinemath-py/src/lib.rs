//! `kinemath._core`: thin PyO3 bindings over the `kinemath` core.
//!
//! Each function converts (contiguous float64 numpy arrays in, new arrays out),
//! validates shapes, calls one core kernel with the GIL released for large inputs,
//! and maps the core's [`kinemath::Error`] to a Python exception in [`to_py_err`].
//! Argument semantics (defaults, dtype promotion, scipy compatibility) live in the
//! Python package.

use numpy::{
    PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyTuple};

/// Defines a `#[pyfunction]` that runs one batch kernel over array operands, each
/// `(..., *trailing)`, into a new `(..., *tout)` array: one operand through [`unary`],
/// several through [`broadcast_call`] (the kernel takes the operands' slices, then
/// the output): `kernel_fn!(quaternion_mul(p: [4], q: [4]) -> [4], kinemath::quaternion::mul_batch)`.
/// Scalar arguments follow a `;` (`(quat: [4]; n: f64)`) and may be used in the
/// kernel expression; attributes (docs, `#[pyo3(signature = ...)]`) go first. The
/// operands' Python names are the argument names.
macro_rules! kernel_fn {
    ($(#[$attr:meta])* $name:ident($a:ident: $ta:expr $(; $($p:ident: $pt:ty),+)?) -> $tout:expr, $kernel:expr) => {
        #[pyfunction]
        $(#[$attr])*
        fn $name<'py>(
            py: Python<'py>,
            $a: numpy::PyReadonlyArrayDyn<'py, f64>,
            $($($p: $pt),+)?
        ) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
            $crate::unary(py, &$a, stringify!($a), &$ta, &$tout, $kernel)
        }
    };
    ($(#[$attr:meta])* $name:ident($a:ident: $ta:expr, $($b:ident: $tb:expr),+ $(; $($p:ident: $pt:ty),+)?) -> $tout:expr, $kernel:expr) => {
        #[pyfunction]
        $(#[$attr])*
        fn $name<'py>(
            py: Python<'py>,
            $a: numpy::PyReadonlyArrayDyn<'py, f64>,
            $($b: numpy::PyReadonlyArrayDyn<'py, f64>,)+
            $($($p: $pt),+)?
        ) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
            $crate::broadcast_call(
                py,
                [&$a, $(&$b),+],
                [stringify!($a), $(stringify!($b)),+],
                [&$ta[..], $(&$tb[..]),+],
                &$tout,
                |[$a, $($b),+], o| ($kernel)($a, $($b,)+ o),
            )
        }
    };
}

/// [`kernel_fn!`] with a fast path for one element: when every operand is exactly
/// its trailing shape (one rotation, one vector...), given as a float64 array or as
/// a list of numbers, it is read with [`small`], the same batch kernel runs on that
/// one element and the result is a new array made by [`filled_array`], skipping
/// rust-numpy's general path (borrow registry, shape vectors) and the TypeError a
/// list would raise. Anything else goes the way of [`kernel_fn!`]. The operands'
/// Python names are the argument names.
macro_rules! small_kernel_fn {
    ($(#[$attr:meta])* $name:ident($($a:ident: $ta:expr),+ $(; $($p:ident: $pt:ty),+)?) -> $tout:expr, $kernel:expr) => {
        #[pyfunction]
        $(#[$attr])*
        fn $name<'py>(
            py: Python<'py>,
            $($a: &Bound<'py, PyAny>,)+
            $($($p: $pt),+)?
        ) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
            const OUT: usize = $crate::numel(&$tout);
            if let ($(Some($a),)+) = ($($crate::small::<{ $crate::numel(&$ta) }>($a, &$ta),)+) {
                let mut o = [0.0; OUT];
                ($kernel)($(&$a[..],)+ &mut o[..]).map_err($crate::to_py_err)?;
                return Ok($crate::filled_array(py, &$tout, &o));
            }
            small_kernel_fn!(@general py, $kernel, $($a: $ta),+ ; $tout)
        }
    };
    (@general $py:ident, $kernel:expr, $a:ident: $ta:expr ; $tout:expr) => {{
        let $a: numpy::PyReadonlyArrayDyn<'py, f64> = $a.extract()?;
        $crate::unary($py, &$a, stringify!($a), &$ta, &$tout, $kernel)
    }};
    (@general $py:ident, $kernel:expr, $a:ident: $ta:expr, $($b:ident: $tb:expr),+ ; $tout:expr) => {{
        let $a: numpy::PyReadonlyArrayDyn<'py, f64> = $a.extract()?;
        $(let $b: numpy::PyReadonlyArrayDyn<'py, f64> = $b.extract()?;)+
        $crate::broadcast_call(
            $py,
            [&$a, $(&$b),+],
            [stringify!($a), $(stringify!($b)),+],
            [&$ta[..], $(&$tb[..]),+],
            &$tout,
            |[$a, $($b),+], o| ($kernel)($a, $($b,)+ o),
        )
    }};
}

/// `m.add_function` of each named `#[pyfunction]`.
macro_rules! register {
    ($m:ident: $($f:ident),* $(,)?) => {{
        $($m.add_function(wrap_pyfunction!($f, $m)?)?;)*
        Ok(())
    }};
}

mod bvh;
mod errors;
mod ik;
mod interpolation;
mod motion;
mod quaternion;
mod random;
mod rigid;
mod rotation;
mod rotvec;
mod skeleton;
mod vector;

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
        _ => format!("({})", s.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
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

/// The core's [`kinemath::Error::Shape`] as a Python exception: "Expected `what` to
/// have shape {expected}, got {shape}." with `shape` as Python prints it.
pub(crate) fn shape_error(what: &'static str, expected: String, shape: &[usize]) -> PyErr {
    to_py_err(kinemath::Error::Shape { what, expected, got: py_shape(shape) })
}

/// The length `N` of an array of shape `(N, *trailing)`, `N` spelt `letter` in the
/// message of any other shape ([`leading`], then [`shape_error`]).
pub(crate) fn count(
    a: &PyReadonlyArrayDyn<'_, f64>,
    what: &'static str,
    letter: &str,
    trailing: &[usize],
) -> PyResult<usize> {
    match leading(a, what, trailing)?.as_slice() {
        [n] => Ok(*n),
        _ => {
            let dims: Vec<String> = trailing.iter().map(|d| d.to_string()).collect();
            Err(shape_error(what, format!("({letter}, {})", dims.join(", ")), a.shape()))
        }
    }
}

/// A contiguous view of the array's data. A non-contiguous array raises TypeError,
/// like an array of another dtype: the Python layer converts and calls again.
pub(crate) fn slice<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>, name: &str) -> PyResult<&'a [f64]> {
    // `as_slice` also accepts Fortran order, whose memory the kernels would misread.
    if !a.is_c_contiguous() {
        return Err(PyTypeError::new_err(format!("`{name}` must be C-contiguous")));
    }
    a.as_slice().map_err(|_| PyTypeError::new_err(format!("`{name}` must be C-contiguous")))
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

/// The number of elements of an array of `shape` (`1` for `[]`).
pub(crate) const fn numel(shape: &[usize]) -> usize {
    let mut n = 1;
    let mut i = 0;
    while i < shape.len() {
        n *= shape[i];
        i += 1;
    }
    n
}

/// A Python number as numpy converts it in a list: a float (or subclass, such as
/// `numpy.float64`), or an exact `int` or `bool` within `i64`. None for anything else
/// (numpy scalars of other types, big ints, strings...), which the general path
/// converts or rejects.
pub(crate) fn number(x: &Bound<'_, PyAny>) -> Option<f64> {
    if let Ok(f) = x.cast::<PyFloat>() {
        return Some(f.value());
    }
    if x.is_exact_instance_of::<PyInt>() || x.is_exact_instance_of::<PyBool>() {
        return x.extract::<i64>().ok().map(|i| i as f64);
    }
    None
}

/// The data of `x`, in place, when it is a C-contiguous numpy array of `T` whose shape
/// passes `shape`; None for anything else.
///
/// # Safety
/// The caller reads the slice with the GIL held and runs no Python code while it
/// does, so that nothing can write the array meanwhile. This stands in for the borrow
/// registry of `readonly`, whose cost matters for one element or one pose.
pub(crate) unsafe fn array_data<'a, T: numpy::Element>(
    x: &'a Bound<'_, PyAny>,
    shape: impl FnOnce(&[usize]) -> bool,
) -> Option<&'a [T]> {
    let a = x.cast::<PyArrayDyn<T>>().ok()?;
    if !shape(a.shape()) || !a.is_c_contiguous() {
        return None;
    }
    // SAFETY: the caller's.
    unsafe { a.as_slice() }.ok()
}

/// Fills `out` from `x` when it is exactly one small element of `shape` (at most 2
/// dimensions): a C-contiguous float64 array of that shape, or a (nested) list or
/// tuple of numbers ([`number`]) of that shape, read as `numpy.asarray` would. Returns
/// false, with `out` unspecified, for anything else.
pub(crate) fn read_small(x: &Bound<'_, PyAny>, shape: &[usize], out: &mut [f64]) -> bool {
    if <PyArrayDyn<f64> as pyo3::type_object::PyTypeInfo>::is_type_of(x) {
        // SAFETY: the data are copied out at once, with the GIL held.
        return match unsafe { array_data::<f64>(x, |s| s == shape) } {
            Some(s) if s.len() == out.len() => {
                out.copy_from_slice(s);
                true
            }
            _ => false,
        };
    }
    let Some((&n, rest)) = shape.split_first() else {
        return false;
    };
    let seq = if let Ok(l) = x.cast_exact::<PyList>() {
        l.as_sequence().clone()
    } else if let Ok(t) = x.cast_exact::<PyTuple>() {
        t.as_sequence().clone()
    } else {
        return false;
    };
    if seq.len().ok() != Some(n) {
        return false;
    }
    let step = numel(rest);
    for (i, chunk) in out.chunks_exact_mut(step).enumerate() {
        let Ok(item) = seq.get_item(i) else { return false };
        if rest.is_empty() {
            match number(&item) {
                Some(v) => chunk[0] = v,
                None => return false,
            }
        } else if !read_small(&item, rest, chunk) {
            return false;
        }
    }
    true
}

/// One element of exactly `shape` (`N` numbers) read from `x` by [`read_small`], or
/// None when `x` is anything else (a batch, another dtype, a strided view...).
pub(crate) fn small<const N: usize>(x: &Bound<'_, PyAny>, shape: &[usize]) -> Option<[f64; N]> {
    let mut out = [0.0; N];
    read_small(x, shape, &mut out).then_some(out)
}

/// A new float64 array of `shape` holding a copy of `data`, filled without the
/// borrow registry of `readwrite` (whose cost matters for one-element calls).
pub(crate) fn filled_array<'py>(
    py: Python<'py>,
    shape: &[usize],
    data: &[f64],
) -> Bound<'py, PyArrayDyn<f64>> {
    let a = new_array(py, shape);
    // SAFETY: `a` is new, C-contiguous and not yet seen by Python code: no other
    // reference to its data exists.
    unsafe { a.as_slice_mut() }.expect("a new array is contiguous").copy_from_slice(data);
    a
}

/// `x` as a `numpy.float64` scalar (what numpy returns for one element of a float64
/// array), made directly rather than through a 0-d array.
pub(crate) fn f64_scalar(py: Python<'_>, x: f64) -> PyResult<Bound<'_, PyAny>> {
    let descr = numpy::dtype::<f64>(py);
    let mut x = x;
    // SAFETY: `PyArray_Scalar` copies the 8 bytes of `x`, described by the float64
    // descriptor (a live reference for the duration of the call); no base object is
    // needed for a builtin numeric type. It returns a new reference or NULL with an
    // exception set (out of memory), which becomes the error.
    unsafe {
        let p = numpy::PY_ARRAY_API.PyArray_Scalar(
            py,
            (&raw mut x).cast(),
            descr.as_dtype_ptr(),
            std::ptr::null_mut(),
        );
        Bound::from_owned_ptr_or_err(py, p)
    }
}

/// numpy's broadcasting rule for any number of shapes (aligned at the right, each
/// dimension equal or 1), or None when they are incompatible.
fn broadcast_shapes(shapes: &[&[usize]]) -> Option<Vec<usize>> {
    let n = shapes.iter().map(|s| s.len()).max().unwrap_or(0);
    let mut out = vec![1; n];
    for s in shapes {
        for (k, &d) in s.iter().enumerate() {
            let o = &mut out[n - s.len() + k];
            if *o == 1 {
                *o = d;
            } else if d != 1 && d != *o {
                return None;
            }
        }
    }
    Some(out)
}

/// Applies a broadcasting kernel of `K` operands `(..., *trailing[k])` to give
/// `(..., *tout)`: the one broadcasting rule of the bindings, the pairs the kernels
/// take without copying. Every operand has the common leading shape or holds a
/// single element; the result has numpy's broadcast shape of the leading shapes.
/// Other shapes raise `ShapeMismatch`, naming every operand (the Python layer
/// catches it where scipy broadcasts further, or words the error its own way).
pub(crate) fn broadcast_call<'py, const K: usize, F>(
    py: Python<'py>,
    arrays: [&PyReadonlyArrayDyn<'py, f64>; K],
    names: [&str; K],
    trailing: [&[usize]; K],
    tout: &[usize],
    kernel: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: FnOnce([&[f64]; K], &mut [f64]) -> kinemath::Result<()> + Send,
{
    let mut leads: Vec<Vec<usize>> = Vec::with_capacity(K);
    for k in 0..K {
        leads.push(leading(arrays[k], names[k], trailing[k])?);
    }
    let shapes: Vec<&[usize]> = leads.iter().map(|l| l.as_slice()).collect();
    let many: Vec<&[usize]> =
        shapes.iter().copied().filter(|s| s.iter().product::<usize>() != 1).collect();
    let pairable = many.windows(2).all(|w| w[0] == w[1]);
    let Some(lead) = broadcast_shapes(&shapes).filter(|_| pairable) else {
        let parts: Vec<String> = (0..K)
            .map(|k| format!("`{}` of leading shape {}", names[k], py_shape(&leads[k])))
            .collect();
        return Err(ShapeMismatch::new_err(match parts.as_slice() {
            [a, b] => format!("Cannot broadcast {a} against {b}."),
            [init @ .., last] => {
                format!("Cannot broadcast {} and {last} together.", init.join(", "))
            }
            [] => "Cannot broadcast.".to_string(),
        }));
    };
    let mut inputs: [&[f64]; K] = [&[]; K];
    for k in 0..K {
        inputs[k] = slice(arrays[k], names[k])?;
    }
    let out = new_array(py, &with_trailing(&lead, tout));
    {
        let mut guard = out.readwrite();
        let o = guard.as_slice_mut().expect("fresh array is contiguous");
        run(py, lead.iter().product(), || kernel(inputs, o)).map_err(to_py_err)?;
    }
    Ok(out)
}

/// Runs a mean kernel (`rotation::mean_batch`, `rigid::mean_batch`) over `data` of
/// shape `(G, K, width)`, with `weights (G, K)` or None: `G` means of `K` elements
/// each, returned as `(G, width)`.
pub(crate) fn group_means<'py, F>(
    py: Python<'py>,
    data: &PyReadonlyArrayDyn<'py, f64>,
    what: &'static str,
    width: usize,
    weights: Option<&PyReadonlyArrayDyn<'py, f64>>,
    kernel: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: FnOnce(&[f64], Option<&[f64]>, usize, &mut [f64]) -> kinemath::Result<()> + Send,
{
    let (g, k) = match leading(data, what, &[width])?.as_slice() {
        &[g, k] => (g, k),
        _ => return Err(shape_error(what, format!("(G, K, {width})"), data.shape())),
    };
    let x = slice(data, what)?;
    let w = match weights {
        Some(w) if w.shape() != [g, k] => {
            return Err(shape_error("weights", format!("({g}, {k})"), w.shape()));
        }
        Some(w) => Some(slice(w, "weights")?),
        None => None,
    };
    let out = new_array(py, &[g, width]);
    {
        let mut guard = out.readwrite();
        let o = guard.as_slice_mut().expect("fresh array is contiguous");
        run(py, g * k, || kernel(x, w, k, o)).map_err(to_py_err)?;
    }
    Ok(out)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add("PAR_THRESHOLD", kinemath::batch::PAR_THRESHOLD)?;
    rotation::register(m)?;
    quaternion::register(m)?;
    vector::register(m)?;
    rotvec::register(m)?;
    interpolation::register(m)?;
    rigid::register(m)?;
    motion::register(m)?;
    skeleton::register(m)?;
    ik::register(m)?;
    bvh::register(m)?;
    Ok(())
}
