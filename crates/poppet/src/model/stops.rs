//! Stops beyond the seat: bounds on the position coordinate, and the view of a model in
//! which one of its stops is the seat.
//!
//! Stop `k` bounds `y[POS]` from below or above. In the coordinates of its [`Frame`],
//! `z[POS] = s (y[POS] − b)` and `z[VEL] = s y[VEL]` (`s = +1` below, `−1` above), the stop is
//! a seat `z[POS] = 0` with the open side `z[POS] > 0`. [`AtStop`] is the model in those
//! coordinates with stop `k`'s laws as its seat laws, so the simulator's contact, chatter and
//! sticking logic (written for the seat) runs on every stop unchanged.

use super::{ImpactingSystem, Parameters, VectorField};
use crate::Error;
use serde::Serialize;

/// A bound on the position coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Bound {
    /// `y[POS] >= b` (the seat is `Lower(0.0)`).
    Lower(f64),
    /// `y[POS] <= b` (an upper lift stop).
    Upper(f64),
}

impl Bound {
    /// The bound's value `b`.
    pub fn value(&self) -> f64 {
        match *self {
            Bound::Lower(b) | Bound::Upper(b) => b,
        }
    }

    /// `+1` for a lower bound, `−1` for an upper one: the sign that makes the gap
    /// `s (y[POS] − b)` positive on the open side.
    pub fn sign(&self) -> f64 {
        match self {
            Bound::Lower(_) => 1.0,
            Bound::Upper(_) => -1.0,
        }
    }

    /// The coordinates in which this bound is the seat.
    pub fn frame(&self) -> Frame {
        Frame {
            sign: self.sign(),
            bound: self.value(),
        }
    }
}

/// The affine change of coordinates that makes a stop the seat: `z[POS] = s (y[POS] − b)`,
/// `z[VEL] = s y[VEL]`, the other components unchanged. The seat's frame (`s = 1`, `b = 0`)
/// is the identity, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// `s`: `+1` or `−1`.
    pub sign: f64,
    /// `b`.
    pub bound: f64,
}

impl Frame {
    /// The seat's frame (the identity).
    pub const SEAT: Frame = Frame {
        sign: 1.0,
        bound: 0.0,
    };

    /// The gap to the stop, `s (x − b)`.
    #[inline]
    pub fn gap(&self, x: f64) -> f64 {
        self.sign * (x - self.bound)
    }

    /// The position on the stop's open side at gap `g`, `b + s g`.
    #[inline]
    pub fn position(&self, g: f64) -> f64 {
        self.bound + self.sign * g
    }

    /// A state in the stop's coordinates.
    #[inline]
    pub fn to<const N: usize>(&self, y: &[f64; N], pos: usize, vel: usize) -> [f64; N] {
        let mut z = *y;
        z[pos] = self.gap(y[pos]);
        z[vel] = self.sign * y[vel];
        z
    }

    /// A state back from the stop's coordinates.
    #[inline]
    pub fn from<const N: usize>(&self, z: &[f64; N], pos: usize, vel: usize) -> [f64; N] {
        let mut y = *z;
        y[pos] = self.position(z[pos]);
        y[vel] = self.sign * z[vel];
        y
    }

    /// A tangent vector (a rate, a Taylor coefficient of order ≥ 1) in the stop's coordinates
    /// (the linear part of the change; it is its own inverse).
    #[inline]
    pub fn tangent<const N: usize>(&self, v: &[f64; N], pos: usize, vel: usize) -> [f64; N] {
        let mut w = *v;
        w[pos] = self.sign * v[pos];
        w[vel] = self.sign * v[vel];
        w
    }

    /// A matrix `A` as `T A T` in the stop's coordinates (`T` the linear part).
    pub fn matrix<const N: usize>(
        &self,
        a: &[[f64; N]; N],
        pos: usize,
        vel: usize,
    ) -> [[f64; N]; N] {
        let t = |i: usize| {
            if i == pos || i == vel {
                self.sign
            } else {
                1.0
            }
        };
        let mut out = *a;
        for (i, row) in out.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v *= t(i) * t(j);
            }
        }
        out
    }
}

/// A model seen from its stop `k`: in the stop's [`Frame`], with the stop's impact law, held
/// dynamics and release condition as the seat's. What the simulator runs its contact,
/// chatter and sticking logic on for every stop but the seat.
#[derive(Debug, Clone, Copy)]
pub struct AtStop<'m, M> {
    model: &'m M,
    k: usize,
    frame: Frame,
}

impl<'m, M> AtStop<'m, M> {
    /// The view of `model` from its stop `k`.
    pub fn new<const N: usize>(model: &'m M, k: usize) -> Self
    where
        M: ImpactingSystem<N>,
    {
        AtStop {
            model,
            k,
            frame: model.stop_bound(k).frame(),
        }
    }

    /// The stop's frame.
    pub fn frame(&self) -> Frame {
        self.frame
    }

    /// The stop's index.
    pub fn stop(&self) -> usize {
        self.k
    }
}

impl<M: Parameters> Parameters for AtStop<'_, M> {
    fn param_names(&self) -> &'static [&'static str] {
        self.model.param_names()
    }

    fn param(&self, name: &str) -> Result<f64, Error> {
        self.model.param(name)
    }

    fn with_param(&self, name: &str, _value: f64) -> Result<Self, Error> {
        Err(Error::InvalidState(format!(
            "the view of a model from its stop {} has fixed parameters (asked to set {name})",
            self.k
        )))
    }
}

impl<M: ImpactingSystem<N>, const N: usize> VectorField<N> for AtStop<'_, M> {
    fn name(&self) -> &'static str {
        self.model.name()
    }

    fn state_names(&self) -> [&'static str; N] {
        self.model.state_names()
    }

    #[inline]
    fn rhs(&self, z: &[f64; N]) -> [f64; N] {
        let (p, v) = (M::POS, M::VEL);
        let f = self.model.rhs(&self.frame.from(z, p, v));
        self.frame.tangent(&f, p, v)
    }

    fn jacobian(&self, z: &[f64; N]) -> [[f64; N]; N] {
        let (p, v) = (M::POS, M::VEL);
        let j = self.model.jacobian(&self.frame.from(z, p, v));
        self.frame.matrix(&j, p, v)
    }

    fn in_domain(&self, z: &[f64; N]) -> bool {
        self.model.in_domain(&self.frame.from(z, M::POS, M::VEL))
    }

    fn state_bound(&self) -> f64 {
        self.model.state_bound()
    }
}

impl<M: ImpactingSystem<N>, const N: usize> ImpactingSystem<N> for AtStop<'_, M> {
    const POS: usize = M::POS;
    const VEL: usize = M::VEL;

    fn impact(&self, z: &[f64; N]) -> [f64; N] {
        let (p, v) = (M::POS, M::VEL);
        let after = self.model.stop_impact(self.k, &self.frame.from(z, p, v));
        self.frame.to(&after, p, v)
    }

    fn impact_jacobian(&self, z: &[f64; N]) -> [[f64; N]; N] {
        let (p, v) = (M::POS, M::VEL);
        let j = self
            .model
            .stop_impact_jacobian(self.k, &self.frame.from(z, p, v));
        self.frame.matrix(&j, p, v)
    }

    fn stuck_rhs(&self, z: &[f64; N]) -> [f64; N] {
        let (p, v) = (M::POS, M::VEL);
        let f = self.model.stop_rhs(self.k, &self.frame.from(z, p, v));
        self.frame.tangent(&f, p, v)
    }

    fn seat_force(&self, z: &[f64; N]) -> f64 {
        self.model
            .stop_force(self.k, &self.frame.from(z, M::POS, M::VEL))
    }

    fn taylor<const K: usize>(&self, z: &[f64; N], c: &mut [[f64; N]; K]) -> bool {
        let (p, v) = (M::POS, M::VEL);
        if !self.model.taylor(&self.frame.from(z, p, v), c) {
            return false;
        }
        for (j, ck) in c.iter_mut().enumerate() {
            *ck = if j == 0 {
                self.frame.to(ck, p, v)
            } else {
                self.frame.tangent(ck, p, v)
            };
        }
        true
    }
}
