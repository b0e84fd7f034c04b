//! Every batch kernel of `kinemath::rotation`, `quaternion`, `vector` and `rotvec` on
//! arbitrary numbers (NaN, infinities,
//! subnormals, huge values), lengths and flags. Checks: no panic or hang; malformed
//! lengths are errors; results have the documented properties for finite input
//! (unit quaternions, angles in their ranges, lengths preserved); the parallel path
//! gives the serial path's bits.
#![no_main]

use kinemath::euler::EulerSeq;
use kinemath::Error;
use kinemath::{quaternion, rotation, rotvec, vector};
use kinemath_fuzz::{assert_unit, in_range, same, tile, start, units, Layout, Reader};
use libfuzzer_sys::fuzz_target;
use std::f64::consts::PI;

const SEQS: [&str; 16] = [
    "XYZ", "zyx", "ZXY", "yxz", "ZYZ", "xyx", "YXY", "zxz", "X", "y", "XY", "zx", "XZX", "xzy",
    "YZX", "zyz",
];

/// A unary kernel: `width_in` numbers per element in, `width_out` out.
type Unary<'a> = &'a dyn Fn(&[f64], &mut [f64]) -> kinemath::Result<()>;

/// Runs `kernel` on `input` as the layout says; returns the output when the call
/// succeeded. Checks that malformed lengths fail and that the tiled (parallel) run
/// repeats the serial output.
fn run_unary(
    lay: &Layout,
    input: &[f64],
    win: usize,
    wout: usize,
    kernel: Unary,
) -> Option<Vec<f64>> {
    let n = input.len() / win;
    let mut out = vec![0.0; lay.out_len(n, wout)];
    let res = kernel(input, &mut out);
    if lay.malformed(win) {
        assert!(
            res.is_err(),
            "malformed lengths accepted: {} in, {} out",
            input.len(),
            out.len()
        );
        return None;
    }
    if lay.tiled && res.is_ok() && n > 0 {
        let (big, reps) = tile(input, win);
        let mut big_out = vec![0.0; reps * n * wout];
        kernel(&big, &mut big_out).expect("tiled input fails though the serial run did not");
        for chunk in big_out.chunks(n * wout) {
            assert!(
                same(chunk, &out),
                "parallel result differs from the serial one"
            );
        }
    }
    res.ok().map(|()| out)
}

fn check_unit_outputs(input: &[f64], win: usize, out: &[f64], limit: f64, what: &str) {
    for (x, q) in input.chunks_exact(win).zip(out.chunks_exact(4)) {
        if in_range(x, limit) {
            assert_unit(q, 4e-15, what, x);
        }
    }
}

fn seq(r: &mut Reader) -> EulerSeq {
    EulerSeq::parse(SEQS[r.below(SEQS.len())]).expect("valid sequence")
}

fn scale(r: &mut Reader) -> f64 {
    if r.flag() {
        PI / 180.0
    } else {
        1.0
    }
}

fuzz_target!(|data: &[u8]| {
    let (mut r, op, lay) = start(data);
    let n = lay.n;
    match op % 24 {
        0 => {
            // from_quat: unit output for finite non-zero input; zero norm is an error.
            let sf = r.flag();
            let q = r.elements(n, 4, lay.ragged);
            match run_unary(&lay, &q, 4, 4, &|a, o| rotation::from_quat_batch(a, o, sf)) {
                Some(out) => {
                    for (x, u) in q.chunks_exact(4).zip(out.chunks_exact(4)) {
                        assert!(x.iter().any(|&c| c != 0.0), "zero quaternion accepted");
                        if in_range(x, f64::MAX) {
                            assert_unit(u, 4e-15, "from_quat", x);
                        }
                    }
                }
                None if !lay.malformed(4) => {
                    assert!(
                        q.chunks_exact(4).any(|x| x.iter().all(|&c| c == 0.0)),
                        "error without a zero quaternion"
                    );
                }
                None => {}
            }
        }
        1 => {
            let (canonical, sf) = (r.flag(), r.flag());
            let q = r.elements(n, 4, lay.ragged);
            if let Some(out) = run_unary(&lay, &q, 4, 4, &|a, o| {
                rotation::to_quat_batch(a, o, canonical, sf)
            }) {
                for (x, y) in q.chunks_exact(4).zip(out.chunks_exact(4)) {
                    let y = if sf {
                        [y[1], y[2], y[3], y[0]]
                    } else {
                        [y[0], y[1], y[2], y[3]]
                    };
                    let neg = x.iter().zip(&y).all(|(a, b)| same(&[-a], &[*b]));
                    assert!(
                        same(x, &y) || (canonical && neg),
                        "export changed {x:?} to {y:?}"
                    );
                }
            }
        }
        2 => {
            let q = units(&r.elements(n, 4, lay.ragged));
            if let Some(m) = run_unary(&lay, &q, 4, 9, &|a, o| rotation::to_matrix_batch(a, o)) {
                for c in m.chunks_exact(9) {
                    for i in 0..3 {
                        for j in 0..3 {
                            let d: f64 = (0..3).map(|k| c[3 * i + k] * c[3 * j + k]).sum();
                            let e = if i == j { 1.0 } else { 0.0 };
                            assert!((d - e).abs() < 1e-14, "as_matrix not orthonormal: {c:?}");
                        }
                    }
                }
            }
        }
        3 => {
            let assume_valid = r.flag();
            let m = r.elements(n, 9, lay.ragged);
            let mut out = vec![0.0; lay.out_len(n, 4)];
            let res = rotation::from_matrix_batch(&m, &mut out, assume_valid);
            if lay.malformed(9) {
                assert!(res.is_err());
            } else if res.is_ok() && !assume_valid {
                check_unit_outputs(&m, 9, &out, 1e100, "from_matrix");
            } else if let Err(e) = res {
                assert!(matches!(e, Error::NonPositiveDeterminant { .. }), "{e:?}");
            }
        }
        4 => {
            let s = scale(&mut r);
            let v = r.elements(n, 3, lay.ragged);
            if let Some(out) =
                run_unary(&lay, &v, 3, 4, &|a, o| rotation::from_rotvec_batch(a, o, s))
            {
                check_unit_outputs(&v, 3, &out, 1e150, "from_rotvec");
            }
        }
        5 => {
            let s = scale(&mut r);
            let q = units(&r.elements(n, 4, lay.ragged));
            if let Some(out) = run_unary(&lay, &q, 4, 3, &|a, o| rotation::to_rotvec_batch(a, o, s))
            {
                for v in out.chunks_exact(3) {
                    let a = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    assert!(a <= (PI + 1e-12) * s, "rotvec angle {a} beyond pi");
                }
            }
        }
        6 => {
            let p = r.elements(n, 3, lay.ragged);
            if let Some(out) = run_unary(&lay, &p, 3, 4, &|a, o| rotation::from_mrp_batch(a, o)) {
                check_unit_outputs(&p, 3, &out, 1e100, "from_mrp");
            }
        }
        7 => {
            let q = units(&r.elements(n, 4, lay.ragged));
            if let Some(out) = run_unary(&lay, &q, 4, 3, &|a, o| rotation::to_mrp_batch(a, o)) {
                for p in out.chunks_exact(3) {
                    assert!(
                        (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() <= 1.0 + 1e-15,
                        "|mrp| > 1: {p:?}"
                    );
                }
            }
        }
        8 => {
            let (sq, s) = (seq(&mut r), scale(&mut r));
            let a = r.elements(n, sq.len, lay.ragged);
            if let Some(out) = run_unary(&lay, &a, sq.len, 4, &|x, o| {
                rotation::from_euler_batch(&sq, x, o, s)
            }) {
                check_unit_outputs(&a, sq.len, &out, f64::MAX, "from_euler");
            }
        }
        9 => {
            let (sq, s) = (seq(&mut r), scale(&mut r));
            let q = units(&r.elements(n, 4, lay.ragged));
            let mut out = vec![0.0; lay.out_len(n, 3)];
            match rotation::to_euler_batch(&sq, &q, &mut out, s) {
                Ok(locked) => {
                    assert!(sq.len == 3 && !lay.malformed(4) && locked <= n);
                    let tait_bryan = sq.axes[0] != sq.axes[2];
                    for a in out.chunks_exact(3) {
                        let a = [a[0] / s, a[1] / s, a[2] / s];
                        let lim = PI + 1e-12;
                        assert!(
                            a[0].abs() <= lim && a[2].abs() <= lim,
                            "outer Euler angle beyond pi: {a:?}"
                        );
                        if tait_bryan {
                            assert!(
                                a[1].abs() <= PI / 2.0 + 1e-12,
                                "middle angle beyond pi/2: {a:?}"
                            );
                        } else {
                            assert!(
                                a[1] >= -1e-12 && a[1] <= lim,
                                "middle angle outside [0, pi]: {a:?}"
                            );
                        }
                    }
                }
                Err(_) => assert!(sq.len != 3 || lay.malformed(4)),
            }
        }
        10 => {
            let k = 1 + r.below(3);
            let axes: Vec<[f64; 3]> = (0..k).map(|_| [r.f64(), r.f64(), r.f64()]).collect();
            let (extrinsic, s) = (r.flag(), scale(&mut r));
            let a = r.elements(n, k, lay.ragged);
            let mut out = vec![0.0; lay.out_len(n, 4)];
            if rotation::from_davenport_batch(&axes, extrinsic, &a, &mut out, s).is_ok() {
                assert!(!lay.malformed(k));
                if in_range(axes.as_flattened(), 1e100) {
                    check_unit_outputs(&a, k, &out, 1e15, "from_davenport");
                }
            }
            let q = units(&r.elements(n, 4, lay.ragged));
            let mut out = vec![0.0; lay.out_len(n, 3)];
            if let Ok(locked) = rotation::to_davenport_batch(&axes, extrinsic, &q, &mut out, s) {
                assert!(!lay.malformed(4) && k == 3 && locked <= n);
            }
        }
        11 | 12 | 13 | 15 => {
            // Binary kernels with broadcasting: each operand has 1 or n elements.
            let (na, nb) = match r.below(4) {
                0 => (1, n),
                1 => (n, 1),
                2 => (n, n),
                _ => (n, r.below(9)),
            };
            let p = units(&r.elements(na, 4, lay.ragged));
            let wb = if op % 24 == 13 { 3 } else { 4 };
            let b = r.elements(nb, wb, false);
            let b = if wb == 4 { units(&b) } else { b };
            let m = if na == 1 { nb } else { na };
            let wout = match op % 24 {
                11 => 4,
                13 => 3,
                _ => 1,
            };
            let mut out = vec![0.0; lay.out_len(m, wout)];
            let inverse = r.flag();
            let res = match op % 24 {
                11 => rotation::compose_batch(&p, &b, &mut out),
                13 => rotation::apply_batch(&p, &b, &mut out, inverse),
                _ => rotation::angle_between_batch(&p, &b, &mut out),
            };
            let compatible = na == nb || na == 1 || nb == 1;
            assert_eq!(
                res.is_ok(),
                compatible && !lay.malformed(4),
                "{na} against {nb} elements, layout {lay:?}"
            );
            if res.is_ok() {
                match op % 24 {
                    11 => {
                        for q in out.chunks_exact(4) {
                            assert_unit(q, 4e-15, "compose", &p);
                        }
                    }
                    13 => {
                        for (i, y) in out.chunks_exact(3).enumerate() {
                            let x = if nb == 1 {
                                &b[..3]
                            } else {
                                &b[3 * i..3 * i + 3]
                            };
                            if in_range(x, 1e150) {
                                let (nx, ny) = (
                                    x.iter().map(|c| c * c).sum::<f64>().sqrt(),
                                    y.iter().map(|c| c * c).sum::<f64>().sqrt(),
                                );
                                assert!(
                                    (nx - ny).abs() <= 1e-14 * nx,
                                    "apply changed a length: {x:?} -> {y:?}"
                                );
                            }
                        }
                    }
                    _ => {
                        for a in &out {
                            assert!((0.0..=PI).contains(a), "angle {a} outside [0, pi]");
                        }
                    }
                }
            }
        }
        14 => {
            let q = r.elements(n, 4, lay.ragged);
            if let Some(out) = run_unary(&lay, &q, 4, 4, &|a, o| rotation::inv_batch(a, o)) {
                for (x, y) in q.chunks_exact(4).zip(out.chunks_exact(4)) {
                    assert!(
                        same(&[-x[0], -x[1], -x[2], x[3]], y),
                        "inv of {x:?} is {y:?}"
                    );
                }
            }
            if let Some(out) = run_unary(&lay, &units(&q), 4, 1, &|a, o| {
                rotation::magnitude_batch(a, o)
            }) {
                assert!(
                    out.iter().all(|a| (0.0..=PI).contains(a)),
                    "magnitude outside [0, pi]: {out:?}"
                );
            }
        }
        16 => {
            let e = r.f64();
            let q = units(&r.elements(n, 4, lay.ragged));
            if let Some(out) = run_unary(&lay, &q, 4, 4, &|a, o| rotation::pow_batch(a, o, e)) {
                if in_range(&[e], 1e6) {
                    check_unit_outputs(&q, 4, &out, 1.0, "pow");
                }
            }
        }
        17 => {
            let k = r.below(5);
            let groups = r.below(4);
            let q = r.elements(groups * k, 4, lay.ragged);
            let w = if r.flag() {
                Some(r.f64s(groups * k + lay.bad_out as usize))
            } else {
                None
            };
            let mut out = vec![0.0; 4 * groups];
            if rotation::mean_batch(&q, w.as_deref(), k, &mut out).is_ok() {
                assert!(k > 0 && !lay.ragged && !(lay.bad_out && w.is_some()));
                let finite_weights = w
                    .as_ref()
                    .is_none_or(|w| w.iter().all(|x| x.is_finite() && *x > 1e-100 && *x < 1e100));
                if finite_weights {
                    let uq = units(&q);
                    if same(&uq, &q) {
                        for m in out.chunks_exact(4) {
                            assert_unit(m, 1e-12, "mean", &q);
                        }
                    }
                }
            }
        }
        19 => {
            // The unary general-quaternion kernels: no panic; errors only for malformed
            // lengths or a zero quaternion (inv, normalize, log).
            let q = r.elements(n, 4, lay.ragged);
            let kernels: [(Unary, usize, bool); 6] = [
                (&|a, o| quaternion::conj_batch(a, o), 4, false),
                (&|a, o| quaternion::inv_batch(a, o), 4, true),
                (&|a, o| quaternion::norm_batch(a, o), 1, false),
                (&|a, o| quaternion::normalize_batch(a, o), 4, true),
                (&|a, o| quaternion::exp_batch(a, o), 4, false),
                (&|a, o| quaternion::log_batch(a, o), 4, true),
            ];
            let has_zero = q.chunks_exact(4).any(|x| x.iter().all(|&c| c == 0.0));
            for (kernel, wout, zero_fails) in kernels {
                let res = run_unary(&lay, &q, 4, wout, kernel);
                if !lay.malformed(4) {
                    assert_eq!(res.is_none(), zero_fails && has_zero, "zero quaternion");
                }
            }
        }
        20 | 21 => {
            // Binary general-quaternion kernels with broadcasting.
            let (na, nb) = if r.flag() { (1, n) } else { (n, n) };
            let p = r.elements(na, 4, lay.ragged);
            let (wb, wout) = if op % 24 == 20 { (4, 4) } else { (3, 3) };
            let b = r.elements(nb, wb, false);
            let m = if na == 1 { nb } else { na };
            let mut out = vec![0.0; lay.out_len(m, wout)];
            let res = if op % 24 == 20 {
                quaternion::mul_batch(&p, &b, &mut out)
            } else {
                quaternion::rotate_batch(&p, &b, &mut out)
            };
            let zero = p.chunks_exact(4).any(|x| x.iter().all(|&c| c == 0.0));
            if !lay.malformed(4) && !(op % 24 == 21 && zero) {
                assert!(res.is_ok(), "{res:?}");
            }
            let t = r.f64s(na);
            let mut out = vec![0.0; lay.out_len(na, 4)];
            let res = quaternion::pow_batch(&p, &t, &mut out);
            if !lay.malformed(4) && !zero {
                assert!(res.is_ok(), "{res:?}");
            }
        }
        22 => {
            // vector kernels: vee inverts skew; rotation_between gives unit quaternions
            let v = r.elements(n, 3, lay.ragged);
            if let Some(m) = run_unary(&lay, &v, 3, 9, &|a, o| vector::skew_batch(a, o)) {
                let mut back = vec![0.0; v.len()];
                vector::vee_batch(&m, &mut back).expect("vee of skew");
                assert!(
                    back.iter()
                        .zip(&v)
                        .all(|(x, y)| x == y || !(y.abs() <= f64::MAX / 2.0)),
                    "vee(skew(v)) != v"
                );
            }
            let b = r.elements(n, 3, false);
            let mut out = vec![0.0; lay.out_len(n, 4)];
            if vector::rotation_between_batch(&v, &b, &mut out).is_ok() {
                let pairs = v.chunks_exact(3).zip(b.chunks_exact(3));
                for ((x, y), q) in pairs.zip(out.chunks_exact(4)) {
                    if in_range(x, 1e300) && in_range(y, 1e300) {
                        assert_unit(q, 4e-15, "rotation_between", x);
                    }
                }
            }
        }
        23 => {
            let k = r.elements(n, 4, lay.ragged);
            let v = r.elements(n, 3, false);
            let mut out = vec![0.0; lay.out_len(n, 3)];
            let res = rotvec::rodrigues_batch(&k, &v, &mut out);
            let zero = k.chunks_exact(4).any(|x| x[..3].iter().all(|&c| c == 0.0));
            if !lay.malformed(4) && !zero {
                assert!(res.is_ok(), "{res:?}");
            }
        }
        _ => {
            let nl = r.below(4);
            let nr = r.below(4);
            let left: Vec<[f64; 4]> = units(&r.f64s(4 * nl))
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect();
            let right: Vec<[f64; 4]> = units(&r.f64s(4 * nr))
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect();
            let q = units(&r.elements(n, 4, lay.ragged));
            let m = q.len() / 4;
            let mut out = vec![0.0; lay.out_len(m, 4)];
            let (mut li, mut ri) = (vec![0i64; m], vec![0i64; m]);
            if rotation::reduce_batch(&q, &left, &right, &mut out, &mut li, &mut ri).is_ok() {
                assert!(!lay.malformed(4));
                for (i, q) in out.chunks_exact(4).enumerate() {
                    assert_unit(q, 1e-14, "reduce", &[]);
                    assert!(
                        li[i] >= 0
                            && (li[i] as usize) < nl.max(1)
                            && ri[i] >= 0
                            && (ri[i] as usize) < nr.max(1)
                    );
                }
            }
        }
    }
});
