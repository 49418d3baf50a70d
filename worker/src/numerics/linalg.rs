//! Small dense symmetric positive-definite algebra for normal equations (the relaxation fits'
//! four parameters, chapter 9's three-parameter fits): Cholesky factorisation, solve and
//! inverse of an N×N matrix, scaled to unit diagonal first so that the singularity test is
//! independent of the parameters' units. (Kept here rather than taken from a linear-algebra
//! crate: two fixed-size solves of at most 4×4 do not pay for a dozen dependencies.)

/// An N×N matrix, row major.
pub(crate) type Mat<const N: usize> = [[f64; N]; N];

/// Cholesky factor L (lower) of a symmetric matrix `a`, or `None` when a pivot falls below
/// `min_pivot` (relative to a unit diagonal, i.e. `a` should be scaled first).
fn cholesky<const N: usize>(a: &Mat<N>, min_pivot: f64) -> Option<Mat<N>> {
    let mut l = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if !(s > min_pivot) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// Solve L Lᵀ x = b.
fn cholesky_solve<const N: usize>(l: &Mat<N>, b: &[f64; N]) -> [f64; N] {
    let mut z = [0.0; N];
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * z[k];
        }
        z[i] = s / l[i][i];
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let mut s = z[i];
        for k in i + 1..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x
}

/// Diagonal scaling d_i = 1/√a_ii, or `None` if a diagonal entry is not positive and finite.
fn unit_diagonal<const N: usize>(a: &Mat<N>) -> Option<[f64; N]> {
    let mut d = [0.0; N];
    for i in 0..N {
        if !(a[i][i] > 0.0 && a[i][i].is_finite()) {
            return None;
        }
        d[i] = 1.0 / a[i][i].sqrt();
    }
    Some(d)
}

/// x with a x = b for symmetric positive-definite `a`, or `None` if `a` is numerically
/// singular (a pivot of the unit-diagonal form below `min_pivot`).
pub(crate) fn spd_solve<const N: usize>(
    a: &Mat<N>,
    b: &[f64; N],
    min_pivot: f64,
) -> Option<[f64; N]> {
    let d = unit_diagonal(a)?;
    let mut s = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            s[i][j] = a[i][j] * d[i] * d[j];
        }
    }
    let l = cholesky(&s, min_pivot)?;
    let mut bs = [0.0; N];
    for i in 0..N {
        bs[i] = b[i] * d[i];
    }
    let y = cholesky_solve(&l, &bs);
    let mut x = [0.0; N];
    for i in 0..N {
        x[i] = y[i] * d[i];
    }
    Some(x)
}

/// The inverse of symmetric positive-definite `a`, or `None` if it is numerically singular.
pub(crate) fn spd_inverse<const N: usize>(a: &Mat<N>, min_pivot: f64) -> Option<Mat<N>> {
    let mut inv = [[0.0; N]; N];
    for j in 0..N {
        let mut e = [0.0; N];
        e[j] = 1.0;
        let col = spd_solve(a, &e, min_pivot)?;
        for i in 0..N {
            inv[i][j] = col[i];
        }
    }
    // symmetrise against rounding
    for i in 0..N {
        for j in 0..i {
            let m = 0.5 * (inv[i][j] + inv[j][i]);
            inv[i][j] = m;
            inv[j][i] = m;
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: usize = 4;

    #[test]
    fn inverse_of_a_badly_scaled_spd_matrix() {
        // A = D M D with M well conditioned and D spanning 12 decades
        let m = [
            [4.0, 1.0, 0.5, 0.2],
            [1.0, 3.0, 0.3, 0.1],
            [0.5, 0.3, 2.0, 0.4],
            [0.2, 0.1, 0.4, 1.0],
        ];
        let d = [1e6, 1.0, 1e-6, 1e3];
        let mut a = [[0.0; K]; K];
        for i in 0..K {
            for j in 0..K {
                a[i][j] = d[i] * m[i][j] * d[j];
            }
        }
        let inv = spd_inverse(&a, 1e-14).expect("not singular");
        for i in 0..K {
            for j in 0..K {
                let mut s = 0.0;
                for k in 0..K {
                    s += a[i][k] * inv[k][j];
                }
                // (A A⁻¹)_ij = δ_ij; an off-diagonal entry's rounding scales with d_i/d_j
                let s = s * d[j] / d[i];
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((s - want).abs() < 1e-12, "(A A⁻¹)[{i}][{j}]·d_j/d_i = {s}");
            }
        }
    }

    #[test]
    fn singular_matrix_is_detected() {
        let mut a = [[1.0; K]; K];
        a[3][3] = 2.0;
        assert!(spd_inverse(&a, 1e-14).is_none());
    }
}
