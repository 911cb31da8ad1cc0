//! Equilibria of any [`VectorField`]: Newton from a guess, continuation in a named parameter,
//! eigenvalues and stability at every point, Hopf points with their first Lyapunov coefficient,
//! and the Hopf curve in two parameters.
//!
//! * [`spectrum`]: eigenvalues, eigenvectors, the bialternate Hopf test function;
//! * [`hopf`]: Hopf points on equilibrium branches and the first Lyapunov coefficient;
//! * [`hopf_curve`]: the Hopf curve in two parameters with its Bautin points;
//! * [`pseudo`]: pseudo-equilibria held on a stop, their stability and their border.

pub mod hopf;
pub mod hopf_curve;
pub mod pseudo;
pub mod spectrum;

pub use pseudo::{pseudo_branch, pseudo_equilibrium, PseudoBranch, PseudoEquilibrium};

use crate::cont::Special;
use crate::cont::{self, Branch, Settings, ZeroProblem};
use crate::model::VectorField;
use crate::Error;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// An equilibrium with its linear stability.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Equilibrium {
    /// The parameters (name, value).
    pub parameters: Vec<(String, f64)>,
    /// The state.
    pub y: Vec<f64>,
    /// Eigenvalues `[re, im]`, by decreasing real part.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Unit eigenvectors, one per eigenvalue, each component `[re, im]` (empty where inverse
    /// iteration failed).
    pub eigenvectors: Vec<Vec<[f64; 2]>>,
    /// Whether every eigenvalue has a negative real part.
    pub stable: bool,
}

/// Eigen-analysis of the equilibrium `y` of `model`.
pub fn analyse<M: VectorField<N>, const N: usize>(model: &M, y: &[f64; N]) -> Equilibrium {
    let a = spectrum::matrix(&model.jacobian(y));
    let ev = spectrum::eigenvalues(&a);
    let ac = a.map(|v| nalgebra::Complex::new(v, 0.0));
    let eigenvectors = ev
        .iter()
        .map(|l| {
            spectrum::eigenvector(&ac, *l)
                .map(|v| v.iter().map(|c| [c.re, c.im]).collect())
                .unwrap_or_default()
        })
        .collect();
    Equilibrium {
        eigenvectors,
        parameters: model
            .param_list()
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
        y: y.to_vec(),
        stable: ev.iter().all(|l| l.re < 0.0),
        eigenvalues: ev.iter().map(|l| [l.re, l.im]).collect(),
    }
}

/// An equilibrium of `model` by Newton's method (with step halving) from `guess`.
pub fn find<M: VectorField<N>, const N: usize>(
    model: &M,
    guess: &[f64; N],
) -> Result<[f64; N], Error> {
    let fail =
        |why: &str| Error::NoConvergence(format!("no equilibrium found from {guess:?}: {why}"));
    if !model.in_domain(guess) {
        return Err(Error::InvalidState(format!(
            "no equilibrium found from {guess:?}: the guess is outside the model's domain"
        )));
    }
    let norm = |f: &[f64; N]| f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut y = *guess;
    let mut f = model.rhs(&y);
    for _ in 0..100 {
        let scale = 1.0 + norm(&y);
        if norm(&f) <= 1e-13 * scale {
            return Ok(y);
        }
        let j = spectrum::matrix(&model.jacobian(&y));
        let rhs = DVector::from_fn(N, |i, _| f[i]);
        let dy = j
            .lu()
            .solve(&rhs)
            .ok_or_else(|| fail("singular Jacobian"))?;
        // A step at the rounding level of y: converged, even where the residual cannot get
        // below its own rounding error (a large parameter multiplying a difference, β q − β y1 √y3).
        if norm(&std::array::from_fn(|i| dy[i])) <= 1e-14 * scale {
            let mut y1 = y;
            for i in 0..N {
                y1[i] -= dy[i];
            }
            return Ok(y1);
        }
        let mut lambda = 1.0;
        loop {
            let mut trial = y;
            for i in 0..N {
                trial[i] -= lambda * dy[i];
            }
            if model.in_domain(&trial) {
                let ft = model.rhs(&trial);
                if norm(&ft) < norm(&f) || lambda < 1e-3 {
                    y = trial;
                    f = ft;
                    break;
                }
            }
            lambda *= 0.5;
            if lambda < 1e-6 {
                return Err(fail("Newton's method stalled"));
            }
        }
    }
    Err(fail("no convergence in 100 iterations"))
}

/// The equilibrium condition `f(y; λ) = 0` as a zero problem in `x = (y, λ)`, with the Hopf
/// test function as its monitor.
pub struct EquilibriumProblem<'m, M> {
    model: &'m M,
    param: String,
}

impl<'m, M> EquilibriumProblem<'m, M> {
    /// Equilibria of `model` as the parameter `param` varies.
    pub fn new<const N: usize>(model: &'m M, param: &str) -> Result<Self, Error>
    where
        M: VectorField<N>,
    {
        model.param(param)?;
        Ok(EquilibriumProblem {
            model,
            param: param.to_string(),
        })
    }

    fn at<const N: usize>(&self, x: &DVector<f64>) -> Result<(M, [f64; N]), Error>
    where
        M: VectorField<N>,
    {
        let m = self.model.with_param(&self.param, x[N])?;
        let y = state_in(&m, x)?;
        Ok((m, y))
    }
}

/// The state part (first `N` unknowns) of `x`, checked against the model's domain.
pub(crate) fn state_in<M: VectorField<N>, const N: usize>(
    m: &M,
    x: &DVector<f64>,
) -> Result<[f64; N], Error> {
    let mut y = [0.0; N];
    for i in 0..N {
        y[i] = x[i];
    }
    if m.in_domain(&y) {
        Ok(y)
    } else {
        Err(Error::InvalidState("outside the model's domain".into()))
    }
}

/// Implements [`ZeroProblem`] for a fixed state dimension (a macro-free way to bind `N`).
pub struct Equilibria<'a, 'm, M, const N: usize>(pub &'a EquilibriumProblem<'m, M>);

impl<M: VectorField<N>, const N: usize> ZeroProblem for Equilibria<'_, '_, M, N> {
    fn equations(&self) -> usize {
        N
    }

    fn unknown_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .0
            .model
            .state_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.push(self.0.param.clone());
        v
    }

    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>, Error> {
        let (m, y) = self.0.at::<N>(x)?;
        let f = m.rhs(&y);
        Ok(DVector::from_fn(N, |i, _| f[i]))
    }

    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
        let (m, y) = self.0.at::<N>(x)?;
        let j = m.jacobian(&y);
        let mut out = DMatrix::zeros(N, N + 1);
        for r in 0..N {
            for c in 0..N {
                out[(r, c)] = j[r][c];
            }
        }
        // The parameter column by differences (one-sided at a bound of the parameter).
        let lam = x[N];
        let h = 1e-7 * (1.0 + lam.abs());
        let f_at = |l: f64| -> Result<[f64; N], Error> {
            Ok(self.0.model.with_param(&self.0.param, l)?.rhs(&y))
        };
        let col: Vec<f64> = match (f_at(lam + h), f_at(lam - h)) {
            (Ok(p), Ok(q)) => (0..N).map(|i| (p[i] - q[i]) / (2.0 * h)).collect(),
            (Ok(p), Err(_)) => {
                let f0 = m.rhs(&y);
                (0..N).map(|i| (p[i] - f0[i]) / h).collect()
            }
            (Err(_), Ok(q)) => {
                let f0 = m.rhs(&y);
                (0..N).map(|i| (f0[i] - q[i]) / h).collect()
            }
            (Err(e), Err(_)) => return Err(e),
        };
        for r in 0..N {
            out[(r, N)] = col[r];
        }
        Ok(out)
    }

    fn monitor_names(&self) -> Vec<Special> {
        vec![Special::Hopf]
    }

    fn monitors(&self, x: &DVector<f64>) -> Result<Vec<f64>, Error> {
        let (m, y) = self.0.at::<N>(x)?;
        Ok(vec![spectrum::hopf_test(&spectrum::matrix(
            &m.jacobian(&y),
        ))])
    }
}

/// The equilibrium branch of `model` as `param` goes from its current value towards `to`,
/// starting from the equilibrium found from `guess` (or the model's own guess). Folds with
/// respect to the parameter and sign changes of the Hopf test function are located.
pub fn branch<M: VectorField<N>, const N: usize>(
    model: &M,
    param: &str,
    to: f64,
    guess: Option<[f64; N]>,
    settings: &Settings,
) -> Result<Branch, Error> {
    let from = model.param(param)?;
    if !to.is_finite() || to == from {
        return Err(Error::setting(
            param,
            to,
            "the end value must be finite and differ from the start",
        ));
    }
    let guess = guess
        .or_else(|| model.equilibrium_guess())
        .ok_or_else(|| Error::InvalidState("no initial guess for the equilibrium".into()))?;
    let y0 = find(model, &guess)?;
    let problem = EquilibriumProblem::new(model, param)?;
    let wrapped = Equilibria::<M, N>(&problem);
    let mut x0 = DVector::zeros(N + 1);
    for i in 0..N {
        x0[i] = y0[i];
    }
    x0[N] = from;
    let mut dir = DVector::zeros(N + 1);
    dir[N] = (to - from).signum();
    let mut s = settings.clone();
    s.fold = Some(N);
    let (lo, hi) = if to > from {
        (f64::NEG_INFINITY, to)
    } else {
        (to, f64::INFINITY)
    };
    s.bounds.push((N, lo, hi));
    cont::continuation(&wrapped, &x0, &dir, &s)
}
