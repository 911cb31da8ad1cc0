//! # The poppet guide
//!
//! Two short chapters, each a runnable program (they are tested with the crate):
//!
//! 1. [`valve`]: the pressure relief valve of Hős & Champneys: a simulation with chatter and
//!    sticking, the equilibrium and its Hopf point, an impacting periodic orbit with its Floquet
//!    multipliers, and the same valve in physical units.
//! 2. [`own_model`]: your own impacting system: implement [`Parameters`](crate::model::Parameters),
//!    [`VectorField`](crate::model::VectorField) and
//!    [`ImpactingSystem`](crate::model::ImpactingSystem), and every analysis works on it.
//!
//! The command line (`poppet --help`) is a shell over exactly these calls.

pub mod own_model;
pub mod valve;
