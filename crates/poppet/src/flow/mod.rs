//! The flow of the smooth vector field: a DOP853 stepper with error control and 7th-order
//! dense output, on fixed-size states, optionally carrying the variational equations.
//!
//! * [`vector`]: the small vector-space trait the stepper works on (plain states and states
//!   with their state-transition matrix);
//! * [`field`]: what the stepper integrates (closures, or types with an inlined field);
//! * [`stepper`]: one adaptive step at a time ([`Dop853::advance`]), plus [`integrate`] for a
//!   plain smooth segment;
//! * [`dense`]: the interpolant of an accepted step, with its time derivative;
//! * [`tableau`]: the published coefficients, and [`stages`]: the stages unrolled over them.

pub mod dense;
pub mod field;
pub mod stages;
pub mod stepper;
pub mod tableau;
pub mod variational;
pub mod vector;

pub use dense::Dense;
pub use field::{Field, FreeFlight, TangentFlight};
pub use stepper::{integrate, Dop853, Step, StepperOptions};
pub use variational::{variational_rhs, Tangent};
pub use vector::Vector;
