//! The local chatter map: once impacts accumulate on the seat, the rest of the sequence is
//! summed from a local expansion of the flow instead of being integrated impact by impact.
//!
//! After an impact the system leaves the seat with velocity `v > 0` under an acceleration
//! `A = f(y)[VEL] < 0` with rate ("jerk") `J = (Df(y) f(y))[VEL]`. The flight time `τ` is the
//! small root of the cubic Taylor polynomial of the position, `v + A τ/2 + J τ²/6 = 0` (to
//! first order `τ = τ0 (1 + 2 J v / (3 A²))`, `τ0 = -2 v / A`); the return velocity is
//! `w = v + A τ + J τ²/2` and the other components follow `y + τ f + τ²/2 Df f`. The impact
//! law turns `w` into the next `v`. Iterating this map until the rest of the sequence can be
//! extrapolated from its last four flights (a power series in `r^k` along the sequence, its
//! error bounded from two successive extrapolations; or, where the restitution varies, until
//! the plain geometric tail is within the budget, its flights' corrections and the drift of
//! the acceleration over it bounded) and adding that tail gives the accumulation time.
//!
//! Before that, while the flights are still too long for the cubic map, models that supply
//! Taylor series of their flow ([`ImpactingSystem::taylor`]) have each flight solved from the
//! series (the first positive root of the position series, by Newton), to near machine
//! precision with a truncation estimate; these impacts are reported individually.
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
        /// Time of the impact from which the cubic map summed.
        t_start: f64,
        /// Accumulation time.
        t: f64,
        /// State at accumulation.
        y: [f64; N],
        /// Impacts summed by the cubic map (not reported individually).
        impacts: u64,
        /// Error estimate of `t`.
        error: f64,
    },
    /// The seat force grows to zero before the impacts accumulate: the map hands back after
    /// `impacts` impacts at time `t` with the state `y` just after the last impact law.
    Incomplete {
        /// Time of the impact from which the cubic map summed (if it did).
        t_start: f64,
        /// Time of the last impact handled.
        t: f64,
        /// State just after it.
        y: [f64; N],
        /// Impacts summed by the cubic map (not reported individually).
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
    /// The field, its Jacobian and their product J·f (the jerk is its velocity component)
    /// at the start of the flight.
    f: [f64; N],
    jac: [[f64; N]; N],
    jf: [f64; N],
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
        f,
        jac,
        jf,
    })
}

/// One flight of the cubic map from the post-impact state `y` (on the seat, moving up): its
/// time and the state just before the next impact, as the map takes it; `None` where the map
/// has no flight (no return, or a correction beyond what it trusts).
pub fn cubic_flight<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    y: &[f64; N],
) -> Option<(f64, [f64; N])> {
    flight(m, y)
        .filter(|fl| fl.correction.abs() <= MAX_CORRECTION && fl.tau.is_finite())
        .map(|fl| (fl.tau, fl.y_pre))
}

/// J·f at `y`: the second time derivative of the state along the flow.
fn second_derivative<M: ImpactingSystem<N>, const N: usize>(m: &M, y: &[f64; N]) -> [f64; N] {
    let f = m.rhs(y);
    let jac = m.jacobian(y);
    std::array::from_fn(|i| (0..N).map(|k| jac[i][k] * f[k]).sum())
}

/// First-order propagation of the cubic map's errors along the flights it takes: the
/// signed error (map minus true) of the state after the last impact and of the elapsed time.
/// Each flight adds its own truncation (the third derivative `d3`, from the first flight, in
/// the state, and S τ⁴/24 in the position, S = d3[VEL]) and carries the error it starts with
/// through its linearised flight map (the state-transition matrix to second order in τ, with
/// the flight time's sensitivity) and the impact law's Jacobian.
struct Carried<const N: usize> {
    d3: [f64; N],
    dy: [f64; N],
    dt: f64,
}

impl<const N: usize> Carried<N> {
    fn flight<M: ImpactingSystem<N>>(&mut self, m: &M, fl: &Flight<N>) {
        let (pos, vel) = (M::POS, M::VEL);
        let tau = fl.tau;
        let w = fl.y_pre[vel];
        if w.is_nan() || w >= 0.0 {
            // A return at zero speed: the flight time's sensitivity is unbounded, and the
            // estimate falls back to the sum of the flights' terms.
            self.dt = f64::NAN;
            return;
        }
        // Φ dy with Φ = I + τ J + τ²/2 J².
        let j_dy: [f64; N] =
            std::array::from_fn(|i| (0..N).map(|k| fl.jac[i][k] * self.dy[k]).sum());
        let jj_dy: [f64; N] = std::array::from_fn(|i| (0..N).map(|k| fl.jac[i][k] * j_dy[k]).sum());
        let phi_dy: [f64; N] =
            std::array::from_fn(|i| self.dy[i] + tau * j_dy[i] + 0.5 * tau * tau * jj_dy[i]);
        let s = self.d3[vel];
        let dtau = -phi_dy[pos] / w - s * tau.powi(4) / (24.0 * -w);
        let f_pre: [f64; N] = std::array::from_fn(|i| fl.f[i] + tau * fl.jf[i]);
        let mut dz: [f64; N] =
            std::array::from_fn(|i| phi_dy[i] - self.d3[i] * tau.powi(3) / 6.0 + f_pre[i] * dtau);
        dz[pos] = 0.0;
        let r = m.impact_jacobian(&fl.y_pre);
        self.dy = std::array::from_fn(|i| (0..N).map(|k| r[i][k] * dz[k]).sum());
        self.dy[pos] = 0.0;
        self.dt += dtau;
    }

    /// The error estimate from the carried time error plus `more` (the tail's share): twice
    /// its size, a margin for what the first-order propagation leaves out (the change of
    /// `d3` over the sequence, terms of second order in the errors). Zero when the
    /// propagation broke down (the sum of the flights' terms then stands alone).
    fn bound(&self, more: f64) -> f64 {
        let e = 2.0 * (self.dt + more).abs();
        if e.is_finite() {
            e
        } else {
            0.0
        }
    }
}

/// Share of the chatter tolerance for all the flights solved from the series in one sequence
/// (the cubic map and its tail have the rest). Each flight may use [`SERIES_SPEND`] of the
/// share its predecessors left unused, so the estimates never sum past the share. (A fixed
/// allowance per flight, `share / ((n + 1)(n + 2))` for flight `n`, held the short last flights
/// of a sequence to ~1e-15 although their errors fall fastest, and they took two orders more:
/// case b summed afresh 95.9 -> 89.3 million instructions with the unused share.)
const SERIES_SHARE: f64 = 0.25;
/// Fraction of the unused series share one flight may take (0.3-0.7 cost the same).
const SERIES_SPEND: f64 = 0.5;

/// Receives an impact solved individually: (time, state before the law, state after).
pub type ImpactSink<'a, const N: usize> = dyn FnMut(f64, &[f64; N], &[f64; N]) + 'a;

/// What the series flights have learnt about which order handles which flight length, kept
/// for a whole run so that most flights take the cheapest sufficient order at the first try.
/// (The truncation error is still checked on every flight.)
#[derive(Debug, Clone)]
pub struct SeriesMemory {
    /// Largest predicted flight time handled by each order.
    ok: [f64; SERIES_ORDERS.len()],
    /// Smallest predicted flight time that failed with each order.
    failed: [f64; SERIES_ORDERS.len()],
}

impl Default for SeriesMemory {
    fn default() -> Self {
        SeriesMemory {
            ok: [0.0; SERIES_ORDERS.len()],
            failed: [f64::INFINITY; SERIES_ORDERS.len()],
        }
    }
}

impl SeriesMemory {
    /// The order index to try first for a flight of predicted length `tau`, or `None` when
    /// even the highest order failed on a shorter flight (the integrator takes it).
    fn first(&self, tau: f64) -> Option<usize> {
        let top = SERIES_ORDERS.len() - 1;
        if tau >= self.failed[top] && tau > self.ok[top] {
            return None;
        }
        Some(
            (0..SERIES_ORDERS.len())
                .find(|&i| tau <= self.ok[i] || (self.ok[i] == 0.0 && tau < self.failed[i]))
                .unwrap_or(top),
        )
    }
}

/// Orders of the Taylor series tried for one flight, cheapest first.
/// The cost grows as the order squared, so the ladder is fine enough that a flight seldom
/// takes a much higher order than it needs (from [6, 10, 16, 26]: case b summed afresh ~7%
/// faster).
const SERIES_ORDERS: [usize; 7] = [6, 8, 10, 13, 16, 20, 26];
// (flight_of_order is instantiated with K = order + 1 coefficients for each of these.)

/// One flight from the seat solved from the model's Taylor series: the flight time, the state
/// just before the next impact, and the estimated error of the flight time.
/// `first` is the index into [`SERIES_ORDERS`] to start from; on success the index of the
/// order used is returned with the flight.
fn series_flight<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    y: &[f64; N],
    tail_factor: f64,
    tol: f64,
    memory: &mut SeriesMemory,
) -> Option<(f64, [f64; N], f64)> {
    let v = y[M::VEL];
    let a = m.rhs(y)[M::VEL];
    if !(v > 0.0 && a < 0.0) {
        return None;
    }
    let tau_guess = -2.0 * v / a;
    let first = memory.first(tau_guess)?;
    for index in first..SERIES_ORDERS.len() {
        let attempt = match index {
            0 => flight_of_order::<M, N, 7>(m, y, tail_factor, tol),
            1 => flight_of_order::<M, N, 9>(m, y, tail_factor, tol),
            2 => flight_of_order::<M, N, 11>(m, y, tail_factor, tol),
            3 => flight_of_order::<M, N, 14>(m, y, tail_factor, tol),
            4 => flight_of_order::<M, N, 17>(m, y, tail_factor, tol),
            5 => flight_of_order::<M, N, 21>(m, y, tail_factor, tol),
            _ => flight_of_order::<M, N, 27>(m, y, tail_factor, tol),
        };
        match attempt {
            Attempt::Done(tau, y_pre, error) => {
                memory.ok[index] = memory.ok[index].max(tau_guess);
                return Some((tau, y_pre, error));
            }
            Attempt::TooShort { hopeless } => {
                memory.failed[index] = memory.failed[index].min(tau_guess);
                if hopeless {
                    // No order is tried on this flight: remember that for the longer ones.
                    let top = SERIES_ORDERS.len() - 1;
                    memory.failed[top] = memory.failed[top].min(tau_guess);
                    return None;
                }
            }
            Attempt::Invalid => return None,
        }
    }
    None
}

/// One try at a flight with a series of `K` coefficients (order `K - 1`).
enum Attempt<const N: usize> {
    Done(f64, [f64; N], f64),
    /// The truncation error is too large; `hopeless` if far too large for any order.
    TooShort {
        hopeless: bool,
    },
    /// The series or the flight is unusable (no series, no return, leaves the domain).
    Invalid,
}

fn flight_of_order<M: ImpactingSystem<N>, const N: usize, const K: usize>(
    m: &M,
    y: &[f64; N],
    tail_factor: f64,
    tol: f64,
) -> Attempt<N> {
    let (pos, vel) = (M::POS, M::VEL);
    let v = y[vel];
    let mut c = [[0.0; N]; K];
    if K < 4 || !m.taylor(y, &mut c) {
        return Attempt::Invalid;
    }
    // Q(tau) = P(tau) / tau for the position series P; its root is the flight time. Q, Q' and
    // Q'' each from their own coefficients, evaluated in even and odd halves (two chains of
    // half the length: the iteration waits on every evaluation).
    let mut q0 = [0.0; K];
    let mut q1 = [0.0; K];
    let mut q2 = [0.0; K];
    for j in 0..K - 1 {
        q0[j] = c[j + 1][pos];
    }
    for j in 0..K - 2 {
        q1[j] = (j + 1) as f64 * q0[j + 1];
    }
    for j in 0..K - 3 {
        q2[j] = (j + 1) as f64 * q1[j + 1];
    }
    let q = |tau: f64| halves(&q0[..K - 1], tau);
    let q_and_derivatives = |tau: f64| {
        (
            halves(&q0[..K - 1], tau),
            halves(&q1[..K - 2], tau),
            halves(&q2[..K - 3], tau),
        )
    };
    // Start from the root of the cubic Taylor polynomial.
    let (c2, c3) = (c[2][pos], c[3][pos]);
    let disc = c2 * c2 - 4.0 * c3 * v;
    if c2 >= 0.0 {
        return Attempt::Invalid;
    }
    let mut tau = if disc > 0.0 {
        2.0 * v / (-c2 + disc.sqrt())
    } else {
        -v / c2
    };
    // Halley's iteration converges cubically: once a correction is below 1e-6 of the root,
    // the error left after it is of the order of its cube, far below rounding, so no further
    // iteration is needed to confirm it.
    let mut converged = false;
    for _ in 0..40 {
        let (val, der, sec) = q_and_derivatives(tau);
        // tau - 2 Q Q' / (2 Q'² - Q Q''): one division on the chain.
        let next = tau - 2.0 * val * der / (2.0 * der * der - val * sec);
        if !(next.is_finite() && next > 0.0) {
            break;
        }
        let done = (next - tau).abs() <= 1e-6 * next;
        tau = next;
        if done {
            converged = true;
            break;
        }
    }
    if !converged {
        return Attempt::TooShort { hopeless: true };
    }
    if q(0.25 * tau) <= 0.0 || q(0.5 * tau) <= 0.0 || q(0.75 * tau) <= 0.0 {
        return Attempt::TooShort { hopeless: true };
    }
    let mut y_pre = [0.0; N];
    let (mut powk, mut pow_last) = (1.0, 1.0);
    for ck in c.iter() {
        for i in 0..N {
            y_pre[i] += ck[i] * powk;
        }
        pow_last = powk;
        powk *= tau;
    }
    // pow_last = tau^(K-1); the last two terms estimate the truncation.
    let w = y_pre[vel];
    let last = |i: usize| (c[K - 1][i] * pow_last).abs() + (c[K - 2][i] * pow_last / tau).abs();
    // Time error from the truncated position, plus the later flights shifted by the
    // relative error of the return velocity.
    let error = last(pos) / w.abs() + last(vel) / w.abs() * tau * tail_factor;
    if !(w < 0.0 && error.is_finite()) {
        return Attempt::Invalid;
    }
    if error > tol {
        // A far-off estimate at a high order means a long flight: the integrator takes it.
        return Attempt::TooShort {
            hopeless: K >= 17 && error > 1e6 * tol,
        };
    }
    y_pre[pos] = 0.0;
    if !m.in_domain(&y_pre) {
        return Attempt::Invalid;
    }
    Attempt::Done(tau, y_pre, error)
}

/// The polynomial with coefficients `a` (constant first) at `x`, as its even part plus `x`
/// times its odd part, each by Horner's rule in `x²`.
#[inline(always)]
fn halves(a: &[f64], x: f64) -> f64 {
    let x2 = x * x;
    let (mut even, mut odd) = (0.0, 0.0);
    let n = a.len();
    let mut k = n;
    if n % 2 == 1 {
        k -= 1;
        even = a[k];
    }
    while k >= 2 {
        k -= 2;
        odd = odd * x2 + a[k + 1];
        even = even * x2 + a[k];
    }
    even + x * odd
}

/// Tries to sum the chatter sequence that starts with the post-impact state `y` at time `t`
/// (on the seat, moving up). `tol` bounds the estimated error of the accumulation time.
/// Impacts solved individually from the model's Taylor series are passed to `on_impact`
/// as (time, state before, state after).
pub fn sum<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    t: f64,
    y: &[f64; N],
    tol: f64,
    memory: &mut SeriesMemory,
    on_impact: &mut ImpactSink<'_, N>,
) -> Outcome<N> {
    sum_until(m, t, y, tol, f64::INFINITY, memory, on_impact)
}

/// [`sum`] that never goes past `horizon` (a run's end time). A sequence whose accumulation
/// lies beyond it is taken flight by flight, every impact before the horizon counted: the
/// outcome is then [`Outcome::Incomplete`] at the last impact before the horizon (or
/// [`Outcome::NotApplicable`] when the first flight already crosses it), and the caller
/// integrates the flight that crosses. An accumulation within rounding of the horizon (its
/// remaining flights below the resolution of time there) is complete at the horizon.
pub fn sum_until<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    t: f64,
    y: &[f64; N],
    tol: f64,
    horizon: f64,
    memory: &mut SeriesMemory,
    on_impact: &mut ImpactSink<'_, N>,
) -> Outcome<N> {
    let vel = M::VEL;
    let mut state = *y;
    let mut t_now = t;
    let mut error = 0.0;
    let mut resolved = 0u64;
    // The cubic map's estimate scales as v^3: retry it only when that predicts success.
    let mut next_cubic_check = f64::INFINITY;
    // The speed and relative correction of the last try refused for its correction.
    let mut last_refusal: Option<(f64, f64)> = None;
    loop {
        let v = state[vel];
        let outcome = if v <= next_cubic_check {
            let map_tol = (1.0 - SERIES_SHARE) * tol;
            // The speed at which an estimate `e`, scaling as v³, would come down to `share`.
            let retry_at = |share: f64, e: f64| {
                if e.is_finite() {
                    v * (share / e).cbrt()
                } else {
                    0.5 * v
                }
            };
            let (outcome, admission) = cubic(m, t_now, &state, map_tol, horizon);
            match admission {
                Admission::Estimate(e) if e.is_finite() && e > tol => {
                    next_cubic_check = retry_at(tol, e);
                }
                // The correction tends to a multiple of v, but where the seat force is weak
                // it keeps a large part that does not shrink with v (case b: 0.18 at v = 0.49,
                // 0.05 at v = 0.011): the map is retried where the line through the last two
                // refusals reaches the bound (but not below a quarter of the next rule, so
                // that a line that never reaches it cannot put the map off for good), or,
                // after the first, where a correction proportional to v would (8 refused
                // tries per sequence with that alone).
                Admission::Correction(c) => {
                    let proportional = v * (MAX_CORRECTION / c);
                    next_cubic_check = match last_refusal {
                        Some((v0, c0)) if c0 > c && v0 > v => {
                            let slope = (c0 - c) / (v0 - v);
                            (v - (c - MAX_CORRECTION) / slope)
                                .clamp(0.25 * proportional, proportional)
                        }
                        _ => proportional,
                    };
                    last_refusal = Some((v, c));
                }
                _ => {}
            }
            // The map is admitted on a prediction from its first flight; the estimate of an
            // accumulation time from the flights it took can come out above its share. Then
            // the series takes the next flight, and the map is tried again where its v³
            // scaling predicts success. (A sequence the map hands back incomplete is not held
            // to the tolerance: the integrator goes on from it.)
            match outcome {
                Outcome::Complete { error: e, .. } if e > map_tol || e.is_nan() => {
                    next_cubic_check = retry_at(map_tol, e);
                    Outcome::NotApplicable
                }
                _ => outcome,
            }
        } else {
            Outcome::NotApplicable
        };
        match outcome {
            Outcome::NotApplicable => {}
            Outcome::Complete {
                t_start,
                t,
                y,
                impacts,
                error: e,
            } => {
                return Outcome::Complete {
                    t_start,
                    t,
                    y,
                    impacts,
                    error: error + e,
                }
            }
            Outcome::Incomplete {
                t_start,
                t,
                y,
                impacts,
                error: e,
            } => {
                return Outcome::Incomplete {
                    t_start,
                    t,
                    y,
                    impacts,
                    error: error + e,
                }
            }
        }
        // One more flight from the series, if the model has one and it is accurate.
        let r_guess = {
            let mut probe = state;
            probe[vel] = -state[vel];
            let back = m.impact(&probe)[vel];
            if state[vel] > 0.0 {
                (back / state[vel]).clamp(0.0, 0.999)
            } else {
                0.0
            }
        };
        let tail_factor = r_guess / (1.0 - r_guess);
        let allowance = (SERIES_SHARE * tol - error).max(0.0) * SERIES_SPEND;
        match series_flight(m, &state, tail_factor, allowance, memory) {
            Some((tau, y_pre, e)) if resolved < MAX_IMPACTS && tau <= (horizon - t_now) => {
                t_now += tau;
                error += e;
                resolved += 1;
                let after = m.impact(&y_pre);
                on_impact(t_now, &y_pre, &after);
                state = after;
                if state[vel] <= 0.0 {
                    // A plastic impact: the seat holds or releases; the simulator decides.
                    return Outcome::Incomplete {
                        t_start: t_now,
                        t: t_now,
                        y: state,
                        impacts: 0,
                        error,
                    };
                }
            }
            _ => {
                if resolved == 0 {
                    return Outcome::NotApplicable;
                }
                return Outcome::Incomplete {
                    t_start: t_now,
                    t: t_now,
                    y: state,
                    impacts: 0,
                    error,
                };
            }
        }
    }
}

/// The rest of a sequence after its last four flights, extrapolated from them, with a bound on
/// the extrapolation's error, and the change of the state over the rest; `None` where the
/// flights are not yet close to geometric or the restitution varies.
///
/// Near the accumulation the chatter map contracts the speed by the restitution `r` along a
/// one-dimensional fibre (the seat at rest is a line of fixed points, neutral along itself),
/// so with a constant restitution the flights' times and every component's change are power
/// series in `r^k` along the sequence: `x_k = a r^k + b r^{2k} + c r^{3k} + ...` (the first
/// term the geometric tail, the second the flights' first-order corrections and the drift of
/// the state, the third second order). The three are fitted to the last three flights (k = 0,
/// -1, -2) and summed over k = 1, 2, ... in closed form. The same sum from the three flights
/// before (k = -1, -2, -3) differs from it by what the fit leaves out, `d r^{4k}` and higher;
/// for `r^{4k}` the error is `r⁴/(1 - r⁴)` times that difference (less for the higher
/// powers), and the bound is twice that, plus the rounding of the weighted sums (their weights
/// grow as `r` approaches 1). The tail is taken only within 1% of the plain geometric one
/// (the corrections small, the expansion converging). (The map iterated every flight until
/// its plain geometric tail, `τ r/(1 - r)`, was within a thousandth of the tolerance: 43
/// flights per sequence in case b.) A restitution that depends on the state changes the limit
/// ratio along the sequence, outside this model: then `None`, and the map iterates on.
fn extrapolated_tail<const N: usize>(
    flights: [(f64, [f64; N], f64); 4],
    weights: &mut Option<TailWeights>,
) -> Option<(f64, f64, [f64; N])> {
    let r = flights[0].2;
    if !(r > 0.0 && r < 0.99) || flights.iter().any(|f| (f.2 - r).abs() > 1e-13 * r) {
        return None;
    }
    // The restitution is constant along a sequence: its weights are computed once.
    let w = match weights {
        Some(tw) if tw.r == r => tw.w,
        _ => {
            let tw = TailWeights::new(r)?;
            *weights = Some(tw);
            tw.w
        }
    };
    let extrapolate = |x: [f64; 3]| w[0] * x[0] + w[1] * x[1] + w[2] * x[2];
    let times = flights.map(|f| f.0);
    let tail = extrapolate([times[0], times[1], times[2]]);
    // From one flight earlier: the sum from k = 0 on, less the newest flight.
    let earlier = extrapolate([times[1], times[2], times[3]]) - times[0];
    let geometric = times[0] * r / (1.0 - r);
    // Only near the geometric limit (the corrections a small part of the tail).
    if !(tail > 0.0 && (tail - geometric).abs() <= 0.01 * geometric) {
        return None;
    }
    let r4 = r.powi(4);
    let rounding = 16.0 * f64::EPSILON * (0..3).map(|i| (w[i] * times[i]).abs()).sum::<f64>();
    let bound = 2.0 * (tail - earlier).abs() * r4 / (1.0 - r4) + rounding;
    let dy =
        std::array::from_fn(|i| extrapolate([flights[0].1[i], flights[1].1[i], flights[2].1[i]]));
    Some((tail, bound, dy))
}

/// The weights of [`extrapolated_tail`] for one restitution `r`: `w` with
/// `sum_{k>=1} x_k = w · (x_0, x_-1, x_-2)` for `x` in the span of `r^k`, `r^2k`, `r^3k`.
#[derive(Debug, Clone, Copy)]
struct TailWeights {
    r: f64,
    w: [f64; 3],
}

impl TailWeights {
    /// The solution of `M^T w = s`, `M`'s rows the three powers at k = 0, -1, -2 and `s`
    /// their sums; `None` if singular.
    fn new(r: f64) -> Option<Self> {
        let q = 1.0 / r;
        let m = [
            [1.0, 1.0, 1.0],
            [q, q * q, q * q * q],
            [q * q, q.powi(4), q.powi(6)],
        ];
        let sums = [1, 2, 3].map(|j| r.powi(j) / (1.0 - r.powi(j)));
        Some(TailWeights {
            r,
            w: solve3_transposed(&m, &sums)?,
        })
    }
}

/// `state` moved on by `change`, put on the seat at rest: where a summed sequence ends.
fn at_rest_after<M: ImpactingSystem<N>, const N: usize>(
    state: &[f64; N],
    change: impl Fn(usize) -> f64,
) -> [f64; N] {
    let mut y: [f64; N] = std::array::from_fn(|i| state[i] + change(i));
    y[M::POS] = 0.0;
    y[M::VEL] = 0.0;
    y
}

/// `w` with `M^T w = s` for a 3×3 `M`, by Cramer's rule; `None` if `M` is singular.
fn solve3_transposed(m: &[[f64; 3]; 3], s: &[f64; 3]) -> Option<[f64; 3]> {
    let a: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[j][i]));
    let det = |a: &[[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(&a);
    if !(d.abs() > 0.0 && d.is_finite()) {
        return None;
    }
    Some(std::array::from_fn(|c| {
        let mut ac = a;
        for (row, &v) in ac.iter_mut().zip(s) {
            row[c] = v;
        }
        det(&ac) / d
    }))
}

/// The cubic map alone: sums the sequence from the post-impact state `y` at time `t` if its
/// estimated error, predicted from the first flight, is below `tol`. Returns the outcome and
/// that prediction (infinite when the map does not apply at all). The outcome's own error,
/// from the flights actually taken, can come out a little above `tol`; [`sum`] holds it to
/// its share.
pub fn cubic_sum<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    t: f64,
    y: &[f64; N],
    tol: f64,
) -> (Outcome<N>, f64) {
    let (outcome, admission) = cubic(m, t, y, tol, f64::INFINITY);
    let estimate = match admission {
        Admission::Estimate(e) => e,
        Admission::Refused | Admission::Correction(_) => f64::INFINITY,
    };
    (outcome, estimate)
}

/// What the cubic map's first flight predicted.
enum Admission {
    /// The error estimate of the whole sequence (scaling as v³).
    Estimate(f64),
    /// The first flight's relative correction was above [`MAX_CORRECTION`] (it scales as v).
    Correction(f64),
    /// The map does not apply here for another reason.
    Refused,
}

/// [`cubic_sum`] with what its first flight predicted, never past `horizon` (see
/// [`sum_until`]).
fn cubic<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    t: f64,
    y: &[f64; N],
    tol: f64,
    horizon: f64,
) -> (Outcome<N>, Admission) {
    let na = (Outcome::NotApplicable, Admission::Refused);
    let Some(first) = flight(m, y) else {
        return na;
    };
    if !first.tau.is_finite() {
        return na;
    }
    if first.correction.abs() > MAX_CORRECTION {
        return (
            Outcome::NotApplicable,
            Admission::Correction(first.correction.abs()),
        );
    }
    let v0 = y[M::VEL];
    let after = m.impact(&first.y_pre);
    let w0 = -first.y_pre[M::VEL];
    if w0 <= 0.0 {
        return na;
    }
    let ratio = after[M::VEL] / w0;
    if !(0.0..1.0).contains(&ratio) {
        return na;
    }
    // Third derivatives from the change of J·f over the first flight; S is the velocity's.
    let jf_end = second_derivative(m, &first.y_pre);
    let d3: [f64; N] = std::array::from_fn(|i| (jf_end[i] - first.jf[i]) / first.tau);
    let s = d3[M::VEL].abs();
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
    if m.seat_force(&y_acc) >= 0.0 {
        return na;
    }
    if estimate.is_nan() || estimate > tol {
        return (Outcome::NotApplicable, Admission::Estimate(estimate));
    }

    let mut state = *y;
    let mut elapsed = 0.0;
    // Two estimates of the time's error: the sum of each flight's `term`, which assumes
    // flights that shrink by a constant ratio, and the error carried along the flights
    // actually taken, which also holds where the seat force fades within the sequence and
    // the later flights lengthen. The larger is reported.
    let mut error: f64 = 0.0;
    let mut carried = Carried {
        d3,
        dy: [0.0; N],
        dt: 0.0,
    };
    let mut impacts = 0u64;
    // The last four flights (time and change of the state after the impact law), newest at
    // `impacts % 4`, for the extrapolated tail.
    let mut recent = [(0.0, [0.0; N], 0.0); 4];
    // The map hands the sequence back after `impacts` flights, `elapsed` after its start.
    let handed_back = |y: [f64; N], elapsed: f64, impacts: u64, error: f64| {
        (
            Outcome::Incomplete {
                t_start: t,
                t: t + elapsed,
                y,
                impacts,
                error,
            },
            Admission::Estimate(estimate),
        )
    };
    let mut weights = None;
    loop {
        let v = state[M::VEL];
        // Time left before the horizon (from the start, so that it keeps its precision).
        let left = (horizon - t) - elapsed;
        let fl = match flight(m, &state) {
            Some(fl) if fl.correction.abs() <= MAX_CORRECTION && fl.tau <= left => fl,
            _ => {
                if impacts == 0 {
                    return (Outcome::NotApplicable, Admission::Estimate(estimate));
                }
                return handed_back(state, elapsed, impacts, error.max(carried.bound(0.0)));
            }
        };
        elapsed += fl.tau;
        error += term(fl.tau, v);
        carried.flight(m, &fl);
        let before = state;
        state = m.impact(&fl.y_pre);
        let v_new = state[M::VEL];
        let r = if fl.y_pre[M::VEL] < 0.0 {
            v_new / -fl.y_pre[M::VEL]
        } else {
            0.0
        };
        let change = std::array::from_fn(|i| state[i] - before[i]);
        recent[(impacts % 4) as usize] = (fl.tau, change, r);
        impacts += 1;
        if impacts >= 4 && v_new > 0.0 {
            let last = |j: u64| recent[((impacts - 1 - j) % 4) as usize];
            let flights = [last(0), last(1), last(2), last(3)];
            if let Some((tail, bound, dy)) = extrapolated_tail(flights, &mut weights) {
                // The truncation of the flights the tail stands for (scaling as v³).
                let rest = term(fl.tau, v) * r.powi(3) / (1.0 - r.powi(3));
                let tail_shift = tail * carried.dy[M::VEL] / v_new;
                let so_far = (error + rest).max(carried.bound(tail_shift));
                // Within what is left of the tolerance, and a small part of the estimate
                // (which stays sharp) or of the tolerance.
                let allowed = (0.05 * so_far).max(1e-3 * tol).min(0.5 * (tol - so_far));
                let at_rest = at_rest_after::<M, N>(&state, |i| dy[i]);
                // The seat must still hold where the sequence ends (else iterate on: the
                // flights find where it lets go).
                if bound <= allowed && tail <= left - fl.tau && m.seat_force(&at_rest) < 0.0 {
                    state = at_rest;
                    return (
                        Outcome::Complete {
                            t_start: t,
                            t: t + elapsed + tail,
                            y: state,
                            impacts,
                            error: so_far + bound,
                        },
                        Admission::Estimate(estimate),
                    );
                }
            }
        }
        let tail = if r < 1.0 {
            fl.tau * r / (1.0 - r)
        } else {
            f64::INFINITY
        };
        // The geometric tail is exact but for the flights' relative corrections (the
        // first-order term, of size `correction`, shrinking with the speed) and the drift of
        // the acceleration over the tail (J·tail/A): once the time they can move is below
        // the budget, sum the tail instead of iterating to the end.
        let drift = (fl.jf[M::VEL] * tail / -m.rhs(&state)[M::VEL]).abs();
        let tail_error = tail * (fl.correction.abs() / (1.0 - r * r) + drift);
        // Past the horizon the flights are taken one by one until one crosses it, unless the
        // rest is below the resolution of time there.
        let left = left - fl.tau;
        let unresolved = horizon.is_finite() && tail <= 4.0 * f64::EPSILON * horizon.abs();
        if !(tail <= left || unresolved || v_new <= 0.0) {
            if impacts >= MAX_IMPACTS {
                return handed_back(state, elapsed, impacts, error.max(carried.bound(0.0)));
            }
            continue;
        }
        if tail <= 1e-3 * tol
            || (tail_error.is_finite() && tail_error <= 1e-3 * tol)
            || v_new <= 0.0
            || impacts >= MAX_IMPACTS
            || unresolved
        {
            // The tail's own error: a hundredth of it when it is negligible anyway, else
            // the bound above.
            let tail_bound = if tail <= 1e-3 * tol || !tail_error.is_finite() {
                0.01 * tail
            } else {
                tail_error.max(0.01 * tail.min(1e-3 * tol))
            };
            let tail = if tail.is_finite() { tail } else { 0.0 };
            // The tail's flights scale with the speed they start from: shifted by its
            // relative error.
            let tail_shift = if tail > 0.0 && v_new > 0.0 {
                tail * carried.dy[M::VEL] / v_new
            } else {
                0.0
            };
            let f = m.rhs(&state);
            state = at_rest_after::<M, N>(&state, |i| tail * f[i]);
            return (
                Outcome::Complete {
                    t_start: t,
                    t: (t + elapsed + tail).min(horizon),
                    y: state,
                    impacts,
                    error: error.max(carried.bound(tail_shift)) + tail_bound,
                },
                Admission::Estimate(estimate),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::extrapolated_tail;

    /// Sequences `x_k = a Σ_j s_j λ^{j-1} r^{jk}` (six powers of `r^k`, signs `s_j`, `λ` the
    /// relative size of each order), seen at k = 0, -1, -2, -3, over a grid of restitutions
    /// from 0.05 to 0.98 and of λ from 1e-7 to 3e-3: the extrapolated tail is within its bound
    /// of the exact sum `a Σ_j s_j λ^{j-1} r^j / (1 - r^j)`, its bound is not far above the
    /// error where the fourth power leads, and a component whose change is minus the flight
    /// time (a clock) extrapolates to minus the tail.
    #[test]
    fn the_extrapolated_tail_is_within_its_bound_of_the_exact_sum() {
        let signs = [
            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            [1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
            [1.0, 0.5, -2.0, 3.0, -1.0, 0.7],
        ];
        let (mut checked, mut refused, mut sharp) = (0, 0, 0);
        for i in 0..60 {
            let r = 0.05 + 0.93 * i as f64 / 59.0;
            for l in 0..20 {
                let lambda = 1e-7 * (1e6f64).powf(l as f64 / 19.0);
                for s in &signs {
                    let a = 1e-4;
                    let x = |k: f64| {
                        (0..6)
                            .map(|j| a * s[j] * lambda.powi(j as i32) * r.powf((j + 1) as f64 * k))
                            .sum::<f64>()
                    };
                    let exact: f64 = (0..6)
                        .map(|j| {
                            let rj = r.powi(j as i32 + 1);
                            a * s[j] * lambda.powi(j as i32) * rj / (1.0 - rj)
                        })
                        .sum();
                    let flights = [0.0, -1.0, -2.0, -3.0].map(|k| (x(k), [-x(k), 0.0], r));
                    let Some((tail, bound, dy)) = extrapolated_tail(flights, &mut None) else {
                        refused += 1;
                        continue;
                    };
                    let error = (tail - exact).abs();
                    assert!(
                        error <= bound,
                        "r {r}, λ {lambda:e}, signs {s:?}: error {error:e} > bound {bound:e}"
                    );
                    assert!(
                        (dy[0] + tail).abs() <= 1e-15 * tail + bound,
                        "r {r}: clock {} vs {tail}",
                        dy[0]
                    );
                    assert_eq!(dy[1], 0.0);
                    // Where the fourth power leads (well above the rounding, and the
                    // flights three back still in the expansion's range, λ r⁻³ small), the
                    // bound is twice the error (2 r⁴/(1 - r⁴) times the difference against
                    // r⁴/(1 - r⁴)), but for the higher powers' share.
                    let fourth = a * lambda.powi(3) * r.powi(4) / (1.0 - r.powi(4));
                    let rounding = 1e3 * f64::EPSILON * a / (1.0 - r).powi(3);
                    if fourth > rounding && lambda <= 1e-2 * r.powi(3) {
                        assert!(
                            bound <= 2.5 * error,
                            "r {r}, λ {lambda:e}: bound {bound:e}, error {error:e}"
                        );
                        sharp += 1;
                    }
                    checked += 1;
                }
            }
        }
        assert!(
            checked >= 3000 && refused >= 300 && sharp >= 300,
            "{checked} checked, {refused} refused, {sharp} sharp"
        );
    }

    /// A restitution that changes along the sequence is outside the model: no tail.
    #[test]
    fn a_varying_restitution_gives_no_extrapolated_tail() {
        for dr in [1e-11, 1e-8, 1e-4] {
            let flights =
                [0.0, 1.0, 2.0, 3.0].map(|j| (1e-4 * 0.8f64.powf(-j), [0.0; 2], 0.8 + dr * j));
            assert!(extrapolated_tail(flights, &mut None).is_none(), "{dr}");
        }
        let flights = [0.0, 1.0, 2.0, 3.0].map(|j| (1e-4 * 0.8f64.powf(-j), [0.0; 2], 0.8));
        assert!(extrapolated_tail(flights, &mut None).is_some());
    }
}
