//! The flow of the smooth vector field: a DOP853 stepper with error control and 7th-order
//! dense output, on fixed-size states, optionally carrying the variational equations, and a
//! Taylor stepper for the free flights of models with series.
//!
//! * [`vector`]: the small vector-space trait the stepper works on (plain states and states
//!   with their state-transition matrix);
//! * [`field`]: what the stepper integrates (closures, or types with an inlined field);
//! * [`stepper`]: one adaptive step at a time ([`Dop853::advance`]), plus [`integrate`] for a
//!   plain smooth segment;
//! * [`dense`]: the interpolant of an accepted step, with its time derivative;
//! * [`taylor`]: a Taylor-series stepper for fields with series, and [`flight`]: the choice
//!   between the two steppers for a free flight; [`interpolant`]: what either step offers
//!   between its ends;
//! * [`tableau`]: the published coefficients, and [`stages`]: the stages unrolled over them.

pub mod dense;
pub mod field;
pub mod flight;
pub mod interpolant;
pub mod stages;
pub mod stepper;
pub mod tableau;
pub mod taylor;
pub mod variational;
pub mod vector;

pub use dense::Dense;
pub use field::{Field, FreeFlight, TangentFlight};
pub use flight::{FlightDense, FlightStepper, Method};
pub use interpolant::Interpolant;
pub use stepper::{integrate, Dop853, Step, StepperOptions};
pub use taylor::{Polynomial, SeriesField, Taylor};
pub use variational::{variational_rhs, Tangent};
pub use vector::Vector;
