//! Zero problems for the continuation engine.

use super::Special;
use crate::Error;
use nalgebra::{DMatrix, DVector};

/// A zero problem `F(x) = 0` with `x` in `R^(n+1)` and `F(x)` in `R^n`, whose solutions form
/// a curve. Monitors are observables along the curve; a sign change of one is an event that the
/// engine locates.
pub trait ZeroProblem {
    /// Number of equations `n` (the unknowns are `n + 1`).
    fn equations(&self) -> usize;

    /// Names of the unknowns, for tables.
    fn unknown_names(&self) -> Vec<String>;

    /// The residual `F(x)`. An `Err` means `x` is outside the problem's domain (for example
    /// a parameter out of range); the engine then shortens its step.
    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>, Error>;

    /// The Jacobian `dF/dx` (`n × (n+1)`); by default central finite differences.
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
        fd_jacobian(self, x)
    }

    /// The event each monitor function signals by a sign change.
    fn monitor_names(&self) -> Vec<Special> {
        Vec::new()
    }

    /// Values of the monitor functions at a solution `x`.
    fn monitors(&self, _x: &DVector<f64>) -> Result<Vec<f64>, Error> {
        Ok(Vec::new())
    }
}

/// Central finite-difference Jacobian of a zero problem.
pub fn fd_jacobian<P: ZeroProblem + ?Sized>(
    p: &P,
    x: &DVector<f64>,
) -> Result<DMatrix<f64>, Error> {
    let n = p.equations();
    let m = x.len();
    let mut jac = DMatrix::zeros(n, m);
    for j in 0..m {
        let h = 1e-7 * (1.0 + x[j].abs());
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[j] += h;
        xm[j] -= h;
        // Central differences; one-sided where a shifted point leaves the domain (a
        // parameter at its bound, say).
        let col = match (p.residual(&xp), p.residual(&xm)) {
            (Ok(fp), Ok(fm)) => (fp - fm) / (2.0 * h),
            (Ok(fp), Err(_)) => (fp - p.residual(x)?) / h,
            (Err(_), Ok(fm)) => (p.residual(x)? - fm) / h,
            (Err(e), Err(_)) => return Err(e),
        };
        jac.set_column(j, &col);
    }
    Ok(jac)
}
