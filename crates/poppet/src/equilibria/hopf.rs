//! Hopf points on equilibrium branches and their first Lyapunov coefficient.
//!
//! At a Hopf point the Jacobian `A` has eigenvalues `±iω`. With `A q = iω q`,
//! `Aᵀ p = -iω p`, `⟨q, q⟩ = ⟨p, q⟩ = 1` (`⟨u, v⟩ = ūᵀv`), Kuznetsov's formula (*Elements of
//! Applied Bifurcation Theory*, 3rd ed., §3.5 and §5.4) gives
//!
//! `l1 = Re[⟨p, C(q,q,q̄)⟩ − 2⟨p, B(q, A⁻¹B(q,q̄))⟩ + ⟨p, B(q̄, (2iωI − A)⁻¹B(q,q))⟩] / (2ω)`
//!
//! with `B`, `C` the model's exact second and third derivatives. `l1 < 0`: supercritical (a
//! stable cycle is born); `l1 > 0`: subcritical. With this normalisation the planar normal form
//! `z' = (α + iω) z + (a + ib)|z|² z` has `l1 = 2a/ω`.

use super::{find, spectrum, Equilibria, EquilibriumProblem};
use crate::cont::Special;
use crate::cont::{Branch, Settings};
use crate::model::VectorField;
use crate::Error;
use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;

type C64 = Complex<f64>;

/// Super- or subcritical.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HopfKind {
    /// `l1 < 0`: a stable cycle is born.
    Supercritical,
    /// `l1 > 0`: an unstable cycle is born.
    Subcritical,
}

impl HopfKind {
    /// The kind for a first Lyapunov coefficient.
    pub fn of(l1: f64) -> Self {
        if l1 < 0.0 {
            HopfKind::Supercritical
        } else {
            HopfKind::Subcritical
        }
    }

    /// `supercritical` or `subcritical`.
    pub fn name(&self) -> &'static str {
        match self {
            HopfKind::Supercritical => "supercritical",
            HopfKind::Subcritical => "subcritical",
        }
    }
}

/// A Hopf point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HopfPoint {
    /// All model parameters at the point (name, value).
    pub parameters: Vec<(String, f64)>,
    /// The equilibrium.
    pub y: Vec<f64>,
    /// Frequency of the critical pair.
    pub omega: f64,
    /// First Lyapunov coefficient.
    pub l1: f64,
    /// Super- or subcritical.
    pub kind: HopfKind,
}

impl HopfPoint {
    /// The value of the parameter `name` at the point (NaN if the model has no such one).
    pub fn param(&self, name: &str) -> f64 {
        self.parameters
            .iter()
            .find(|(n, _)| n == name)
            .map(|v| v.1)
            .unwrap_or(f64::NAN)
    }

    /// The Hopf point of `model` at its Hopf equilibrium `y`: frequency, l1 and kind.
    pub fn at<M: VectorField<N>, const N: usize>(model: &M, y: &[f64; N]) -> Result<Self, Error> {
        let (omega, l1) = first_lyapunov(model, y)?;
        Ok(HopfPoint {
            parameters: model
                .param_list()
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
            y: y.to_vec(),
            omega,
            l1,
            kind: HopfKind::of(l1),
        })
    }
}

fn to_c<const N: usize>(v: &DVector<C64>) -> ([f64; N], [f64; N]) {
    let (mut re, mut im) = ([0.0; N], [0.0; N]);
    for i in 0..N {
        re[i] = v[i].re;
        im[i] = v[i].im;
    }
    (re, im)
}

fn from_parts<const N: usize>(re: [f64; N], im: [f64; N]) -> DVector<C64> {
    DVector::from_fn(N, |i, _| C64::new(re[i], im[i]))
}

/// `B(u, v)` for complex vectors, from the real bilinear form.
fn b_c<M: VectorField<N>, const N: usize>(
    m: &M,
    y: &[f64; N],
    u: &DVector<C64>,
    v: &DVector<C64>,
) -> DVector<C64> {
    let (ur, ui) = to_c::<N>(u);
    let (vr, vi) = to_c::<N>(v);
    let (rr, ii, ri, ir) = (
        m.second(y, &ur, &vr),
        m.second(y, &ui, &vi),
        m.second(y, &ur, &vi),
        m.second(y, &ui, &vr),
    );
    let mut re = [0.0; N];
    let mut im = [0.0; N];
    for k in 0..N {
        re[k] = rr[k] - ii[k];
        im[k] = ri[k] + ir[k];
    }
    from_parts(re, im)
}

/// `C(u, v, w)` for complex vectors, from the real trilinear form.
fn c_c<M: VectorField<N>, const N: usize>(
    m: &M,
    y: &[f64; N],
    u: &DVector<C64>,
    v: &DVector<C64>,
    w: &DVector<C64>,
) -> DVector<C64> {
    let parts = [to_c::<N>(u), to_c::<N>(v), to_c::<N>(w)];
    let mut out = DVector::from_element(N, C64::new(0.0, 0.0));
    for mask in 0..8u32 {
        let pick = |k: usize| {
            if mask >> k & 1 == 1 {
                parts[k].1
            } else {
                parts[k].0
            }
        };
        let val = m.third(y, &pick(0), &pick(1), &pick(2));
        // i^(number of imaginary parts)
        let factor = match mask.count_ones() % 4 {
            0 => C64::new(1.0, 0.0),
            1 => C64::new(0.0, 1.0),
            2 => C64::new(-1.0, 0.0),
            _ => C64::new(0.0, -1.0),
        };
        for k in 0..N {
            out[k] += factor * val[k];
        }
    }
    out
}

fn inner(p: &DVector<C64>, v: &DVector<C64>) -> C64 {
    p.iter().zip(v.iter()).map(|(a, b)| a.conj() * b).sum()
}

/// Frequency and first Lyapunov coefficient at a Hopf equilibrium `y` of `model`. Fails if the
/// Jacobian has no pair of eigenvalues on (or, to 1e-6, near) the imaginary axis.
pub fn first_lyapunov<M: VectorField<N>, const N: usize>(
    model: &M,
    y: &[f64; N],
) -> Result<(f64, f64), Error> {
    let a = spectrum::matrix(&model.jacobian(y));
    let ev = spectrum::eigenvalues(&a);
    let crit = ev
        .iter()
        .filter(|l| l.im > 0.0)
        .min_by(|x, z| x.re.abs().total_cmp(&z.re.abs()))
        .copied()
        .ok_or_else(|| {
            Error::InvalidState("no complex pair of eigenvalues: not a Hopf point".into())
        })?;
    let omega = crit.im;
    if crit.re.abs() > 1e-6 * (1.0 + omega) {
        return Err(Error::InvalidState(format!(
            "critical pair {} ± {}i is off the imaginary axis: not a Hopf point",
            crit.re, omega
        )));
    }
    let iw = C64::new(0.0, omega);
    let ac: DMatrix<C64> = a.map(|v| C64::new(v, 0.0));
    let fail = || Error::InvalidState("eigenvector computation failed at the Hopf point".into());
    let mut q = spectrum::eigenvector(&ac, iw).ok_or_else(fail)?;
    let mut p = spectrum::eigenvector(&ac.transpose(), -iw).ok_or_else(fail)?;
    q /= C64::new(q.norm(), 0.0);
    let pq = inner(&p, &q);
    p /= pq.conj();
    let qb = q.map(|v| v.conj());
    let b_qqb = b_c(model, y, &q, &qb);
    let b_qq = b_c(model, y, &q, &q);
    let s1 = ac.clone().lu().solve(&b_qqb).ok_or_else(fail)?;
    let shifted = DMatrix::from_diagonal_element(N, N, C64::new(0.0, 2.0 * omega)) - &ac;
    let s2 = shifted.lu().solve(&b_qq).ok_or_else(fail)?;
    let term = inner(&p, &c_c(model, y, &q, &q, &qb)) - 2.0 * inner(&p, &b_c(model, y, &q, &s1))
        + inner(&p, &b_c(model, y, &qb, &s2));
    Ok((omega, term.re / (2.0 * omega)))
}

/// The Hopf point(s) on the equilibrium branch of `model` as `param` goes from its current
/// value to `to`. Zeros of the Hopf test function where the eigenvalues are a real pair
/// (neutral saddles) are left out.
pub fn hopf_points<M: VectorField<N>, const N: usize>(
    model: &M,
    param: &str,
    to: f64,
    guess: Option<[f64; N]>,
    settings: &Settings,
) -> Result<(Vec<HopfPoint>, Branch), Error> {
    let branch = super::branch(model, param, to, guess, settings)?;
    let mut points = Vec::new();
    for sp in branch.special_of(Special::Hopf) {
        let mut y = [0.0; N];
        y.copy_from_slice(&sp.x[..N]);
        let m = model.with_param(param, sp.x[N])?;
        // The engine located the point to its event tolerance already; refinement polishes it
        // where Newton's method converges.
        let (m, y) = refine(&m, param, &y).unwrap_or((m, y));
        if let Ok(h) = HopfPoint::at(&m, &y) {
            points.push(h);
        }
    }
    Ok((points, branch))
}

/// Refines a Hopf point: Newton on the equilibrium plus the Hopf test function in the
/// unknowns `(y, param)`, from a nearby point.
pub fn refine<M: VectorField<N>, const N: usize>(
    model: &M,
    param: &str,
    y: &[f64; N],
) -> Result<(M, [f64; N]), Error> {
    let problem = EquilibriumProblem::new(model, param)?;
    let eq = Equilibria::<M, N>(&problem);
    let mut x = DVector::zeros(N + 1);
    for i in 0..N {
        x[i] = y[i];
    }
    x[N] = model.param(param)?;
    use crate::cont::ZeroProblem;
    let mut converged = false;
    let mut last_step = f64::NAN;
    let mut prev = f64::INFINITY;
    for _ in 0..30 {
        let f = eq.residual(&x)?;
        let g = eq.monitors(&x)?[0];
        let mut r = DVector::zeros(N + 1);
        r.rows_mut(0, N).copy_from(&f);
        r[N] = g;
        let mut jac = DMatrix::zeros(N + 1, N + 1);
        jac.view_mut((0, 0), (N, N + 1))
            .copy_from(&eq.jacobian(&x)?);
        for j in 0..=N {
            let h = 1e-7 * (1.0 + x[j].abs());
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[j] += h;
            xm[j] -= h;
            jac[(N, j)] = (eq.monitors(&xp)?[0] - eq.monitors(&xm)?[0]) / (2.0 * h);
        }
        let dx = jac
            .lu()
            .solve(&r)
            .ok_or_else(|| Error::NoConvergence("singular Hopf system".into()))?;
        x -= &dx;
        last_step = dx.amax();
        if !x.iter().all(|v| v.is_finite()) {
            return Err(Error::NoConvergence(
                "Hopf refinement left the finite numbers".into(),
            ));
        }
        // Converged, or stalled at the round-off floor of the differenced test function.
        let scale = 1.0 + x.amax();
        if dx.amax() <= 1e-14 * scale || (dx.amax() <= 1e-9 * scale && dx.amax() >= 0.5 * prev) {
            converged = true;
            break;
        }
        prev = dx.amax();
    }
    if !converged {
        return Err(Error::NoConvergence(format!(
            "Hopf refinement did not converge in 30 iterations (last step {:e})",
            last_step
        )));
    }
    let m = model.with_param(param, x[N])?;
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = x[i];
    }
    let _ = find(&m, &out)?;
    Ok((m, out))
}
