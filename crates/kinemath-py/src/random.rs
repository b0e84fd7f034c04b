//! Standard normal draws from a `numpy.random.Generator`, the same numbers in the same
//! order as `rng.standard_normal(n)`.
//!
//! For one small draw (the four numbers of one random rotation) numpy's method costs
//! far more than the draw: argument parsing, a new array, the lock. When numpy's
//! static distributions library was linked at build time (`cfg(npyrandom)`, see
//! `build.rs`), [`standard_normal`] calls numpy's own `random_standard_normal_fill` on
//! the generator's bit generator, under the bit generator's lock as numpy does. So
//! the numbers are numpy's by construction, not a reimplementation of its ziggurat.
//!
//! That path is used only after a check, once per process, that it gives exactly
//! the numbers of `standard_normal(n)` (a library from another numpy than the one
//! imported could differ), and only for a `Generator` itself, not a subclass, whose
//! method could be overridden. Otherwise it calls the method.

use pyo3::prelude::*;

/// `N` standard normal numbers from the generator `rng`: exactly those of
/// `rng.standard_normal(N)`, advancing `rng` the same way.
pub(crate) fn standard_normal<const N: usize>(rng: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
    #[cfg(npyrandom)]
    if direct::usable(rng)? {
        return direct::fill(rng);
    }
    let py = rng.py();
    let draw = rng.call_method1(pyo3::intern!(py, "standard_normal"), (N,))?;
    crate::small::<N>(&draw, &[N]).ok_or_else(|| {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "rng.standard_normal({N}) did not return {N} float64 numbers"
        ))
    })
}

#[cfg(npyrandom)]
mod direct {
    use numpy::PyReadonlyArray1;
    use pyo3::intern;
    use pyo3::prelude::*;
    use pyo3::sync::PyOnceLock;
    use pyo3::types::{PyCapsule, PyCapsuleMethods, PyType};

    /// numpy's `bitgen_t`, only ever handled by pointer.
    #[repr(C)]
    struct BitGen {
        _opaque: [u8; 0],
    }

    unsafe extern "C" {
        /// numpy's `random_standard_normal_fill(bitgen_t *, npy_intp, double *)`: `cnt`
        /// draws into `out`, what `Generator.standard_normal(cnt)` runs under its lock.
        fn random_standard_normal_fill(bitgen: *mut BitGen, cnt: isize, out: *mut f64);
    }

    /// Draws checked against `standard_normal`, in blocks of 4: enough for numpy's
    /// ziggurat to take its slower branches (the wedges and the tail, which under 1% of
    /// draws reach) dozens of times.
    const CHECK_DRAWS: usize = 4096;

    /// Whether `rng` takes the direct path: it is a `Generator` and the linked library
    /// matched numpy's method.
    pub(super) fn usable(rng: &Bound<'_, PyAny>) -> PyResult<bool> {
        let py = rng.py();
        static GENERATOR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
        if !rng.get_type().is(GENERATOR.import(py, "numpy.random", "Generator")?) {
            return Ok(false);
        }
        static MATCHES: PyOnceLock<bool> = PyOnceLock::new();
        Ok(*MATCHES.get_or_init(py, || matches_numpy(py).unwrap_or(false)))
    }

    /// Two generators seeded alike, one drawn from by `standard_normal(CHECK_DRAWS)`,
    /// the other by [`fill`] four at a time: bit for bit the same numbers?
    fn matches_numpy(py: Python<'_>) -> PyResult<bool> {
        let random = py.import("numpy.random")?;
        let seeded = || random.call_method1("default_rng", (20261225,));
        let (by_numpy, by_fill) = (seeded()?, seeded()?);
        let expected: PyReadonlyArray1<'_, f64> =
            by_numpy.call_method1("standard_normal", (CHECK_DRAWS,))?.extract()?;
        let expected = expected.as_slice()?;
        for want in expected.chunks_exact(4) {
            if fill::<4>(&by_fill)? != want {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// `N` draws from the `Generator` `rng` through its bit generator's capsule.
    pub(super) fn fill<const N: usize>(rng: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
        let py = rng.py();
        let bit_generator = rng.getattr(intern!(py, "_bit_generator"))?;
        let capsule = bit_generator.getattr(intern!(py, "capsule"))?;
        let capsule = capsule.cast::<PyCapsule>()?;
        let bitgen = capsule.pointer_checked(Some(c"BitGenerator"))?;
        let lock = bit_generator.getattr(intern!(py, "lock"))?;
        let mut out = [0.0; N];
        lock.call_method0(intern!(py, "acquire"))?;
        // SAFETY: `bitgen` is the `bitgen_t` of the capsule named "BitGenerator", which
        // numpy's bit generators keep valid while they live, and `bit_generator` is held
        // here. Its lock, held from here to the release below, keeps other threads
        // (numpy's own methods draw without the GIL) off its state, as numpy does.
        // `out` has room for `N` doubles.
        unsafe {
            random_standard_normal_fill(bitgen.as_ptr().cast(), N as isize, out.as_mut_ptr())
        };
        lock.call_method0(intern!(py, "release"))?;
        Ok(out)
    }
}
