//! Bindings of the rotation kernels used by `kinemath.Rotation`: `rotation_op` runs
//! `kinemath::rotation::op_batch` (or `rotation::op`), and [`RotationBase`], the
//! compiled base class of `Rotation`, holds its state and its conversions.

use crate::{
    broadcast_call, f64_scalar, filled_array, group_means, leading, new_array, number, read_small,
    run, slice, small, to_py_err, unary, with_trailing, Flag,
};
use kinemath::euler::{self, EulerSeq};
use kinemath::rotation;
use kinemath::{rotvec, Quat, Vec3};
use numpy::ndarray::IxDyn;
use numpy::{
    IntoPyArray, PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyAttributeError, PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple, PyType};

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;
type Out<'py> = PyResult<Bound<'py, PyArrayDyn<f64>>>;

small_kernel_fn!(
    rotation_from_quat(quat: [4]; scalar_first: Flag) -> [4],
    move |i, o| rotation::from_quat_batch(i, o, scalar_first.0)
);

small_kernel_fn!(
    rotation_from_matrix(matrix: [3, 3]; assume_valid: Flag) -> [4],
    move |i, o| rotation::from_matrix_batch(i, o, assume_valid.0)
);

#[pyfunction]
fn rotation_from_rotvec<'py>(py: Python<'py>, rotvec: &Bound<'py, PyAny>, scale: f64) -> Out<'py> {
    let kernel = move |i: &[f64], o: &mut [f64]| rotation::from_rotvec_batch(i, o, scale);
    if let Some(r) = small::<3>(rotvec, &[3]) {
        let mut o = [0.0; 4];
        kernel(&r, &mut o).map_err(to_py_err)?;
        return Ok(filled_array(py, &[4], &o));
    }
    unary(py, &rotvec.extract()?, "rot_vec", &[3], &[4], kernel)
}

small_kernel_fn!(rotation_from_mrp(mrp: [3]) -> [4], rotation::from_mrp_batch);

/// A 0-d angle array stands for one angle when the sequence has one axis.
fn angles_view<'py>(py: Python<'py>, angles: Arr<'py>, k: usize) -> PyResult<Arr<'py>> {
    if k == 1 && angles.ndim() == 0 {
        let a = angles
            .as_array()
            .into_shape_with_order(IxDyn(&[1]))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        return Ok(a.to_owned().into_pyarray(py).readonly());
    }
    Ok(angles)
}

/// Runs an angles-to-quaternion kernel over `(..., k)` angles; a 0-d array counts as
/// one angle when `k == 1` and gives a single quaternion `(4,)`.
fn angles_to_quat<'py, F>(py: Python<'py>, angles: Arr<'py>, k: usize, kernel: F) -> Out<'py>
where
    F: FnOnce(&[f64], &mut [f64]) -> kinemath::Result<()> + Send,
{
    let single = angles.ndim() == 0;
    let angles = angles_view(py, angles, k)?;
    let last = angles.shape().last().copied().unwrap_or(1); // a 0-d array is one angle
    if angles.ndim() == 0 || last != k {
        return Err(PyValueError::new_err(format!(
            "Expected last dimension of `angles` to match number of sequence axes specified, got {last}."
        )));
    }
    let out = unary(py, &angles, "angles", &[k], &[4], kernel)?;
    if single {
        return out.reshape(vec![4]);
    }
    Ok(out)
}

#[pyfunction]
fn rotation_from_euler<'py>(
    py: Python<'py>,
    seq: &str,
    angles: &Bound<'py, PyAny>,
    scale: f64,
) -> Out<'py> {
    let s = EulerSeq::parse(seq).map_err(to_py_err)?;
    let k = s.len;
    // one rotation: `k` angles, or one number for a single axis
    let mut a = [0.0; 3];
    let one = match number(angles) {
        Some(x) if k == 1 => {
            a[0] = x;
            true
        }
        Some(_) => false,
        None => read_small(angles, &[k], &mut a[..k]),
    };
    if one {
        let mut o = [0.0; 4];
        rotation::from_euler_batch(&s, &a[..k], &mut o, scale).map_err(to_py_err)?;
        return Ok(filled_array(py, &[4], &o));
    }
    angles_to_quat(py, angles.extract()?, k, |i, o| rotation::from_euler_batch(&s, i, o, scale))
}

/// `(angles (..., 3), number of rotations at a gimbal lock)`.
type Angles<'py> = PyResult<(Bound<'py, PyArrayDyn<f64>>, usize)>;

/// Runs a quaternion-to-angles kernel that counts the gimbal locks over `quat (..., 4)`.
fn quat_to_angles<'py, F>(py: Python<'py>, quat: Arr<'py>, kernel: F) -> Angles<'py>
where
    F: FnOnce(&[f64], &mut [f64]) -> kinemath::Result<usize> + Send,
{
    let mut locked = 0;
    let out = unary(py, &quat, "quat", &[4], &[3], |i, o| {
        locked = kernel(i, o)?;
        Ok(())
    })?;
    Ok((out, locked))
}

/// The rows of an `(..., N)` array as fixed-size arrays (for small inputs such as
/// axes, symmetry groups and vector sets).
fn rows<const N: usize>(a: &Arr<'_>, name: &str) -> PyResult<Vec<[f64; N]>> {
    leading(a, name, &[N])?;
    Ok(slice(a, name)?.chunks_exact(N).map(|c| std::array::from_fn(|i| c[i])).collect())
}

/// Checks Davenport axes `(..., k, 3)`, every set of `k` as the kernels do
/// ([`euler::check_davenport_count`], [`euler::check_davenport_axes`]), so that
/// `Rotation.from_davenport` reports them before the angles, in scipy's order.
#[pyfunction]
fn rotation_check_davenport_axes(axes: Arr<'_>) -> PyResult<()> {
    let lead = leading(&axes, "axes", &[3])?;
    let k = lead.last().copied().unwrap_or(1);
    euler::check_davenport_count(k).map_err(to_py_err)?;
    let ax: Vec<Vec3> = rows(&axes, "axes")?;
    for set in ax.chunks_exact(k) {
        euler::check_davenport_axes(set).map_err(to_py_err)?;
    }
    Ok(())
}

/// Davenport angles `(..., k)` about one set of `axes (k, 3)` to quaternions `(..., 4)`.
#[pyfunction]
fn rotation_from_davenport<'py>(
    py: Python<'py>,
    axes: Arr<'py>,
    extrinsic: Flag,
    angles: Arr<'py>,
    scale: f64,
) -> Out<'py> {
    let ax: Vec<Vec3> = rows(&axes, "axes")?;
    angles_to_quat(py, angles, ax.len(), |i, o| {
        rotation::from_davenport_batch(&ax, extrinsic.0, i, o, scale)
    })
}

/// Quaternions `(..., 4)` to Davenport angles about one set of `axes (3, 3)`.
#[pyfunction]
fn rotation_to_davenport<'py>(
    py: Python<'py>,
    axes: Arr<'py>,
    extrinsic: Flag,
    quat: Arr<'py>,
    scale: f64,
) -> Angles<'py> {
    let ax: Vec<Vec3> = rows(&axes, "axes")?;
    quat_to_angles(py, quat, |i, o| rotation::to_davenport_batch(&ax, extrinsic.0, i, o, scale))
}

small_kernel_fn!(rotation_compose(p: [4], q: [4]) -> [4], rotation::compose_batch);

small_kernel_fn!(rotation_inv(quat: [4]) -> [4], rotation::inv_batch);

small_kernel_fn!(
    rotation_apply(quat: [4], vectors: [3]; inverse: Flag) -> [3],
    move |a, b, o| rotation::apply_batch(a, b, o, inverse.0)
);

/// The one number a kernel writes for single operands, as a `numpy.float64`.
fn one_number<'py>(
    py: Python<'py>,
    kernel: impl FnOnce(&mut [f64]) -> kinemath::Result<()>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut o = [0.0];
    kernel(&mut o).map_err(to_py_err)?;
    f64_scalar(py, o[0])
}

/// The angles between rotations `p`, `q` `(..., 4)` (broadcast as [`broadcast_call`]
/// pairs them), and for two single quaternions `(4,)` a `numpy.float64`.
#[pyfunction]
fn rotation_angle_between<'py>(
    py: Python<'py>,
    p: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    if let (Some(a), Some(b)) = (small::<4>(p, &[4]), small::<4>(q, &[4])) {
        return one_number(py, |o| rotation::angle_between_batch(&a, &b, o));
    }
    let (p, q): (Arr, Arr) = (p.extract()?, q.extract()?);
    let out = broadcast_call(py, [&p, &q], ["p", "q"], [&[4], &[4]], &[], |[p, q], o| {
        rotation::angle_between_batch(p, q, o)
    })?;
    Ok(out.into_any())
}

/// Means of `quat` shaped `(G, K, 4)` over K; `weights` is `(G, K)` or None.
#[pyfunction]
#[pyo3(signature = (quat, weights=None))]
fn rotation_mean<'py>(py: Python<'py>, quat: Arr<'py>, weights: Option<Arr<'py>>) -> Out<'py> {
    group_means(py, &quat, "quat", 4, weights.as_ref(), rotation::mean_batch)
}

#[pyfunction]
#[allow(clippy::type_complexity)]
fn rotation_reduce<'py>(
    py: Python<'py>,
    quat: Arr<'py>,
    left: Arr<'py>,
    right: Arr<'py>,
) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>)> {
    let lead = leading(&quat, "quat", &[4])?;
    let n: usize = lead.iter().product();
    let (l, r): (Vec<Quat>, Vec<Quat>) = (rows(&left, "left")?, rows(&right, "right")?);
    let q = slice(&quat, "quat")?;
    let out = new_array(py, &with_trailing(&lead, &[4]));
    let li = PyArray1::<i64>::zeros(py, n, false);
    let ri = PyArray1::<i64>::zeros(py, n, false);
    {
        let mut og = out.readwrite();
        let mut lg = li.readwrite();
        let mut rg = ri.readwrite();
        let (o, lo, ro) =
            (og.as_slice_mut().unwrap(), lg.as_slice_mut().unwrap(), rg.as_slice_mut().unwrap());
        run(py, n, || rotation::reduce_batch(q, &l, &r, o, lo, ro)).map_err(to_py_err)?;
    }
    Ok((out, li, ri))
}

/// Wahba's problem for `(N, 3)` vectors; returns `(quat, rssd, sensitivity or None)`.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn rotation_align_vectors<'py>(
    py: Python<'py>,
    a: Arr<'py>,
    b: Arr<'py>,
    weights: Arr<'py>,
    return_sensitivity: Flag,
) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, f64, Option<Bound<'py, PyArrayDyn<f64>>>, bool)> {
    let return_sensitivity = return_sensitivity.0;
    let (va, vb): (Vec<Vec3>, Vec<Vec3>) = (rows(&a, "a")?, rows(&b, "b")?);
    let w = slice(&weights, "weights")?;
    if va.len() != vb.len() || w.len() != va.len() {
        return Err(PyValueError::new_err("`a`, `b` and `weights` must have the same length"));
    }
    let res =
        kinemath::rotation::align_vectors(&va, &vb, w, return_sensitivity).map_err(to_py_err)?;
    let q = new_array(py, &[4]);
    q.readwrite().as_slice_mut().unwrap().copy_from_slice(&res.rotation);
    let sens = res.sensitivity.map(|s| {
        let arr = new_array(py, &[3, 3]);
        arr.readwrite().as_slice_mut().unwrap().copy_from_slice(&s.concat());
        arr
    });
    Ok((q, res.rssd, sens, res.unique))
}

/// The elements of the finite rotation group `symbol` (`"I"`, `"O"`, `"T"`, `"D"` or
/// `"C"`) of `order` (dihedral and cyclic) about coordinate `axis` (0, 1, 2), as
/// `(n, 4)` quaternions.
#[pyfunction]
fn rotation_group<'py>(py: Python<'py>, symbol: &str, order: usize, axis: usize) -> Out<'py> {
    let kind = match symbol {
        "I" => rotation::Group::Icosahedral,
        "O" => rotation::Group::Octahedral,
        "T" => rotation::Group::Tetrahedral,
        "D" => rotation::Group::Dihedral,
        "C" => rotation::Group::Cyclic,
        _ => return Err(PyValueError::new_err(format!("unknown rotation group {symbol:?}"))),
    };
    let g = rotation::group(kind, order, axis).map_err(to_py_err)?;
    let out = new_array(py, &[g.len(), 4]);
    out.readwrite()
        .as_slice_mut()
        .expect("fresh array is contiguous")
        .copy_from_slice(g.as_flattened());
    Ok(out)
}

/// The quaternions of `items`, rotations that are single or 1-D batches, joined along
/// the first axis into a new `(N, 4)` array; `None` (for the general path, with its
/// checks and messages) when an item is anything else or there are none.
#[pyfunction]
fn rotation_concatenate<'py>(
    py: Python<'py>,
    items: Vec<Bound<'py, PyAny>>,
) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
    let mut quats = Vec::with_capacity(items.len());
    for item in &items {
        let Ok(r) = item.cast::<RotationBase>() else {
            return Ok(None);
        };
        match r.borrow().quat_array(py) {
            Some(q) if q.ndim() <= 2 && q.is_c_contiguous() => quats.push(q.clone()),
            _ => return Ok(None),
        }
    }
    if quats.is_empty() {
        return Ok(None);
    }
    let n: usize = quats.iter().map(|q| q.len()).sum();
    let out = new_array(py, &[n / 4, 4]);
    // SAFETY: `out` is new and not yet seen by Python code; the quaternions are read
    // and copied with the GIL held, no Python code running in between (as in
    // `array_data`).
    let mut o = unsafe { out.as_slice_mut() }.expect("a new array is contiguous");
    for q in &quats {
        let (head, rest) = o.split_at_mut(q.len());
        head.copy_from_slice(unsafe { q.as_slice() }.expect("checked contiguous"));
        o = rest;
    }
    Ok(Some(out))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<RotationBase>()?;
    m.add("GIMBAL_MESSAGE", GIMBAL_MESSAGE.to_str().expect("ASCII"))?;
    register!(
        m:
        rotation_from_quat, rotation_from_matrix, rotation_from_rotvec, rotation_from_mrp,
        rotation_from_euler, rotation_check_davenport_axes, rotation_from_davenport,
        rotation_to_davenport, rotation_compose, rotation_inv, rotation_apply,
        rotation_angle_between, rotation_mean, rotation_reduce, rotation_align_vectors,
        rotation_group, rotation_concatenate
    )
}

/// The state of `kinemath.Rotation` and its conversions to the other representations.
///
/// `kinemath.Rotation` (Python) subclasses this class. The quaternion array `_quat`
/// (`(4,)` for one rotation, `(..., 4)` for a batch; C-contiguous float64, unit,
/// owned by the rotation) lives here, so that a conversion is one method call of a
/// compiled class: for a single rotation it reads the four numbers, runs the
/// element function and fills a new array, with no Python frame, argument parsing
/// in Python or general array path in between. A new instance has no `_quat` until
/// `__init__`, `_wrap` or `__setstate__` sets it.
#[pyclass(subclass, weakref, module = "kinemath._core", name = "RotationBase")]
pub(crate) struct RotationBase {
    quat: Option<Py<PyArrayDyn<f64>>>,
}

/// Degrees per radian.
const RAD: f64 = 180.0 / std::f64::consts::PI;

/// scipy's warning at a gimbal lock.
const GIMBAL_MESSAGE: &std::ffi::CStr = c"Gimbal lock detected. Setting third angle to zero since it is not possible to uniquely determine all angles.";

impl RotationBase {
    /// The quaternion array, or None before it is set.
    pub(crate) fn quat_array<'a, 'py>(
        &'a self,
        py: Python<'py>,
    ) -> Option<&'a Bound<'py, PyArrayDyn<f64>>> {
        self.quat.as_ref().map(|q| q.bind(py))
    }

    fn quat<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.quat {
            Some(q) => Ok(q.bind(py).clone().into_any()),
            None => Err(PyAttributeError::new_err("_quat")),
        }
    }

    /// The quaternion of a single rotation, or None for a batch.
    fn single(&self, py: Python<'_>) -> Option<Quat> {
        // The field is a float64 array (typed when set): only its shape is looked at.
        let a = self.quat.as_ref()?.bind(py);
        if a.shape() != [4] || !a.is_c_contiguous() {
            return None;
        }
        // SAFETY: copied out at once, with the GIL held (see `array_data`).
        let q = unsafe { a.as_slice() }.ok()?;
        Some([q[0], q[1], q[2], q[3]])
    }

    /// A conversion to `N` numbers of shape `tout` per rotation: for a single rotation
    /// `one` (the element function) into a new `tout` array, else `batch` over the
    /// quaternions `(..., 4)` into `(..., *tout)`.
    fn convert<'py, const N: usize>(
        &self,
        py: Python<'py>,
        tout: &[usize],
        one: impl FnOnce(&Quat) -> [f64; N],
        batch: impl FnOnce(&[f64], &mut [f64]) -> kinemath::Result<()> + Send,
    ) -> Out<'py> {
        if let Some(q) = self.single(py) {
            return Ok(filled_array(py, tout, &one(&q)));
        }
        unary(py, &self.quat(py)?.extract()?, "quat", &[4], tout, batch)
    }
}

#[pymethods]
impl RotationBase {
    /// An instance without state (the arguments are `__init__`'s).
    #[new]
    #[pyo3(signature = (*_args, **_kwargs))]
    fn new(_args: &Bound<'_, PyTuple>, _kwargs: Option<&Bound<'_, PyDict>>) -> Self {
        RotationBase { quat: None }
    }

    /// A new `cls` holding `quat` as it is: an owned, normalised, C-contiguous
    /// float64 array `(..., 4)` (not copied or checked).
    #[classmethod]
    pub(crate) fn _wrap<'py>(
        cls: &Bound<'py, PyType>,
        quat: Bound<'py, PyArrayDyn<f64>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = cls.py();
        // SAFETY: `cls` is a type object; its `tp_new` slot (this class's `__new__`,
        // inherited, unless a subclass defines its own) is called as `type.__call__`
        // calls it, with a live empty argument tuple and no keywords. It returns a
        // new reference, or NULL with an exception set, which becomes the error.
        let obj = unsafe {
            let slot = pyo3::ffi::PyType_GetSlot(cls.as_type_ptr(), pyo3::ffi::Py_tp_new);
            if slot.is_null() {
                return Err(PyTypeError::new_err("cannot create instances of this type"));
            }
            let tp_new: pyo3::ffi::newfunc = std::mem::transmute(slot);
            let args = PyTuple::empty(py);
            let p = tp_new(cls.as_type_ptr(), args.as_ptr(), std::ptr::null_mut());
            Bound::from_owned_ptr_or_err(py, p)?
        };
        obj.cast::<RotationBase>()?.borrow_mut().quat = Some(quat.unbind());
        Ok(obj)
    }

    /// One random rotation drawn from the numpy Generator `rng`: its
    /// `standard_normal(4)` (the numbers of scipy's `rng.normal(size=4)`), normalised
    /// as `from_quat`. The fast path of `Rotation.random(rng=...)`, in one call.
    #[classmethod]
    fn _random_one<'py>(
        cls: &Bound<'py, PyType>,
        rng: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = cls.py();
        let q = crate::random::standard_normal::<4>(rng)?;
        let mut o = [0.0; 4];
        rotation::from_quat_batch(&q, &mut o, false).map_err(to_py_err)?;
        Self::_wrap(cls, filled_array(py, &[4], &o))
    }

    /// The unit quaternions `[x, y, z, w]`, `(4,)` or `(..., 4)`.
    #[getter(_quat)]
    fn get_quat<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.quat(py)
    }

    #[setter(_quat)]
    fn set_quat(&mut self, quat: Py<PyArrayDyn<f64>>) {
        self.quat = Some(quat);
    }

    /// The unit quaternions, shape ``(..., 4)``.
    ///
    /// ``canonical=True`` picks the one of ``q, -q`` with ``w >= 0`` (the first
    /// nonzero of ``w, x, y, z`` positive); ``scalar_first=True`` orders the
    /// components ``[w, x, y, z]``. A new array.
    ///
    /// Examples
    /// --------
    /// >>> from kinemath import Rotation
    /// >>> Rotation.from_quat([0, 0, 0, -1]).as_quat(canonical=True)
    /// array([-0., -0., -0.,  1.])
    #[pyo3(signature = (canonical=Flag(false), *, scalar_first=Flag(false)))]
    #[pyo3(text_signature = "(self, canonical=False, *, scalar_first=False)")]
    fn as_quat<'py>(&self, py: Python<'py>, canonical: Flag, scalar_first: Flag) -> Out<'py> {
        let (c, s) = (canonical.0, scalar_first.0);
        self.convert(
            py,
            &[4],
            |q| rotation::to_quat(q, c, s),
            move |i, o| rotation::to_quat_batch(i, o, c, s),
        )
    }

    /// The rotation matrices, shape ``(..., 3, 3)`` (acting on column vectors).
    ///
    /// Examples
    /// --------
    /// >>> import numpy as np
    /// >>> from kinemath import Rotation
    /// >>> Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix().round(6)
    /// array([[ 0., -1.,  0.],
    ///        [ 1.,  0.,  0.],
    ///        [ 0.,  0.,  1.]])
    #[pyo3(text_signature = "(self)")]
    fn as_matrix<'py>(&self, py: Python<'py>) -> Out<'py> {
        self.convert(py, &[3, 3], rotation::to_matrix, rotation::to_matrix_batch)
    }

    /// Rotation vectors (angle in ``[0, pi]`` times the unit axis), shape ``(..., 3)``;
    /// in degrees with ``degrees=True``.
    ///
    /// Exact near angle 0 (series) and at angle pi (atan2, no acos).
    ///
    /// Examples
    /// --------
    /// >>> from kinemath import Rotation
    /// >>> Rotation.from_euler("x", 90, degrees=True).as_rotvec(degrees=True).round(6)
    /// array([90.,  0.,  0.])
    #[pyo3(signature = (degrees=Flag(false)))]
    #[pyo3(text_signature = "(self, degrees=False)")]
    fn as_rotvec<'py>(&self, py: Python<'py>, degrees: Flag) -> Out<'py> {
        let scale = if degrees.0 { RAD } else { 1.0 };
        self.convert(
            py,
            &[3],
            |q| rotvec::from_quat(q).map(|x| x * scale),
            move |i, o| rotation::to_rotvec_batch(i, o, scale),
        )
    }

    /// Modified Rodrigues parameters ``n tan(angle / 4)`` with ``|p| <= 1``, shape
    /// ``(..., 3)``.
    ///
    /// Examples
    /// --------
    /// >>> import numpy as np
    /// >>> from kinemath import Rotation
    /// >>> Rotation.from_rotvec([np.pi, 0, 0]).as_mrp().round(6)
    /// array([1., 0., 0.])
    #[pyo3(text_signature = "(self)")]
    fn as_mrp<'py>(&self, py: Python<'py>) -> Out<'py> {
        self.convert(py, &[3], rotvec::quat_to_mrp, rotation::to_mrp_batch)
    }

    /// Euler angles in a 3-axis sequence, shape ``(..., 3)``.
    ///
    /// Uppercase ``seq`` is intrinsic, lowercase extrinsic. The first and third
    /// angles are in ``[-pi, pi]``, the middle one in ``[-pi/2, pi/2]`` (Tait-Bryan)
    /// or ``[0, pi]`` (proper Euler). At a gimbal lock the third angle is set to 0
    /// and a UserWarning is issued (unless ``suppress_warnings``); the angles still
    /// reproduce the rotation (exactly at an exact lock, to 1e-7 rad inside the
    /// lock tolerance).
    ///
    /// Examples
    /// --------
    /// >>> from kinemath import Rotation
    /// >>> r = Rotation.from_euler("XYZ", [10, 20, 30], degrees=True)
    /// >>> r.as_euler("XYZ", degrees=True).round(6)
    /// array([10., 20., 30.])
    #[pyo3(signature = (seq, degrees=Flag(false), *, suppress_warnings=Flag(false)))]
    #[pyo3(text_signature = "(self, seq, degrees=False, *, suppress_warnings=False)")]
    fn as_euler<'py>(
        slf: PyRef<'py, Self>,
        seq: &Bound<'py, PyAny>,
        degrees: Flag,
        suppress_warnings: Flag,
    ) -> Out<'py> {
        let py = slf.py();
        let Ok(seq) = seq.cast::<PyString>() else {
            let name = seq.get_type().name()?;
            return Err(PyTypeError::new_err(format!("Expected `seq` to be a string, got {name}")));
        };
        let s = EulerSeq::parse_three(seq.to_str()?).map_err(to_py_err)?;
        let scale = if degrees.0 { RAD } else { 1.0 };
        let (angles, locked) = match slf.single(py) {
            Some(q) => {
                let (a, locked) = euler::from_quat(&s, &q);
                (filled_array(py, &[3], &[a[0] * scale, a[1] * scale, a[2] * scale]), locked)
            }
            None => {
                let quat: Arr = slf.quat(py)?.extract()?;
                let (a, n) =
                    quat_to_angles(py, quat, |i, o| rotation::to_euler_batch(&s, i, o, scale))?;
                (a, n > 0)
            }
        };
        drop(slf); // a warning filter may run Python code, which may set `_quat`
        if locked && !suppress_warnings.0 {
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), GIMBAL_MESSAGE, 1)?;
        }
        Ok(angles)
    }

    /// Rotation angles in ``[0, pi]`` radians, shape ``(...)``; a ``numpy.float64``
    /// for a single rotation.
    ///
    /// Examples
    /// --------
    /// >>> from kinemath import Rotation
    /// >>> Rotation.from_rotvec([0, 0, 3.0]).magnitude()
    /// np.float64(3.0)
    #[pyo3(text_signature = "(self)")]
    fn magnitude<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(q) = self.single(py) {
            return f64_scalar(py, rotation::magnitude(&q)); // a numpy.float64, as scipy's
        }
        let quat: Arr = self.quat(py)?.extract()?;
        Ok(unary(py, &quat, "quat", &[4], &[], rotation::magnitude_batch)?.into_any())
    }

    /// `self ** n` for a float exponent `n` (checked by the caller) as a new `cls`
    /// (scipy returns a `Rotation` for a subclass too): `q^n` per rotation
    /// ([`rotation::pow`]).
    fn _pow<'py>(&self, cls: &Bound<'py, PyType>, n: f64) -> PyResult<Bound<'py, PyAny>> {
        let quat = self.convert::<4>(
            cls.py(),
            &[4],
            |q| rotation::pow(q, n),
            move |i, o| rotation::pow_batch(i, o, n),
        )?;
        Self::_wrap(cls, quat)
    }
}
