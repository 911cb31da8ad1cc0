//! The cycle born at a Hopf point, started at a small fixed amplitude instead of a fixed
//! parameter offset, so the start works on either side of the Hopf point (super- or
//! subcritical, near a Bautin point, on a branch with folds) without knowing which way the
//! branch runs.
//!
//! The seed is the critical eigenvector's circle of radius `a` around the Hopf equilibrium.
//! Newton's method then solves the cycle's fixed-point equations on the section of maxima with
//! the largest position held at `y_H + a`: the parameter is an unknown, so it lands on
//! whichever side the cycle exists. Continuation leaves that point with the amplitude growing.

use super::branch::{continue_orbit_along, OrbitBranch, OrbitKind, OrbitProblem};
use crate::cont::Special;
use crate::cont::{self, BranchStop, Settings};
use crate::equilibria::{find, hopf::HopfPoint, spectrum};
use crate::model::ImpactingSystem;
use crate::sim::SimOptions;
use crate::Error;
use nalgebra::{Complex, DVector};

/// A small cycle next to a Hopf point, on the section of maxima.
#[derive(Debug, Clone)]
pub struct HopfSeed<M, const N: usize> {
    /// The model at the seed's parameter value.
    pub model: M,
    /// The seed on the section of maxima (velocity 0).
    pub state: [f64; N],
    /// The amplitude it was solved at (largest position minus the Hopf equilibrium's).
    pub amplitude: f64,
}

/// Amplitudes tried for the seed, as fractions of the Hopf equilibrium's distance to the seat.
const SEED_FRACTIONS: [f64; 4] = [0.02, 0.005, 0.05, 0.001];

/// A cycle of amplitude near `fraction` × (distance to the seat) born at the Hopf point
/// `hopf` of `model` (any parameter values: the Hopf point's own are used), solved with the
/// amplitude held fixed and `param` free. Tries several amplitudes and guesses; fails only
/// if none converges to a cycle whose period is within 25% of 2π/ω.
pub fn hopf_seed<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    hopf: &HopfPoint,
    param: &str,
    opts: &SimOptions,
) -> Result<HopfSeed<M, N>, Error> {
    let mut at = model.clone();
    for (k, v) in &hopf.parameters {
        at = at.with_param(k, *v)?;
    }
    if hopf.y.len() != N {
        return Err(Error::setting(
            "hopf",
            hopf.y.len() as f64,
            "the Hopf point's state has the wrong dimension",
        ));
    }
    let mut yh = [0.0; N];
    yh.copy_from_slice(&hopf.y);
    let p0 = at.param(param)?;
    let a = spectrum::matrix(&at.jacobian(&yh));
    let ac = a.map(|v| Complex::new(v, 0.0));
    let iw = Complex::new(0.0, hopf.omega);
    let mut q = spectrum::eigenvector(&ac, iw)
        .ok_or_else(|| Error::NoSolution("no critical eigenvector at the Hopf point".into()))?;
    q /= Complex::new(q.norm(), 0.0);
    let qpos = q[M::POS].norm();
    if qpos < 1e-12 {
        return Err(Error::NoSolution(
            "the Hopf cycle does not move the position coordinate".into(),
        ));
    }
    // x = y_H + 2ρ Re(q e^{iθ}); the position is largest at θ = −arg q_POS.
    let rot = Complex::from_polar(1.0, -q[M::POS].arg());
    let problem = OrbitProblem::<M, N>::new(&at, OrbitKind::Smooth, param, *opts)?;
    let free = problem.free();
    let ipos = free
        .iter()
        .position(|i| *i == M::POS)
        .ok_or_else(|| Error::NoSolution("no position coordinate on the section".into()))?;
    let d = N - 1;
    let newton = Settings {
        newton_tol: 100.0 * opts.stepper.rtol,
        newton_max_iter: 20,
        ..Settings::default()
    };
    let period = 2.0 * std::f64::consts::PI / hopf.omega;
    let scale = yh[M::POS].abs().max(1e-6);
    // The normal form's parameter offset for a radius ρ: α'(p) Δp = −l1 ρ², used
    // as a first guess; the unshifted Hopf value as a second.
    let slope = critical_slope(&at, &yh, param, hopf.omega)?;
    let mut last = None;
    for frac in SEED_FRACTIONS {
        let amp = frac * scale;
        let rho = amp / (2.0 * qpos);
        let mut y = yh;
        for i in 0..N {
            y[i] += 2.0 * rho * (q[i] * rot).re;
        }
        y[M::VEL] = 0.0;
        let shift = if slope.is_finite() && slope != 0.0 {
            let dp = -hopf.l1 * rho * rho / slope;
            dp.clamp(-0.05 * (1.0 + p0.abs()), 0.05 * (1.0 + p0.abs()))
        } else {
            0.0
        };
        for dp in [shift, 0.0] {
            let mut x = DVector::zeros(d + 1);
            for (k, i) in free.iter().enumerate() {
                x[k] = y[*i];
            }
            x[d] = p0 + dp;
            let mut e = DVector::zeros(d + 1);
            e[ipos] = 1.0;
            match cont::correct(&problem, &x, &e, &newton) {
                Ok((sol, _)) => match problem.describe(sol.as_slice()) {
                    Ok(o) if (o.period - period).abs() <= 0.25 * period => {
                        return Ok(HopfSeed {
                            model: at.with_param(param, sol[d])?,
                            state: problem.state(sol.as_slice()),
                            amplitude: amp,
                        });
                    }
                    Ok(o) => {
                        last = Some(Error::NoSolution(format!(
                        "the seed converged to another orbit (period {} against 2π/ω = {period})",
                        o.period
                    )))
                    }
                    Err(err) => last = Some(err),
                },
                Err(err) => last = Some(err),
            }
        }
    }
    Err(Error::NoSolution(format!(
        "no small cycle found next to the Hopf point at {param} = {p0} ({})",
        last.map(|e| e.to_string()).unwrap_or_default()
    )))
}

/// dRe λ/dp of the critical pair at the Hopf point (central differences).
fn critical_slope<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    yh: &[f64; N],
    param: &str,
    omega: f64,
) -> Result<f64, Error> {
    let p0 = m.param(param)?;
    let h = 1e-6 * (1.0 + p0.abs());
    let re = |p: f64| -> Result<f64, Error> {
        let mp = m.with_param(param, p)?;
        let y = find(&mp, yh)?;
        Ok(spectrum::eigenvalues(&spectrum::matrix(&mp.jacobian(&y)))
            .iter()
            .filter(|l| l.im > 0.0)
            .min_by(|a, b| (a.im - omega).abs().total_cmp(&(b.im - omega).abs()))
            .map(|l| l.re)
            .unwrap_or(f64::NAN))
    };
    Ok((re(p0 + h)? - re(p0 - h)?) / (2.0 * h))
}

/// The branch of cycles born at the Hopf point `hopf`, from a small seed with the amplitude
/// growing, in `param` within `range`, until the cycle grazes the seat (the last point,
/// labelled `grazing`, with stop [`BranchStop::Event`]), leaves the range, or the corrector
/// fails. Folds are located where the branch turns in `param`, so branches that fold (on
/// either side of a Bautin point) are followed through.
pub fn hopf_cycle_branch<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    hopf: &HopfPoint,
    param: &str,
    range: (f64, f64),
    opts: &SimOptions,
    settings: &Settings,
) -> Result<OrbitBranch, Error> {
    let seed = hopf_seed(model, hopf, param, opts)?;
    let problem = OrbitProblem::<M, N>::new(&seed.model, OrbitKind::Smooth, param, *opts)?;
    let free = problem.free();
    let mut dir = vec![0.0; N];
    if let Some(k) = free.iter().position(|i| *i == M::POS) {
        dir[k] = 1.0;
    }
    // The first step in proportion to the seed, the largest in proportion to the distance to
    // the seat: the branch runs from the seed's amplitude to that distance.
    let size = hopf.y[M::POS].abs().max(1e-6);
    let mut s = settings.clone();
    s.step = s.step.min(0.5 * seed.amplitude).max(s.min_step);
    s.max_step = (s.max_step * size.max(1.0)).max(s.step);
    continue_orbit_along(
        &seed.model,
        OrbitKind::Smooth,
        &seed.state,
        param,
        &dir,
        range,
        opts,
        &s,
    )
}

/// Whether a branch from [`hopf_cycle_branch`] reached grazing, and the grazing point.
pub fn grazing_of(branch: &OrbitBranch) -> Option<&super::OrbitPoint> {
    (branch.stop == BranchStop::Event)
        .then(|| branch.points.last())
        .flatten()
        .filter(|p| p.label == Some(Special::Grazing))
}

/// Continuation settings for branches of cycles from a Hopf point.
pub fn branch_settings() -> Settings {
    Settings {
        step: 0.01,
        max_step: 0.2,
        ..Settings::default()
    }
}
