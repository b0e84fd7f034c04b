//! Long chains of small rotations: composing a million steps must keep the quaternion
//! unit (to a few ulp, which holds only if every product is renormalised) and the
//! accumulated angle must match the analytic one (`n` steps of angle `a` about a
//! fixed axis are one rotation by `n a` modulo 2 pi).

use kinemath::{quaternion, rotation};

mod support;
use support::{axis_angle, rotation_angle};

const STEPS: usize = 1_000_000;

/// A dyadic step angle, so that `n a` is exact in binary and the reference angle has
/// no rounding of its own: 2^-10 rad, about 0.056 degrees; a million steps go round
/// about 155 times.
const STEP: f64 = 1.0 / 1024.0;

/// The allowed drift of the angle after `STEPS` products. Each product rounds the
/// angle by at most a few ulp of 1, so the worst case grows like `n * 2 eps` (4.4e-10
/// here); the roundings mostly cancel, and the drift seen is about 9e-13 (and 7e-14
/// for the plain product). A wrong product, step or axis is off by whole steps (1e-3).
const ANGLE_TOL: f64 = 2e-11;

/// Norm within a few ulp of 1.
const NORM_TOL: f64 = 4.0 * f64::EPSILON;

fn norm_error(q: &[f64]) -> f64 {
    (q.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs()
}

/// The reference rotation after `n` steps of `STEP` about `axis`, reduced mod 2 pi
/// before the sine and cosine are taken.
fn expected(axis: &[f64; 3], n: usize) -> [f64; 4] {
    axis_angle(axis, (n as f64 * STEP).rem_euclid(std::f64::consts::TAU))
}

#[test]
fn a_million_normalized_products_stay_unit_and_on_angle() {
    for axis in [[0.0, 0.0, 1.0], [0.3, -0.5, 0.81], [1.0, 1.0, 1e-3]] {
        let step = axis_angle(&axis, STEP);
        let mut q = [0.0, 0.0, 0.0, 1.0];
        let mut worst_norm = 0.0f64;
        for n in 1..=STEPS {
            q = quaternion::mul_normalized(&step, &q);
            worst_norm = worst_norm.max(norm_error(&q));
            if n % 100_000 == 0 {
                let angle = rotation_angle(&q, &expected(&axis, n));
                assert!(angle <= ANGLE_TOL, "axis {axis:?}, step {n}: off by {angle:e} rad");
            }
        }
        assert!(worst_norm <= NORM_TOL, "axis {axis:?}: |q| drifted from 1 by {worst_norm:e}");
    }
}

#[test]
fn a_million_batch_compositions_stay_unit_and_on_angle() {
    // Four rotations about different axes composed in one buffer each step (the
    // kernel behind `Rotation.__mul__`), the step broadcast over the buffer.
    let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, -0.5, 0.81], [-2.0, 1e-3, 0.5]];
    let steps: Vec<f64> = axes.iter().flat_map(|a| axis_angle(a, STEP)).collect();
    let mut q: Vec<f64> = [0.0, 0.0, 0.0, 1.0].repeat(axes.len());
    let mut next = vec![0.0; q.len()];
    let mut worst_norm = 0.0f64;
    for n in 1..=STEPS {
        rotation::compose_batch(&steps, &q, &mut next).unwrap();
        std::mem::swap(&mut q, &mut next);
        for r in q.chunks_exact(4) {
            worst_norm = worst_norm.max(norm_error(r));
        }
        if n % 100_000 == 0 {
            for (axis, r) in axes.iter().zip(q.chunks_exact(4)) {
                let r = [r[0], r[1], r[2], r[3]];
                let angle = rotation_angle(&r, &expected(axis, n));
                assert!(angle <= ANGLE_TOL, "axis {axis:?}, step {n}: off by {angle:e} rad");
            }
        }
    }
    assert!(worst_norm <= NORM_TOL, "|q| drifted from 1 by {worst_norm:e}");
}

#[test]
fn the_products_without_renormalisation_do_drift() {
    // The check above can fail: the plain Hamilton product leaves the norm to the
    // rounding, which wanders away from 1 by far more than a few ulp (3.7e-11 here,
    // against 2.2e-16 with the renormalisation).
    let step = axis_angle(&[0.3, -0.5, 0.81], STEP);
    let mut q = [0.0, 0.0, 0.0, 1.0];
    let mut worst_norm = 0.0f64;
    for _ in 0..STEPS {
        q = quaternion::mul(&step, &q);
        worst_norm = worst_norm.max(norm_error(&q));
    }
    assert!(worst_norm > NORM_TOL, "{worst_norm:e}");
}
