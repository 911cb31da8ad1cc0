//! Pseudo-equilibria: equilibria of the dynamics held on a stop (sliding on the constraint),
//! found by Newton's method, classified, followed in a parameter to the border where the
//! force on the stop passes through zero and they cease.
//!
//! On stop `k` the position sits on the bound and the velocity is zero; the other components
//! follow [`ImpactingSystem::stop_rhs`]. A zero of that field is a pseudo-equilibrium when the
//! force holds the system on the stop ([`ImpactingSystem::stop_force`] `< 0`); it is stable
//! when, in addition, every eigenvalue of the held field's Jacobian (in the free components)
//! has a negative real part. Where the force reaches zero the state leaves the stop: that is
//! the border of the pseudo-equilibria.

use super::spectrum;
use crate::model::ImpactingSystem;
use crate::Error;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// A pseudo-equilibrium on a stop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PseudoEquilibrium {
    /// The stop it sits on.
    pub stop: usize,
    /// The state (position on the bound, velocity zero).
    pub y: Vec<f64>,
    /// The force on the stop there (negative: held).
    pub force: f64,
    /// Eigenvalues `[re, im]` of the held dynamics in the free components, by decreasing
    /// real part.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Whether the force holds the system on the stop (`force < 0`): the zero is a
    /// pseudo-equilibrium, not a point the motion leaves at once.
    pub admissible: bool,
    /// Admissible, with every eigenvalue in the left half-plane.
    pub stable: bool,
}

fn free<M: ImpactingSystem<N>, const N: usize>() -> Vec<usize> {
    (0..N).filter(|&i| i != M::POS && i != M::VEL).collect()
}

/// The held field's Jacobian in the free components, by central differences.
fn held_jacobian<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    k: usize,
    y: &[f64; N],
    idx: &[usize],
) -> DMatrix<f64> {
    let d = idx.len();
    DMatrix::from_fn(d, d, |r, c| {
        let j = idx[c];
        let h = 1e-7 * if y[j] != 0.0 { y[j].abs() } else { 1.0 };
        let (mut yp, mut ym) = (*y, *y);
        yp[j] += h;
        ym[j] -= h;
        (model.stop_rhs(k, &yp)[idx[r]] - model.stop_rhs(k, &ym)[idx[r]]) / (2.0 * h)
    })
}

/// The pseudo-equilibrium of `model` on stop `k` near `guess` (its position and velocity are
/// put on the stop), by Newton's method.
pub fn pseudo_equilibrium<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    k: usize,
    guess: &[f64; N],
) -> Result<PseudoEquilibrium, Error> {
    if k >= model.stops() {
        return Err(Error::setting(
            "stop",
            k as f64,
            &format!("the model has {} stop(s)", model.stops()),
        ));
    }
    let idx = free::<M, N>();
    let mut y = *guess;
    y[M::POS] = model.stop_bound(k).value();
    y[M::VEL] = 0.0;
    if !model.in_domain(&y) {
        return Err(Error::InvalidState(format!(
            "the guess {y:?} is outside the model's domain"
        )));
    }
    let mut last = f64::INFINITY;
    for _ in 0..60 {
        let f = model.stop_rhs(k, &y);
        let g = DVector::from_fn(idx.len(), |i, _| f[idx[i]]);
        let jac = held_jacobian(model, k, &y, &idx);
        let step = jac
            .lu()
            .solve(&g)
            .ok_or_else(|| Error::NoSolution("singular Jacobian of the held dynamics".into()))?;
        // Damped until the state stays in the domain and the residual decreases.
        let size = |f: &[f64; N]| idx.iter().fold(0.0f64, |m, &j| m.max(f[j].abs()));
        let r0 = size(&f);
        let mut lambda = 1.0;
        let mut next = y;
        loop {
            for (i, &j) in idx.iter().enumerate() {
                next[j] = y[j] - lambda * step[i];
            }
            if model.in_domain(&next) && size(&model.stop_rhs(k, &next)) < r0 {
                break;
            }
            lambda *= 0.5;
            if lambda < 1e-10 {
                if r0 <= 1e-14 * (1.0 + size(&y)) {
                    // Already at the zero to rounding.
                    next = y;
                    break;
                }
                return Err(Error::NoSolution(format!(
                    "Newton's method for the pseudo-equilibrium stalled at {y:?}"
                )));
            }
        }
        y = next;
        last = lambda * step.amax();
        let scale = 1.0 + idx.iter().fold(0.0f64, |m, &j| m.max(y[j].abs()));
        if last <= 1e-13 * scale {
            let jac = held_jacobian(model, k, &y, &idx);
            let ev = spectrum::eigenvalues(&jac);
            let force = model.stop_force(k, &y);
            let admissible = force < 0.0;
            return Ok(PseudoEquilibrium {
                stop: k,
                y: y.to_vec(),
                force,
                eigenvalues: ev.iter().map(|l| [l.re, l.im]).collect(),
                admissible,
                stable: admissible && ev.iter().all(|l| l.re < 0.0),
            });
        }
    }
    Err(Error::NoSolution(format!(
        "Newton's method for the pseudo-equilibrium did not converge (last step {last:e})"
    )))
}

/// Pseudo-equilibria along a parameter, with the border where they cease.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PseudoBranch {
    /// The parameter followed.
    pub param: String,
    /// Parameter values and the pseudo-equilibrium at each.
    pub points: Vec<(f64, PseudoEquilibrium)>,
    /// Parameter values where the force on the stop passes through zero (the border), each
    /// located to the Newton tolerance by the secant method on the force.
    pub borders: Vec<f64>,
}

/// Follows the pseudo-equilibrium on stop `k` from `guess` over `values` of `param` (in the
/// order given, each point starting from the last), and locates every sign change of the force.
pub fn pseudo_branch<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    k: usize,
    param: &str,
    values: &[f64],
    guess: &[f64; N],
) -> Result<PseudoBranch, Error> {
    let mut points: Vec<(f64, PseudoEquilibrium)> = Vec::with_capacity(values.len());
    let mut borders = Vec::new();
    let mut start = *guess;
    for &v in values {
        let m = model.with_param(param, v)?;
        let p = pseudo_equilibrium(&m, k, &start)?;
        start.copy_from_slice(&p.y);
        if let Some((v0, p0)) = points.last() {
            if (p0.force < 0.0) != (p.force < 0.0) {
                borders.push(border(model, k, param, (*v0, p0), (v, &p))?);
            }
        }
        points.push((v, p));
    }
    Ok(PseudoBranch {
        param: param.to_string(),
        points,
        borders,
    })
}

/// The parameter value between two points where the force is zero (secant, bracketed).
fn border<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    k: usize,
    param: &str,
    a: (f64, &PseudoEquilibrium),
    b: (f64, &PseudoEquilibrium),
) -> Result<f64, Error> {
    // The Illinois variant of regula falsi on the force, each value from Newton's method
    // started at the last point on the held side.
    let (mut va, mut fa, mut ya) = (a.0, a.1.force, a.1.y.clone());
    let (mut vb, mut fb) = (b.0, b.1.force);
    let mut side = 0;
    for _ in 0..200 {
        let v = (va * fb - vb * fa) / (fb - fa);
        let v = if v.is_finite() && (v - va) * (v - vb) < 0.0 {
            v
        } else {
            0.5 * (va + vb)
        };
        let mut guess = [0.0; N];
        guess.copy_from_slice(&ya);
        let p = pseudo_equilibrium(&model.with_param(param, v)?, k, &guess)?;
        if p.force == 0.0 {
            return Ok(v);
        }
        if (p.force < 0.0) == (fa < 0.0) {
            (va, fa, ya) = (v, p.force, p.y);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            (vb, fb) = (v, p.force);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        if (vb - va).abs() <= 4.0 * f64::EPSILON * (1.0 + va.abs()) {
            break;
        }
    }
    Ok(0.5 * (va + vb))
}
