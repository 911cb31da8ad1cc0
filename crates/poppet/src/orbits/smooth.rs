//! Cycles of the free (smooth) flow on the section of the position's maxima, ignoring the seat:
//! the cycle born at a Hopf point, continued until it touches the seat. Past grazing it is a
//! virtual orbit of the unconstrained flow, which is what lets the grazing monitor (the minimum
//! position over the cycle) change sign and be located.

use crate::flow::{Dop853, Field, StepperOptions, Tangent, TangentFlight};
use crate::model::ImpactingSystem;
use crate::sim::contact::bracketed_root;
use crate::Error;
use nalgebra::DMatrix;

/// One return to the section `y[VEL] = 0` (falling) of the free flow, with its Jacobian
/// (projected onto the section) and the lowest position on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothReturn<const N: usize> {
    /// State at the return.
    pub next: [f64; N],
    /// Return time.
    pub time: f64,
    /// Jacobian of the return map in the full state.
    pub jacobian: DMatrix<f64>,
    /// Lowest position between the two maxima (the grazing monitor).
    pub min_position: f64,
    /// The state at that lowest position.
    pub min_state: [f64; N],
    /// State-transition matrix of the flow over the return time.
    pub phi: DMatrix<f64>,
}

/// The return map of the free flow on the maxima of the position, from `y` (with `y[VEL] = 0`).
pub fn smooth_return<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    y: &[f64; N],
    tol: f64,
) -> Result<SmoothReturn<N>, Error> {
    let (pos, vel) = (M::POS, M::VEL);
    let f = TangentFlight(model);
    let opts = StepperOptions {
        rtol: tol,
        atol: tol,
        ..StepperOptions::default()
    };
    let mut st: Dop853<Tangent<N>> = Dop853::new(opts);
    let (mut t, mut s) = (0.0, Tangent::identity(*y));
    let mut fs = f
        .eval(&s)
        .ok_or_else(|| Error::InvalidState("outside the model's domain".into()))?;
    let mut h = st.initial_step(&f, &s, &fs);
    let mut min_position = f64::INFINITY;
    let mut min_state = *y;
    let mut rising = false;
    for _ in 0..1_000_000 {
        let step = st.advance(&f, t, &s, &fs, h, 1e4)?;
        let (v0, v1) = (step.y0.y[vel], step.y1.y[vel]);
        if v0 < 0.0 && v1 >= 0.0 || (v0 > 0.0 && v1 <= 0.0 && rising) {
            let d = st
                .dense(&f, &step)
                .ok_or_else(|| Error::InvalidState("outside the model's domain".into()))?;
            let th = bracketed_root(0.0, 1.0, |th| {
                let (val, der) = d.component(vel, th);
                (val, der * d.h)
            });
            let at = d.eval(th);
            if v0 < 0.0 {
                if at.y[pos] < min_position {
                    min_position = at.y[pos];
                    min_state = at.y;
                }
                rising = true;
            } else {
                // The next maximum: the return.
                let time = d.time(th);
                let phi = DMatrix::from_fn(N, N, |r, c| at.phi[r][c]);
                let f1 = model.rhs(&at.y);
                let normal = f1[vel];
                if normal.abs() < 1e-12 {
                    return Err(Error::InvalidState("degenerate maximum".into()));
                }
                let mut proj: DMatrix<f64> = DMatrix::identity(N, N);
                for r in 0..N {
                    proj[(r, vel)] -= f1[r] / normal;
                }
                let mut next = at.y;
                next[vel] = 0.0;
                return Ok(SmoothReturn {
                    next,
                    time,
                    jacobian: &proj * &phi,
                    min_position,
                    min_state,
                    phi,
                });
            }
        }
        t = step.t1();
        s = step.y1;
        fs = step.f1;
        h = step.h_next;
    }
    Err(Error::NoSolution(
        "no return to the section of maxima".into(),
    ))
}
