//! Studies: the analyses a user names, as values with `compute`, holding the recipe that makes
//! them work (where to start, which seeds and settings, what to try when a start fails).
//! Each returns a typed, serialisable result carrying its settings and version, reports to an
//! [`Observer`] that can also stop it, and lists a part it could not compute as a failure of
//! the result instead of leaving it out. The studies here work for any model; a model's own
//! studies live in its wing (the valve's: [`crate::valve::studies`]).
//!
//! * [`observer`]: progress, a deadline, cancellation: the one control every long
//!   computation takes;
//! * [`report`]: the [`Study`] trait and the [`Report`] envelope every study's run returns;
//! * [`hopf_cycle`]: the cycle born at a Hopf point, followed to grazing (any model).

pub mod hopf_cycle;
pub mod observer;
pub mod report;

pub use hopf_cycle::{HopfCycle, HopfCycleStudy};
pub use observer::{Deadline, Observer, Quiet};
pub use report::{Described, Report, StopReason, Study};
