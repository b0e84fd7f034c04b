//! Inputs found by the fuzz targets in `fuzz/` (and by the robustness tests), kept as
//! regression tests: each feeds the input and checks the documented result. A test
//! marked `#[ignore]` records a known bug; remove the mark with the fix.

use kinemath::{batch, quaternion};

fn unit_norm_error(q: &[f64]) -> f64 {
    (q.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs()
}

/// Quaternions whose norm is subnormal (below 2.2e-308): `1 / |q|` overflows to
/// infinity, so scaling by it gives `[inf, NaN, NaN, NaN]` instead of a unit
/// quaternion. Dividing by the norm (or rescaling by a power of two first) gives
/// the exact unit quaternion, as scipy's `q / |q|` does.
const TINY: [[f64; 4]; 3] = [
    [5e-324, 0.0, 0.0, 0.0],
    [1e-310, 0.0, 0.0, 1e-310],
    [0.0, 0.0, 0.0, 1e-309],
];

#[test]
#[ignore = "bug in batch::quat_normalize: multiplies by 1/|q|, which is inf for subnormal |q|"]
fn from_quat_of_a_subnormal_quaternion_is_unit() {
    for q in TINY {
        let mut out = [0.0; 4];
        batch::quat_normalize(&q, &mut out, false).expect("non-zero quaternion");
        assert!(unit_norm_error(&out) < 4e-16, "{q:?} -> {out:?}");
    }
}

#[test]
#[ignore = "bug in quaternion::normalize: multiplies by 1/|q|, which is inf for subnormal |q|"]
fn normalize_of_a_subnormal_quaternion_is_unit() {
    for q in TINY {
        let u = quaternion::normalize(&q).expect("non-zero quaternion");
        assert!(unit_norm_error(&u) < 4e-16, "{q:?} -> {u:?}");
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
    batch::euler_to_quat(&seq, &angles, &mut out, 1.0).unwrap();
    for q in out.chunks_exact(4) {
        assert!(unit_norm_error(q) < 4e-16, "{q:?}");
        assert_eq!((q[0], q[2]), (0.0, 0.0));
    }
    let mut short = [0.0; 16];
    assert!(batch::euler_to_quat(&seq, &angles, &mut short, 1.0).is_err());
}

/// Davenport angles about one axis: one angle per rotation (rotation_kernels, op
/// `davenport_to_quat` with a single axis).
#[test]
fn one_axis_davenport_angles_are_one_rotation_each() {
    let mut out = [0.0; 8];
    batch::davenport_to_quat(&[[0.0, 0.0, 2.0]], false, &[0.25, 0.0], &mut out, 1.0).unwrap();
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
/// `interpolate_decoupled_batch`; `slerp_batch` and `interp.slerp` alike). The
/// rotations are equal to rounding, so the result is `p` (or any unit quaternion
/// within an ulp of it).
#[test]
#[ignore = "bug in interpolation::slerp: scales by 1/|w| for subnormal |w| (the 1e-3 > |w| > 0 branch)"]
fn slerp_of_rotations_a_subnormal_angle_apart_is_unit() {
    let p = [0.0, 0.0, 0.0, 1.0];
    let q = [5e-324, 5e-324, 5e-324, -1.0];
    for t in [-4.0, 0.5, 2.0] {
        let r = kinemath::interpolation::slerp(&p, &q, t, true);
        assert!(unit_norm_error(&r) < 4e-16, "t = {t}: {r:?}");
    }
}

/// A rotation spline whose rate iteration diverges (keyframes 1e5 apart after one
/// 4 apart): the fit succeeds but every evaluation, even at the keyframes, is NaN.
/// scipy raises ValueError for these keyframes; the documented result is a spline
/// through the keyframes, or an error from the fit (motion_kernels,
/// `RotationSplineTable`).
#[test]
#[ignore = "bug in RotationSplineTable::new: non-finite rates after the iteration are not reported"]
fn rotation_spline_with_diverging_rates_is_an_error_or_finite() {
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
    if let Ok(spline) = kinemath::interpolation::RotationSplineTable::new(&times, &quats) {
        let mut out = [0.0; 16];
        spline.eval(&times, 0, &mut out).unwrap();
        for q in out.chunks_exact(4) {
            assert!(unit_norm_error(q) < 1e-12, "{q:?}");
        }
    }
}

/// A finite quaternion whose norm overflows (`|q| > f64::MAX`): `1 / |q|` is 0 and the
/// "unit" quaternion is `[0, 0, 0, 0]` (rotation_kernels, `quat_normalize`). Scaling by
/// a power of two before taking the norm gives the unit quaternion.
#[test]
#[ignore = "bug in batch::quat_normalize / quaternion::norm: the norm overflows to inf for |q| > f64::MAX"]
fn from_quat_of_a_huge_quaternion_is_unit() {
    let q = [f64::MAX, 1e-300, 1e300, f64::MAX];
    let mut out = [0.0; 4];
    batch::quat_normalize(&q, &mut out, false).expect("non-zero quaternion");
    assert!(unit_norm_error(&out) < 4e-16, "{out:?}");
}

/// A Davenport axis with a subnormal norm: `vector::normalize` scales by `1 / |a|`,
/// which is inf, so the rotation is NaN (rotation_kernels, `davenport_to_quat` with
/// the axis `[5e-324, 0, 0]` and angle -4).
#[test]
#[ignore = "bug in vector::normalize: multiplies by 1/|a|, which is inf for subnormal |a|"]
fn davenport_about_a_subnormal_axis_is_unit() {
    for axis in [[5e-324, 0.0, 0.0], [1e-310, 0.0, 0.0]] {
        let mut out = [0.0; 4];
        batch::davenport_to_quat(&[axis], true, &[-4.0], &mut out, 1.0).unwrap();
        assert!(unit_norm_error(&out) < 4e-16, "{axis:?}: {out:?}");
        let expected = [(-2.0f64).sin(), 0.0, 0.0, (-2.0f64).cos()];
        assert!(
            out.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-15),
            "{out:?}"
        );
    }
}
