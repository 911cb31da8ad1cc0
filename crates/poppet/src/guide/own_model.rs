//! # Chapter 2: your own model
//!
//! Any system with one seat fits: a position coordinate whose zero is the seat, its velocity,
//! an impact law, and the dynamics while held on the seat. Here is a mass on a spring whose rest
//! position x_eq < 0 lies behind a wall at x = 0, with restitution r:
//!
//! ```text
//! x' = v,   v' = −(x − x_eq),   v ↦ −r v at x = 0.
//! ```
//!
//! Three traits make it a poppet model: [`Parameters`](crate::model::Parameters) (named,
//! validated parameters, so continuation and sweeps can vary them),
//! [`VectorField`](crate::model::VectorField) (the flow and its Jacobian; second and third
//! derivatives default to finite differences, give them exactly for Hopf analysis), and
//! [`ImpactingSystem`](crate::model::ImpactingSystem) (seat, impact law, stuck dynamics; the
//! release condition defaults to the sign of the seat force).
//!
//! Dropped from rest at x = 1 the mass moves as x(t) = x_eq + (1 − x_eq) cos t until its first
//! impact at cos t = x_eq/(x_eq − 1). Each later flight of this linear oscillator is an arc of the
//! same harmonic motion, and the impacts accumulate: chatter, then sticking for ever, since the
//! spring keeps pressing the mass against the wall.
//!
//! ```
//! use poppet::model::{ImpactingSystem, Parameters, VectorField};
//! use poppet::sim::{Event, Recorder, SimOptions, Simulator};
//! use poppet::Error;
//!
//! #[derive(Clone)]
//! struct Stop { x_eq: f64, r: f64 }
//!
//! impl Parameters for Stop {
//!     fn param_names(&self) -> &'static [&'static str] { &["x_eq", "r"] }
//!     fn param(&self, name: &str) -> Result<f64, Error> {
//!         match name {
//!             "x_eq" => Ok(self.x_eq),
//!             "r" => Ok(self.r),
//!             _ => Err(Error::UnknownParameter { name: name.into(), known: "x_eq, r".into() }),
//!         }
//!     }
//!     fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
//!         let mut s = self.clone();
//!         match name {
//!             "x_eq" => s.x_eq = value,
//!             "r" if (0.0..1.0).contains(&value) => s.r = value,
//!             "r" => return Err(Error::parameter("r", value, "must lie in [0, 1)")),
//!             _ => return Err(Error::UnknownParameter { name: name.into(), known: "x_eq, r".into() }),
//!         }
//!         Ok(s)
//!     }
//! }
//!
//! impl VectorField<2> for Stop {
//!     fn name(&self) -> &'static str { "spring-against-a-wall" }
//!     fn state_names(&self) -> [&'static str; 2] { ["x", "v"] }
//!     fn rhs(&self, y: &[f64; 2]) -> [f64; 2] { [y[1], -(y[0] - self.x_eq)] }
//!     fn jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] { [[0.0, 1.0], [-1.0, 0.0]] }
//! }
//!
//! impl ImpactingSystem<2> for Stop {
//!     const POS: usize = 0;
//!     const VEL: usize = 1;
//!     fn impact(&self, y: &[f64; 2]) -> [f64; 2] { [0.0, -self.r * y[1]] }
//!     fn impact_jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] { [[1.0, 0.0], [0.0, -self.r]] }
//!     fn stuck_rhs(&self, _y: &[f64; 2]) -> [f64; 2] { [0.0, 0.0] }
//! }
//!
//! # fn main() -> Result<(), Error> {
//! let m = Stop { x_eq: -0.5, r: 0.5 };
//! let mut rec = Recorder::default();
//! let stats = Simulator::new(&m, SimOptions::default())?.run(0.0, [1.0, 0.0], 20.0, &mut rec)?;
//! let first = rec.events.iter().find_map(|e| match e {
//!     Event::Impact { t, .. } => Some(*t),
//!     _ => None,
//! });
//! let exact = (m.x_eq / (m.x_eq - 1.0)).acos();
//! assert!((first.unwrap() - exact).abs() < 1e-9);
//! // The impacts accumulate and the mass stays on the wall.
//! assert_eq!(stats.sticks, 1);
//! assert_eq!(stats.y_end, [0.0, 0.0]);
//! # Ok(())
//! # }
//! ```
