//! Periodic orbits as fixed points of `m` applications of a section map, found by Newton's
//! method with the analytic Jacobian, and their Floquet multipliers.

use super::maps::{map, Section};
use crate::equilibria::spectrum;
use crate::model::ImpactingSystem;
use crate::sim::SimOptions;
use crate::sweep::{attractor, Class, WindowSettings};
use crate::Error;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// A periodic orbit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeriodicOrbit {
    /// Section of the fixed point.
    pub section: Section,
    /// The state on the section.
    pub point: Vec<f64>,
    /// Period.
    pub period: f64,
    /// Resolved impacts per period.
    pub impacts_per_period: usize,
    /// Whether the orbit sticks on the seat (chatter with sticking).
    pub sticks: bool,
    /// Floquet multipliers `[re, im]`: the trivial one (1, for the flow direction) first,
    /// then the eigenvalues of the section map's Jacobian.
    pub multipliers: Vec<[f64; 2]>,
    /// Whether every non-trivial multiplier lies inside the unit circle.
    pub stable: bool,
    /// Newton's final correction (size of the last step).
    pub residual: f64,
}

impl PeriodicOrbit {
    /// The section map's multipliers: [`Self::multipliers`] without the trivial one (as a
    /// branch point lists them).
    pub fn section_multipliers(&self) -> &[[f64; 2]] {
        self.multipliers.get(1..).unwrap_or(&[])
    }
}

/// Indices of the section's free coordinates.
fn free<M: ImpactingSystem<N>, const N: usize>(section: Section) -> Vec<usize> {
    let fixed = section.fixed::<M, N>();
    (0..N).filter(|i| *i != fixed).collect()
}

/// The fixed point of `m` applications of the section map near `y0` (a state on the section),
/// by Newton's method with the analytic Jacobian.
pub fn fixed_point<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    section: Section,
    y0: &[f64; N],
    m: usize,
    opts: &SimOptions,
) -> Result<PeriodicOrbit, Error> {
    if m == 0 {
        return Err(Error::setting(
            "m",
            0.0,
            "need at least one map application",
        ));
    }
    let idx = free::<M, N>(section);
    let d = idx.len();
    let mut y = *y0;
    let mut last = f64::INFINITY;
    for _ in 0..40 {
        let (mut z, mut jac, mut period): ([f64; N], DMatrix<f64>, f64) =
            (y, DMatrix::identity(N, N), 0.0);
        for _ in 0..m {
            let s = map(model, section, &z, opts)?;
            jac = &s.jacobian * jac;
            period += s.time;
            z = s.next;
        }
        let g = DVector::from_fn(d, |i, _| z[idx[i]] - y[idx[i]]);
        let jr = DMatrix::from_fn(d, d, |r, c| jac[(idx[r], idx[c])]);
        let a = &jr - DMatrix::identity(d, d);
        let step = a.lu().solve(&g).ok_or_else(|| {
            Error::InvalidState("singular Newton matrix: a multiplier is 1".into())
        })?;
        for i in 0..d {
            y[idx[i]] -= step[i];
        }
        last = step.amax();
        if last <= 1e-11 * (1.0 + y.iter().fold(0.0f64, |a, v| a.max(v.abs()))) {
            let ev = spectrum::eigenvalues(&jr);
            let mut multipliers = vec![[1.0, 0.0]];
            multipliers.extend(ev.iter().map(|l| [l.re, l.im]));
            return Ok(PeriodicOrbit {
                section,
                point: y.to_vec(),
                period,
                impacts_per_period: if section == Section::Impact { m } else { 0 },
                sticks: false,
                stable: ev.iter().all(|l| l.norm() < 1.0),
                multipliers,
                residual: last,
            });
        }
    }
    Err(Error::NoSolution(format!(
        "Newton's method for the periodic orbit did not converge (last step {last:e})"
    )))
}

/// The periodic orbit that the motion from `y0` settles on: simulated, classified, then
/// refined by Newton's method. An orbit with sticking leaves from the release point every
/// period, so its section map is constant: its multipliers are 0.
pub fn attracting_orbit<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    y0: [f64; N],
    opts: &SimOptions,
    window: &WindowSettings,
) -> Result<PeriodicOrbit, Error> {
    let a = attractor(model, y0, opts, window)?;
    // The seed is the whole state at the window's last section crossing, on the section
    // exactly (position 0 at an impact, velocity 0 at a maximum): any dimension.
    let seed = |state: &Option<Vec<f64>>, zero: usize, what: &str| -> Result<[f64; N], Error> {
        let s = state
            .as_ref()
            .filter(|s| s.len() == N)
            .ok_or_else(|| Error::InvalidState(format!("no {what} in the window")))?;
        let mut y = [0.0; N];
        y.copy_from_slice(s);
        y[zero] = 0.0;
        Ok(y)
    };
    match a.class {
        Class::ImpactingPeriodic(k) => fixed_point(
            model,
            Section::Impact,
            &seed(&a.last_impact_state, M::POS, "impact")?,
            k as usize,
            opts,
        ),
        Class::Periodic => fixed_point(
            model,
            Section::Maximum,
            &seed(&a.last_maximum_state, M::VEL, "maximum")?,
            1,
            opts,
        ),
        Class::ChatterSticking => {
            let period = a.period.ok_or_else(|| {
                Error::InvalidState("fewer than two sticking phases in the window".into())
            })?;
            Ok(PeriodicOrbit {
                section: Section::Impact,
                point: a.y_end.clone(),
                period,
                impacts_per_period: (a.impacts as f64 * period / window.window).round() as usize,
                sticks: true,
                multipliers: vec![[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]][..N.min(3)].to_vec(),
                stable: true,
                residual: 0.0,
            })
        }
        Class::Equilibrium => Err(Error::NoSolution(
            "the motion settles on an equilibrium: no periodic orbit".into(),
        )),
        Class::Pinned => Err(Error::NoSolution(
            "the motion comes to rest on a stop (a pseudo-equilibrium): no periodic orbit".into(),
        )),
        Class::ImpactingStop(_) => Err(Error::NoSolution(
            "the orbit impacts only a stop other than the seat: its section map (on the seat) \
             is not defined"
                .into(),
        )),
        Class::Irregular => Err(Error::NoSolution(
            "no period found in the window (irregular motion): no periodic orbit to refine".into(),
        )),
    }
}
