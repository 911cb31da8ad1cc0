//! Lift-dependent pressure-loaded area and discharge coefficient of the valve.
//!
//! Real valves open onto a larger effective area (pop action, blowdown) and their discharge
//! coefficient changes with the lift. Both are given relative to their values on the seat, as
//! quadratics in the lift: `A(y1) = 1 + a1 y1 + a2 y1²` multiplies the pressure force, and
//! `C(y1) = 1 + c1 y1 + c2 y1²` the orifice flow, so the equations become
//! `y2' = −κ y2 − (y1 + δ) + A(y1) y3` and `y3' = β (q − C(y1) y1 √y3)`. With all four
//! coefficients zero the model is the paper's exactly; on the seat nothing changes (release
//! at `y3 = δ`).

use crate::Error;
use serde::{Deserialize, Serialize};

/// The coefficients of the lift-dependent area and discharge coefficient.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LiftShape {
    /// `[a1, a2]`: `A(y1) = 1 + a1 y1 + a2 y1²`.
    #[serde(default)]
    pub area: [f64; 2],
    /// `[c1, c2]`: `C(y1) = 1 + c1 y1 + c2 y1²`.
    #[serde(default)]
    pub discharge: [f64; 2],
}

/// Largest magnitude of a shape coefficient accepted.
pub const MAX_COEFFICIENT: f64 = 1e4;

impl LiftShape {
    /// Checks the coefficients: finite and at most [`MAX_COEFFICIENT`] in magnitude.
    pub fn validate(&self) -> Result<(), Error> {
        for (name, v) in [
            ("area1", self.area[0]),
            ("area2", self.area[1]),
            ("cd1", self.discharge[0]),
            ("cd2", self.discharge[1]),
        ] {
            if !v.is_finite() || v.abs() > MAX_COEFFICIENT {
                return Err(Error::parameter(
                    name,
                    v,
                    &format!("must be finite and at most {MAX_COEFFICIENT:e} in magnitude"),
                ));
            }
        }
        Ok(())
    }

    /// Checks that the area and the discharge coefficient stay positive over the lift range
    /// `[0, top]` (an upper stop): a non-positive area or discharge has no physical meaning
    /// and sends the pressure off without bound.
    pub fn positive_up_to(&self, top: f64) -> Result<(), Error> {
        // The smallest value of 1 + c1 x + c2 x² on [0, top]: at an end or at the vertex.
        let lowest = |[c1, c2]: [f64; 2]| {
            let at = |x: f64| 1.0 + x * (c1 + c2 * x);
            let v = if c2 > 0.0 { -c1 / (2.0 * c2) } else { 0.0 };
            let low = at(0.0).min(at(top));
            if v > 0.0 && v < top {
                low.min(at(v))
            } else {
                low
            }
        };
        for (name, what, c) in [
            ("area1", "seat area", self.area),
            ("cd1", "discharge coefficient", self.discharge),
        ] {
            let low = lowest(c);
            if low.is_nan() || low <= 0.0 {
                return Err(Error::parameter(
                    name,
                    c[0],
                    &format!(
                        "the {what} 1 + {} y1 + {} y1² falls to {low:.4e} within the lift range \
                         [0, {top}]: it must stay positive up to the stop",
                        c[0], c[1]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `A(x)` with its first and second derivatives.
    #[inline]
    pub fn area(&self, x: f64) -> [f64; 3] {
        let [a1, a2] = self.area;
        [1.0 + x * (a1 + a2 * x), a1 + 2.0 * a2 * x, 2.0 * a2]
    }

    /// `C(x)`.
    #[inline]
    pub fn discharge(&self, x: f64) -> f64 {
        let [c1, c2] = self.discharge;
        1.0 + x * (c1 + c2 * x)
    }

    /// `D(x) = x C(x)` with its first three derivatives.
    #[inline]
    pub fn outflow(&self, x: f64) -> [f64; 4] {
        let [c1, c2] = self.discharge;
        [
            x * (1.0 + x * (c1 + c2 * x)),
            1.0 + x * (2.0 * c1 + 3.0 * c2 * x),
            2.0 * c1 + 6.0 * c2 * x,
            6.0 * c2,
        ]
    }
}
