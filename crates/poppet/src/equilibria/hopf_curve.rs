//! The Hopf curve in two parameters: the equilibrium condition plus the Hopf test function,
//! continued in `(y, p1, p2)`, with the first Lyapunov coefficient along it as a monitor whose
//! zeros are Bautin (generalised Hopf) points.

use super::hopf::{first_lyapunov, hopf_points, HopfPoint};
use super::spectrum;
use crate::cont::Special;
use crate::cont::{self, Branch, Settings, ZeroProblem};
use crate::model::VectorField;
use crate::Error;
use nalgebra::DVector;
use serde::Serialize;

/// `f(y; p1, p2) = 0` and `det(2 D_y f ⊙ I) = 0` in the unknowns `(y, p1, p2)`.
pub struct HopfCurveProblem<'m, M, const N: usize> {
    model: &'m M,
    p1: String,
    p2: String,
}

impl<'m, M: VectorField<N>, const N: usize> HopfCurveProblem<'m, M, N> {
    /// The Hopf curve of `model` in the parameters `p1`, `p2`.
    pub fn new(model: &'m M, p1: &str, p2: &str) -> Result<Self, Error> {
        model.param(p1)?;
        model.param(p2)?;
        if p1 == p2 {
            return Err(Error::setting("p2", 0.0, "the two parameters must differ"));
        }
        Ok(HopfCurveProblem {
            model,
            p1: p1.to_string(),
            p2: p2.to_string(),
        })
    }

    fn at(&self, x: &DVector<f64>) -> Result<(M, [f64; N]), Error> {
        let m = self
            .model
            .with_param(&self.p1, x[N])?
            .with_param(&self.p2, x[N + 1])?;
        let y = super::state_in(&m, x)?;
        Ok((m, y))
    }

    /// The Hopf point (frequency, l1, kind) at a solution `x` of the curve.
    pub fn point(&self, x: &[f64]) -> Result<HopfPoint, Error> {
        let (m, y) = self.at(&DVector::from_column_slice(x))?;
        HopfPoint::at(&m, &y)
    }
}

impl<M: VectorField<N>, const N: usize> ZeroProblem for HopfCurveProblem<'_, M, N> {
    fn equations(&self) -> usize {
        N + 1
    }

    fn unknown_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .model
            .state_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.push(self.p1.clone());
        v.push(self.p2.clone());
        v
    }

    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>, Error> {
        let (m, y) = self.at(x)?;
        let f = m.rhs(&y);
        let psi = spectrum::hopf_test(&spectrum::matrix(&m.jacobian(&y)));
        Ok(DVector::from_fn(
            N + 1,
            |i, _| if i < N { f[i] } else { psi },
        ))
    }

    fn monitor_names(&self) -> Vec<Special> {
        vec![Special::Bautin]
    }

    fn monitors(&self, x: &DVector<f64>) -> Result<Vec<f64>, Error> {
        // Where the zero of the test function is a neutral saddle, l1 is undefined (NaN).
        let (m, y) = self.at(x)?;
        Ok(vec![first_lyapunov(&m, &y)
            .map(|(_, l1)| l1)
            .unwrap_or(f64::NAN)])
    }
}

/// The Hopf curve with its Bautin points and ends.
#[derive(Debug, Clone, Serialize)]
pub struct HopfCurve {
    /// The curve, ordered by increasing `p2` at its start.
    pub points: Vec<HopfPoint>,
    /// Located Bautin points (l1 = 0).
    pub bautin: Vec<HopfPoint>,
    /// Parameters where the curve ends on a bound of the `p1`, `p2` ranges.
    pub ends: Vec<Vec<(String, f64)>>,
    /// Folds of the curve with respect to `p2`.
    pub folds: Vec<Vec<(String, f64)>>,
}

/// Continues the Hopf curve of `model` in `(p1, p2)` over `p2 ∈ [p2_lo, p2_hi]` and
/// `p1 ∈ [p1_lo, p1_hi]`, starting from the first Hopf point found by sweeping `p1` from its
/// current value towards `p1_hi` with `p2` at its current value.
pub fn hopf_curve<M: VectorField<N>, const N: usize>(
    model: &M,
    p1: &str,
    p2: &str,
    p1_range: (f64, f64),
    p2_range: (f64, f64),
    settings: &Settings,
) -> Result<HopfCurve, Error> {
    let problem = HopfCurveProblem::<M, N>::new(model, p1, p2)?;
    let p2_now = model.param(p2)?;
    if p2_range.0.is_nan() || p2_range.0 >= p2_range.1 || p2_now < p2_range.0 || p2_now > p2_range.1
    {
        return Err(Error::setting(
            p2,
            p2_now,
            "the start must lie inside the range",
        ));
    }
    let mut sweep = settings.clone();
    sweep.max_step = sweep.max_step.max((p1_range.1 - model.param(p1)?) / 50.0);
    let (start, _) = hopf_points(model, p1, p1_range.1, None, &sweep)?;
    let first = start.first().ok_or_else(|| {
        Error::InvalidState(format!(
            "no Hopf point for {p2} = {p2_now} with {p1} up to {}",
            p1_range.1
        ))
    })?;
    let mut x0 = DVector::zeros(N + 2);
    for i in 0..N {
        x0[i] = first.y[i];
    }
    let value = |name: &str| {
        first
            .parameters
            .iter()
            .find(|(n, _)| n == name)
            .map(|p| p.1)
    };
    x0[N] = value(p1).unwrap_or(f64::NAN);
    x0[N + 1] = value(p2).unwrap_or(f64::NAN);
    let mut s = settings.clone();
    s.bounds.push((N, p1_range.0, p1_range.1));
    s.bounds.push((N + 1, p2_range.0, p2_range.1));
    s.fold = Some(N + 1);
    let mut halves: Vec<Branch> = Vec::new();
    for sign in [-1.0, 1.0] {
        let mut dir = DVector::zeros(N + 2);
        dir[N + 1] = sign;
        halves.push(cont::continuation(&problem, &x0, &dir, &s)?);
    }
    // Join: the downward half reversed, then the upward half without its first point.
    let mut xs: Vec<(Vec<f64>, Option<Special>)> = Vec::new();
    for p in halves[0].points.iter().rev() {
        xs.push((p.x.clone(), p.label));
    }
    for p in halves[1].points.iter().skip(1) {
        xs.push((p.x.clone(), p.label));
    }
    let mut curve = HopfCurve {
        points: Vec::new(),
        bautin: Vec::new(),
        ends: Vec::new(),
        folds: Vec::new(),
    };
    for (x, label) in xs {
        let Ok(h) = problem.point(&x) else { continue };
        match label {
            Some(Special::Bautin) => curve.bautin.push(h.clone()),
            Some(Special::Boundary) => curve.ends.push(h.parameters.clone()),
            Some(Special::Fold) => curve.folds.push(h.parameters.clone()),
            _ => {}
        }
        curve.points.push(h);
    }
    Ok(curve)
}
