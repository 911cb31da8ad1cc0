//! A model in reversed time. With `z = S y` (`S` negates the velocity coordinate) and
//! `s = −t`, the backward flow is `dz/ds = −S f(S z)`, whose position again moves with the
//! velocity, `z[POS]' = z[VEL]`: the simulator integrates it unchanged. A forward impact
//! `y⁻ → y⁺ = R(y⁻)` read backwards arrives at the seat in the state `S y⁺` and leaves in
//! `S y⁻ = S R⁻¹(y⁺)`, so the reversed model's impact law is `S R⁻¹ S` (the valve's
//! `y2 → −r y2` becomes `z2 → −z2 / r`).

use crate::model::{ImpactingSystem, Parameters, VectorField};
use crate::Error;

/// An impacting model that can be run backwards: it provides its inverse impact law.
pub trait Reversible<const N: usize>: ImpactingSystem<N> + Clone {
    /// The state just before an impact from the state just after it (the inverse of
    /// [`ImpactingSystem::impact`]).
    fn inverse_impact(&self, after: &[f64; N]) -> [f64; N];

    /// Whether the impact law can be inverted at these parameters (a plastic impact cannot).
    fn check_reversible(&self) -> Result<(), Error> {
        Ok(())
    }

    /// The backward vector field in the reversed coordinates `z = S y`: by default
    /// `−S f(S z)`. A model whose backward flow is unstable in directions that do not matter
    /// (an attracting circle carrying a forcing phase, say) may return a field with the same
    /// motion and those directions kept attracting.
    fn reversed_rhs(&self, z: &[f64; N]) -> [f64; N] {
        let f = self.rhs(&flip::<Self, N>(z));
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = if i == Self::VEL { f[i] } else { -f[i] };
        }
        out
    }

    /// The Jacobian of [`reversed_rhs`](Self::reversed_rhs): by default `−S J(S z) S`.
    fn reversed_jacobian(&self, z: &[f64; N]) -> [[f64; N]; N] {
        let j = self.jacobian(&flip::<Self, N>(z));
        let s = |i: usize| if i == Self::VEL { -1.0 } else { 1.0 };
        let mut out = [[0.0; N]; N];
        for r in 0..N {
            for c in 0..N {
                out[r][c] = -s(r) * j[r][c] * s(c);
            }
        }
        out
    }
}

/// `S y`: the state with its velocity negated (an involution: forward to reversed and back).
pub fn flip<M: ImpactingSystem<N>, const N: usize>(y: &[f64; N]) -> [f64; N] {
    let mut z = *y;
    z[M::VEL] = -z[M::VEL];
    z
}

/// A model in reversed time (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reversed<M>(M);

impl<M> Reversed<M> {
    /// The model in reversed time, if its impact law can be inverted.
    pub fn new<const N: usize>(model: M) -> Result<Self, Error>
    where
        M: Reversible<N>,
    {
        model.check_reversible()?;
        Ok(Reversed(model))
    }

    /// The forward model.
    pub fn forward(&self) -> &M {
        &self.0
    }
}

impl<M: Parameters> Parameters for Reversed<M> {
    fn param_names(&self) -> &'static [&'static str] {
        self.0.param_names()
    }
    fn param(&self, name: &str) -> Result<f64, Error> {
        self.0.param(name)
    }
    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        Ok(Reversed(self.0.with_param(name, value)?))
    }
}

impl<M: Reversible<N>, const N: usize> VectorField<N> for Reversed<M> {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn state_names(&self) -> [&'static str; N] {
        self.0.state_names()
    }
    fn rhs(&self, z: &[f64; N]) -> [f64; N] {
        self.0.reversed_rhs(z)
    }
    fn jacobian(&self, z: &[f64; N]) -> [[f64; N]; N] {
        self.0.reversed_jacobian(z)
    }
    fn in_domain(&self, z: &[f64; N]) -> bool {
        self.0.in_domain(&flip::<M, N>(z))
    }
    fn state_bound(&self) -> f64 {
        self.0.state_bound()
    }
}

impl<M: Reversible<N>, const N: usize> ImpactingSystem<N> for Reversed<M> {
    const POS: usize = M::POS;
    const VEL: usize = M::VEL;

    fn impact(&self, z: &[f64; N]) -> [f64; N] {
        flip::<M, N>(&self.0.inverse_impact(&flip::<M, N>(z)))
    }

    /// Central differences of [`impact`](ImpactingSystem::impact) (the reversed model is
    /// simulated, never differentiated through its impacts).
    fn impact_jacobian(&self, z: &[f64; N]) -> [[f64; N]; N] {
        let mut out = [[0.0; N]; N];
        for c in 0..N {
            let h = 1e-7 * (1.0 + z[c].abs());
            let (mut a, mut b) = (*z, *z);
            a[c] += h;
            b[c] -= h;
            let (fa, fb) = (self.impact(&a), self.impact(&b));
            for r in 0..N {
                out[r][c] = (fa[r] - fb[r]) / (2.0 * h);
            }
        }
        out
    }

    /// Held on the seat, the other coordinates follow the forward seat dynamics backwards.
    fn stuck_rhs(&self, z: &[f64; N]) -> [f64; N] {
        let f = self.0.stuck_rhs(&flip::<M, N>(z));
        let mut out = [0.0; N];
        for i in 0..N {
            if i != M::POS && i != M::VEL {
                out[i] = -f[i];
            }
        }
        out
    }
}
