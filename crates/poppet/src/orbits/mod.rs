//! Periodic orbits through impacts: maps on sections with Jacobians composed from flow
//! state-transition matrices and the impact law, fixed points by Newton's method, and Floquet
//! multipliers.
//!
//! * [`maps`]: the impact map (just before one impact to just before the next) and the Poincaré
//!   map on the maxima of the position (`y[VEL] = 0`, falling), each with its Jacobian;
//! * [`periodic`]: periodic orbits as fixed points of composed maps, their multipliers, and the
//!   attracting orbit found from a simulated attractor;
//! * [`smooth`]: cycles of the free flow (the seat ignored), for the cycle born at a Hopf point;
//! * [`branch`]: continuation of orbits in a parameter with fold, period-doubling, torus and
//!   grazing monitors, and branch switching at period doubling;
//! * [`from_hopf`]: the cycle born at a Hopf point, seeded at a small fixed amplitude and
//!   followed to grazing whichever way its branch runs;
//! * [`curves`]: two-parameter curves of grazing, period doubling and folds;
//! * [`sticking`]: orbits with complete chatter and sticking (constant section map), followed in
//!   a parameter to where sticking ends.

pub mod branch;
pub mod curves;
pub mod from_hopf;
pub mod maps;
pub mod periodic;
pub mod smooth;
pub mod sticking;

pub use branch::{
    continue_orbit, continue_orbit_along, OrbitBranch, OrbitKind, OrbitPoint, OrbitProblem,
};
pub use maps::{map, MapStep, Section};
pub use periodic::{attracting_orbit, fixed_point, PeriodicOrbit};
