//! Maps on sections, with analytic Jacobians.
//!
//! The impact map takes a state just before an impact (on the seat, `y[VEL] < 0`) through the
//! impact law and the following flight to the state just before the next impact. Its Jacobian
//! is `(I − f' e_POSᵀ / f'[POS]) Φ R_y`: the impact law's Jacobian `R_y`, the flight's
//! state-transition matrix `Φ` (variational equations) and the projection onto the section at
//! arrival. The Poincaré map on the maxima of the position is `(I − f e_VELᵀ / f[VEL]) Φ`. A
//! grazing arrival (`f'[POS] = y[VEL] → 0`) is reported as an error, never divided by.
//! Section coordinates are the state components other than the one the section fixes.
//!
//! An impact at another stop than the seat (an upper lift stop) on the way is part of the
//! flight: its saltation matrix `R + (f⁺ − R f⁻) e_POSᵀ / f⁻[POS]` joins the Jacobian.

use crate::flow::{integrate, StepperOptions, Tangent, TangentFlight};
use crate::model::ImpactingSystem;
use crate::sim::{Event, Recorder, Sampling, SimOptions, Simulator};
use crate::Error;
use nalgebra::DMatrix;
use serde::Serialize;

/// A section of the state space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Section {
    /// Just before an impact: `y[POS] = 0`, `y[VEL] < 0`.
    Impact,
    /// A maximum of the position in flight: `y[VEL] = 0`, falling.
    Maximum,
}

impl Section {
    /// The component the section fixes.
    pub fn fixed<M: ImpactingSystem<N>, const N: usize>(&self) -> usize {
        match self {
            Section::Impact => M::POS,
            Section::Maximum => M::VEL,
        }
    }
}

/// One application of a map.
#[derive(Debug, Clone, PartialEq)]
pub struct MapStep<const N: usize> {
    /// The full state at arrival on the section.
    pub next: [f64; N],
    /// Time of flight.
    pub time: f64,
    /// Jacobian of the map in the full state (`N × N`, with the section's fixed direction
    /// projected out).
    pub jacobian: DMatrix<f64>,
}

fn grazing(v: f64) -> Error {
    Error::InvalidState(format!(
        "grazing contact (normal velocity {v:e}): the map is singular here"
    ))
}

/// The state-transition matrix of the free flow from `y0` over time `t` (variational equations,
/// tolerance `tol`).
pub fn flow_jacobian<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    y0: &[f64; N],
    t: f64,
    tol: f64,
) -> Result<([f64; N], DMatrix<f64>), Error> {
    let f = TangentFlight(model);
    let opts = StepperOptions {
        rtol: tol,
        atol: tol,
        ..StepperOptions::default()
    };
    let (end, _) = integrate(&f, 0.0, Tangent::identity(*y0), t, opts)?;
    Ok((end.y, DMatrix::from_fn(N, N, |r, c| end.phi[r][c])))
}

/// Applies the map of `section` once from the full state `y` (on the section), with the
/// simulator options `opts` (its tolerance is also used for the variational equations).
pub fn map<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    section: Section,
    y: &[f64; N],
    opts: &SimOptions,
) -> Result<MapStep<N>, Error> {
    let (pos, vel) = (M::POS, M::VEL);
    let tol = opts.stepper.rtol;
    let mut o = *opts;
    o.sampling = Sampling::None;
    o.maxima = section == Section::Maximum;
    o.max_events = 1;
    let sim = Simulator::new(model, o)?;
    let (start, r_y) = match section {
        Section::Impact => {
            if y[pos] != 0.0 || y[vel] >= 0.0 {
                return Err(Error::InvalidState(
                    "not a state just before an impact".into(),
                ));
            }
            let rj = model.impact_jacobian(y);
            (model.impact(y), DMatrix::from_fn(N, N, |r, c| rj[r][c]))
        }
        Section::Maximum => {
            if y[vel] != 0.0 || y[pos] <= 0.0 {
                return Err(Error::InvalidState(
                    "not a maximum of the position in flight".into(),
                ));
            }
            (*y, DMatrix::identity(N, N))
        }
    };
    // Each run stops after its first event (the budget). An impact at another stop than the
    // seat is a step of the flight: its saltation matrix joins the Jacobian and the flight
    // goes on from the state after it.
    let mut state = start;
    let mut elapsed = 0.0;
    let mut jac = r_y;
    let mut segments = 0;
    let (t1, next) = loop {
        let mut rec = Recorder::default();
        let _ = sim.run(0.0, state, 1e4, &mut rec)?;
        match (section, rec.events.first()) {
            (_, Some(Event::Impact { t, before, after }))
                if model.stop_of(before).is_some_and(|k| k > 0) =>
            {
                let k = model.stop_of(before).unwrap_or(0);
                let (_, phi) = flow_jacobian(model, &state, *t, tol)?;
                jac = saltation(model, k, before, after)? * phi * jac;
                state = *after;
                elapsed += *t;
                segments += 1;
                if segments > MAX_STOP_IMPACTS || elapsed > 1e4 {
                    return Err(Error::InvalidState(format!(
                        "no return to the section after {segments} impacts at the other stops"
                    )));
                }
            }
            (Section::Impact, Some(Event::Impact { t, before, .. })) => break (*t, *before),
            (Section::Maximum, Some(Event::Maximum { t, y })) => break (*t, *y),
            (_, Some(Event::Graze { y, .. })) => return Err(grazing(y[vel])),
            (_, Some(e)) => {
                return Err(Error::InvalidState(format!(
                    "the flight ends in a {} instead of the next section crossing",
                    e.kind()
                )))
            }
            (_, None) => return Err(Error::InvalidState("no return to the section".into())),
        }
    };
    // The last flight, to the section (its Jacobian multiplied in the order of one flight).
    let (_, phi) = flow_jacobian(model, &state, t1, tol)?;
    let t1 = elapsed + t1;
    let fixed = section.fixed::<M, N>();
    let f1 = model.rhs(&next);
    let normal = f1[fixed];
    if normal.abs() <= 1e-9 * (1.0 + f1.iter().fold(0.0f64, |m, v| m.max(v.abs()))) {
        return Err(grazing(normal));
    }
    let mut proj: DMatrix<f64> = DMatrix::identity(N, N);
    for r in 0..N {
        proj[(r, fixed)] -= f1[r] / normal;
    }
    let mut next = next;
    next[fixed] = 0.0;
    Ok(MapStep {
        next,
        time: t1,
        jacobian: proj * phi * jac,
    })
}

/// Impacts at other stops than the seat allowed inside one application of a map.
pub const MAX_STOP_IMPACTS: usize = 64;

/// The saltation matrix of an impact at stop `k` (`before` on the stop, `after` the law
/// applied): `S = R + (f⁺ − R f⁻) e_POSᵀ / f⁻[POS]`, the derivative of the flow through the
/// impact (the impact time moves with the state). A grazing impact is an error.
pub fn saltation<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    k: usize,
    before: &[f64; N],
    after: &[f64; N],
) -> Result<DMatrix<f64>, Error> {
    let (pos, vel) = (M::POS, M::VEL);
    let fm = model.rhs(before);
    let fp = model.rhs(after);
    if fm[pos].abs() <= 1e-9 * (1.0 + fm.iter().fold(0.0f64, |m, v| m.max(v.abs()))) {
        return Err(grazing(before[vel]));
    }
    let rj = model.stop_impact_jacobian(k, before);
    let mut s = DMatrix::from_fn(N, N, |i, j| rj[i][j]);
    for i in 0..N {
        let rf: f64 = (0..N).map(|j| rj[i][j] * fm[j]).sum();
        s[(i, pos)] += (fp[i] - rf) / fm[pos];
    }
    Ok(s)
}
