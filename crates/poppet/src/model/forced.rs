//! Periodically forced impacting systems, written as the user writes them: a second-order
//! equation for the distance `p` to the wall, `p'' = g(p, p', cos φ, sin φ)` with the forcing
//! phase `φ = ω t`, and an impact law `p' ↦ −e p'` at `p = 0`. [`Autonomous`] turns it into a
//! four-dimensional [`ImpactingSystem`] with the state `(p, w = p', u, v)`, where the forcing
//! `(u, v) = (cos φ, sin φ)` runs on an attracting circle,
//! `u' = −ω v + u (1 − u² − v²)`, `v' = ω u + v (1 − u² − v²)`,
//! so every analysis of poppet (simulation, periodic orbits, continuation, two-parameter
//! curves) applies unchanged. The circle's own Floquet multiplier is exactly `e^{−2T}`;
//! [`split_multipliers`] sets it apart from the oscillator's.

use super::params::Parameters;
use super::{ImpactingSystem, VectorField};
use crate::Error;

/// A periodically forced impacting oscillator, in the distance `p` to its wall.
pub trait ForcedOscillator: Parameters + Sync {
    /// Short model name.
    fn name(&self) -> &'static str;

    /// The forcing frequency ω.
    fn omega(&self) -> f64;

    /// The restitution coefficient `e` of the wall.
    fn restitution(&self) -> f64;

    /// The acceleration `p'' = g(p, w, u, v)`, with `(u, v) = (cos ωt, sin ωt)`.
    fn accel(&self, p: f64, w: f64, u: f64, v: f64) -> f64;

    /// The gradient of [`accel`](Self::accel) with respect to `(p, w, u, v)`.
    fn accel_gradient(&self, p: f64, w: f64, u: f64, v: f64) -> [f64; 4];
}

/// The autonomous four-dimensional impacting system of a [`ForcedOscillator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Autonomous<F>(pub F);

impl<F: ForcedOscillator> Parameters for Autonomous<F> {
    fn param_names(&self) -> &'static [&'static str] {
        self.0.param_names()
    }

    fn param(&self, name: &str) -> Result<f64, Error> {
        self.0.param(name)
    }

    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        Ok(Autonomous(self.0.with_param(name, value)?))
    }
}

impl<F: ForcedOscillator> VectorField<4> for Autonomous<F> {
    fn name(&self) -> &'static str {
        self.0.name()
    }

    fn state_names(&self) -> [&'static str; 4] {
        ["p", "w", "u", "v"]
    }

    fn rhs(&self, y: &[f64; 4]) -> [f64; 4] {
        let [p, w, u, v] = *y;
        let (om, s) = (self.0.omega(), 1.0 - u * u - v * v);
        [w, self.0.accel(p, w, u, v), -om * v + u * s, om * u + v * s]
    }

    fn jacobian(&self, y: &[f64; 4]) -> [[f64; 4]; 4] {
        let [p, w, u, v] = *y;
        let (om, s) = (self.0.omega(), 1.0 - u * u - v * v);
        [
            [0.0, 1.0, 0.0, 0.0],
            self.0.accel_gradient(p, w, u, v),
            [0.0, 0.0, s - 2.0 * u * u, -om - 2.0 * u * v],
            [0.0, 0.0, om - 2.0 * u * v, s - 2.0 * v * v],
        ]
    }
}

impl<F: ForcedOscillator> ImpactingSystem<4> for Autonomous<F> {
    const POS: usize = 0;
    const VEL: usize = 1;

    fn impact(&self, y: &[f64; 4]) -> [f64; 4] {
        [0.0, -self.0.restitution() * y[1], y[2], y[3]]
    }

    fn impact_jacobian(&self, _y: &[f64; 4]) -> [[f64; 4]; 4] {
        [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, -self.0.restitution(), 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }

    /// Held on the wall, the forcing phase runs on.
    fn stuck_rhs(&self, y: &[f64; 4]) -> [f64; 4] {
        let f = self.rhs(y);
        [0.0, 0.0, f[2], f[3]]
    }
}

/// The start of a forced oscillator at distance `p` and rate `w` with the forcing at phase 0.
pub fn start(p: f64, w: f64) -> [f64; 4] {
    [p, w, 1.0, 0.0]
}

/// Splits the section map's multipliers `[re, im]` of a periodic orbit of period `period`
/// into the forcing circle's exact multiplier `e^{−2T}` and the oscillator's own (the one
/// nearest `e^{−2T}` is taken as the circle's). The multipliers are those of the section map,
/// the trivial multiplier 1 left out: as a branch point lists them
/// ([`crate::orbits::OrbitPoint::multipliers`]) and as
/// [`crate::orbits::PeriodicOrbit::section_multipliers`] gives them.
pub fn split_multipliers(section: &[[f64; 2]], period: f64) -> (f64, Vec<[f64; 2]>) {
    let circle = (-2.0 * period).exp();
    let dist = |z: &[f64; 2]| (z[0] - circle).hypot(z[1]);
    let k = (0..section.len()).min_by(|&a, &b| dist(&section[a]).total_cmp(&dist(&section[b])));
    let osc = section
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != k)
        .map(|(_, z)| *z)
        .collect();
    (circle, osc)
}

#[cfg(test)]
mod tests {
    use super::split_multipliers;

    /// Every multiplier but the circle's is the oscillator's: a real one far from 1 (a ball on
    /// a vibrating table's -0.1007) is kept, and none is taken for the trivial one.
    #[test]
    fn the_circle_is_set_apart_and_every_other_multiplier_kept() {
        let period: f64 = 2.0;
        let circle = (-2.0 * period).exp();
        let section = [[-0.1007, 0.0], [circle * (1.0 + 1e-9), 0.0], [0.3, 0.2]];
        let (c, osc) = split_multipliers(&section, period);
        assert_eq!(c, circle);
        assert_eq!(osc, vec![[-0.1007, 0.0], [0.3, 0.2]]);
    }
}
