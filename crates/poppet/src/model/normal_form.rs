//! The planar Hopf (Bautin) normal form, a smooth model with known answers for tests:
//! `z' = (α + iω) z + (a + ib) |z|² z` in `z = x + iy`. Its equilibrium is the origin, the Hopf
//! point is `α = 0` with frequency `ω`, and the first Lyapunov coefficient is `l1 = a / ω`.

use super::params::{finite, unknown, Parameters};
use super::VectorField;
use crate::Error;

/// The Hopf normal form with parameters `alpha`, `omega` (> 0), `a`, `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HopfNormalForm {
    /// Real part of the eigenvalues at the origin.
    pub alpha: f64,
    /// Imaginary part of the eigenvalues at the origin (> 0).
    pub omega: f64,
    /// Real part of the cubic coefficient (`l1 = a / omega`).
    pub a: f64,
    /// Imaginary part of the cubic coefficient.
    pub b: f64,
}

const NAMES: &[&str] = &["alpha", "omega", "a", "b"];

impl HopfNormalForm {
    /// A validated normal form.
    pub fn new(alpha: f64, omega: f64, a: f64, b: f64) -> Result<Self, Error> {
        for (n, v) in [("alpha", alpha), ("omega", omega), ("a", a), ("b", b)] {
            finite(n, v)?;
        }
        if omega <= 0.0 {
            return Err(Error::parameter("omega", omega, "must be > 0"));
        }
        Ok(HopfNormalForm { alpha, omega, a, b })
    }
}

impl Parameters for HopfNormalForm {
    fn param_names(&self) -> &'static [&'static str] {
        NAMES
    }

    fn param(&self, name: &str) -> Result<f64, Error> {
        Ok(match name {
            "alpha" => self.alpha,
            "omega" => self.omega,
            "a" => self.a,
            "b" => self.b,
            _ => return Err(unknown(name, NAMES)),
        })
    }

    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        let mut m = *self;
        match name {
            "alpha" => m.alpha = value,
            "omega" => m.omega = value,
            "a" => m.a = value,
            "b" => m.b = value,
            _ => return Err(unknown(name, NAMES)),
        }
        HopfNormalForm::new(m.alpha, m.omega, m.a, m.b)
    }
}

impl VectorField<2> for HopfNormalForm {
    fn name(&self) -> &'static str {
        "hopf-normal-form"
    }

    fn state_names(&self) -> [&'static str; 2] {
        ["x", "y"]
    }

    fn rhs(&self, v: &[f64; 2]) -> [f64; 2] {
        let (x, y) = (v[0], v[1]);
        let r2 = x * x + y * y;
        [
            self.alpha * x - self.omega * y + r2 * (self.a * x - self.b * y),
            self.omega * x + self.alpha * y + r2 * (self.b * x + self.a * y),
        ]
    }

    fn jacobian(&self, v: &[f64; 2]) -> [[f64; 2]; 2] {
        let (x, y) = (v[0], v[1]);
        let r2 = x * x + y * y;
        let (a, b) = (self.a, self.b);
        [
            [
                self.alpha + r2 * a + 2.0 * x * (a * x - b * y),
                -self.omega - r2 * b + 2.0 * y * (a * x - b * y),
            ],
            [
                self.omega + r2 * b + 2.0 * x * (b * x + a * y),
                self.alpha + r2 * a + 2.0 * y * (b * x + a * y),
            ],
        ]
    }

    fn second(&self, v: &[f64; 2], u: &[f64; 2], w: &[f64; 2]) -> [f64; 2] {
        // The cubic part is (v·v) M v with M = [[a, -b], [b, a]].
        let dot = |p: &[f64; 2], q: &[f64; 2]| p[0] * q[0] + p[1] * q[1];
        let mv = |p: &[f64; 2]| [self.a * p[0] - self.b * p[1], self.b * p[0] + self.a * p[1]];
        let (mvv, mu, mw) = (mv(v), mv(u), mv(w));
        let (wu, vu, vw) = (dot(w, u), dot(v, u), dot(v, w));
        [
            2.0 * (wu * mvv[0] + vu * mw[0] + vw * mu[0]),
            2.0 * (wu * mvv[1] + vu * mw[1] + vw * mu[1]),
        ]
    }

    fn third(&self, _v: &[f64; 2], u: &[f64; 2], w: &[f64; 2], z: &[f64; 2]) -> [f64; 2] {
        let dot = |p: &[f64; 2], q: &[f64; 2]| p[0] * q[0] + p[1] * q[1];
        let mv = |p: &[f64; 2]| [self.a * p[0] - self.b * p[1], self.b * p[0] + self.a * p[1]];
        let (mu, mw, mz) = (mv(u), mv(w), mv(z));
        let (wu, zu, zw) = (dot(w, u), dot(z, u), dot(z, w));
        [
            2.0 * (wu * mz[0] + zu * mw[0] + zw * mu[0]),
            2.0 * (wu * mz[1] + zu * mw[1] + zw * mu[1]),
        ]
    }

    fn equilibrium_guess(&self) -> Option<[f64; 2]> {
        Some([0.0, 0.0])
    }
}
