//! Rigid transforms (rotation + translation).
