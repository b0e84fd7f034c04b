//! What the core's tests share: one random generator, comparisons of numbers (close, and bit for bit), one
//! comparison of rotations. Compiled into the unit tests (`crate::support`, through
//! a `#[path]` module in lib.rs) and into each integration test (`mod support;`), so
//! it uses nothing of the crate: the comparisons are independent references.
#![allow(dead_code)]

/// A deterministic xorshift64 generator (Marsaglia): reproducible inputs without a
/// dependency.
pub struct XorShift(pub u64);

impl XorShift {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    /// A number in `[0, n)`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// A uniform number in `[0, 1)` (53 random bits).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform number in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// The same numbers bit for bit (any NaN matching any NaN): for kernels that must
/// give their element functions' results exactly. Lengths must match.
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

/// `|a_i - b_i| <= tol (1 + |b_i|)` for every `i`: absolute near zero, relative
/// for large values. Lengths must match.
pub fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
}

/// The angle in `[0, pi]` of the rotation taking unit quaternion `p` (`[x, y, z, w]`)
/// to `q`: `2 atan2(|v|, |w|)` of `p* q`. Accurate for tiny angles (unlike
/// `acos(|p.q|)`, which cannot resolve angles below about 1e-8), the same for `q`
/// and `-q`, and exactly 0 for `q = +-p`.
pub fn rotation_angle(p: &[f64; 4], q: &[f64; 4]) -> f64 {
    // p* q = (pw qv - qw pv - pv x qv, pw qw + pv . qv), paired so that q = +-p gives
    // exactly zero (each bracket is a b - b a).
    let (px, py, pz, pw) = (p[0], p[1], p[2], p[3]);
    let (qx, qy, qz, qw) = (q[0], q[1], q[2], q[3]);
    let x = (pw * qx - qw * px) - (py * qz - pz * qy);
    let y = (pw * qy - qw * py) - (pz * qx - px * qz);
    let z = (pw * qz - qw * pz) - (px * qy - py * qx);
    let w = pw * qw + px * qx + py * qy + pz * qz;
    2.0 * (x * x + y * y + z * z).sqrt().atan2(w.abs())
}

/// `p` and `q` are the same rotation to within `tol` radians.
pub fn same_rotation(p: &[f64; 4], q: &[f64; 4], tol: f64) -> bool {
    rotation_angle(p, q) <= tol
}

/// `v / |v|` for a non-zero 4-vector (no crate code: the strategies below are
/// independent of what they test).
fn normalized4(v: [f64; 4]) -> [f64; 4] {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    [v[0] / n, v[1] / n, v[2] / n, v[3] / n]
}

/// `v / |v|` for a non-zero 3-vector.
fn normalized3(v: [f64; 3]) -> [f64; 3] {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

/// Axes that make the edge cases hard: the coordinate axes, the diagonal and two
/// skew axes (one nearly along y-z, one with a tiny x component).
pub const EDGE_AXES: [[f64; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 1.0, 1.0],
    [0.3, -0.5, 0.81],
    [-2.0, 1e-3, 0.5],
];

/// The unit quaternion `[sin(angle/2) u, cos(angle/2)]` of a rotation by `angle`
/// about `axis` (normalised here).
pub fn axis_angle(axis: &[f64; 3], angle: f64) -> [f64; 4] {
    let u = normalized3(*axis);
    let (s, c) = (0.5 * angle).sin_cos();
    [s * u[0], s * u[1], s * u[2], c]
}

/// Hand-built unit quaternions where conversions and comparisons are fragile, for
/// each of `EDGE_AXES`: angle 0 (the identity, and `-1`), angle 1e-12, angle pi with
/// `w` exactly 0 for both `q` and its negation `-q` (the two signs of the same
/// rotation), angle `pi - 1e-9`, and quaternions near `-1` (`w` close to -1: small
/// rotations stored with the other sign).
pub fn edge_unit_quats() -> Vec<[f64; 4]> {
    let mut out = vec![[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, -1.0]];
    for axis in &EDGE_AXES {
        let u = normalized3(*axis);
        out.push(axis_angle(axis, 1e-12));
        out.push([u[0], u[1], u[2], 0.0]);
        out.push([-u[0], -u[1], -u[2], 0.0]);
        out.push(axis_angle(axis, std::f64::consts::PI - 1e-9));
        for eps in [1e-300, 1e-12, 1e-6] {
            out.push(normalized4([eps * u[0], eps * u[1], eps * u[2], -1.0]));
        }
    }
    out
}

/// Hand-built rotation vectors: zero, length 1e-12, length pi exactly and just
/// below, and length 2 pi (the identity the long way round), along `EDGE_AXES`.
pub fn edge_rotvecs() -> Vec<[f64; 3]> {
    use std::f64::consts::PI;
    let mut out = vec![[0.0; 3]];
    for axis in &EDGE_AXES {
        let u = normalized3(*axis);
        for len in [1e-12, PI - 1e-9, PI, 2.0 * PI] {
            out.push([len * u[0], len * u[1], len * u[2]]);
        }
    }
    out
}

/// Angles (radians) where formulas switch branches: 0, +-1e-12, +-pi, pi/2, 2 pi.
pub const EDGE_ANGLES: [f64; 8] = [
    0.0,
    1e-12,
    -1e-12,
    std::f64::consts::PI,
    -std::f64::consts::PI,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    std::f64::consts::TAU,
];

/// Proptest strategies shared by the core's tests. Random draws, with the curated
/// edge cases above mixed in (about one draw in four), so that every law is also
/// checked where it is hardest to satisfy.
pub mod strategies {
    use super::{edge_rotvecs, edge_unit_quats, normalized4, EDGE_ANGLES};
    use proptest::prelude::*;
    use proptest::sample::select;

    /// Unit quaternions `[x, y, z, w]`: uniform directions of the 4-cube (normalised,
    /// away from zero), or one of `edge_unit_quats()` (angles 0, 1e-12, pi for `q`
    /// and `-q`, near `-1`).
    pub fn unit_quat() -> impl Strategy<Value = [f64; 4]> {
        let random = prop::array::uniform4(-1.0f64..1.0)
            .prop_filter("non-degenerate", |v| v.iter().map(|x| x * x).sum::<f64>() > 1e-6)
            .prop_map(normalized4);
        prop_oneof![3 => random, 1 => select(edge_unit_quats())]
    }

    /// Quaternions of norm between about 1e-3 and 6, not normalised; a quarter are
    /// edge-case unit quaternions scaled by 0.5 or 3.
    pub fn any_quat() -> impl Strategy<Value = [f64; 4]> {
        let random = prop::array::uniform4(-3.0f64..3.0)
            .prop_filter("non-zero", |v| v.iter().map(|x| x * x).sum::<f64>() > 1e-6);
        let edge = (select(edge_unit_quats()), select(vec![0.5, 3.0]))
            .prop_map(|(q, s)| [s * q[0], s * q[1], s * q[2], s * q[3]]);
        prop_oneof![3 => random, 1 => edge]
    }

    /// Rotation vectors with components in `[-4, 4]` (angles up to about 2 pi), or
    /// one of `edge_rotvecs()` (length 0, 1e-12, pi, 2 pi).
    pub fn rotvec() -> impl Strategy<Value = [f64; 3]> {
        prop_oneof![
            3 => prop::array::uniform3(-4.0f64..4.0),
            1 => select(edge_rotvecs())
        ]
    }

    /// Vectors with components in `[-10, 10]`, or a coordinate axis, or zero.
    pub fn vec3() -> impl Strategy<Value = [f64; 3]> {
        prop_oneof![
            6 => prop::array::uniform3(-10.0f64..10.0),
            1 => select(vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, -1.0, 0.0],
                [0.0, 0.0, 1e-12],
            ])
        ]
    }

    /// `vec3()` without the zero vector and the ones shorter than 1e-6 (inputs that
    /// need a direction).
    pub fn nonzero_vec3() -> impl Strategy<Value = [f64; 3]> {
        vec3().prop_filter("non-zero", |v| v.iter().map(|x| x * x).sum::<f64>() > 1e-12)
    }

    /// Angles in `[-7, 7]` radians, or one of `EDGE_ANGLES` (0, 1e-12, pi, pi/2,
    /// 2 pi).
    pub fn angle() -> impl Strategy<Value = f64> {
        prop_oneof![3 => -7.0f64..7.0, 1 => select(EDGE_ANGLES.to_vec())]
    }

    /// Three Euler angles in `[-pi, pi]`, a quarter of them in gimbal lock: the
    /// middle angle is `+-pi/2` (lock of the Tait-Bryan sequences) or `0` / `pi`
    /// (lock of the proper Euler sequences), so every sequence meets its own lock.
    pub fn euler_angles() -> impl Strategy<Value = [f64; 3]> {
        use std::f64::consts::{FRAC_PI_2, PI};
        let random = prop::array::uniform3(-PI..PI);
        let locked = (-PI..PI, select(vec![FRAC_PI_2, -FRAC_PI_2, 0.0, PI]), -PI..PI)
            .prop_map(|(a, b, c)| [a, b, c]);
        prop_oneof![3 => random, 1 => locked]
    }
}
