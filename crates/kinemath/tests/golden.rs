//! The golden rotations shared with the Python tests (`tests/python/golden/`),
//! computed with 50-digit arithmetic from hand-specified axes and angles.

use kinemath::euler::{self, EulerSeq};
use kinemath::{quaternion, rotation, rotvec, Mat3, Quat};
use serde_json::Value;

mod support;
use support::rotation_angle;

/// Angle tolerances (radians) of the conversions back to quaternions: a few 1e-16,
/// the rounding of the golden input itself (the largest seen is 3.1e-16 for the
/// matrices and 5.7e-16 for the rotation vectors, at the half turns).
const FROM_MATRIX_TOL: f64 = 4.5e-16;
const FROM_ROTVEC_TOL: f64 = 2.0 * 4.5e-16;

/// Each golden case: its name, its quaternion and the whole record.
fn cases() -> Vec<(String, Quat, Value)> {
    let path = format!("{}/../../tests/python/golden/rotations.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("golden file");
    let cases = serde_json::from_str::<Vec<Value>>(&text).expect("golden JSON");
    cases
        .into_iter()
        .map(|c| (c["name"].as_str().unwrap().to_owned(), quat_of(&c["quat"]), c))
        .collect()
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

fn quat_of(v: &Value) -> Quat {
    let q = vec_of(v);
    [q[0], q[1], q[2], q[3]]
}

fn mat_of(v: &Value) -> Mat3 {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vec_of).collect();
    [
        [rows[0][0], rows[0][1], rows[0][2]],
        [rows[1][0], rows[1][1], rows[1][2]],
        [rows[2][0], rows[2][1], rows[2][2]],
    ]
}

#[test]
fn matrix_and_quaternion_agree_with_golden() {
    for (name, q, c) in cases() {
        let m = mat_of(&c["matrix"]);
        let got = quaternion::to_matrix(&q);
        for i in 0..3 {
            for j in 0..3 {
                assert!((got[i][j] - m[i][j]).abs() <= 4e-16, "{name}: matrix {got:?} vs {m:?}");
            }
        }
        // The golden matrix is rounded once per entry (half an ulp, <= 1.1e-16 each).
        let back = rotation::from_matrix(&m, false).unwrap();
        let angle = rotation_angle(&back, &q);
        assert!(angle <= FROM_MATRIX_TOL, "{name}: from_matrix {back:?} vs {q:?}: {angle:e} rad");
    }
}

#[test]
fn rotation_vectors_and_mrp_agree_with_golden() {
    for (name, q, c) in cases() {
        let r = vec_of(&c["rotvec"]);
        let got = rotvec::from_quat(&q);
        for i in 0..3 {
            assert!(
                (got[i] - r[i]).abs() <= 1e-15 * (1.0 + r[i].abs()),
                "{name}: rotvec {got:?} vs {r:?}"
            );
        }
        // The golden rotation vector is rounded once per component, which moves its
        // angle by up to about ulp(pi) = 4.4e-16.
        let back = rotvec::to_quat(&[r[0], r[1], r[2]]);
        let angle = rotation_angle(&back, &q);
        assert!(angle <= FROM_ROTVEC_TOL, "{name}: from_rotvec {back:?} vs {q:?}: {angle:e} rad");
        let p = vec_of(&c["mrp"]);
        let gp = rotvec::quat_to_mrp(&quaternion::canonical(&q));
        for i in 0..3 {
            assert!((gp[i] - p[i]).abs() <= 1e-15, "{name}: mrp {gp:?} vs {p:?}");
        }
    }
}

#[test]
fn euler_angles_agree_with_golden() {
    for (name, q, c) in cases() {
        let locked: Vec<&str> =
            c["gimbal_lock"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        for (seq, angles) in c["euler"].as_object().unwrap() {
            let s = EulerSeq::parse(seq).unwrap();
            let want = vec_of(angles);
            let (got, lock) = euler::from_quat(&s, &q);
            assert_eq!(lock, locked.contains(&seq.as_str()), "{name} {seq}: lock flag");
            // the recovered angles reproduce the rotation; within the lock tolerance
            // the part about the dropped third axis is lost
            let back = euler::to_quat(&s, &got);
            let tol = if lock { euler::GIMBAL_EPS } else { 1e-15 };
            let angle = rotation_angle(&back, &q);
            assert!(angle <= tol, "{name} {seq}: {got:?}: {angle:e} rad");
            if !lock {
                for i in 0..3 {
                    let d = (got[i] - want[i]).abs();
                    let d = d.min((d - 2.0 * std::f64::consts::PI).abs());
                    assert!(d <= 2e-15, "{name} {seq}: {got:?} vs {want:?}");
                }
            }
        }
    }
}
