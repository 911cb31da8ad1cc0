//! # poppet
//!
//! Dynamics of impacting systems, with the pressure relief valve model of Hős & Champneys
//! (*Grazing bifurcations and chatter in a pressure relief valve model*, Physica D 2012) as the
//! flagship.
//!
//! The crate follows one data flow (see `ARCHITECTURE.md`):
//!
//! * [`model`]: impacting systems as data (vector field, seat, impact law, sticking dynamics),
//!   with validated, named parameters;
//! * [`flow`]: the DOP853 stepper with dense output, optionally carrying the variational equations;
//! * [`sim`]: the hybrid simulator, the one owner of event semantics (impacts, grazing, chatter,
//!   sticking, release, section crossings), emitting typed records to an observer.
//!
//! * [`equilibria`], [`orbits`], [`cont`], [`sweep`]: the analyses, all built on the
//!   simulator's flows and their derivatives;
//! * [`geometry`]: the geometry of chatter (pre-images of the grazing set) on any model
//!   that provides its inverse impact law;
//! * [`study`]: the analyses a user names, with their recipes, typed results and failures;
//! * [`ball`]: a bouncing ball, the smallest model (closed-form impact and accumulation times
//!   for tests);
//! * [`valve`]: the relief valve's wing (its model, physical units, chatter geometry and
//!   studies); the generic modules above never name it, and a user's own model is a wing of
//!   its own.
//!
//! Start with the [`guide`]: the valve as chapter one, your own model as chapter two.
//!
//! Library code never prints and never panics on user input: every fallible call returns a typed
//! [`Error`].

// Index loops read like the formulas in the numerical kernels (matrix products, stages).
#![allow(clippy::needless_range_loop)]

pub mod ball;
pub mod cont;
pub mod equilibria;
pub mod error;
pub mod flow;
pub mod geometry;
pub mod guide;
pub mod model;
pub mod orbits;
pub mod sim;
pub mod study;
pub mod sweep;
pub mod valve;

pub use error::Error;
