//! The local chatter map: once impacts accumulate on the seat, the rest of the sequence is
//! summed from a local expansion of the flow instead of being integrated impact by impact.
//!
//! After an impact the system leaves the seat with velocity `v > 0` under an acceleration
//! `A = f(y)[VEL] < 0` with rate ("jerk") `J = (Df(y) f(y))[VEL]`. The flight time `τ` is the
//! small root of the cubic Taylor polynomial of the position, `v + A τ/2 + J τ²/6 = 0` (to
//! first order `τ = τ0 (1 + 2 J v / (3 A²))`, `τ0 = -2 v / A`); the return velocity is
//! `w = v + A τ + J τ²/2` and the other components follow `y + τ f + τ²/2 Df f`. The impact
//! law turns `w` into the next `v`. Iterating this map until the remaining flights sum to a
//! negligible time and adding that geometric tail gives the accumulation time.
//!
//! The neglected quartic term of the position is estimated from the change of `J` over one
//! flight (`S`); its effect on the flight time and, through the return velocity, on all later
//! flights is summed over the geometric sequence. The map takes over only when that estimate
//! is below the tolerance, and the estimate is reported with the accumulation time (tests
//! compare it with fully resolved chatter).

use crate::model::ImpactingSystem;

/// What the chatter map did with a sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome<const N: usize> {
    /// The expansion is not accurate enough here (or the seat does not hold): integrate.
    NotApplicable,
    /// The impacts accumulate at `t` where the state is `y` (on the seat, at rest).
    Complete {
        /// Accumulation time.
        t: f64,
        /// State at accumulation.
        y: [f64; N],
        /// Impacts summed.
        impacts: u64,
        /// Error estimate of `t`.
        error: f64,
    },
    /// The seat force grows to zero before the impacts accumulate: the map hands back after
    /// `impacts` impacts at time `t` with the state `y` just after the last impact law.
    Incomplete {
        /// Time of the last summed impact.
        t: f64,
        /// State just after it.
        y: [f64; N],
        /// Impacts summed.
        impacts: u64,
        /// Error estimate of `t`.
        error: f64,
    },
}

/// Largest relative first-order correction at which the second-order map is trusted.
const MAX_CORRECTION: f64 = 0.05;
/// Hard cap on the impacts summed in one sequence.
const MAX_IMPACTS: u64 = 1_000_000;

struct Flight<const N: usize> {
    tau: f64,
    /// State just before the next impact (on the seat).
    y_pre: [f64; N],
    correction: f64,
    jerk: f64,
}

fn flight<M: ImpactingSystem<N>, const N: usize>(m: &M, y: &[f64; N]) -> Option<Flight<N>> {
    let v = y[M::VEL];
    let f = m.rhs(y);
    let a = f[M::VEL];
    if !(a < 0.0 && v > 0.0) {
        return None;
    }
    let jac = m.jacobian(y);
    let mut jf = [0.0; N];
    for i in 0..N {
        jf[i] = (0..N).map(|k| jac[i][k] * f[k]).sum();
    }
    let jerk = jf[M::VEL];
    let correction = 2.0 * jerk * v / (3.0 * a * a);
    // The flight time is the small positive root of the cubic Taylor polynomial of the
    // position, v + (A/2) tau + (J/6) tau^2 = 0, taken in its cancellation-free form.
    let disc = 0.25 * a * a - 4.0 * (jerk / 6.0) * v;
    if disc <= 0.0 {
        return None;
    }
    let tau = 2.0 * v / (-0.5 * a + disc.sqrt());
    let w = v + a * tau + 0.5 * jerk * tau * tau;
    let mut y_pre = *y;
    for i in 0..N {
        y_pre[i] += tau * f[i] + 0.5 * tau * tau * jf[i];
    }
    y_pre[M::POS] = 0.0;
    y_pre[M::VEL] = w.min(0.0);
    Some(Flight {
        tau,
        y_pre,
        correction,
        jerk,
    })
}

fn jerk_at<M: ImpactingSystem<N>, const N: usize>(m: &M, y: &[f64; N]) -> f64 {
    let f = m.rhs(y);
    let jac = m.jacobian(y);
    (0..N).map(|k| jac[M::VEL][k] * f[k]).sum()
}

/// Tries to sum the chatter sequence that starts with the post-impact state `y` at time `t`
/// (on the seat, moving up). `tol` bounds the estimated error of the accumulation time.
pub fn sum<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    t: f64,
    y: &[f64; N],
    tol: f64,
) -> Outcome<N> {
    let Some(first) = flight(m, y) else {
        return Outcome::NotApplicable;
    };
    if first.correction.abs() > MAX_CORRECTION || !first.tau.is_finite() {
        return Outcome::NotApplicable;
    }
    let v0 = y[M::VEL];
    let after = m.impact(&first.y_pre);
    let w0 = -first.y_pre[M::VEL];
    if w0 <= 0.0 {
        return Outcome::NotApplicable;
    }
    let ratio = after[M::VEL] / w0;
    if !(0.0..1.0).contains(&ratio) {
        return Outcome::NotApplicable;
    }
    // Third-order size S from the change of the jerk over the first flight.
    let s = ((jerk_at(m, &first.y_pre) - first.jerk) / first.tau).abs();
    let term = |tau: f64, v: f64| {
        s * tau.powi(4) / (24.0 * v) + s * tau.powi(3) / (6.0 * v) * tau / (1.0 - ratio)
    };
    let estimate = term(first.tau, v0) / (1.0 - ratio.powi(3));
    // The seat must still hold at the predicted accumulation time.
    let t_acc = first.tau / (1.0 - ratio);
    let mut y_acc = *y;
    let f = m.rhs(y);
    for i in 0..N {
        y_acc[i] += t_acc * f[i];
    }
    if !(estimate <= tol) || m.seat_force(&y_acc) >= 0.0 {
        return Outcome::NotApplicable;
    }

    let mut state = *y;
    let mut elapsed = 0.0;
    let mut error = 0.0;
    let mut impacts = 0u64;
    loop {
        let v = state[M::VEL];
        let fl = match flight(m, &state) {
            Some(fl) if fl.correction.abs() <= MAX_CORRECTION => fl,
            _ => {
                if impacts == 0 {
                    return Outcome::NotApplicable;
                }
                return Outcome::Incomplete {
                    t: t + elapsed,
                    y: state,
                    impacts,
                    error,
                };
            }
        };
        elapsed += fl.tau;
        error += term(fl.tau, v);
        impacts += 1;
        state = m.impact(&fl.y_pre);
        let v_new = state[M::VEL];
        let r = if fl.y_pre[M::VEL] < 0.0 {
            v_new / -fl.y_pre[M::VEL]
        } else {
            0.0
        };
        let tail = if r < 1.0 { fl.tau * r / (1.0 - r) } else { f64::INFINITY };
        if tail <= 1e-3 * tol || v_new <= 0.0 || impacts >= MAX_IMPACTS {
            let tail = if tail.is_finite() { tail } else { 0.0 };
            let f = m.rhs(&state);
            for i in 0..N {
                state[i] += tail * f[i];
            }
            state[M::POS] = 0.0;
            state[M::VEL] = 0.0;
            return Outcome::Complete {
                t: t + elapsed + tail,
                y: state,
                impacts,
                error: error + 0.01 * tail,
            };
        }
    }
}
