//! Inputs found by the fuzz targets in `fuzz/` (and by the robustness tests), kept as
//! regression tests: each feeds the input and checks the documented result. A test
//! marked `#[ignore]` records a known bug; remove the mark with the fix.

use kinemath::{quaternion, rotation};

fn unit_norm_error(q: &[f64]) -> f64 {
    (q.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs()
}

/// Quaternions whose norm is subnormal (below 2.2e-308): `1 / |q|` overflows to
/// infinity, so scaling by it gives `[inf, NaN, NaN, NaN]` instead of a unit
/// quaternion. Dividing by the norm (or rescaling by a power of two first) gives
/// the exact unit quaternion, as scipy's `q / |q|` does.
const TINY: [[f64; 4]; 3] =
    [[5e-324, 0.0, 0.0, 0.0], [1e-310, 0.0, 0.0, 1e-310], [0.0, 0.0, 0.0, 1e-309]];

/// The exact unit quaternions of `TINY`, by hand: `[1, 0, 0, 0]`, `[1, 0, 0, 1] /
/// sqrt(2)` and `[0, 0, 0, 1]`.
fn tiny_expected() -> [[f64; 4]; 3] {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    [[1.0, 0.0, 0.0, 0.0], [h, 0.0, 0.0, h], [0.0, 0.0, 0.0, 1.0]]
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn from_quat_of_a_subnormal_quaternion_is_unit() {
    for (q, e) in TINY.into_iter().zip(tiny_expected()) {
        let mut out = [0.0; 4];
        rotation::from_quat_batch(&q, &mut out, false).expect("non-zero quaternion");
        assert!(max_diff(&out, &e) < 2.5e-16, "{q:?} -> {out:?}");
    }
}

#[test]
fn normalize_of_a_subnormal_quaternion_is_unit() {
    for (q, e) in TINY.into_iter().zip(tiny_expected()) {
        let u = quaternion::normalize(&q).expect("non-zero quaternion");
        assert!(max_diff(&u, &e) < 2.5e-16, "{q:?} -> {u:?}");
    }
}

// The inputs below made early versions of the fuzz targets fail because the targets
// expected more than the kernels document; the tests pin the documented results.

/// A one-axis sequence takes one angle per rotation, so any number of angles is a
/// whole number of rotations (rotation_kernels, op `euler_to_quat`, 5 angles).
#[test]
fn one_axis_euler_angles_are_one_rotation_each() {
    let seq = kinemath::euler::EulerSeq::parse("y").unwrap();
    let angles = [0.5, -4.0, 1e300, -0.0, 3.0];
    let mut out = [0.0; 20];
    rotation::from_euler_batch(&seq, &angles, &mut out, 1.0).unwrap();
    for q in out.chunks_exact(4) {
        assert!(unit_norm_error(q) < 4e-16, "{q:?}");
        assert_eq!((q[0], q[2]), (0.0, 0.0));
    }
    let mut short = [0.0; 16];
    assert!(rotation::from_euler_batch(&seq, &angles, &mut short, 1.0).is_err());
}

/// Davenport angles about one axis: one angle per rotation (rotation_kernels, op
/// `davenport_to_quat` with a single axis).
#[test]
fn one_axis_davenport_angles_are_one_rotation_each() {
    let mut out = [0.0; 8];
    rotation::from_davenport_batch(&[[0.0, 0.0, 2.0]], false, &[0.25, 0.0], &mut out, 1.0).unwrap();
    assert_eq!(out[4..], [0.0, 0.0, 0.0, 1.0]);
    let half = 0.125f64;
    assert_eq!(out[..4], [0.0, 0.0, half.sin(), half.cos()]);
}

/// `lerp(a, b, 0) == a` as numbers: a negative zero in `a` comes back as +0, since
/// `-0 + 0 * (b - a)` is +0 (motion_kernels, crash-93bc17d1, `lerp_batch`).
#[test]
fn lerp_at_zero_gives_a_up_to_the_sign_of_zero() {
    let a = [-0.0, -0.0, 3.625];
    let b = [1.0, -2.5, 0.0];
    let mut out = [f64::NAN; 3];
    kinemath::interpolation::lerp_batch(&a, &b, &[0.0], &mut out).unwrap();
    assert_eq!(out, a);
    kinemath::interpolation::lerp_batch(&a, &b, &[1.0], &mut out).unwrap();
    assert_eq!(out, b);
}

/// Slerp between rotations a subnormal angle apart: `w = q - d p` has a subnormal
/// norm, `1 / |w|` is inf and the re-orthogonalised direction NaN (motion_kernels,
/// `decoupled_lerp_batch`; `slerp_batch` and `interp.slerp` alike). The
/// rotations are equal to rounding, so the result is `p` to rounding: the angle is
/// about 1e-323, so every component is within 1e-322 of `p`'s.
#[test]
fn slerp_of_rotations_a_subnormal_angle_apart_is_unit() {
    let p = [0.0, 0.0, 0.0, 1.0];
    let q = [5e-324, 5e-324, 5e-324, -1.0];
    for t in [-4.0, 0.5, 2.0] {
        let r = kinemath::interpolation::slerp(&p, &q, t, true);
        assert!(max_diff(&r, &p) < 1e-322, "t = {t}: {r:?}");
    }
    let mut out = [f64::NAN; 4];
    kinemath::interpolation::slerp_batch(&p, &q, &[0.5], &mut out, true).unwrap();
    assert!(max_diff(&out, &p) < 1e-322, "{out:?}");
}

/// A rotation spline whose rate iteration diverges (keyframes 1e5 apart after one
/// 4 apart): the rates overflow, and scipy 1.17.1 raises ValueError("array must not
/// contain infs or NaNs") from its banded solve. The fit is the same error, never a
/// spline that is NaN at its keyframes (motion_kernels, `RotationSplineTable`).
#[test]
fn rotation_spline_with_diverging_rates_is_an_error() {
    let times = [-4.0, 0.0, 100000.0, 200000.0];
    let quats = [
        0.5773502690631801,
        0.5773502690631801,
        2.092894725354028e-5,
        0.5773502690631801,
        0.5,
        0.5,
        0.5,
        0.5,
        0.5773502691894754,
        0.5773502691894754,
        7.216878364868442e-7,
        0.5773502691894754,
        0.9999999982766299,
        1.5707963240878333e-5,
        -3.9999999931065196e-5,
        -3.9999999931065196e-5,
    ];
    let err = kinemath::interpolation::RotationSplineTable::new(&times, &quats).unwrap_err();
    assert!(err.to_string().starts_with("array must not contain infs or NaNs"), "{err}");
    // The same keyframes on an even time grid converge.
    let even = [0.0, 1.0, 2.0, 3.0];
    let spline = kinemath::interpolation::RotationSplineTable::new(&even, &quats).unwrap();
    let mut out = [0.0; 16];
    spline.eval(&even, kinemath::interpolation::SplineOrder::Rotation, &mut out).unwrap();
    for q in out.chunks_exact(4) {
        assert!(unit_norm_error(q) < 1e-15, "{q:?}");
    }
}

/// A finite quaternion whose norm overflows (`|q| > f64::MAX`): `1 / |q|` is 0 and the
/// "unit" quaternion is `[0, 0, 0, 0]` (rotation_kernels, `quat_normalize`). Scaling by
/// a power of two before taking the norm gives the unit quaternion.
/// By hand: `1e300 / MAX` is about 5.6e-9, so the unit quaternion is `[1, 0, 0, 1] /
/// sqrt(2)` plus `5.6e-9 / sqrt(2)` in z (and a 1e-17 change in x, w).
#[test]
fn from_quat_of_a_huge_quaternion_is_unit() {
    let q = [f64::MAX, 1e-300, 1e300, f64::MAX];
    let mut out = [0.0; 4];
    rotation::from_quat_batch(&q, &mut out, false).expect("non-zero quaternion");
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let z = 1e300 / f64::MAX * h;
    assert!(max_diff(&out, &[h, 0.0, z, h]) < 2.5e-16, "{out:?}");
    assert_eq!(out[1], 0.0);
    assert!((out[2] - z).abs() < 1e-22, "{out:?}");
    assert_eq!(quaternion::normalize(&q).unwrap(), *arr4(&out));
}

fn arr4(a: &[f64]) -> &[f64; 4] {
    a.try_into().unwrap()
}

/// A Davenport axis with a subnormal norm: `vector::normalize` scales by `1 / |a|`,
/// which is inf, so the rotation is NaN (rotation_kernels, `davenport_to_quat` with
/// the axis `[5e-324, 0, 0]` and angle -4).
#[test]
fn davenport_about_a_subnormal_axis_is_unit() {
    for axis in [[5e-324, 0.0, 0.0], [1e-310, 0.0, 0.0]] {
        let mut out = [0.0; 4];
        rotation::from_davenport_batch(&[axis], true, &[-4.0], &mut out, 1.0).unwrap();
        assert!(unit_norm_error(&out) < 4e-16, "{axis:?}: {out:?}");
        let expected = [(-2.0f64).sin(), 0.0, 0.0, (-2.0f64).cos()];
        assert!(out.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-15), "{out:?}");
    }
}
