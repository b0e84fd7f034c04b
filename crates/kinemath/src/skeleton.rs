//! Skeletons and forward kinematics.
