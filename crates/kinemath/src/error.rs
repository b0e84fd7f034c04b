//! The single error type of the core.

use std::fmt;

/// Everything that can go wrong in the core. Batch kernels report the index of
/// the first offending element so that callers can point at it.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A quaternion or vector whose norm is zero where a direction is needed.
    ZeroNorm { what: &'static str, index: usize },
    /// A matrix that is not a proper rotation (det <= 0, or not invertible).
    NotRotation { index: usize, det: f64 },
    /// A malformed Euler / Davenport axis specification.
    InvalidSequence(String),
    /// Any other argument that is out of its domain.
    InvalidArgument(String),
    /// A malformed BVH file: 1-based line and column, and what was expected.
    Bvh {
        line: usize,
        column: usize,
        message: String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::ZeroNorm { what, index } => write!(f, "zero-norm {what} at index {index}"),
            Error::NotRotation { index, det } => write!(
                f,
                "Non-positive determinant (left-handed or null coordinate frame) in rotation matrix {index}: det = {det}."
            ),
            Error::InvalidSequence(s) => write!(f, "{s}"),
            Error::InvalidArgument(s) => write!(f, "{s}"),
            Error::Bvh { line, column, message } => write!(f, "line {line}, column {column}: {message}"),
        }
    }
}

impl std::error::Error for Error {}

/// Result alias used throughout the core.
pub type Result<T> = std::result::Result<T, Error>;
