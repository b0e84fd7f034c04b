//! The interpolation, rigid-transform and forward-kinematics kernels (the batch entry
//! points the bindings call) on arbitrary numbers, lengths and flags. Checks: no
//! panic or hang; malformed lengths are errors; documented properties for finite
//! input (unit rotations, exact endpoints, the three slerp evaluators agree bit for
//! bit, round trips).
#![no_main]

use kinemath::interpolation::{self as interp, RotationSplineTable, SlerpTable, SplineOrder};
use kinemath::{rigid, skeleton};
use kinemath_fuzz::{assert_unit, in_range, same, start, units, Reader};
use libfuzzer_sys::fuzz_target;

/// Transforms (7 numbers: unit quaternion, translation) from arbitrary numbers.
fn transforms(r: &mut Reader, n: usize, ragged: bool) -> Vec<f64> {
    let raw = r.elements(n, 7, ragged);
    let mut out = Vec::with_capacity(raw.len());
    for c in raw.chunks(7) {
        if c.len() == 7 {
            out.extend(units(&c[..4]));
            out.extend_from_slice(&c[4..]);
        } else {
            out.extend_from_slice(c);
        }
    }
    out
}

/// Strictly increasing times from arbitrary numbers (positive steps), unless `raw`.
fn times(r: &mut Reader, n: usize, raw: bool) -> Vec<f64> {
    let v = r.f64s(n);
    if raw {
        return v;
    }
    let mut t = Vec::with_capacity(n);
    let mut acc = v.first().copied().unwrap_or(0.0);
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            acc += x.abs().max(1e-3);
        }
        t.push(acc);
    }
    t
}

fn quat_unit_rows(out: &[f64], width: usize, tol: f64, what: &str) {
    for c in out.chunks_exact(width) {
        if in_range(&c[..4], f64::MAX) {
            assert_unit(&c[..4], tol, what, c);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let (mut r, op, lay) = start(data);
    let n = lay.n;
    match op % 8 {
        0 => {
            // The pairwise interpolations, broadcast over 0, 1 or n elements each.
            let mut count = || match r.below(4) {
                0 => 1,
                1 => n,
                2 => 0,
                _ => r.below(9),
            };
            let (na, nb, nt) = (count(), count(), count());
            let kind = r.below(7);
            let w = if kind == 0 {
                3
            } else if kind == 6 {
                9
            } else {
                4
            };
            let a = r.elements(na, w, lay.ragged);
            let b = r.elements(nb, w, false);
            let (a, b) = if w == 4 {
                (units(&a), units(&b))
            } else {
                (a, b)
            };
            let t = r.f64s(nt);
            let m = if na == 0 || nb == 0 || nt == 0 {
                0
            } else {
                na.max(nb).max(nt)
            };
            let mut out = vec![0.0; lay.out_len(m, w)];
            let shortest = r.flag();
            let res = match kind {
                0 => interp::lerp_batch(&a, &b, &t, &mut out),
                1 => interp::quat_lerp_batch(&a, &b, &t, &mut out),
                2 => interp::nlerp_batch(&a, &b, &t, &mut out, shortest),
                3 => interp::slerp_batch(&a, &b, &t, &mut out, shortest),
                4 => interp::rotvec_lerp_batch(&a, &b, &t, &mut out),
                5 => interp::rotvec_offset_batch(&a, &b, &t, &mut out),
                _ => interp::matrix_lerp_batch(&a, &b, &t, &mut out),
            };
            let compatible = [na, nb, nt].iter().all(|&k| k == m || k == 1);
            assert_eq!(
                res.is_ok(),
                compatible && !lay.malformed(w),
                "{na}, {nb}, {nt} elements, {lay:?}"
            );
            if res.is_err() {
                return;
            }
            for i in 0..m {
                let pick = |v: &[f64], k: usize, w: usize| {
                    if k == 1 {
                        v[..w].to_vec()
                    } else {
                        v[i * w..(i + 1) * w].to_vec()
                    }
                };
                let (x, y, s) = (pick(&a, na, w), pick(&b, nb, w), pick(&t, nt, 1)[0]);
                let o = &out[i * w..(i + 1) * w];
                if kind == 0 && in_range(&x, 1e300) && in_range(&y, 1e300) {
                    // Equal as numbers: `-0 + 0 * (b - a)` is +0 (as numpy's lerp).
                    if s == 0.0 {
                        assert!(o == &x[..], "lerp at t = 0 is not a: {o:?} vs {x:?}");
                    } else if s == 1.0 {
                        assert!(o == &y[..], "lerp at t = 1 is not b: {o:?} vs {y:?}");
                    }
                }
                if (2..=5).contains(&kind) && in_range(&[s], 1e6) {
                    assert_unit(
                        o,
                        1e-13,
                        "quaternion interpolation",
                        &[x, y, vec![s]].concat(),
                    );
                }
            }
        }
        1 => {
            // Slerp: the table, the table over a caller buffer and the one-shot
            // evaluation give the same bits; queries out of range are errors.
            let k = r.below(7);
            let raw = r.byte() & 0x0f == 0x0f;
            let ts = times(&mut r, k, raw);
            let q = units(&r.elements(k, 4, lay.ragged));
            let nq = n + r.below(3);
            let lo = ts.first().copied().unwrap_or(0.0);
            let hi = ts.last().copied().unwrap_or(0.0);
            let query: Vec<f64> = (0..nq)
                .map(|_| match r.below(4) {
                    0 => r.f64(),
                    1 => lo + (hi - lo) * (r.byte() as f64 / 255.0),
                    2 => ts.get(r.below(k.max(1))).copied().unwrap_or(0.0),
                    _ => hi,
                })
                .collect();
            let table = SlerpTable::new(&ts, &q);
            let mut out1 = vec![0.0; lay.out_len(nq, 4)];
            let one_shot = interp::slerp_keyframes(&ts, &q, &query, &mut out1);
            match &table {
                Err(_) => assert!(one_shot.is_err()),
                Ok(tab) => {
                    let mut out2 = vec![0.0; lay.out_len(nq, 4)];
                    let via_table = tab.eval(&query, &mut out2);
                    let mut buf = vec![0.0; interp::SLERP_RECORD * ts.len()];
                    interp::slerp_table_build(&ts, &q, &mut buf).expect("table over a buffer");
                    let bins = interp::slerp_table_index(&buf);
                    let mut out3 = vec![0.0; lay.out_len(nq, 4)];
                    let via_buf = interp::slerp_table_eval(&buf, &ts, &bins, &query, &mut out3);
                    let mut out4 = vec![0.0; lay.out_len(nq, 4)];
                    let no_index = interp::slerp_table_eval(&buf, &ts, &[], &query, &mut out4);
                    assert_eq!(one_shot.is_ok(), via_table.is_ok());
                    assert_eq!(one_shot.is_ok(), via_buf.is_ok());
                    assert_eq!(one_shot.is_ok(), no_index.is_ok());
                    let inside = query.iter().all(|&x| x >= lo && x <= hi);
                    assert_eq!(
                        one_shot.is_ok(),
                        inside && !lay.malformed(4),
                        "queries {query:?} in [{lo}, {hi}]"
                    );
                    if one_shot.is_ok() {
                        assert!(
                            same(&out1, &out2) && same(&out1, &out3) && same(&out1, &out4),
                            "slerp evaluators disagree"
                        );
                        quat_unit_rows(&out1, 4, 1e-14, "slerp");
                    }
                }
            }
        }
        2 => {
            // The rotation spline: fit, then evaluate rotations, rates, accelerations.
            let k = r.below(7);
            let raw = r.byte() & 0x0f == 0x0f;
            let ts = times(&mut r, k, raw);
            let q = units(&r.elements(k, 4, lay.ragged));
            let order = r.below(4);
            let query = r.f64s(n);
            if let Ok(s) = RotationSplineTable::new(&ts, &q) {
                assert!(!lay.ragged && k >= 2);
                let w = if order == 0 { 4 } else { 3 };
                let mut out = vec![0.0; lay.out_len(n, w)];
                let res = SplineOrder::from_index(order as i64)
                    .and_then(|o| s.eval(&query, o, &mut out));
                assert_eq!(
                    res.is_ok(),
                    order < 3 && !lay.bad_out,
                    "spline order {order}, {lay:?}"
                );
                if res.is_ok()
                    && order == 0
                    && in_range(&ts, 1e6)
                    && ts.windows(2).all(|p| p[1] - p[0] > 1e-2)
                {
                    for (x, o) in query.iter().zip(out.chunks_exact(4)) {
                        if x.is_finite() && *x >= ts[0] && *x <= ts[k - 1] {
                            assert_unit(o, 1e-12, "spline", &[&[*x], &ts[..], &q[..]].concat());
                        }
                    }
                }
            }
        }
        3 => {
            let q = units(&r.elements(n, 4, lay.ragged));
            let dt = r.f64();
            let m = (q.len() / 4).saturating_sub(1);
            let mut out = vec![0.0; m + lay.bad_out as usize];
            if interp::angular_speed(&q, dt, &mut out).is_ok() {
                assert!(!lay.malformed(4) && dt > 0.0 && dt.is_finite());
                assert!(
                    out.iter()
                        .all(|&s| s >= 0.0 && s <= std::f64::consts::PI / dt * (1.0 + 1e-15)),
                    "speeds {out:?}"
                );
            }
        }
        4 => {
            // Rigid transforms: unary kernels and round trips.
            let a = transforms(&mut r, n, lay.ragged);
            let m = a.len() / 7;
            let bad = lay.bad_out as usize;
            let mut o7 = vec![0.0; 7 * m + bad];
            let ok = rigid::inv_batch(&a, &mut o7).is_ok();
            assert_eq!(ok, !lay.malformed(7));
            if !ok {
                return;
            }
            quat_unit_rows(&o7, 7, 1e-15, "inverse");
            let mut mat = vec![0.0; 16 * m];
            rigid::to_matrix_batch(&a, &mut mat).expect("to_matrix");
            let mut back = vec![0.0; 7 * m];
            let tol = r.f64();
            if rigid::from_matrix_batch(&mat, &mut back, tol).is_ok() {
                quat_unit_rows(&back, 7, 1e-14, "from_matrix");
            }
            let mut e = vec![0.0; 6 * m];
            rigid::to_exp_coords_batch(&a, &mut e).expect("to_exp_coords");
            rigid::from_exp_coords_batch(&e, &mut o7).expect("from_exp_coords");
            quat_unit_rows(&o7, 7, 1e-14, "exp round trip");
            let sf = r.flag();
            let mut dq = vec![0.0; 8 * m];
            rigid::to_dual_quat_batch(&a, &mut dq, sf).expect("to_dual_quat");
            let mut dqn = vec![0.0; 8 * m];
            rigid::normalize_dual_quat_batch(&dq, &mut dqn, sf).expect("normalize_dual_quat");
            rigid::from_dual_quat_batch(&dqn, &mut o7, sf).expect("from_dual_quat");
            for (x, y) in a.chunks_exact(7).zip(o7.chunks_exact(7)) {
                if in_range(&x[4..], 1e100) {
                    let scale = 1.0 + x[4..].iter().fold(0.0f64, |s, v| s.max(v.abs()));
                    for c in 4..7 {
                        assert!(
                            (x[c] - y[c]).abs() <= 1e-12 * scale,
                            "dual quaternion round trip: {x:?} -> {y:?}"
                        );
                    }
                }
            }
            let p = r.f64();
            rigid::pow_batch(&a, &mut o7, p).expect("pow");
            if in_range(&[p], 1e6) && in_range(&a, 1e100) {
                quat_unit_rows(&o7, 7, 1e-12, "pow");
            }
        }
        5 => {
            // Rigid transforms: binary and interpolation kernels with broadcasting.
            let nb = match r.below(3) {
                0 => 1,
                1 => n,
                _ => r.below(9),
            };
            let a = transforms(&mut r, n, lay.ragged);
            let b = transforms(&mut r, nb, false);
            let v = r.elements(nb, 3, false);
            let t = r.f64s(nb);
            let m = if n == 1 { nb } else { n };
            let compatible = n == nb || n == 1 || nb == 1;
            let mut o7 = vec![0.0; lay.out_len(m, 7)];
            let res = rigid::compose_batch(&a, &b, &mut o7);
            assert_eq!(res.is_ok(), compatible && !lay.malformed(7));
            if res.is_ok() {
                quat_unit_rows(&o7, 7, 1e-14, "rigid compose");
            }
            let mut o3 = vec![0.0; lay.out_len(m, 3)];
            let inverse = r.flag();
            assert_eq!(
                rigid::apply_batch(&a, &v, &mut o3, inverse).is_ok(),
                compatible && !lay.malformed(7)
            );
            let mut oc = vec![0.0; lay.out_len(m, 7)];
            let _ = rigid::from_components_batch(&v, &a[..a.len() / 7 * 4], &mut oc);
            let mm = if n == 0 || nb == 0 { 0 } else { n.max(nb) };
            let mut oi = vec![0.0; lay.out_len(mm, 7)];
            let res = if r.flag() {
                rigid::sclerp_batch(&a, &b, &t, &mut oi)
            } else {
                rigid::decoupled_lerp_batch(&a, &b, &t, &mut oi)
            };
            if res.is_ok() {
                assert!(!lay.malformed(7));
                for (i, o) in oi.chunks_exact(7).enumerate() {
                    let s = t[if nb == 1 { 0 } else { i }];
                    if in_range(&[s], 1e3) && in_range(&a, 1e100) && in_range(&b, 1e100) {
                        let (x, y) = (&a[7 * (i % n.max(1))..][..7], &b[7 * if nb == 1 { 0 } else { i }..][..7]);
                        assert_unit(&o[..4], 1e-12, "rigid interpolation", &[&[s], x, y].concat());
                    }
                }
            }
        }
        _ => {
            // Forward kinematics and its inverse, on arbitrary parent arrays.
            let j = r.below(6);
            let parents: Vec<i64> = (0..j)
                .map(|i| {
                    if r.flag() {
                        -1
                    } else {
                        r.below(i + 2) as i64 - 1 + (r.byte() == 255) as i64 * 7
                    }
                })
                .collect();
            let frames = r.below(4);
            let offsets = r.f64s(3 * j);
            let rot = units(&r.elements(frames * j, 4, lay.ragged));
            let trans = if r.flag() {
                Some(r.f64s(3 * j * frames))
            } else {
                None
            };
            let mut pos = vec![0.0; lay.out_len(frames * j, 3)];
            let mut grot = vec![0.0; 4 * frames * j];
            let valid_parents = skeleton::check_parents(&parents).is_ok();
            let res = skeleton::forward_kinematics(
                &parents,
                &offsets,
                &rot,
                trans.as_deref(),
                &mut pos,
                &mut grot,
            );
            if !valid_parents {
                assert!(res.is_err());
                return;
            }
            if res.is_err() || j == 0 {
                return;
            }
            assert!(!lay.malformed(4));
            quat_unit_rows(&grot, 4, 1e-14 * (j as f64 + 1.0), "fk rotation");
            let mut lr = vec![0.0; 4 * frames * j];
            let mut lt = vec![0.0; 3 * frames * j];
            skeleton::local_from_global(&parents, &pos, &grot, &mut lr, &mut lt)
                .expect("inverse of fk");
            for (x, y) in rot.chunks_exact(4).zip(lr.chunks_exact(4)) {
                let d = (x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>().abs() - 1.0).abs();
                assert!(d < 1e-12, "inverse kinematics of fk: {x:?} -> {y:?}");
            }
        }
    }
});
