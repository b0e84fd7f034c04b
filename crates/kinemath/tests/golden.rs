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

/// Asserts `|got[i] - want[i]| <= tol(want[i])` for every component.
fn assert_components(what: &str, got: &[f64], want: &[f64], tol: impl Fn(f64) -> f64) {
    assert_eq!(got.len(), want.len(), "{what}");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= tol(*w), "{what}: {got:?} vs {want:?}");
    }
}

/// Asserts that `back` is the rotation `q` to `tol` radians.
fn assert_same_rotation(what: &str, back: &Quat, q: &Quat, tol: f64) {
    let angle = rotation_angle(back, q);
    assert!(angle <= tol, "{what}: {back:?} vs {q:?}: {angle:e} rad");
}

#[test]
fn matrix_and_quaternion_agree_with_golden() {
    for (name, q, c) in cases() {
        let m = mat_of(&c["matrix"]);
        let got = quaternion::to_matrix(&q);
        assert_components(&format!("{name}: matrix"), got.as_flattened(), m.as_flattened(), |_| {
            4e-16
        });
        // The golden matrix is rounded once per entry (half an ulp, <= 1.1e-16 each).
        let back = rotation::from_matrix(&m, false).unwrap();
        assert_same_rotation(&format!("{name}: from_matrix"), &back, &q, FROM_MATRIX_TOL);
    }
}

#[test]
fn rotation_vectors_and_mrp_agree_with_golden() {
    for (name, q, c) in cases() {
        let r = vec_of(&c["rotvec"]);
        let got = rotvec::from_quat(&q);
        assert_components(&format!("{name}: rotvec"), &got, &r, |x| 1e-15 * (1.0 + x.abs()));
        // The golden rotation vector is rounded once per component, which moves its
        // angle by up to about ulp(pi) = 4.4e-16.
        let back = rotvec::to_quat(&[r[0], r[1], r[2]]);
        assert_same_rotation(&format!("{name}: from_rotvec"), &back, &q, FROM_ROTVEC_TOL);
        let gp = rotvec::quat_to_mrp(&quaternion::canonical(&q));
        assert_components(&format!("{name}: mrp"), &gp, &vec_of(&c["mrp"]), |_| 1e-15);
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
            let tol = if lock { euler::GIMBAL_EPS } else { 1e-15 };
            assert_same_rotation(
                &format!("{name} {seq}: {got:?}"),
                &euler::to_quat(&s, &got),
                &q,
                tol,
            );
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
