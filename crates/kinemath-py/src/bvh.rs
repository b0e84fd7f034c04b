//! Bindings for reading and writing BVH files.

use crate::skeleton::{frames_joints, joints_by_3, pair, parents_slice, Pair};
use crate::{count, new_array, run, slice, to_py_err, Flag};
use kinemath::bvh::{self, Bvh, Channel, Joint, NameEncoding, ReadOptions, WriteOptions};
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString};

type Arr<'py> = PyReadonlyArrayDyn<'py, f64>;

/// The parsed parts of a BVH file, in the order `bvh_write` takes them.
type Parsed<'py> = (
    Vec<String>,
    Vec<i64>,
    Bound<'py, PyArrayDyn<f64>>,
    Vec<Vec<&'static str>>,
    Vec<bool>,
    f64,
    Bound<'py, PyArrayDyn<f64>>,
    &'static str,
);

/// The Python codec name of a name encoding.
fn codec(e: NameEncoding) -> &'static str {
    match e {
        NameEncoding::Utf8 => "utf-8",
        NameEncoding::Latin1 => "latin-1",
    }
}

/// Parses BVH bytes (a `bytes` object, or the contiguous uint8 array `read_bvh` reads
/// a large file into): `(names, parents, offsets (J, 3), channels, end_site,
/// frame_time, values (F, C), name_encoding)` with `name_encoding` `"utf-8"` or
/// `"latin-1"` (the file's names are not UTF-8). Malformed input raises `BvhError`
/// with `line` and `column`.
#[pyfunction]
#[pyo3(signature = (data, accept_frame_count_mismatch=Flag(false)))]
fn bvh_parse<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    accept_frame_count_mismatch: Flag,
) -> PyResult<Parsed<'py>> {
    let array: PyReadonlyArray1<'py, u8>;
    let data = match data.cast::<PyBytes>() {
        Ok(b) => b.as_bytes(),
        Err(_) => {
            array = data.extract()?;
            array.as_slice()?
        }
    };
    let accept_frame_count_mismatch = accept_frame_count_mismatch.0;
    let opts = ReadOptions { accept_frame_count_mismatch };
    let mut b = py.detach(|| bvh::parse_with(data, &opts)).map_err(to_py_err)?;
    let j = b.joints.len();
    let names = b.joints.iter().map(|jt| jt.name.clone()).collect();
    let parents = b.joints.iter().map(|jt| jt.parent.map_or(-1, |p| p as i64)).collect();
    let offsets = new_array(py, &[j, 3]);
    {
        let mut g = offsets.readwrite();
        let o = g.as_slice_mut().expect("fresh");
        for (k, jt) in b.joints.iter().enumerate() {
            o[3 * k..3 * k + 3].copy_from_slice(&jt.offset);
        }
    }
    let channels =
        b.joints.iter().map(|jt| jt.channels.iter().map(|c| c.label()).collect()).collect();
    let end_site = b.joints.iter().map(|jt| jt.is_end_site).collect();
    let c = b.num_channels();
    // The parsed values become the array's buffer: no copy (peak memory file + values).
    let values = numpy::PyArray1::from_vec(py, std::mem::take(&mut b.motion))
        .reshape(numpy::IxDyn(&[b.frames, c]))?;
    Ok((names, parents, offsets, channels, end_site, b.frame_time, values, codec(b.name_encoding)))
}

/// Writes a BVH file's bytes; the inverse of `bvh_parse` (`decimals=None` round-trips
/// exactly). `name_encoding` `"latin-1"` writes the names as Latin-1 when the reader
/// detects that again (some name is then not valid UTF-8), else as UTF-8.
#[pyfunction]
#[pyo3(signature = (names, parents, offsets, channels, end_site, frame_time, values, decimals=None, name_encoding="utf-8"))]
#[allow(clippy::too_many_arguments)]
fn bvh_write<'py>(
    py: Python<'py>,
    names: Vec<String>,
    parents: Vec<i64>,
    offsets: PyReadonlyArrayDyn<'_, f64>,
    channels: ChannelLabels,
    end_site: Vec<bool>,
    frame_time: f64,
    values: PyReadonlyArrayDyn<'_, f64>,
    decimals: Option<usize>,
    name_encoding: &str,
) -> PyResult<Bound<'py, PyBytes>> {
    let name_encoding = match name_encoding {
        "utf-8" => NameEncoding::Utf8,
        "latin-1" => NameEncoding::Latin1,
        other => {
            return Err(PyValueError::new_err(format!(
                "name_encoding must be 'utf-8' or 'latin-1', got {other:?}"
            )))
        }
    };
    let j = names.len();
    if parents.len() != j || channels.per_joint.len() != j || end_site.len() != j {
        return Err(PyValueError::new_err(
            "names, parents, channels and end_site must have one entry per joint",
        ));
    }
    joints_by_3(&offsets, "offsets", j)?;
    let off = slice(&offsets, "offsets")?;
    let c = channels.total;
    let mut joints = Vec::with_capacity(j);
    for (k, chans) in channels.per_joint.into_iter().enumerate() {
        let parent = match parents[k] {
            p if p < 0 => None,
            p => Some(p as usize),
        };
        joints.push(Joint {
            name: names[k].clone(),
            parent,
            offset: [off[3 * k], off[3 * k + 1], off[3 * k + 2]],
            channels: chans,
            is_end_site: end_site[k],
        });
    }
    let frames = count(&values, "values", "F", &[c])?;
    let mut b =
        Bvh { joints, frame_time, frames, motion: slice(&values, "values")?, name_encoding };
    b.name_encoding = b.written_name_encoding();
    b.validate().map_err(to_py_err)?;
    let opts = WriteOptions { decimals };
    let parts = py.detach(|| bvh::write_bytes_parts(&b, &opts));
    // The parts go straight into the bytes object (no joined copy in between).
    PyBytes::new_with(py, parts.len(), |out| {
        py.detach(|| parts.copy_to(out));
        Ok(())
    })
}

/// The channels of each joint, read from their labels: for each joint a sequence of
/// strings such as `"Xrotation"` (any letter case; a `Skeleton`'s `channels` as they
/// are), borrowed, not copied. `total` counts them all.
pub(crate) struct ChannelLabels {
    per_joint: Vec<Vec<Channel>>,
    total: usize,
}

impl<'a, 'py> FromPyObject<'a, 'py> for ChannelLabels {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let items = |x: &Bound<'py, PyAny>| {
            if x.is_instance_of::<PyString>() {
                return Err(PyTypeError::new_err(
                    "`channels` must hold a sequence of labels per joint, got a str",
                ));
            }
            x.try_iter()
        };
        let (mut per_joint, mut total) = (Vec::new(), 0);
        for joint in items(&obj)? {
            let mut channels = Vec::new();
            for label in items(&joint?)? {
                let label = label?;
                let Ok(label) = label.cast::<PyString>() else {
                    return Err(PyTypeError::new_err(format!(
                        "a channel label must be a str, got {}",
                        label.get_type().name()?
                    )));
                };
                let label = label.to_str()?;
                channels.push(Channel::from_label(label).ok_or_else(|| {
                    PyValueError::new_err(format!("unknown BVH channel {label:?}"))
                })?);
            }
            total += channels.len();
            per_joint.push(channels);
        }
        Ok(ChannelLabels { per_joint, total })
    }
}

/// The joints (channels and offsets only) and the frame count of the arguments of
/// `bvh_local_pose` / `bvh_local_translations`, checked.
pub(crate) fn pose_joints(
    channels: ChannelLabels,
    offsets: &Arr<'_>,
    values: &Arr<'_>,
) -> PyResult<(Vec<Joint>, usize)> {
    joints_by_3(offsets, "offsets", channels.per_joint.len())?;
    let f = count(values, "values", "F", &[channels.total])?;
    let off = slice(offsets, "offsets")?;
    let joints = (channels.per_joint.into_iter())
        .enumerate()
        .map(|(k, ch)| Joint {
            name: String::new(),
            parent: None,
            offset: [off[3 * k], off[3 * k + 1], off[3 * k + 2]],
            channels: ch,
            is_end_site: false,
        })
        .collect();
    Ok((joints, f))
}

/// Local rotations `(F, J, 4)` and translations `(F, J, 3)` decoded from channel
/// values `(F, C)` (see `kinemath::bvh::decode_pose`), in parallel over frames.
#[pyfunction]
fn bvh_local_pose<'py>(
    py: Python<'py>,
    channels: ChannelLabels,
    offsets: Arr<'py>,
    values: Arr<'py>,
) -> PyResult<Pair<'py>> {
    let (joints, f) = pose_joints(channels, &offsets, &values)?;
    let j = joints.len();
    let v = slice(&values, "values")?;
    pair(py, f * j, (&[f, j, 4], &[f, j, 3]), |q, t| bvh::decode_pose(&joints, v, q, t))
}

/// `(positions (F, J, 3), rotations (F, J, 4))` of forward kinematics straight from
/// channel values `(F, C)`, without the local pose in between (see
/// `kinemath::bvh::forward_kinematics`).
#[pyfunction]
fn bvh_forward_kinematics<'py>(
    py: Python<'py>,
    channels: ChannelLabels,
    offsets: Arr<'py>,
    parents: PyReadonlyArray1<'py, i64>,
    values: Arr<'py>,
) -> PyResult<Pair<'py>> {
    let (joints, f) = pose_joints(channels, &offsets, &values)?;
    let (par, j) = (parents_slice(&parents)?, joints.len());
    let v = slice(&values, "values")?;
    pair(py, f * j, (&[f, j, 3], &[f, j, 4]), |p, r| bvh::forward_kinematics(&joints, par, v, p, r))
}

/// The local translations `(F, J, 3)` of `bvh_local_pose` alone, without decoding the
/// rotations (see `kinemath::bvh::decode_translations`).
#[pyfunction]
fn bvh_local_translations<'py>(
    py: Python<'py>,
    channels: ChannelLabels,
    offsets: Arr<'py>,
    values: Arr<'py>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (joints, f) = pose_joints(channels, &offsets, &values)?;
    let j = joints.len();
    let v = slice(&values, "values")?;
    filled(py, f * j, &[f, j, 3], |t| bvh::decode_translations(&joints, v, t))
}

/// A new array of `shape` filled by `kernel` (the GIL released for at least
/// `elements` joint-frames, see `run`).
pub(crate) fn filled<'py, F>(
    py: Python<'py>,
    elements: usize,
    shape: &[usize],
    kernel: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: FnOnce(&mut [f64]) -> kinemath::Result<()> + Send,
{
    let out = new_array(py, shape);
    {
        let mut g = out.readwrite();
        let o = g.as_slice_mut().expect("fresh");
        run(py, elements, || kernel(o)).map_err(to_py_err)?;
    }
    Ok(out)
}

/// Channel values `(F, C)` encoding local rotations `(F, J, 4)` and translations
/// `(F, J, 3)` (the inverse of `bvh_local_pose`; see `kinemath::bvh::encode_pose`).
#[pyfunction]
fn bvh_encode_pose<'py>(
    py: Python<'py>,
    channels: ChannelLabels,
    rotations: Arr<'py>,
    translations: Arr<'py>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (j, c) = (channels.per_joint.len(), channels.total);
    let f = frames_joints(&rotations, "rotations", 4, j)?;
    if frames_joints(&translations, "translations", 3, j)? != f {
        return Err(PyValueError::new_err(
            "`translations` must have as many frames as `rotations`",
        ));
    }
    let (q, t) = (slice(&rotations, "rotations")?, slice(&translations, "translations")?);
    filled(py, f * j, &[f, c], |v| bvh::encode_pose(&channels.per_joint, q, t, v))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    register!(
        m: bvh_encode_pose,
        bvh_forward_kinematics,
        bvh_local_pose,
        bvh_local_translations,
        bvh_parse,
        bvh_write
    )
}
