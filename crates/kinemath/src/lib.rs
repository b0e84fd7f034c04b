//! # kinemath
//!
//! Rotations, rigid transforms and motion for character animation, in `f64`.
//!
//! Conventions (see CONVENTIONS.md): quaternions are `[x, y, z, w]` (scalar last),
//! vectors are columns, rotations are active and right-handed, matrices are
//! row-major `[[f64; 3]; 3]`, and `p * q` (here [`quaternion::mul`]) applies `q`
//! first. Angles are in radians.
//!
//! The per-element functions live in the concept modules ([`vector`], [`matrix`],
//! [`quaternion`], [`rotvec`], [`euler`], [`rotation`], [`so3`], [`interpolation`],
//! [`rigid`]), each with its batch kernels (`op_batch`) over flat buffers beside
//! it; [`batch`] holds the machinery those kernels share (the broadcasting maps,
//! the instruction-set dispatch, the thread split above [`batch::PAR_THRESHOLD`]
//! elements).

/// Checks a precondition of a per-element function (a unit quaternion, a proper
/// rotation matrix) when the crate is built with the `assert-preconditions` feature;
/// compiles to nothing otherwise, so the kernels stay branch-free. Functions that use
/// it say so under `# Panics`.
#[macro_export]
macro_rules! precondition {
    ($cond:expr, $($msg:tt)+) => {
        #[cfg(feature = "assert-preconditions")]
        assert!($cond, $($msg)+);
    };
}

pub mod batch;
pub mod bvh;
pub mod eigen;
pub mod error;
pub mod euler;
pub mod fastmath;
pub mod ik;
pub mod interpolation;
pub mod matrix;
pub mod motion;
pub mod quaternion;
pub mod rigid;
pub mod rotation;
pub mod rotvec;
pub mod skeleton;
pub mod so3;
pub mod vector;

pub use error::{Error, Result};

#[cfg(test)]
#[path = "../tests/support/mod.rs"]
pub(crate) mod support;

/// A 3-vector.
pub type Vec3 = [f64; 3];
/// A quaternion `[x, y, z, w]`.
pub type Quat = [f64; 4];
/// A row-major 3x3 matrix.
pub type Mat3 = [[f64; 3]; 3];
