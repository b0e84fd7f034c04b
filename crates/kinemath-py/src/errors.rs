//! The one place where core errors become Python exceptions.
//!
//! `kinemath::Error` and `PyErr` are both foreign to this crate, so the mapping is a
//! function (`to_py_err`, used as `.map_err(to_py_err)`) rather than a `From` impl.
//! It picks the exception class by the error's variant; the message is the error's
//! `Display`, written once in the core.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pyo3::create_exception!(
    kinemath._core,
    BvhError,
    PyValueError,
    "A malformed BVH file (carries line and column)."
);
pyo3::create_exception!(
    kinemath._core,
    ShapeMismatch,
    PyValueError,
    "Leading shapes the kernels cannot pair directly (neither equal nor one a single element)."
);

/// The Python exception for a core error: `BvhError` (with `line` and `column`
/// attributes) for malformed files, `ShapeMismatch` for operands that cannot be
/// paired, `ValueError` for everything else.
pub(crate) fn to_py_err(e: kinemath::Error) -> PyErr {
    use kinemath::Error as E;
    match e {
        E::Bvh { line, column, .. } => {
            let err = BvhError::new_err(e.to_string());
            Python::attach(|py| {
                let v = err.value(py);
                // Attributes for programmatic use; setting them on a fresh exception cannot fail.
                let _ = v.setattr("line", line);
                let _ = v.setattr("column", column);
            });
            err
        }
        E::Broadcast { .. } => ShapeMismatch::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// Registers the exception classes on the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BvhError", m.py().get_type::<BvhError>())?;
    m.add("ShapeMismatch", m.py().get_type::<ShapeMismatch>())?;
    Ok(())
}
