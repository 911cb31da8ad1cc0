//! Forced oscillators run backwards. Reversing time as is would make the forcing's attracting
//! circle repelling, and the backward phase would drift off it; the reversed field here runs
//! the phase backwards on the same circle and keeps the circle attracting.

use super::Reversible;
use crate::model::forced::{Autonomous, ForcedOscillator};
use crate::Error;

impl<F: ForcedOscillator + Clone> Reversible<4> for Autonomous<F> {
    fn inverse_impact(&self, after: &[f64; 4]) -> [f64; 4] {
        [0.0, -after[1] / self.0.restitution(), after[2], after[3]]
    }

    fn check_reversible(&self) -> Result<(), Error> {
        let e = self.0.restitution();
        if e > 0.0 {
            Ok(())
        } else {
            Err(Error::parameter(
                "e",
                e,
                "impacts with e = 0 cannot be reversed",
            ))
        }
    }

    /// `z = (p, −w, u, v)`: `p' = z1`, `z1' = g(p, w, u, v)`, and the phase runs backwards,
    /// `u' = ω v + u s`, `v' = −ω u + v s` with `s = 1 − u² − v²`.
    fn reversed_rhs(&self, z: &[f64; 4]) -> [f64; 4] {
        let [p, mw, u, v] = *z;
        let (om, s) = (self.0.omega(), 1.0 - u * u - v * v);
        [
            mw,
            self.0.accel(p, -mw, u, v),
            om * v + u * s,
            -om * u + v * s,
        ]
    }

    fn reversed_jacobian(&self, z: &[f64; 4]) -> [[f64; 4]; 4] {
        let [p, mw, u, v] = *z;
        let (om, s) = (self.0.omega(), 1.0 - u * u - v * v);
        let g = self.0.accel_gradient(p, -mw, u, v);
        [
            [0.0, 1.0, 0.0, 0.0],
            [g[0], -g[1], g[2], g[3]],
            [0.0, 0.0, s - 2.0 * u * u, om - 2.0 * u * v],
            [0.0, 0.0, -om - 2.0 * u * v, s - 2.0 * v * v],
        ]
    }
}
