//! Interpolation of rotations and rigid transforms.
