//! What the core's tests share: one random generator, one comparison of numbers, one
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

/// `|a_i - b_i| <= tol (1 + |b_i|)` for every `i`: absolute near zero, relative
/// for large values. Lengths must match.
pub fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
}

/// The angle in `[0, pi]` of the rotation taking unit quaternion `p` (`[x, y, z, w]`)
/// to `q`: `2 atan2(|v|, |w|)` of `p* q`. Accurate for tiny angles (unlike
/// `acos(|p.q|)`, which cannot resolve angles below about 1e-8) and the same for `q`
/// and `-q`.
pub fn rotation_angle(p: &[f64; 4], q: &[f64; 4]) -> f64 {
    // p* q with p* = (-pv, pw)
    let (px, py, pz, pw) = (-p[0], -p[1], -p[2], p[3]);
    let (qx, qy, qz, qw) = (q[0], q[1], q[2], q[3]);
    let x = pw * qx + px * qw + py * qz - pz * qy;
    let y = pw * qy - px * qz + py * qw + pz * qx;
    let z = pw * qz + px * qy - py * qx + pz * qw;
    let w = pw * qw - px * qx - py * qy - pz * qz;
    2.0 * (x * x + y * y + z * z).sqrt().atan2(w.abs())
}

/// `p` and `q` are the same rotation to within `tol` radians.
pub fn same_rotation(p: &[f64; 4], q: &[f64; 4], tol: f64) -> bool {
    rotation_angle(p, q) <= tol
}
