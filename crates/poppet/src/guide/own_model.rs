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
//!
//! ## A forced model: its periodic orbit, multipliers and a branch to grazing
//!
//! A periodically forced system becomes autonomous with the forcing on an attracting circle:
//! `(u, v) = (cos ωt, sin ωt)` solves `u' = −ω v + u (1 − u² − v²)`, `v' = ω u + v (1 − u² − v²)`
//! and every nearby start is drawn onto it. The damped impact oscillator of COCO's impact demo,
//! `x'' + c x' + k x = A cos ωt` with a wall at `x = d`, has the seat coordinate `p = d − x` and
//! its velocity `w = p'`. Its periodic orbit is a fixed point of the impact map. Among its
//! multipliers is the circle's own, `e^{−2T}`. Continued in `A`, the impacting orbit ends where
//! it grazes, on `A = d √((k − ω²)² + (cω)²)`, where the free response just reaches the wall.
//!
//! ```
//! use poppet::cont::{Settings, Special};
//! use poppet::model::{ImpactingSystem, Parameters, VectorField};
//! use poppet::orbits::{attracting_orbit, branch::continue_orbit_to, OrbitKind};
//! use poppet::sim::SimOptions;
//! use poppet::sweep::WindowSettings;
//! use poppet::Error;
//!
//! #[derive(Clone)]
//! struct Forced { c: f64, d: f64, e: f64, a: f64, w: f64 }
//!
//! impl Parameters for Forced {
//!     fn param_names(&self) -> &'static [&'static str] { &["a"] }
//!     fn param(&self, name: &str) -> Result<f64, Error> {
//!         match name {
//!             "a" => Ok(self.a),
//!             _ => Err(Error::UnknownParameter { name: name.into(), known: "a".into() }),
//!         }
//!     }
//!     fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
//!         match name {
//!             "a" => Ok(Forced { a: value, ..self.clone() }),
//!             _ => Err(Error::UnknownParameter { name: name.into(), known: "a".into() }),
//!         }
//!     }
//! }
//!
//! impl VectorField<4> for Forced {
//!     fn name(&self) -> &'static str { "forced-impact-oscillator" }
//!     fn state_names(&self) -> [&'static str; 4] { ["p", "w", "u", "v"] }
//!     fn rhs(&self, y: &[f64; 4]) -> [f64; 4] {
//!         let [p, w, u, v] = *y;
//!         let s = 1.0 - u * u - v * v;
//!         [w, -self.c * w + (self.d - p) - self.a * u, -self.w * v + u * s, self.w * u + v * s]
//!     }
//!     fn jacobian(&self, y: &[f64; 4]) -> [[f64; 4]; 4] {
//!         let [_, _, u, v] = *y;
//!         let s = 1.0 - u * u - v * v;
//!         [
//!             [0.0, 1.0, 0.0, 0.0],
//!             [-1.0, -self.c, -self.a, 0.0],
//!             [0.0, 0.0, s - 2.0 * u * u, -self.w - 2.0 * u * v],
//!             [0.0, 0.0, self.w - 2.0 * u * v, s - 2.0 * v * v],
//!         ]
//!     }
//! }
//!
//! impl ImpactingSystem<4> for Forced {
//!     const POS: usize = 0;
//!     const VEL: usize = 1;
//!     fn impact(&self, y: &[f64; 4]) -> [f64; 4] { [0.0, -self.e * y[1], y[2], y[3]] }
//!     fn impact_jacobian(&self, _y: &[f64; 4]) -> [[f64; 4]; 4] {
//!         [[1.0, 0.0, 0.0, 0.0], [0.0, -self.e, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
//!     }
//!     fn stuck_rhs(&self, y: &[f64; 4]) -> [f64; 4] {
//!         let f = self.rhs(y);
//!         [0.0, 0.0, f[2], f[3]]
//!     }
//! }
//!
//! # fn main() -> Result<(), Error> {
//! let (c, w): (f64, f64) = (0.1, 2.0);
//! let grazing = ((1.0 - w * w).powi(2) + (c * w).powi(2)).sqrt(); // d = 1, k = 1
//! let m = Forced { c, d: 1.0, e: 0.8, a: 1.5 * grazing, w };
//! let o = SimOptions::at_tolerance(1e-11);
//! let orbit = attracting_orbit(&m, [1.0, 0.0, 1.0, 0.0], &o, &WindowSettings::default())?;
//! let t = 2.0 * std::f64::consts::PI / w;
//! assert_eq!(orbit.impacts_per_period, 1);
//! assert!((orbit.period - t).abs() < 1e-8);
//! // The forcing circle's own multiplier.
//! assert!(orbit.multipliers.iter().any(|z| (z[0] - (-2.0 * t).exp()).abs() < 1e-9));
//! // Continued down in A, the impacting orbit grazes on the closed-form curve.
//! let y0 = [orbit.point[0], orbit.point[1], orbit.point[2], orbit.point[3]];
//! let s = Settings { step: 0.02, max_step: 0.05 * grazing, ..Settings::default() };
//! let branch = continue_orbit_to(&m, OrbitKind::Impacting(1), &y0, "a", 0.0, &o, &s)?;
//! let end = branch.points.last().unwrap();
//! assert_eq!(end.label, Some(Special::Grazing));
//! assert!((end.param - grazing).abs() < 1e-6 * grazing);
//! # Ok(())
//! # }
//! ```
//!
//! `tests/forced.rs` checks the same model over a grid of frequencies and amplitudes, damped and
//! undamped, and follows its two-parameter grazing curve in (ω, A).
//!
//! ## Written as a forced equation, and the geometry of chatter
//!
//! The same oscillator without the circle by hand: implement
//! [`ForcedOscillator`](crate::model::ForcedOscillator) (the acceleration of the distance to the
//! wall, the frequency and the restitution) and wrap it in
//! [`Autonomous`](crate::model::forced::Autonomous). A model that gives its inverse impact law
//! is [`Reversible`](crate::geometry::Reversible) (the adaptor already is), and the pre-images
//! of its grazing set follow: here the arc of forcing phases θ where the wall pushes the
//! oscillator away at rest, `k d − A cos θ > 0`, and the states just before an impact from
//! which it reaches that arc after one, two or three impacts.
//!
//! ```
//! use poppet::geometry::{preimages, GrazingSet, PreimageOptions, Section};
//! use poppet::model::forced::Autonomous;
//! use poppet::model::{ForcedOscillator, Parameters};
//! use poppet::Error;
//!
//! #[derive(Clone)]
//! struct Forced { c: f64, d: f64, e: f64, a: f64, w: f64 }
//!
//! impl Parameters for Forced {
//!     fn param_names(&self) -> &'static [&'static str] { &["a"] }
//!     fn param(&self, name: &str) -> Result<f64, Error> {
//!         match name {
//!             "a" => Ok(self.a),
//!             _ => Err(Error::UnknownParameter { name: name.into(), known: "a".into() }),
//!         }
//!     }
//!     fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
//!         match name {
//!             "a" => Ok(Forced { a: value, ..self.clone() }),
//!             _ => Err(Error::UnknownParameter { name: name.into(), known: "a".into() }),
//!         }
//!     }
//! }
//!
//! impl ForcedOscillator for Forced {
//!     fn name(&self) -> &'static str { "forced-impact-oscillator" }
//!     fn omega(&self) -> f64 { self.w }
//!     fn restitution(&self) -> f64 { self.e }
//!     // p'' = −c p' + k (d − p) − A cos ωt, with k = 1.
//!     fn accel(&self, p: f64, w: f64, u: f64, _v: f64) -> f64 {
//!         -self.c * w + (self.d - p) - self.a * u
//!     }
//!     fn accel_gradient(&self, _p: f64, _w: f64, _u: f64, _v: f64) -> [f64; 4] {
//!         [-1.0, -self.c, -self.a, 0.0]
//!     }
//! }
//!
//! # fn main() -> Result<(), Error> {
//! let m = Autonomous(Forced { c: 0.1, d: 1.0, e: 0.8, a: 4.5, w: 2.0 });
//! let theta0 = (1.0f64 / 4.5).acos(); // k d / A
//! let arc = |g: f64| [0.0, 0.0, g.cos(), g.sin()];
//! let set = GrazingSet {
//!     point: &arc,
//!     lo: theta0 + 1e-3,
//!     hi: std::f64::consts::TAU - theta0 - 1e-3,
//!     scales: [None, None, Some(1.0), Some(1.0)], // the phase on its unit circle
//! };
//! let opts = PreimageOptions {
//!     k_max: 3, samples: 60, gap: 0.05, max_points: 2000, t_max: 60.0, tol: 1e-11,
//!     section: Section::Impact,
//! };
//! let pts = preimages(&m, &set, &opts)?;
//! assert!((1..=3).all(|k| pts.iter().any(|p| p.k == k)));
//! // Every point is a state just before an impact, its phase on the forcing circle.
//! assert!(pts.iter().all(|p| p.y[0] == 0.0 && p.y[1] < 0.0));
//! assert!(pts.iter().all(|p| (p.y[2].hypot(p.y[3]) - 1.0).abs() < 1e-8));
//! # Ok(())
//! # }
//! ```
//!
//! `tests/forced.rs` runs such points forwards and finds each touching the wall at its phase
//! after exactly k impacts; `tests/reversal.rs` runs the ball and the valve there and back.
