//! Models as data: smooth vector fields ([`VectorField`]) and impacting systems
//! ([`ImpactingSystem`]), with their implementations.
//!
//! A model is a smooth vector field on the open side of a seat, the seat itself (a coordinate
//! `y[POS] = 0` whose rate is the velocity coordinate `y[VEL]`), an impact law applied when the
//! velocity is non-positive on the seat, and the dynamics while the system is held on the seat.
//! The simulator ([`crate::sim`]) is the only place that decides what an event is; models only
//! answer questions about states.

pub mod forced;
pub mod params;
pub mod stops;

pub use forced::{Autonomous, ForcedOscillator};
pub use params::Parameters;
pub use stops::{AtStop, Bound, Frame};

pub mod normal_form;
pub use normal_form::HopfNormalForm;

/// A smooth vector field `y' = f(y)` with state dimension `N` and named parameters: what
/// equilibria, their stability and the Hopf analysis need.
pub trait VectorField<const N: usize>: Parameters + Sync {
    /// Short model name, used in file metadata.
    fn name(&self) -> &'static str;

    /// Names of the state components, used as CSV column names.
    fn state_names(&self) -> [&'static str; N];

    /// The vector field (for an impacting system: the free-flight phase).
    fn rhs(&self, y: &[f64; N]) -> [f64; N];

    /// Jacobian of [`rhs`](Self::rhs): `jac[i][j] = d rhs_i / d y_j`.
    fn jacobian(&self, y: &[f64; N]) -> [[f64; N]; N];

    /// Second derivative as a bilinear form, `D²f(y)[u, v]`. The default differentiates the
    /// Jacobian by central differences; models should give it exactly (the first Lyapunov
    /// coefficient near its zero needs exact derivatives).
    fn second(&self, y: &[f64; N], u: &[f64; N], v: &[f64; N]) -> [f64; N] {
        let h = 1e-5 * (1.0 + y.iter().fold(0.0f64, |m, c| m.max(c.abs())));
        let shifted = |sign: f64| {
            let mut z = *y;
            for i in 0..N {
                z[i] += sign * h * v[i];
            }
            let j = self.jacobian(&z);
            let mut out = [0.0; N];
            for i in 0..N {
                out[i] = (0..N).map(|k| j[i][k] * u[k]).sum();
            }
            out
        };
        let (p, m) = (shifted(1.0), shifted(-1.0));
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = (p[i] - m[i]) / (2.0 * h);
        }
        out
    }

    /// Third derivative as a trilinear form, `D³f(y)[u, v, w]`; the default differentiates
    /// [`second`](Self::second) by central differences.
    fn third(&self, y: &[f64; N], u: &[f64; N], v: &[f64; N], w: &[f64; N]) -> [f64; N] {
        let h = 1e-4 * (1.0 + y.iter().fold(0.0f64, |m, c| m.max(c.abs())));
        let (mut zp, mut zm) = (*y, *y);
        for i in 0..N {
            zp[i] += h * w[i];
            zm[i] -= h * w[i];
        }
        let (p, m) = (self.second(&zp, u, v), self.second(&zm, u, v));
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = (p[i] - m[i]) / (2.0 * h);
        }
        out
    }

    /// Whether a state lies in the model's domain of definition (used to reject trial steps
    /// and to validate states).
    fn in_domain(&self, y: &[f64; N]) -> bool {
        y.iter().all(|v| v.is_finite())
    }

    /// The largest magnitude a component of an initial state may have: a simulation from
    /// further out would spend its whole budget in one excursion. The default is unbounded.
    fn state_bound(&self) -> f64 {
        f64::INFINITY
    }

    /// A starting guess for an equilibrium at the current parameters, if the model knows one.
    fn equilibrium_guess(&self) -> Option<[f64; N]> {
        None
    }
}

/// An impacting hybrid system with state dimension `N`: a [`VectorField`] for free flight,
/// plus the seat, the impact law and the dynamics on the seat.
///
/// The seat is `y[POS] = 0` with the open region `y[POS] > 0`, and the flow satisfies
/// `y[POS]' = y[VEL]`. At a contact with `y[VEL] <= 0` the impact law [`impact`](Self::impact)
/// applies. While held on the seat (`y[POS] = y[VEL] = 0`) the state follows
/// [`stuck_rhs`](Self::stuck_rhs) until the seat force ([`seat_force`](Self::seat_force))
/// becomes non-negative, which is the release condition.
pub trait ImpactingSystem<const N: usize>: VectorField<N> {
    /// Index of the position coordinate whose zero is the seat.
    const POS: usize;
    /// Index of the velocity coordinate, `y[POS]' = y[VEL]`.
    const VEL: usize;

    /// The impact law, applied to the state just before impact (on the seat, velocity <= 0).
    fn impact(&self, y: &[f64; N]) -> [f64; N];

    /// Jacobian of the impact law.
    fn impact_jacobian(&self, y: &[f64; N]) -> [[f64; N]; N];

    /// The vector field while held on the seat (position and velocity stay zero).
    fn stuck_rhs(&self, y: &[f64; N]) -> [f64; N];

    /// Acceleration of the free flow at the seat with zero velocity: negative means the seat
    /// holds the system (sticking), zero or positive means it lifts off.
    fn seat_force(&self, y: &[f64; N]) -> f64 {
        let mut s = *y;
        s[Self::POS] = 0.0;
        s[Self::VEL] = 0.0;
        self.rhs(&s)[Self::VEL]
    }

    /// Number of stops: the seat (stop 0) and any further bounds on `y[POS]` (stops
    /// `1..stops()`, each with its own impact law, held dynamics and release condition).
    /// The default is the seat alone. Models with more stops override every `stop_*` method.
    fn stops(&self) -> usize {
        1
    }

    /// The bound stop `k` puts on `y[POS]`; stop 0 is the seat, `Bound::Lower(0.0)`.
    fn stop_bound(&self, _k: usize) -> Bound {
        Bound::Lower(0.0)
    }

    /// The impact law at stop `k` (the state on the stop, moving into it). Stop 0 is
    /// [`impact`](Self::impact).
    fn stop_impact(&self, _k: usize, y: &[f64; N]) -> [f64; N] {
        self.impact(y)
    }

    /// Jacobian of [`stop_impact`](Self::stop_impact).
    fn stop_impact_jacobian(&self, _k: usize, y: &[f64; N]) -> [[f64; N]; N] {
        self.impact_jacobian(y)
    }

    /// The vector field while held on stop `k` (position on the bound, velocity zero).
    fn stop_rhs(&self, _k: usize, y: &[f64; N]) -> [f64; N] {
        self.stuck_rhs(y)
    }

    /// The force on stop `k` at rest there, signed like [`seat_force`](Self::seat_force):
    /// negative holds the system on the stop, zero or positive releases it. The default is
    /// the free flow's acceleration away from the stop.
    fn stop_force(&self, k: usize, y: &[f64; N]) -> f64 {
        if k == 0 {
            return self.seat_force(y);
        }
        let b = self.stop_bound(k);
        let mut s = *y;
        s[Self::POS] = b.value();
        s[Self::VEL] = 0.0;
        b.sign() * self.rhs(&s)[Self::VEL]
    }

    /// The stop a state lies on: `Some(k)` when `y[POS]` equals stop `k`'s bound exactly
    /// (the simulator sets states on a stop exactly), `None` in the open region.
    fn stop_of(&self, y: &[f64; N]) -> Option<usize> {
        (0..self.stops()).find(|&k| y[Self::POS] == self.stop_bound(k).value())
    }

    /// Taylor coefficients of the free flow through `y`: `c[k] = y^(k)(0) / k!` for `k < K`.
    /// Models that can compute them (by recursive series arithmetic) return `true`; the
    /// chatter map then solves each short flight on the seat from the series to near machine
    /// precision. The default returns `false` (the cubic chatter map alone is used).
    fn taylor<const K: usize>(&self, _y: &[f64; N], _c: &mut [[f64; N]; K]) -> bool {
        false
    }
}
