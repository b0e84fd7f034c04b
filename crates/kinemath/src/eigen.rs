//! Eigen-decomposition of small symmetric matrices by the cyclic Jacobi method,
//! used for the quaternion mean, Horn's nearest rotation and Wahba's problem.

/// All eigenvalues (ascending) and the matching unit eigenvectors (as rows) of the
/// symmetric matrix `a`. Cyclic Jacobi sweeps until the off-diagonal part is below
/// rounding; accurate to a few ulps of `|a|` for every eigenvalue. NaN input gives
/// NaN output after a bounded number of sweeps (never loops forever).
#[must_use]
#[allow(
    clippy::needless_range_loop,
    clippy::neg_cmp_op_on_partial_ord,
    reason = "Jacobi rotations address rows and columns p, q by index; `!(off > ..)` stops on NaN"
)]
pub fn symmetric<const N: usize>(a: &[[f64; N]; N]) -> ([f64; N], [[f64; N]; N]) {
    let mut m = *a;
    let mut v = [[0.0; N]; N];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..64 {
        let mut off = 0.0;
        let mut diag = 0.0;
        for i in 0..N {
            diag += m[i][i] * m[i][i];
            for j in (i + 1)..N {
                off += m[i][j] * m[i][j];
            }
        }
        if !(off > 1e-36 * diag) || !off.is_finite() {
            break;
        }
        for p in 0..N {
            for q in (p + 1)..N {
                let apq = m[p][q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (m[q][q] - m[p][p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..N {
                    let mkp = m[k][p];
                    let mkq = m[k][q];
                    m[k][p] = c * mkp - s * mkq;
                    m[k][q] = s * mkp + c * mkq;
                }
                for k in 0..N {
                    let mpk = m[p][k];
                    let mqk = m[q][k];
                    m[p][k] = c * mpk - s * mqk;
                    m[q][k] = s * mpk + c * mqk;
                }
                for row in v.iter_mut() {
                    let vkp = row[p];
                    let vkq = row[q];
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    // Columns of v are eigenvectors; sort ascending by eigenvalue.
    let mut idx: [usize; N] = [0; N];
    for (i, x) in idx.iter_mut().enumerate() {
        *x = i;
    }
    idx.sort_by(|&i, &j| m[i][i].partial_cmp(&m[j][j]).unwrap_or(std::cmp::Ordering::Equal));
    let mut vals = [0.0; N];
    let mut vecs = [[0.0; N]; N];
    for (r, &i) in idx.iter().enumerate() {
        vals[r] = m[i][i];
        for k in 0..N {
            vecs[r][k] = v[k][i];
        }
    }
    (vals, vecs)
}

/// The largest eigenvalue of a symmetric matrix and its unit eigenvector.
#[must_use]
pub fn largest_symmetric<const N: usize>(a: &[[f64; N]; N]) -> (f64, [f64; N]) {
    let (vals, vecs) = symmetric(a);
    (vals[N - 1], vecs[N - 1])
}

/// The singular value decomposition `a = U diag(s) V^T` of a 3x3 matrix by one-sided
/// (Hestenes) Jacobi: plane rotations of the columns of `a` until they are mutually
/// orthogonal to rounding (`|w_p . w_q| <= eps |w_p| |w_q|`), accumulated in `V`.
/// Returns `(U, s, V)` with `s` descending and non-negative and `U`, `V` orthogonal;
/// where a singular value is zero the matching column of `U` completes an orthonormal
/// basis. Unlike an eigen-decomposition of `a^T a`, small singular values keep their
/// relative accuracy (no squaring), and singular vectors are accurate for matrices
/// whose columns differ greatly in size (heavily weighted vector pairs).
#[must_use]
pub fn svd3(a: &[[f64; 3]; 3]) -> ([[f64; 3]; 3], [f64; 3], [[f64; 3]; 3]) {
    let col = |m: &[[f64; 3]; 3], j: usize| [m[0][j], m[1][j], m[2][j]];
    let dot = |x: &[f64; 3], y: &[f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let mut w = *a;
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..64 {
        let mut rotated = false;
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let (wp, wq) = (col(&w, p), col(&w, q));
            let (alpha, beta, gamma) = (dot(&wp, &wp), dot(&wq, &wq), dot(&wp, &wq));
            // converged pair (NaN counts as converged: never loops on NaN input)
            let tol = f64::EPSILON * (alpha.sqrt() * beta.sqrt());
            if gamma.abs().partial_cmp(&tol) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            rotated = true;
            let zeta = (beta - alpha) / (2.0 * gamma);
            let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = c * t;
            for m in [&mut w, &mut v] {
                for row in m.iter_mut() {
                    let (x, y) = (row[p], row[q]);
                    row[p] = c * x - s * y;
                    row[q] = s * x + c * y;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let norms = [0, 1, 2].map(|j| crate::fastmath::norm(&col(&w, j)));
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| norms[j].partial_cmp(&norms[i]).unwrap_or(std::cmp::Ordering::Equal));
    let mut u = [[0.0; 3]; 3];
    let mut vs = [[0.0; 3]; 3];
    let mut sv = [0.0; 3];
    let mut ucols: [[f64; 3]; 3] = [[0.0; 3]; 3];
    for (k, &j) in order.iter().enumerate() {
        sv[k] = norms[j];
        let wj = col(&w, j);
        // A column of the size of rounding (a rank-deficient `a`, such as the matrix of
        // coplanar vectors) is not orthogonal to the others, however small: `U` is made
        // orthonormal here. The second column loses its part along the first (a change
        // of rounding size for a column Jacobi made orthogonal), the third is their cross
        // product with the sign of `w_j`, which leaves `U diag(s) V^T` unchanged.
        ucols[k] = match k {
            0 => match crate::vector::normalize_flagged(&wj) {
                (_, true) => [1.0, 0.0, 0.0],
                (d, false) => d,
            },
            1 => {
                let along = dot(&wj, &ucols[0]);
                let rest = crate::vector::sub(&wj, &crate::vector::scale(&ucols[0], along));
                match crate::vector::normalize_flagged(&rest) {
                    (_, true) => crate::vector::perpendicular(&ucols[0]),
                    (d, false) => d,
                }
            }
            _ => {
                let c = crate::vector::cross(&ucols[0], &ucols[1]);
                if dot(&c, &wj) < 0.0 {
                    c.map(|x| -x)
                } else {
                    c
                }
            }
        };
        for r in 0..3 {
            vs[r][k] = v[r][j];
        }
    }
    for r in 0..3 {
        for k in 0..3 {
            u[r][k] = ucols[k][r];
        }
    }
    (u, sv, vs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonalizes_known_matrix() {
        // eigenvalues of [[2,1],[1,2]] are 1 and 3
        let (vals, vecs) = symmetric(&[[2.0, 1.0], [1.0, 2.0]]);
        assert!((vals[0] - 1.0).abs() < 1e-15 && (vals[1] - 3.0).abs() < 1e-15);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((vecs[1][0].abs() - s).abs() < 1e-15);
    }

    #[test]
    fn svd3_reconstructs_graded_matrix() {
        // columns of very different sizes: U diag(s) V^T == a to rounding of each column
        let a =
            [[1e10 * 0.99999999995, 0.0, 0.0], [1e10 * 1e-5, 1.0, 0.0], [1e10 * 1e-5, 0.0, 0.0]];
        let (u, s, v) = svd3(&a);
        for r in 0..3 {
            for c in 0..3 {
                let x: f64 = (0..3).map(|k| u[r][k] * s[k] * v[c][k]).sum();
                assert!(
                    (x - a[r][c]).abs()
                        <= 1e-15 * (1.0 + a[r][c].abs()) + 1e-16 * 1e10 * (c == 0) as u8 as f64,
                    "{r} {c}: {x} vs {}",
                    a[r][c]
                );
            }
        }
        assert!(s[0] >= s[1] && s[1] >= s[2] && s[2] == 0.0);
        assert!((s[1] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn svd3_of_coplanar_columns_has_orthogonal_u() {
        // `a` with a zero last row (the Wahba matrix of vectors in the plane z = 0): the
        // zero singular value's column of `U` must still complete an orthonormal basis
        let a = [[0.0213, -0.0117, 0.0083], [-0.0004, 0.0309, -0.0021], [0.0, 0.0, 0.0]];
        let (u, s, v) = svd3(&a);
        for p in 0..3 {
            for q in 0..3 {
                let g: f64 = (0..3).map(|r| u[r][p] * u[r][q]).sum();
                assert!((g - (p == q) as u8 as f64).abs() < 1e-15, "U^T U [{p}][{q}] = {g}");
                let x: f64 = (0..3).map(|k| u[p][k] * s[k] * v[q][k]).sum();
                assert!((x - a[p][q]).abs() < 1e-17, "{p} {q}: {x} vs {}", a[p][q]);
            }
        }
        assert!(s[2] < 1e-17 && (u[2][2].abs() - 1.0).abs() < 1e-15, "{s:?} {u:?}");
    }

    #[test]
    fn nan_terminates() {
        let (vals, _) = symmetric(&[[f64::NAN, 1.0], [1.0, 2.0]]);
        assert!(vals.iter().any(|v| v.is_nan()) || vals.iter().all(|v| v.is_finite()));
    }
}
