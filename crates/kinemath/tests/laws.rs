//! Algebraic laws of the core, checked with proptest on random inputs.

use kinemath::euler::{self, EulerSeq};
use kinemath::{matrix, quaternion as q, rotation, rotvec, vector};
use proptest::prelude::*;

mod support;
use support::strategies::{
    angle, any_quat, euler_angles, nonzero_vec3, rotvec as rotvec3, unit_quat, vec3,
};
use support::{close, rotation_angle};

const SEQS: [&str; 24] = [
    "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ", "xyz",
    "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",
];

/// Fails the case unless `p` and `q` are the same rotation to `tol` radians.
fn same_rotation(p: &[f64; 4], q: &[f64; 4], tol: f64) -> Result<(), TestCaseError> {
    let angle = rotation_angle(p, q);
    prop_assert!(angle <= tol, "angle {:e}", angle);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn hamilton_product_is_associative(a in any_quat(), b in any_quat(), c in any_quat()) {
        let l = q::mul(&q::mul(&a, &b), &c);
        let r = q::mul(&a, &q::mul(&b, &c));
        prop_assert!(close(&l, &r, 1e-13));
    }

    #[test]
    fn norm_is_multiplicative(a in any_quat(), b in any_quat()) {
        prop_assert!((q::norm(&q::mul(&a, &b)) - q::norm(&a) * q::norm(&b)).abs() <= 1e-13 * q::norm(&a) * q::norm(&b));
    }

    #[test]
    fn reciprocal_inverts(a in any_quat()) {
        prop_assert!(close(&q::mul(&a, &q::inv(&a).unwrap()), &q::IDENTITY, 1e-14));
    }

    #[test]
    fn composition_applies_right_operand_first(a in unit_quat(), b in unit_quat(), v in vec3()) {
        let lhs = q::rotate(&q::mul(&a, &b), &v);
        let rhs = q::rotate(&a, &q::rotate(&b, &v));
        prop_assert!(close(&lhs, &rhs, 1e-13));
    }

    #[test]
    fn rotation_preserves_length_and_matches_matrix(a in unit_quat(), v in vec3()) {
        let r = q::rotate(&a, &v);
        prop_assert!((vector::norm(&r) - vector::norm(&v)).abs() <= 1e-13 * (1.0 + vector::norm(&v)));
        prop_assert!(close(&r, &matrix::mul_vec(&q::to_matrix(&a), &v), 1e-13));
        prop_assert!(close(&q::rotate_inverse(&a, &r), &v, 1e-13));
    }

    #[test]
    fn matrix_roundtrip(a in unit_quat()) {
        let m = q::to_matrix(&a);
        prop_assert!(matrix::is_rotation(&m, 1e-13));
        same_rotation(&q::from_matrix(&m), &a, 1e-15)?;
        same_rotation(&rotation::from_matrix(&m, false).unwrap(), &a, 1e-15)?;
    }

    #[test]
    fn double_cover(a in unit_quat()) {
        let m1 = q::to_matrix(&a);
        let m2 = q::to_matrix(&q::scale(&a, -1.0));
        prop_assert_eq!(m1, m2);
        prop_assert_eq!(rotvec::from_quat(&a), rotvec::from_quat(&q::scale(&a, -1.0)));
    }

    #[test]
    fn rotvec_roundtrip(a in unit_quat()) {
        let r = rotvec::from_quat(&a);
        prop_assert!(vector::norm(&r) <= std::f64::consts::PI + 1e-15);
        // from_quat's angle is within about 3 ulp of pi (1.3e-15) near the half turn.
        same_rotation(&rotvec::to_quat(&r), &a, 1.5e-15)?;
    }

    #[test]
    fn rotvec_to_quat_and_back(r in rotvec3()) {
        // The rotation vector comes back up to a multiple of 2 pi along its axis.
        let a = rotvec::to_quat(&r);
        let back = rotvec::from_quat(&a);
        prop_assert!(vector::norm(&back) <= std::f64::consts::PI * (1.0 + 4.0 * f64::EPSILON));
        same_rotation(&rotvec::to_quat(&back), &a, 1.5e-15)?;
    }

    #[test]
    fn exp_log_roundtrip(a in any_quat()) {
        prop_assert!(close(&q::exp(&q::log(&a).unwrap()), &a, 1e-13));
    }

    #[test]
    fn euler_roundtrip_all_sequences(a in unit_quat(), k in 0usize..24) {
        let s = EulerSeq::parse(SEQS[k]).unwrap();
        let (angles, locked) = euler::from_quat(&s, &a);
        let tol = if locked { euler::GIMBAL_EPS } else { 2e-15 };
        same_rotation(&euler::to_quat(&s, &angles), &a, tol)?;
    }

    #[test]
    fn euler_angles_roundtrip_also_at_gimbal_lock(angles in euler_angles(), k in 0usize..24) {
        // A quarter of the draws put the middle angle at a lock (+-pi/2, 0, pi), as
        // exactly as f64 can: the recovered angles then reproduce the rotation up to
        // that rounding, not only up to the lock threshold GIMBAL_EPS.
        let s = EulerSeq::parse(SEQS[k]).unwrap();
        let a = euler::to_quat(&s, &angles);
        let (back, _locked) = euler::from_quat(&s, &a);
        same_rotation(&euler::to_quat(&s, &back), &a, 2e-15)?;
    }

    #[test]
    fn intrinsic_is_reversed_extrinsic([x, y, z] in euler_angles(), k in 0usize..12) {
        let upper = EulerSeq::parse(SEQS[k]).unwrap();
        let rev: String = SEQS[k].chars().rev().collect::<String>().to_lowercase();
        let lower = EulerSeq::parse(&rev).unwrap();
        let p = euler::to_quat(&upper, &[x, y, z]);
        let r = euler::to_quat(&lower, &[z, y, x]);
        same_rotation(&p, &r, 1e-15)?;
    }

    #[test]
    fn rotation_between_maps_a_to_b(a in nonzero_vec3(), b in nonzero_vec3()) {
        let r = vector::rotation_between(&a, &b).unwrap();
        let ua = vector::normalize(&a).unwrap();
        let ub = vector::normalize(&b).unwrap();
        prop_assert!(close(&q::rotate(&r, &ua), &ub, 1e-14));
        // minimal: the angle equals the angle between the vectors
        let angle = vector::norm(&vector::cross(&ua, &ub)).atan2(vector::dot(&ua, &ub));
        prop_assert!((rotation::magnitude(&r) - angle).abs() <= 1e-14);
    }

    #[test]
    fn nearest_rotation_of_a_rotation_is_itself(a in unit_quat(), s in 0.1f64..10.0) {
        let mut m = q::to_matrix(&a);
        for row in m.iter_mut() { for x in row.iter_mut() { *x *= s; } }
        same_rotation(&matrix::nearest_rotation(&m), &a, 1e-14)?;
    }

    #[test]
    fn rodrigues_matches_rotation(axis in nonzero_vec3(), angle in angle(), v in vec3()) {
        let r1 = rotvec::rodrigues(&axis, angle, &v).unwrap();
        let r2 = q::rotate(&rotvec::axis_angle_to_quat(&axis, angle).unwrap(), &v);
        prop_assert!(close(&r1, &r2, 1e-13));
    }
}
