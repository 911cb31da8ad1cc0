//! Linear stability of an equilibrium: eigenvalues, eigenvectors (by inverse iteration), and
//! the bialternate product whose determinant vanishes at Hopf points.

use nalgebra::{Complex, DMatrix, DVector};

/// A fixed-size Jacobian as a dynamic matrix.
pub fn matrix<const N: usize>(j: &[[f64; N]; N]) -> DMatrix<f64> {
    DMatrix::from_fn(N, N, |r, c| j[r][c])
}

/// Eigenvalues, sorted by decreasing real part (then imaginary part).
pub fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut ev: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    ev
}

/// A unit eigenvector of `a` for the eigenvalue `lambda`, by inverse iteration.
pub fn eigenvector(
    a: &DMatrix<Complex<f64>>,
    lambda: Complex<f64>,
) -> Option<DVector<Complex<f64>>> {
    let n = a.nrows();
    let shift = lambda + Complex::new(1e-10 * (1.0 + lambda.norm()), 0.0);
    let m = a - DMatrix::from_diagonal_element(n, n, shift);
    let lu = m.lu();
    let mut v = DVector::from_fn(n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
    for _ in 0..4 {
        v = lu.solve(&v)?;
        let norm = v.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        v /= Complex::new(norm, 0.0);
    }
    Some(v)
}

/// The bialternate product `2A ⊙ I` (order `n(n-1)/2`), whose eigenvalues are the sums
/// `λi + λj` (i < j) of the eigenvalues of `a` (Kuznetsov, *Elements of Applied Bifurcation
/// Theory*, §10.2).
pub fn bialternate(a: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let pairs: Vec<(usize, usize)> = (1..n).flat_map(|p| (0..p).map(move |q| (p, q))).collect();
    let m = pairs.len();
    DMatrix::from_fn(m, m, |row, col| {
        let (p, q) = pairs[row];
        let (r, s) = pairs[col];
        if r == p && s == q {
            a[(p, p)] + a[(q, q)]
        } else if r == q {
            -a[(p, s)]
        } else if r != p && s == q {
            a[(p, r)]
        } else if r == p && s != q {
            a[(q, s)]
        } else if s == p {
            -a[(q, r)]
        } else {
            0.0
        }
    })
}

/// The Hopf test function: `det(2A ⊙ I) = Π_{i<j} (λi + λj)`. It vanishes at Hopf points
/// (and at neutral saddles, which the eigenvalues then tell apart).
pub fn hopf_test(a: &DMatrix<f64>) -> f64 {
    if a.nrows() < 2 {
        return 1.0;
    }
    bialternate(a).determinant()
}
