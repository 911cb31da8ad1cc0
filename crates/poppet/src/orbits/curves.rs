//! Two-parameter curves of orbit bifurcations: the orbit's fixed-point equations plus one
//! defining condition, continued in `(x, p1, p2)` on the engine of `cont`: grazing (the smooth
//! cycle's lowest position is 0), period doubling (`det(DP + I) = 0`) and fold
//! (`det(DP − I) = 0`).

use super::branch::{OrbitKind, OrbitProblem};
use crate::cont::Special;
use crate::cont::{self, Settings, ZeroProblem};
use crate::model::ImpactingSystem;
use crate::sim::SimOptions;
use crate::Error;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The defining condition of a curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Condition {
    /// A smooth cycle touches the seat.
    Grazing,
    /// A multiplier is −1.
    PeriodDoubling,
    /// A multiplier is +1.
    Fold,
}

/// The extended problem in `(section coordinates, p1, p2)`.
pub struct CurveProblem<'m, M, const N: usize> {
    model: &'m M,
    kind: OrbitKind,
    condition: Condition,
    p1: String,
    p2: String,
    opts: SimOptions,
    /// Fold curves of smooth cycles: the cycle size (largest minus smallest lift) at which the
    /// `vanishing` monitor is zero. A fold of cycles ends where the cycles shrink to nothing,
    /// at a Bautin point of the Hopf curve; past it the condition would follow vanishing
    /// cycles along the Hopf curve.
    vanish: f64,
}

impl<'m, M: ImpactingSystem<N>, const N: usize> CurveProblem<'m, M, N> {
    /// The curve of `condition` for orbits of `kind` in the parameters `p1`, `p2`.
    pub fn new(
        model: &'m M,
        kind: OrbitKind,
        condition: Condition,
        p1: &str,
        p2: &str,
        opts: SimOptions,
    ) -> Result<Self, Error> {
        model.param(p1)?;
        model.param(p2)?;
        if condition == Condition::Grazing && kind != OrbitKind::Smooth {
            return Err(Error::setting(
                "condition",
                0.0,
                "grazing curves are for smooth cycles",
            ));
        }
        Ok(CurveProblem {
            model,
            kind,
            condition,
            p1: p1.to_string(),
            p2: p2.to_string(),
            opts,
            vanish: 0.0,
        })
    }

    fn split(&self, x: &DVector<f64>) -> Result<(M, DVector<f64>), Error> {
        let d = N - 1;
        let m = self.model.with_param(&self.p2, x[d + 1])?;
        Ok((m, x.rows(0, d + 1).into_owned()))
    }
}

impl<M: ImpactingSystem<N>, const N: usize> ZeroProblem for CurveProblem<'_, M, N> {
    fn equations(&self) -> usize {
        N
    }

    fn unknown_names(&self) -> Vec<String> {
        let mut v: Vec<String> = (0..N - 1).map(|i| format!("x{i}")).collect();
        v.push(self.p1.clone());
        v.push(self.p2.clone());
        v
    }

    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>, Error> {
        let (m, inner_x) = self.split(x)?;
        let problem = OrbitProblem::<M, N>::new(&m, self.kind, &self.p1, self.opts)?;
        let e = problem.evaluate(&inner_x)?;
        let d = N - 1;
        let id: DMatrix<f64> = DMatrix::identity(d, d);
        let c = match self.condition {
            Condition::Grazing => e.min_position,
            Condition::PeriodDoubling => (&e.jacobian + &id).determinant(),
            Condition::Fold => (&e.jacobian - &id).determinant(),
        };
        Ok(DVector::from_fn(
            N,
            |i, _| if i < d { e.residual[i] } else { c },
        ))
    }

    fn monitor_names(&self) -> Vec<Special> {
        vec![Special::Vanishing]
    }

    fn monitors(&self, x: &DVector<f64>) -> Result<Vec<f64>, Error> {
        if self.vanish <= 0.0 {
            return Ok(vec![f64::NAN]);
        }
        let (m, inner_x) = self.split(x)?;
        let problem = OrbitProblem::<M, N>::new(&m, self.kind, &self.p1, self.opts)?;
        let e = problem.evaluate(&inner_x)?;
        Ok(vec![e.max_position - e.min_position - self.vanish])
    }
}

/// One point of a two-parameter curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvePoint {
    /// First parameter.
    pub p1: f64,
    /// Second parameter.
    pub p2: f64,
    /// The orbit's state on its section.
    pub state: Vec<f64>,
    /// Label (`boundary`, `fold` with respect to `p2`, `bautin` where a fold of cycles ends
    /// because its cycles vanish).
    pub label: Option<Special>,
}

/// Continues the curve of `condition` from the section state `y0` at the model's current
/// `(p1, p2)` over `p2 ∈ p2_range` and `p1 ∈ p1_range`, in both directions.
#[allow(clippy::too_many_arguments)]
pub fn curve<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    kind: OrbitKind,
    condition: Condition,
    y0: &[f64; N],
    p1: &str,
    p2: &str,
    p1_range: (f64, f64),
    p2_range: (f64, f64),
    opts: &SimOptions,
    settings: &Settings,
) -> Result<Vec<CurvePoint>, Error> {
    let mut problem = CurveProblem::<M, N>::new(model, kind, condition, p1, p2, *opts)?;
    let d = N - 1;
    let inner = OrbitProblem::<M, N>::new(model, kind, p1, *opts)?;
    let mut x0 = DVector::zeros(d + 2);
    for (k, i) in inner.free().iter().enumerate() {
        x0[k] = y0[*i];
    }
    x0[d] = model.param(p1)?;
    x0[d + 1] = model.param(p2)?;
    let mut s = settings.clone();
    if (condition, kind) == (Condition::Fold, OrbitKind::Smooth) {
        let e = inner.evaluate(&x0.rows(0, d + 1).into_owned())?;
        problem.vanish = 1e-2 * (e.max_position - e.min_position).abs();
        s.stop_at.push(Special::Vanishing);
    }
    s.newton_tol = s.newton_tol.max(100.0 * opts.stepper.rtol);
    s.bounds.push((d, p1_range.0, p1_range.1));
    s.bounds.push((d + 1, p2_range.0, p2_range.1));
    s.fold = Some(d + 1);
    let mut halves = Vec::new();
    for sign in [-1.0, 1.0] {
        let mut dir = DVector::zeros(d + 2);
        dir[d + 1] = sign;
        halves.push(cont::continuation(&problem, &x0, &dir, &s)?);
    }
    let mut out = Vec::new();
    let mut push = |x: &[f64], label: Option<Special>| {
        let st = inner.state(&x[..d + 1]);
        // Where a fold of cycles ends because the cycles vanish: at the Bautin point.
        let label = match label {
            Some(Special::Vanishing) => Some(Special::Bautin),
            _ => label,
        };
        out.push(CurvePoint {
            p1: x[d],
            p2: x[d + 1],
            state: st.to_vec(),
            label,
        });
    };
    for p in halves[0].points.iter().rev() {
        push(&p.x, p.label);
    }
    for p in halves[1].points.iter().skip(1) {
        push(&p.x, p.label);
    }
    Ok(out)
}

/// The fold of the cycles born at the first Hopf point of `model` in `param` (searched
/// from its current value up to `search_to`): the largest cycle among the folds of that
/// branch (zeros of det(DP − I) right at the Hopf point belong to vanishing cycles and are
/// left out). On the valve such folds exist above the Bautin point.
pub fn fold_of_hopf_cycles<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    param: &str,
    search_to: f64,
    opts: &SimOptions,
) -> Result<crate::orbits::OrbitPoint, Error> {
    use crate::orbits::branch::{continue_orbit, cycle_from_hopf};
    let (m1, y, _) = cycle_from_hopf(model, param, search_to, opts)?;
    let s = Settings {
        step: 0.02,
        max_step: 0.2,
        ..Settings::default()
    };
    let b = continue_orbit(&m1, OrbitKind::Smooth, &y, param, search_to, opts, &s)?;
    b.into_iter()
        .filter(|p| p.label == Some(Special::Fold))
        .filter(|p| p.max_position - p.min_position > 1e-2 * p.max_position.abs())
        .max_by(|x, y| {
            (x.max_position - x.min_position).total_cmp(&(y.max_position - y.min_position))
        })
        .ok_or_else(|| {
            Error::NoSolution("no fold of cycles on the branch from the Hopf point".into())
        })
}

/// Points where two polylines in the plane cross (segment by segment, linear interpolation
/// on both): for example where the grazing curve meets the Hopf curve. The accuracy is that
/// of the curves' point spacing (second order in it).
pub fn crossings(a: &[(f64, f64)], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for s in a.windows(2) {
        for t in b.windows(2) {
            let (p, r) = (s[0], (s[1].0 - s[0].0, s[1].1 - s[0].1));
            let (q, u) = (t[0], (t[1].0 - t[0].0, t[1].1 - t[0].1));
            let den = r.0 * u.1 - r.1 * u.0;
            if den == 0.0 || !den.is_finite() {
                continue;
            }
            let w = (q.0 - p.0, q.1 - p.1);
            let ta = (w.0 * u.1 - w.1 * u.0) / den;
            let tb = (w.0 * r.1 - w.1 * r.0) / den;
            if (0.0..1.0).contains(&ta) && (0.0..1.0).contains(&tb) {
                out.push((p.0 + ta * r.0, p.1 + ta * r.1));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::crossings;

    #[test]
    fn crossings_of_two_lines_and_none_for_parallel_ones() {
        let a = [(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)];
        let b = [(0.0, 1.0), (2.0, 0.0)];
        let c = crossings(&a, &b);
        assert_eq!(c.len(), 1);
        assert!((c[0].0 - 2.0 / 3.0).abs() < 1e-15 && (c[0].1 - 2.0 / 3.0).abs() < 1e-15);
        assert!(crossings(&a, &[(0.0, 1.0), (2.0, 3.0)]).is_empty());
    }
}
