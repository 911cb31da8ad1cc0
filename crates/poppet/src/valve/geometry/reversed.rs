//! The relief valve in reversed time. With `z = (y1, -y2, y3)` and `s = -t` the backward flow
//! `dz/ds` again has `z1' = z2`, so the simulator can integrate it unchanged. A forward impact
//! `y2⁻ -> y2⁺ = -r y2⁻` read backwards is `z2 -> -z2 / r` (the backward orbit arrives at the seat
//! with the forward post-impact velocity and leaves with the pre-impact one).

use crate::model::{ImpactingSystem, Parameters, VectorField};
use crate::valve::Valve;
use crate::Error;

/// The valve in reversed time (see the module documentation). Requires `r > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReversedValve(pub Valve);

impl ReversedValve {
    /// The reversed valve; plastic impacts (`r = 0`) cannot be reversed.
    pub fn new(v: Valve) -> Result<Self, Error> {
        if v.p.r <= 0.0 {
            return Err(Error::parameter(
                "r",
                v.p.r,
                "impacts with r = 0 cannot be reversed",
            ));
        }
        Ok(ReversedValve(v))
    }

    /// A forward state `y` as a reversed state `z` (and back: the map is an involution).
    pub fn flip(y: &[f64; 3]) -> [f64; 3] {
        [y[0], -y[1], y[2]]
    }
}

impl Parameters for ReversedValve {
    fn param_names(&self) -> &'static [&'static str] {
        self.0.param_names()
    }
    fn param(&self, name: &str) -> Result<f64, Error> {
        self.0.param(name)
    }
    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        ReversedValve::new(self.0.with_param(name, value)?)
    }
}

impl VectorField<3> for ReversedValve {
    fn name(&self) -> &'static str {
        "relief-valve-reversed"
    }
    fn state_names(&self) -> [&'static str; 3] {
        ["y1", "-y2", "y3"]
    }
    fn rhs(&self, z: &[f64; 3]) -> [f64; 3] {
        let f = self.0.rhs(&Self::flip(z));
        // dz1/ds = -dy1/dt = -y2 = z2; dz2/ds = dy2/dt; dz3/ds = -dy3/dt.
        [-f[0], f[1], -f[2]]
    }
    fn jacobian(&self, z: &[f64; 3]) -> [[f64; 3]; 3] {
        let j = self.0.jacobian(&Self::flip(z));
        // d(rhs)/dz = S (-/+ rows) J(flip z) S with S = diag(1, -1, 1).
        let row_sign = [-1.0, 1.0, -1.0];
        let col_sign = [1.0, -1.0, 1.0];
        let mut out = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                out[r][c] = row_sign[r] * j[r][c] * col_sign[c];
            }
        }
        out
    }
    fn in_domain(&self, z: &[f64; 3]) -> bool {
        self.0.in_domain(z)
    }
}

impl ImpactingSystem<3> for ReversedValve {
    const POS: usize = 0;
    const VEL: usize = 1;

    fn impact(&self, z: &[f64; 3]) -> [f64; 3] {
        [0.0, -z[1] / self.0.p.r, z[2]]
    }
    fn impact_jacobian(&self, _z: &[f64; 3]) -> [[f64; 3]; 3] {
        [
            [1.0, 0.0, 0.0],
            [0.0, -1.0 / self.0.p.r, 0.0],
            [0.0, 0.0, 1.0],
        ]
    }
    fn stuck_rhs(&self, _z: &[f64; 3]) -> [f64; 3] {
        [0.0, 0.0, -self.0.p.beta * self.0.p.q]
    }
}
