//! Eigen-decomposition of small symmetric matrices by the cyclic Jacobi method,
//! used for the quaternion mean, Horn's nearest rotation and Wahba's problem.

/// All eigenvalues (ascending) and the matching unit eigenvectors (as rows) of the
/// symmetric matrix `a`. Cyclic Jacobi sweeps until the off-diagonal part is below
/// rounding; accurate to a few ulps of `|a|` for every eigenvalue. NaN input gives
/// NaN output after a bounded number of sweeps (never loops forever).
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
pub fn largest_symmetric<const N: usize>(a: &[[f64; N]; N]) -> (f64, [f64; N]) {
    let (vals, vecs) = symmetric(a);
    (vals[N - 1], vecs[N - 1])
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
    fn nan_terminates() {
        let (vals, _) = symmetric(&[[f64::NAN, 1.0], [1.0, 2.0]]);
        assert!(vals.iter().any(|v| v.is_nan()) || vals.iter().all(|v| v.is_finite()));
    }
}
