//! Continuation of periodic orbits in a named parameter on the engine of `cont`: the fixed
//! point of a section map, with monitors whose zeros are folds (multiplier +1), period
//! doublings (−1), tori (a complex pair on the unit circle) and grazing (the cycle's minimum
//! position reaching the seat).

use super::maps::{map, Section};
use super::smooth::smooth_return;
use crate::cont::Special;
use crate::cont::{self, Settings, ZeroProblem};
use crate::equilibria::spectrum;
use crate::model::ImpactingSystem;
use crate::sim::SimOptions;
use crate::Error;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Which orbits a branch follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrbitKind {
    /// Cycles of the free flow (seat ignored), on the maxima of the position.
    Smooth,
    /// Impacting orbits with `m` impacts per period, on the impact section.
    Impacting(usize),
}

/// The fixed-point problem `P^m(x; λ) − x = 0` in the section's free coordinates and `λ`.
pub struct OrbitProblem<'m, M, const N: usize> {
    model: &'m M,
    kind: OrbitKind,
    param: String,
    opts: SimOptions,
    /// Impacting orbits: the impact speed at which the `grazing` monitor vanishes. The impact
    /// map is singular at grazing (speed ∝ √(distance in the parameter)), so arclength
    /// continuation stops at this speed and [`continue_orbit`] finishes the approach in the
    /// speed itself.
    approach: f64,
}

/// What the section map gives at a point of a branch.
pub(crate) struct Evaluation {
    pub(crate) residual: DVector<f64>,
    pub(crate) jacobian: DMatrix<f64>,
    pub(crate) period: f64,
    pub(crate) min_position: f64,
    pub(crate) max_position: f64,
}

impl<'m, M: ImpactingSystem<N>, const N: usize> OrbitProblem<'m, M, N> {
    /// Orbits of `model` of `kind` as `param` varies.
    pub fn new(
        model: &'m M,
        kind: OrbitKind,
        param: &str,
        opts: SimOptions,
    ) -> Result<Self, Error> {
        model.param(param)?;
        Ok(OrbitProblem {
            model,
            kind,
            param: param.to_string(),
            opts,
            approach: 0.0,
        })
    }

    fn fixed(&self) -> usize {
        match self.kind {
            OrbitKind::Smooth => M::VEL,
            OrbitKind::Impacting(_) => M::POS,
        }
    }

    pub(crate) fn free(&self) -> Vec<usize> {
        let f = self.fixed();
        (0..N).filter(|i| *i != f).collect()
    }

    /// The full state on the section from the unknowns.
    pub fn state(&self, x: &[f64]) -> [f64; N] {
        let mut y = [0.0; N];
        for (k, i) in self.free().iter().enumerate() {
            y[*i] = x[k];
        }
        y
    }

    pub(crate) fn evaluate(&self, x: &DVector<f64>) -> Result<Evaluation, Error> {
        let d = N - 1;
        let m = self.model.with_param(&self.param, x[d])?;
        let y = self.state(x.as_slice());
        let (mut z, mut jac, mut period): ([f64; N], DMatrix<f64>, f64) =
            (y, DMatrix::identity(N, N), 0.0);
        let (mut min_position, mut max_position) = (f64::INFINITY, f64::NEG_INFINITY);
        let reps = match self.kind {
            OrbitKind::Smooth => 1,
            OrbitKind::Impacting(k) => k,
        };
        for _ in 0..reps {
            match self.kind {
                OrbitKind::Smooth => {
                    let r = smooth_return(&m, &z, self.opts.stepper.rtol)?;
                    min_position = min_position.min(r.min_position);
                    max_position = max_position.max(z[M::POS]);
                    jac = &r.jacobian * jac;
                    period += r.time;
                    z = r.next;
                }
                OrbitKind::Impacting(_) => {
                    let s = map(&m, Section::Impact, &z, &self.opts)?;
                    // Impact velocity as the grazing monitor of impacting orbits.
                    min_position = min_position.min(-s.next[M::VEL]);
                    jac = &s.jacobian * jac;
                    period += s.time;
                    z = s.next;
                }
            }
        }
        let free = self.free();
        let residual = DVector::from_fn(d, |i, _| z[free[i]] - y[free[i]]);
        let jr = DMatrix::from_fn(d, d, |r, c| jac[(free[r], free[c])]);
        Ok(Evaluation {
            residual,
            jacobian: jr,
            period,
            min_position,
            max_position,
        })
    }

    /// The orbit at a solution `x`: period, multipliers (section map), lowest position.
    pub fn describe(&self, x: &[f64]) -> Result<OrbitPoint, Error> {
        let e = self.evaluate(&DVector::from_column_slice(x))?;
        let ev = spectrum::eigenvalues(&e.jacobian);
        Ok(OrbitPoint {
            param: x[N - 1],
            state: self.state(x).to_vec(),
            period: e.period,
            min_position: e.min_position,
            max_position: e.max_position,
            amplitude: match self.kind {
                OrbitKind::Smooth => e.max_position,
                OrbitKind::Impacting(_) => self.state(x)[M::VEL].abs(),
            },
            multipliers: ev.iter().map(|l| [l.re, l.im]).collect(),
            stable: ev.iter().all(|l| l.norm() < 1.0),
            label: None,
        })
    }
}

impl<M: ImpactingSystem<N>, const N: usize> ZeroProblem for OrbitProblem<'_, M, N> {
    fn equations(&self) -> usize {
        N - 1
    }

    fn unknown_names(&self) -> Vec<String> {
        let names = self.model.state_names();
        let mut v: Vec<String> = self.free().iter().map(|i| names[*i].to_string()).collect();
        v.push(self.param.clone());
        v
    }

    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>, Error> {
        Ok(self.evaluate(x)?.residual)
    }

    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
        // State columns from the analytic map Jacobian; the parameter column by differences.
        let d = N - 1;
        let e = self.evaluate(x)?;
        let mut out = DMatrix::zeros(d, d + 1);
        let a = &e.jacobian - DMatrix::identity(d, d);
        out.view_mut((0, 0), (d, d)).copy_from(&a);
        let h = 1e-6 * (1.0 + x[d].abs());
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[d] += h;
        xm[d] -= h;
        let col = match (self.evaluate(&xp), self.evaluate(&xm)) {
            (Ok(p), Ok(m)) => (p.residual - m.residual) / (2.0 * h),
            (Ok(p), Err(_)) => (p.residual - &e.residual) / h,
            (Err(_), Ok(m)) => (&e.residual - m.residual) / h,
            (Err(err), Err(_)) => return Err(err),
        };
        out.set_column(d, &col);
        Ok(out)
    }

    fn monitor_names(&self) -> Vec<Special> {
        vec![
            Special::Fold,
            Special::PeriodDoubling,
            Special::Torus,
            Special::Grazing,
        ]
    }

    fn monitors(&self, x: &DVector<f64>) -> Result<Vec<f64>, Error> {
        let e = self.evaluate(x)?;
        let d = N - 1;
        let j = &e.jacobian;
        let id = DMatrix::identity(d, d);
        let fold = match self.kind {
            // Smooth cycles: folds are located on the tangent (see `continue_orbit_along`).
            OrbitKind::Smooth => f64::NAN,
            OrbitKind::Impacting(_) => (j - &id).determinant(),
        };
        let pd = (j + &id).determinant();
        // det(J) − 1 vanishes where the product of the multipliers is 1: a torus when they
        // are a complex pair (a neutral saddle otherwise; kept for 2 × 2 maps only).
        let ev = spectrum::eigenvalues(j);
        let torus = if d == 2 && ev.iter().any(|l| l.im.abs() > 0.0) {
            j.determinant() - 1.0
        } else {
            f64::NAN
        };
        Ok(vec![fold, pd, torus, e.min_position - self.approach])
    }
}

/// One point of an orbit branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrbitPoint {
    /// The parameter value.
    pub param: f64,
    /// The state on the section.
    pub state: Vec<f64>,
    /// Period.
    pub period: f64,
    /// Grazing monitor: the lowest position (smooth cycles) or the smallest impact speed
    /// (impacting orbits).
    pub min_position: f64,
    /// Largest position on the section (smooth cycles: the amplitude of the lift).
    pub max_position: f64,
    /// What diagrams plot: the largest position (smooth cycles) or the impact speed
    /// (impacting orbits).
    pub amplitude: f64,
    /// Multipliers of the section map `[re, im]` (the trivial multiplier 1 left out).
    pub multipliers: Vec<[f64; 2]>,
    /// Whether all multipliers lie inside the unit circle.
    pub stable: bool,
    /// Special point label (`fold`, `period-doubling`, `torus`, `grazing`, `boundary`).
    pub label: Option<Special>,
}

/// An orbit branch with the reason it ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrbitBranch {
    /// The points in order along the branch (special points labelled).
    pub points: Vec<OrbitPoint>,
    /// Why the branch ended: [`cont::BranchStop::Event`] at grazing or a `stop_at` event.
    pub stop: cont::BranchStop,
}

/// Continues the orbit of `kind` through the section state `y0` (at the model's current
/// parameter value) in `param` towards `to`. Stops at grazing for smooth cycles.
pub fn continue_orbit<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    kind: OrbitKind,
    y0: &[f64; N],
    param: &str,
    to: f64,
    opts: &SimOptions,
    settings: &Settings,
) -> Result<Vec<OrbitPoint>, Error> {
    Ok(continue_orbit_to(model, kind, y0, param, to, opts, settings)?.points)
}

/// [`continue_orbit`] with the reason the branch ended.
pub fn continue_orbit_to<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    kind: OrbitKind,
    y0: &[f64; N],
    param: &str,
    to: f64,
    opts: &SimOptions,
    settings: &Settings,
) -> Result<OrbitBranch, Error> {
    let from = model.param(param)?;
    let mut dir = vec![0.0; N];
    dir[N - 1] = (to - from).signum();
    let range = if to > from {
        (f64::NEG_INFINITY, to)
    } else {
        (to, f64::INFINITY)
    };
    continue_orbit_along(model, kind, y0, param, &dir, range, opts, settings)
}

/// Continues the orbit of `kind` through the section state `y0` (at the model's current
/// parameter value), leaving along `direction` (the section's free coordinates, then the
/// parameter: `N` components), with `param` held within `range`. Smooth cycles end at
/// grazing; impacting orbits end at grazing by the fixed-speed approach.
#[allow(clippy::too_many_arguments)]
pub fn continue_orbit_along<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    kind: OrbitKind,
    y0: &[f64; N],
    param: &str,
    direction: &[f64],
    range: (f64, f64),
    opts: &SimOptions,
    settings: &Settings,
) -> Result<OrbitBranch, Error> {
    let problem = OrbitProblem::<M, N>::new(model, kind, param, *opts)?;
    let d = N - 1;
    let from = model.param(param)?;
    if direction.len() != N || direction.iter().all(|v| *v == 0.0) {
        return Err(Error::setting(
            "direction",
            direction.len() as f64,
            "needs one non-zero vector of the section's free coordinates and the parameter",
        ));
    }
    if range.0.is_nan() || range.1.is_nan() || range.0 >= range.1 {
        return Err(Error::setting(param, range.0, "the range needs low < high"));
    }
    let mut x0 = DVector::zeros(d + 1);
    for (k, i) in problem.free().iter().enumerate() {
        x0[k] = y0[*i];
    }
    x0[d] = from;
    let dir = DVector::from_column_slice(direction);
    let mut s = settings.clone();
    // Residuals carry the integration error: Newton cannot converge below it.
    s.newton_tol = s.newton_tol.max(100.0 * opts.stepper.rtol);
    let mut problem = problem;
    if kind == OrbitKind::Smooth {
        // Past grazing the smooth cycle is virtual: the branch ends there.
        s.stop_at.push(Special::Grazing);
        // Folds of cycles where the branch turns in the parameter: det(DP − I) also vanishes
        // as the cycle shrinks to its Hopf point, where its sign is noise.
        s.fold = Some(d);
    } else {
        // Arclength continuation stops where the impact speed has fallen to a twentieth of
        // its start; the approach to grazing is then made in the speed itself.
        problem.approach = 0.05 * y0[M::VEL].abs();
        if problem.approach > 0.0 {
            s.stop_at.push(Special::Grazing);
        }
        s.min_step = s.min_step.max(1e-6);
    }
    s.bounds.push((d, range.0, range.1));
    let branch = cont::continuation(&problem, &x0, &dir, &s)?;
    let mut stop = branch.stop.clone();
    let mut out: Vec<OrbitPoint> = Vec::new();
    for p in &branch.points {
        if let Ok(mut o) = problem.describe(&p.x) {
            o.label = p.label;
            out.push(o);
        }
    }
    if let OrbitKind::Impacting(_) = kind {
        let reached = matches!(out.last(), Some(p) if p.label == Some(Special::Grazing));
        if reached {
            if let Some(last) = out.last_mut() {
                last.label = None;
            }
            let tail: Vec<DVector<f64>> = branch
                .points
                .iter()
                .rev()
                .take(3)
                .rev()
                .map(|p| DVector::from_vec(p.x.clone()))
                .collect();
            out.extend(approach_grazing(&problem, &tail, &s)?);
            if !matches!(out.last(), Some(p) if p.label == Some(Special::Grazing)) {
                stop = cont::BranchStop::StepTooSmall;
            }
            // The approach runs at fixed impact speeds, not within the parameter's range:
            // a grazing beyond the range is not on this branch; it ends at the range.
            if let Some(k) = out
                .iter()
                .position(|p| p.param < range.0 || p.param > range.1)
            {
                out.truncate(k);
                if let Some(last) = out.last_mut() {
                    last.label = Some(Special::Boundary);
                }
                stop = cont::BranchStop::Boundary;
            }
        } else if let cont::BranchStop::StepTooSmall = &branch.stop {
            // An impacting branch whose steps collapse while its impact speed vanishes has
            // reached grazing without the approach (it started too close to it).
            let first = out.first().map(|p| p.min_position).unwrap_or(0.0);
            if let Some(last) = out.last_mut() {
                if last.min_position < 0.05 * first.abs().max(1e-12) {
                    last.label = Some(Special::Grazing);
                    stop = cont::BranchStop::Event;
                }
            }
        }
    }
    Ok(OrbitBranch { points: out, stop })
}

/// From the last points `tail` of an impacting branch (free section coordinates and
/// parameter; the last with a small impact speed), follows the branch with the speed halved
/// at every step, solving for the other coordinates and the parameter, and extrapolates to
/// zero speed: the grazing orbit. The branch is smooth in the speed v (on the valve the
/// parameter distance to grazing is linear in v), but the impact map has a square-root
/// singularity there, so Newton's method in the parameter loses its way near grazing; at
/// fixed speed it does not. The last point returned is the grazing point, labelled `grazing`.
fn approach_grazing<M: ImpactingSystem<N>, const N: usize>(
    problem: &OrbitProblem<'_, M, N>,
    tail: &[DVector<f64>],
    s: &Settings,
) -> Result<Vec<OrbitPoint>, Error> {
    let Some(x) = tail.last() else {
        return Ok(Vec::new());
    };
    let d = N - 1;
    let free = problem.free();
    let Some(iv) = free.iter().position(|i| *i == M::VEL) else {
        return Ok(Vec::new());
    };
    // The unknowns at fixed speed: every other coordinate and the parameter.
    let cols: Vec<usize> = (0..=d).filter(|c| *c != iv).collect();
    let solve = |guess: &DVector<f64>| solve_at_speed(problem, &cols, guess, s);
    let mut pts: Vec<DVector<f64>> = tail.to_vec();
    let mut out = Vec::new();
    let v0 = x[iv];
    let mut period = problem
        .describe(x.as_slice())
        .map(|o| o.period)
        .unwrap_or(f64::NAN);
    for k in 1..=14 {
        let v = v0 * 0.5f64.powi(k);
        // Predict by the quadratic in v through the last three points (the pressure at
        // impact bends like v², the parameter like v), or linearly through two.
        let guess = match pts.as_slice() {
            [.., a, b, c] if a[iv] != b[iv] && b[iv] != c[iv] && a[iv] != c[iv] => {
                let (va, vb, vc) = (a[iv], b[iv], c[iv]);
                let la = (v - vb) * (v - vc) / ((va - vb) * (va - vc));
                let lb = (v - va) * (v - vc) / ((vb - va) * (vb - vc));
                let lc = (v - va) * (v - vb) / ((vc - va) * (vc - vb));
                let mut g = a * la + b * lb + c * lc;
                g[iv] = v;
                g
            }
            [.., a, b] if a[iv] != b[iv] => at_speed(a, b, iv, v),
            [b] => {
                let mut g = b.clone();
                g[iv] = v;
                g
            }
            _ => break,
        };
        let Ok(sol) = solve(&guess) else {
            break;
        };
        let Ok(o) = problem.describe(sol.as_slice()) else {
            break;
        };
        // The same orbit, not another one the map also has: its period moves little.
        if (o.period - period).abs() > 0.1 * period {
            break;
        }
        period = o.period;
        out.push(o);
        pts.push(sol);
    }
    // Richardson extrapolation to v = 0 over the halvings: with three points (v, v/2, v/4)
    // the terms in v and v² cancel, with two the term in v.
    let n = out.len();
    let limit = match pts.as_slice() {
        [.., a, b, c] if n >= 3 => Some((c * 8.0 - b * 6.0 + a) / 3.0),
        [.., b, c] if n >= 2 => Some(c * 2.0 - b),
        _ => None,
    };
    if let Some(g) = limit {
        {
            let mut state = problem.state(g.as_slice());
            state[M::VEL] = 0.0;
            let mut last = out
                .last()
                .cloned()
                .ok_or_else(|| Error::NoSolution("no orbit found on the way to grazing".into()))?;
            last.param = g[d];
            last.state = state.to_vec();
            last.amplitude = 0.0;
            last.min_position = 0.0;
            last.label = Some(Special::Grazing);
            out.push(last);
        }
    }
    Ok(out)
}

/// The point at speed `v` (component `iv`) on the line through branch points `a` and `b`.
fn at_speed(a: &DVector<f64>, b: &DVector<f64>, iv: usize, v: f64) -> DVector<f64> {
    let t = (v - b[iv]) / (b[iv] - a[iv]);
    let mut g = b + (b - a) * t;
    g[iv] = v;
    g
}

/// Damped Newton's method for an impacting orbit at a fixed impact speed: the unknowns are the
/// columns `cols` of `x` (every section coordinate but the speed, and the parameter). Near
/// grazing the map's derivatives grow like 1/v and a full step can land on another orbit, so
/// each step is halved until the residual decreases.
fn solve_at_speed<M: ImpactingSystem<N>, const N: usize>(
    problem: &OrbitProblem<'_, M, N>,
    cols: &[usize],
    guess: &DVector<f64>,
    s: &Settings,
) -> Result<DVector<f64>, Error> {
    let d = N - 1;
    let mut x = guess.clone();
    let mut r = problem.residual(&x)?;
    for _ in 0..(2 * s.newton_max_iter).max(16) {
        let j = problem.jacobian(&x)?;
        let a = DMatrix::from_fn(d, d, |r, c| j[(r, cols[c])]);
        let dx = a
            .lu()
            .solve(&(-&r))
            .ok_or_else(|| Error::NoSolution("singular system near grazing".into()))?;
        let mut lambda = 1.0;
        let mut accepted = None;
        for _ in 0..12 {
            let mut xt = x.clone();
            for (k, c) in cols.iter().enumerate() {
                xt[*c] += lambda * dx[k];
            }
            if let Ok(rt) = problem.residual(&xt) {
                if rt.norm() < r.norm() || rt.norm() <= s.newton_tol {
                    accepted = Some((xt, rt));
                    break;
                }
            }
            lambda *= 0.5;
        }
        // The residual cannot fall below the integration error, which the map's 1/v
        // sensitivity amplifies: stagnation at a small residual is convergence.
        let Some((xt, rt)) = accepted else {
            if r.norm() <= 1e4 * s.newton_tol {
                return Ok(x);
            }
            break;
        };
        let step = lambda * dx.norm();
        x = xt;
        r = rt;
        if step <= s.newton_tol * (1.0 + x.norm()) {
            return Ok(x);
        }
    }
    Err(Error::NoSolution(
        "Newton's method did not converge near grazing".into(),
    ))
}

/// The impacting orbit born where the smooth cycle `grazing` (a point of a smooth branch
/// labelled `grazing`, on the section of maxima) touches the seat, continued in `param`
/// towards `to`. It leaves the grazing orbit at fixed impact speeds v = 0.02, 0.04, ... (in
/// units of the cycle's largest lift, solved by damped Newton's method in the other
/// coordinates and the parameter, keeping the cycle's period within 10%) and goes on by
/// arclength once the speed is no longer small. The returned branch starts at the grazing
/// point (speed 0).
pub fn impacting_from_grazing<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    grazing: &OrbitPoint,
    param: &str,
    to: f64,
    opts: &SimOptions,
    settings: &Settings,
) -> Result<Vec<OrbitPoint>, Error> {
    let d = N - 1;
    let m = model.with_param(param, grazing.param)?;
    let mut y = [0.0; N];
    if grazing.state.len() != N {
        return Err(Error::NoSolution("the grazing point has no state".into()));
    }
    y.copy_from_slice(&grazing.state);
    let r = smooth_return(&m, &y, opts.stepper.rtol)?;
    let mut contact = r.min_state;
    contact[M::POS] = 0.0;
    contact[M::VEL] = 0.0;
    let problem = OrbitProblem::<M, N>::new(model, OrbitKind::Impacting(1), param, *opts)?;
    let free = problem.free();
    let iv = free
        .iter()
        .position(|i| *i == M::VEL)
        .ok_or_else(|| Error::NoSolution("no velocity coordinate on the section".into()))?;
    let cols: Vec<usize> = (0..=d).filter(|c| *c != iv).collect();
    let mut s = settings.clone();
    s.newton_tol = s.newton_tol.max(100.0 * opts.stepper.rtol);
    let mut xg = DVector::zeros(d + 1);
    for (k, i) in free.iter().enumerate() {
        xg[k] = contact[*i];
    }
    xg[d] = grazing.param;
    let scale = grazing.max_position.abs().max(1e-3);
    let mut pts = vec![xg.clone()];
    let mut out = Vec::new();
    let mut start = grazing.clone();
    start.state = contact.to_vec();
    start.amplitude = 0.0;
    start.min_position = 0.0;
    start.label = Some(Special::Grazing);
    out.push(start);
    let period = grazing.period;
    // The impacting orbit lives where the smooth cycle would cross the seat: the side on
    // which the cycle's lowest lift becomes negative.
    let h = 1e-4 * (1.0 + grazing.param.abs());
    let low = |p: f64| -> Result<f64, Error> {
        Ok(smooth_return(&model.with_param(param, p)?, &y, opts.stepper.rtol)?.min_position)
    };
    let side = if low(grazing.param + h)? < low(grazing.param - h)? {
        1.0
    } else {
        -1.0
    };
    // The same orbit as the grazing cycle, not another fixed point of the map (one that goes
    // round twice, say): its period stays within 10% of the cycle's.
    let same = |o: &OrbitPoint| (o.period - period).abs() <= 0.1 * period;
    for k in 0..6 {
        let v = -0.005 * scale * 2f64.powi(k);
        let guesses: Vec<DVector<f64>> = match pts.as_slice() {
            [.., a, b] if a[iv] != b[iv] => vec![at_speed(a, b, iv, v)],
            [.., b] => {
                // Leaving the grazing orbit the parameter moves in proportion to the speed, at
                // a rate not known yet: try a range of rates on the impacting side.
                [0.03, 0.1, 0.3, 1.0, 3.0]
                    .iter()
                    .map(|c| {
                        let mut g = b.clone();
                        g[iv] = v;
                        g[d] = b[d] + c * side * v.abs() * (1.0 + b[d].abs()) / scale;
                        g
                    })
                    .collect()
            }
            [] => break,
        };
        let found = guesses.iter().find_map(|g| {
            let sol = solve_at_speed(&problem, &cols, g, &s).ok()?;
            let o = problem.describe(sol.as_slice()).ok()?;
            same(&o).then_some((sol, o))
        });
        let Some((sol, o)) = found else {
            return Err(Error::NoSolution(format!(
                "no impacting orbit found next to the grazing orbit at impact speed {}",
                v.abs()
            )));
        };
        out.push(o);
        pts.push(sol);
    }
    let Some(last) = pts.last() else {
        return Ok(out);
    };
    let m1 = model.with_param(param, last[d])?;
    let state = problem.state(last.as_slice());
    let rest = continue_orbit(
        &m1,
        OrbitKind::Impacting(1),
        &state,
        param,
        to,
        opts,
        settings,
    )?;
    out.extend(rest.into_iter().skip(1));
    Ok(out)
}

/// Switches to the doubled branch at a period-doubling point `pd` of an impacting branch with
/// `m` impacts per period: the point is perturbed along the eigenvector of the multiplier −1
/// and Newton's method is solved for a fixed point of the doubled map (`2m` impacts) at a
/// parameter `offset` (relative) past the doubling, on whichever side it exists. Returns the
/// model there and the doubled orbit's state on the section.
pub fn switch_at_period_doubling<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    pd: &OrbitPoint,
    m: usize,
    param: &str,
    offset: f64,
    opts: &SimOptions,
) -> Result<(M, [f64; N]), Error> {
    let at = model.with_param(param, pd.param)?;
    let single = OrbitProblem::<M, N>::new(&at, OrbitKind::Impacting(m), param, *opts)?;
    let d = N - 1;
    let mut x = DVector::zeros(d + 1);
    let y_pd: [f64; N] = {
        let mut y = [0.0; N];
        y.copy_from_slice(&pd.state[..N]);
        y
    };
    for (k, i) in single.free().iter().enumerate() {
        x[k] = y_pd[*i];
    }
    x[d] = pd.param;
    let j = single.evaluate(&x)?.jacobian;
    // The eigenvector of the multiplier closest to −1 (real at a doubling).
    let shifted = &j + DMatrix::identity(d, d);
    let svd = shifted.svd(false, true);
    let vt = svd
        .v_t
        .ok_or_else(|| Error::NoSolution("no eigenvector at the doubling".into()))?;
    let k = (0..d)
        .min_by(|a, b| svd.singular_values[*a].total_cmp(&svd.singular_values[*b]))
        .unwrap_or(0);
    let v: Vec<f64> = vt.row(k).iter().copied().collect();
    let newton = Settings {
        newton_tol: 100.0 * opts.stepper.rtol,
        ..Settings::default()
    };
    let scale = 1.0 + x.rows(0, d).amax();
    for side in [-1.0, 1.0] {
        let lam = pd.param * (1.0 + side * offset);
        let m2 = model.with_param(param, lam)?;
        let doubled = OrbitProblem::<M, N>::new(&m2, OrbitKind::Impacting(2 * m), param, *opts)?;
        for eps in [0.3, 0.1, 0.03] {
            for sign in [1.0, -1.0] {
                let mut seed = x.clone();
                for i in 0..d {
                    seed[i] += sign * eps * offset.sqrt() * scale * v[i];
                }
                seed[d] = lam;
                let mut e = DVector::zeros(d + 1);
                e[d] = 1.0;
                let Ok((sol, _)) = cont::correct(&doubled, &seed, &e, &newton) else {
                    continue;
                };
                // Distinct from the period-m orbit: one application of the single map moves it.
                let y = doubled.state(sol.as_slice());
                let once = map(&m2, Section::Impact, &y, opts);
                let moved = once
                    .map(|s| (0..N).map(|i| (s.next[i] - y[i]).abs()).fold(0.0, f64::max))
                    .unwrap_or(0.0);
                if moved > 1e-6 * scale {
                    drop(doubled);
                    return Ok((m2, y));
                }
            }
        }
    }
    Err(Error::NoSolution(
        "no doubled orbit found next to the period-doubling point".into(),
    ))
}

/// The first Hopf point met when `param` goes from the model's current value to `search_to`.
pub fn first_hopf<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    param: &str,
    search_to: f64,
) -> Result<crate::equilibria::hopf::HopfPoint, Error> {
    use crate::equilibria::hopf::hopf_points;
    let from = model.param(param)?;
    let sweep = Settings::spanning(from, search_to, 0.01);
    let (hs, _) = hopf_points(model, param, search_to, None, &sweep)?;
    hs.into_iter().next().ok_or_else(|| {
        Error::NoSolution(format!(
            "no Hopf point for {param} from {from} to {search_to}"
        ))
    })
}

/// The cycle born at the first Hopf point met when `param` goes from the model's current value
/// to `search_to`: the model at the seed's parameter, the seed on the section of maxima, and the
/// Hopf point. The seed is solved at a small fixed amplitude ([`super::from_hopf::hopf_seed`]),
/// so it exists on whichever side of the Hopf point the cycle does.
pub fn cycle_from_hopf<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    param: &str,
    search_to: f64,
    opts: &SimOptions,
) -> Result<(M, [f64; N], crate::equilibria::hopf::HopfPoint), Error> {
    let h = first_hopf(model, param, search_to)?;
    let seed = super::from_hopf::hopf_seed(model, &h, param, opts)?;
    Ok((seed.model, seed.state, h))
}

/// The point where the cycle born at the Hopf point (found as in [`cycle_from_hopf`]) grazes
/// the seat, followed with its amplitude growing, with `param` between the model's value,
/// `search_to` and `to`.
pub fn hopf_cycle_grazing<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    param: &str,
    search_to: f64,
    to: f64,
    opts: &SimOptions,
) -> Result<OrbitPoint, Error> {
    let from = model.param(param)?;
    let h = first_hopf(model, param, search_to)?;
    let lo = from.min(search_to).min(to);
    let hi = from.max(search_to).max(to);
    let b = super::from_hopf::hopf_cycle_branch(
        model,
        &h,
        param,
        (lo, hi),
        opts,
        &super::from_hopf::branch_settings(),
    )?;
    super::from_hopf::grazing_of(&b).cloned().ok_or_else(|| {
        Error::NoSolution(format!(
            "the Hopf cycle does not graze in that range (its branch ended: {:?})",
            b.stop
        ))
    })
}
