//! # Chapter 1: the relief valve
//!
//! The valve is a poppet on a spring over a chamber that a pump fills: lift y1, velocity y2 and
//! pressure y3, all dimensionless, with flow rate q, precompression δ, damping κ, compressibility
//! β and restitution r (see [`crate::valve::Valve`]).
//!
//! ## A simulation with chatter and sticking
//!
//! At low flow the poppet chatters: the impacts come faster and faster, their times accumulate
//! and the poppet sticks on the seat until the pressure reaches the opening pressure δ. The
//! simulator sums each chatter sequence to its accumulation point and reports typed events.
//!
//! ```
//! use poppet::valve::{Valve, ValveParams};
//! use poppet::sim::{Event, Recorder, SimOptions, Simulator};
//!
//! # fn main() -> Result<(), poppet::Error> {
//! // κ, δ, β, q, r
//! let valve = Valve::new(ValveParams::new(1.25, 20.0, 20.0, 0.1, 0.8)?)?;
//! let mut rec = Recorder::default();
//! let stats = Simulator::new(&valve, SimOptions::default())?
//!     .run(0.0, [0.1, 0.0, 20.0], 40.0, &mut rec)?;
//! assert!(stats.sticks >= 1 && stats.chatters >= 1);
//!
//! // On the seat the pressure grows at the rate βq, so a stick that starts at pressure y3
//! // lasts exactly (δ − y3)/(βq): check it against the release the simulator found.
//! let stick = rec.events.iter().find_map(|e| match e {
//!     Event::Stick { t, y, .. } => Some((*t, *y)),
//!     _ => None,
//! });
//! let release = rec.events.iter().find_map(|e| match e {
//!     Event::Release { t, .. } => Some(*t),
//!     _ => None,
//! });
//! let ((t0, y), t1) = (stick.expect("a stick"), release.expect("a release"));
//! let exact = (20.0 - y[2]) / (20.0 * 0.1);
//! assert!((t1 - t0 - exact).abs() < 1e-9);
//! # Ok(())
//! # }
//! ```
//!
//! ## The equilibrium and its Hopf point
//!
//! For large flow the valve settles at an open equilibrium; as q falls it loses stability at a
//! Hopf point. [`hopf_points`](crate::equilibria::hopf::hopf_points) follows the equilibrium
//! branch and refines each Hopf point, with its frequency ω and first Lyapunov coefficient l1
//! (computed from exact derivatives; l1 < 0 is supercritical).
//!
//! ```
//! use poppet::cont::Settings;
//! use poppet::equilibria::{self, hopf::hopf_points};
//! use poppet::model::{Parameters, VectorField};
//! use poppet::valve::{Valve, ValveParams};
//!
//! # fn main() -> Result<(), poppet::Error> {
//! let valve = Valve::new(ValveParams::new(1.25, 10.0, 20.0, 9.5, 0.8)?)?;
//! let y = equilibria::find(&valve, &valve.equilibrium_guess().unwrap_or([1.0, 0.0, 10.0]))?;
//! // The equilibrium in closed form: y2 = 0, y3 = y1 + δ, y1 √y3 = q.
//! assert!((y[0] * y[2].sqrt() - 9.5).abs() < 1e-10 && (y[2] - y[0] - 10.0).abs() < 1e-10);
//! assert!(equilibria::analyse(&valve, &y).stable);
//!
//! let start = valve.with_param("q", 5.0)?;
//! let (points, _branch) = hopf_points(&start, "q", 10.0, None, &Settings::default())?;
//! let h = &points[0];
//! let q_hopf = h.parameters.iter().find(|p| p.0 == "q").map(|p| p.1).unwrap_or(f64::NAN);
//! assert!(q_hopf > 8.0 && q_hopf < 9.0 && h.l1 < 0.0);
//! # Ok(())
//! # }
//! ```
//!
//! ## An impacting periodic orbit and its Floquet multipliers
//!
//! [`attracting_orbit`](crate::orbits::attracting_orbit) simulates until the motion settles,
//! then refines the periodic orbit by Newton's method on its Poincaré map. The multipliers come
//! from the state-transition matrix carried through every impact (with the saltation matrix).
//!
//! ```
//! use poppet::valve::{Valve, ValveParams};
//! use poppet::orbits::attracting_orbit;
//! use poppet::sim::SimOptions;
//! use poppet::sweep::WindowSettings;
//!
//! # fn main() -> Result<(), poppet::Error> {
//! let valve = Valve::new(ValveParams::new(1.25, 10.0, 20.0, 2.0, 0.8)?)?;
//! let orbit = attracting_orbit(&valve, [0.1, 0.0, 10.0], &SimOptions::default(), &WindowSettings::default())?;
//! assert_eq!(orbit.impacts_per_period, 1);
//! assert!(orbit.stable);
//! // The first multiplier is the trivial one of the flow direction.
//! assert!((orbit.multipliers[0][0] - 1.0).abs() < 1e-6);
//! # Ok(())
//! # }
//! ```
//!
//! ## The same valve in physical units
//!
//! A [`PhysicalValve`](crate::valve::units::PhysicalValve) holds mass, spring, seat, fluid, chamber and
//! pump with units; [`dimensionless`](crate::valve::units::PhysicalValve::dimensionless) gives the
//! model's parameters and the scales that turn results back into mm, bar, Hz and l/min. The
//! derivation is in [`crate::valve::units::physical`].
//!
//! ```
//! use poppet::valve::units::PhysicalValve;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let v: PhysicalValve = toml::from_str(r#"
//!     [poppet]
//!     mass = "10 g"
//!     spring_rate = "10 N/mm"
//!     precompression = "10 mm"
//!     damping = "12.5 N s/m"
//!     restitution = 0.8
//!     [seat]
//!     diameter = "12.732395447351628 mm"
//!     area = "250 mm2"
//!     discharge_coefficient = 0.5
//!     [fluid]
//!     density = "800 kg/m3"
//!     bulk_modulus = "1 GPa"
//!     [chamber]
//!     volume = "0.25 l"
//!     [pump]
//!     flow = "24 l/min"
//! "#)?;
//! let (p, scales) = v.dimensionless()?;
//! assert!((p.q - 2.0).abs() < 1e-12 && (p.delta - 10.0).abs() < 1e-12 && (p.beta - 20.0).abs() < 1e-12);
//! // A dimensionless frequency ω = 3.09 (the Hopf point at δ = 10) is ω·ω0/(2π) Hz.
//! assert!((scales.frequency_of(3.09).value() - 3.09 * 1000.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
//! # Ok(())
//! # }
//! ```
