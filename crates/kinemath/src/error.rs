//! The single error type of the core.
//!
//! Each variant carries the data a caller needs to act on it (the offending index,
//! the expected and received shape, the file line); `Display` gives the message the
//! Python layer shows, so the bindings map variants to exception classes and never
//! look at message text.

use std::fmt;

/// Everything that can go wrong in the core. Batch kernels report the index of
/// the first offending element so that callers can point at it.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A buffer or array argument of the wrong size. `what` names the argument,
    /// `expected` and `got` are shapes or lengths as Python prints them.
    Shape { what: &'static str, expected: String, got: String },
    /// A flat buffer whose length is not a whole number of elements of `width` numbers.
    Length { what: &'static str, len: usize, width: usize },
    /// An output buffer of the wrong length (a caller's bug, never a user's input).
    OutputLength { expected: usize, got: usize },
    /// Batched operands whose element counts cannot be paired: each must be the
    /// common count or a single element.
    Broadcast { counts: Vec<usize> },
    /// A quaternion of zero norm where a rotation is needed (scipy's message).
    ZeroNormQuaternion { index: usize },
    /// A vector or axis of zero norm where a direction is needed.
    ZeroNorm { what: &'static str, index: usize },
    /// A matrix that is not a proper rotation: det <= 0 (a reflection or a null frame).
    NonPositiveDeterminant { index: usize, det: f64 },
    /// A 4x4 matrix whose last row is not `[0, 0, 0, 1]` within the tolerance.
    NotRigid { index: usize, tol: f64, last_row: [f64; 4] },
    /// A matrix that cannot be inverted.
    Singular { what: &'static str },
    /// A malformed Euler / Davenport axis specification.
    InvalidSequence(String),
    /// Keyframes that cannot be interpolated: too few, times not finite or not
    /// strictly increasing, or times and rotations of different counts.
    Keyframes(String),
    /// An interpolation time outside the keyframe range.
    OutOfRange { index: usize, t: f64, lo: f64, hi: f64 },
    /// An iterative solve that did not converge (the rotation-spline rate system).
    NotConverged(String),
    /// Any other argument outside its domain, with the message to show.
    InvalidArgument(String),
    /// A malformed BVH file: 1-based line and column, and what was expected.
    Bvh { line: usize, column: usize, message: String },
}

impl Error {
    /// The same error reported at element `index` of a batch (variants that carry an
    /// index get it replaced; the others are returned unchanged).
    #[must_use]
    pub fn at(self, index: usize) -> Error {
        match self {
            Error::ZeroNormQuaternion { .. } => Error::ZeroNormQuaternion { index },
            Error::ZeroNorm { what, .. } => Error::ZeroNorm { what, index },
            Error::NonPositiveDeterminant { det, .. } => {
                Error::NonPositiveDeterminant { index, det }
            }
            Error::NotRigid { tol, last_row, .. } => Error::NotRigid { index, tol, last_row },
            other => other,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Shape { what, expected, got } => {
                write!(f, "Expected `{what}` to have shape {expected}, got {got}.")
            }
            Error::Length { what, len, width } => {
                write!(f, "{what}: length {len} is not a multiple of {width}")
            }
            Error::OutputLength { expected, got } => {
                write!(f, "output: expected {expected} numbers, got {got}")
            }
            Error::Broadcast { counts } => match counts.as_slice() {
                [a, b] => write!(f, "cannot broadcast {a} elements against {b}"),
                [a, b, c] => write!(f, "cannot broadcast {a}, {b} and {c} elements together"),
                _ => write!(f, "cannot broadcast {counts:?} elements together"),
            },
            Error::ZeroNormQuaternion { .. } => write!(f, "Found zero norm quaternions in `quat`."),
            Error::ZeroNorm { what, index } => write!(f, "Found zero-norm {what} at index {index}."),
            Error::NonPositiveDeterminant { index, det } => write!(
                f,
                "Non-positive determinant (left-handed or null coordinate frame) in rotation matrix {index}: det = {det}."
            ),
            Error::NotRigid {
                index,
                tol,
                last_row,
            } => write!(
                f,
                "Expected last row of transformation matrix {index} to be [0, 0, 0, 1] within {tol:e}, got {last_row:?}"
            ),
            Error::Singular { what } => write!(f, "{what} is singular"),
            Error::InvalidSequence(s)
            | Error::Keyframes(s)
            | Error::NotConverged(s)
            | Error::InvalidArgument(s) => write!(f, "{s}"),
            Error::OutOfRange { index, t, lo, hi } => write!(
                f,
                "Interpolation times must be within the range [{lo:?}, {hi:?}], both inclusive (got {t:?} at index {index})."
            ),
            Error::Bvh { line, column, message } => write!(f, "line {line}, column {column}: {message}"),
        }
    }
}

impl std::error::Error for Error {}

/// Result alias used throughout the core.
pub type Result<T> = std::result::Result<T, Error>;
