//! A ball bouncing on a floor under gravity: the second implementation of the model trait,
//! with closed-form impact times and accumulation (Zeno) time for tests.
//!
//! State `(x, v)`: height and velocity; `x' = v`, `v' = -g`; impact law `v -> -r v`. Once the
//! impacts accumulate the ball rests on the floor for ever (the seat force `-g` never turns).

use crate::model::params::{finite, unknown, Parameters};
use crate::model::{ImpactingSystem, VectorField};
use crate::Error;
use serde::{Deserialize, Serialize};

/// Bouncing ball with gravity `g > 0` and restitution `0 <= r < 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BouncingBall {
    /// Gravitational acceleration.
    pub g: f64,
    /// Restitution coefficient.
    pub r: f64,
}

const NAMES: &[&str] = &["g", "r"];

impl BouncingBall {
    /// A validated ball.
    pub fn new(g: f64, r: f64) -> Result<Self, Error> {
        finite("g", g)?;
        finite("r", r)?;
        if g <= 0.0 {
            return Err(Error::parameter("g", g, "must be > 0"));
        }
        if !(0.0..1.0).contains(&r) {
            return Err(Error::parameter("r", r, "restitution must lie in [0, 1)"));
        }
        Ok(BouncingBall { g, r })
    }

    /// Closed form: time of the k-th impact (k = 0, 1, ...) when dropped from rest at height h0.
    pub fn impact_time(&self, h0: f64, k: u32) -> f64 {
        let t0 = (2.0 * h0 / self.g).sqrt();
        let v0 = self.g * t0;
        // flights after impact j last 2 r^(j+1) v0 / g
        let sum: f64 = (1..=k).map(|j| self.r.powi(j as i32)).sum();
        t0 + 2.0 * v0 / self.g * sum
    }

    /// Closed form: the accumulation time of the impacts when dropped from rest at height h0.
    pub fn accumulation_time(&self, h0: f64) -> f64 {
        let t0 = (2.0 * h0 / self.g).sqrt();
        t0 + 2.0 * self.g * t0 / self.g * self.r / (1.0 - self.r)
    }
}

impl Parameters for BouncingBall {
    fn param_names(&self) -> &'static [&'static str] {
        NAMES
    }

    fn param(&self, name: &str) -> Result<f64, Error> {
        match name {
            "g" => Ok(self.g),
            "r" => Ok(self.r),
            _ => Err(unknown(name, NAMES)),
        }
    }

    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        match name {
            "g" => BouncingBall::new(value, self.r),
            "r" => BouncingBall::new(self.g, value),
            _ => Err(unknown(name, NAMES)),
        }
    }
}

impl VectorField<2> for BouncingBall {
    fn name(&self) -> &'static str {
        "bouncing-ball"
    }

    fn state_names(&self) -> [&'static str; 2] {
        ["x", "v"]
    }

    fn rhs(&self, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -self.g]
    }

    fn jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] {
        [[0.0, 1.0], [0.0, 0.0]]
    }

    fn second(&self, _y: &[f64; 2], _u: &[f64; 2], _v: &[f64; 2]) -> [f64; 2] {
        [0.0, 0.0]
    }

    fn third(&self, _y: &[f64; 2], _u: &[f64; 2], _v: &[f64; 2], _w: &[f64; 2]) -> [f64; 2] {
        [0.0, 0.0]
    }
}

impl ImpactingSystem<2> for BouncingBall {
    const POS: usize = 0;
    const VEL: usize = 1;

    fn impact(&self, y: &[f64; 2]) -> [f64; 2] {
        [0.0, -self.r * y[1]]
    }

    fn impact_jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] {
        [[1.0, 0.0], [0.0, -self.r]]
    }

    fn stuck_rhs(&self, _y: &[f64; 2]) -> [f64; 2] {
        [0.0, 0.0]
    }

    fn taylor<const K: usize>(&self, y: &[f64; 2], c: &mut [[f64; 2]; K]) -> bool {
        for (k, ck) in c.iter_mut().enumerate() {
            *ck = match k {
                0 => *y,
                1 => [y[1], -self.g],
                2 => [-0.5 * self.g, 0.0],
                _ => [0.0, 0.0],
            };
        }
        true
    }
}

/// Run backwards, a bounce `v → −r v` is undone by `v → −v / r`.
impl crate::geometry::Reversible<2> for BouncingBall {
    fn inverse_impact(&self, after: &[f64; 2]) -> [f64; 2] {
        [0.0, -after[1] / self.r]
    }

    fn check_reversible(&self) -> Result<(), Error> {
        if self.r > 0.0 {
            Ok(())
        } else {
            Err(Error::parameter(
                "r",
                self.r,
                "impacts with r = 0 cannot be reversed",
            ))
        }
    }
}
