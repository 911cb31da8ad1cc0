//! The relief valve's wing: everything specific to the valve of Hős & Champneys, built on the
//! generic machinery (`model` traits, `flow`, `sim`, `cont`, `orbits`, `sweep`, `equilibria`,
//! `study`), which never names it.
//!
//! * [`model`]: the valve as an impacting system, its validated parameters and their bounds;
//! * [`shape`]: the lift-dependent pressure-loaded area and discharge coefficient;
//! * [`units`]: physical valves (mm, bar, l/min) and their dimensionless parameters, both ways;
//! * [`geometry`]: the chatter geometry (pre-images of the grazing set, basins of complete
//!   chatter), valve-only because it integrates the valve backwards through its inverse impact
//!   law;
//! * [`studies`]: the valve's named analyses: a branch, a two-parameter curve, the diagram, the
//!   map, the chart's curves and the chatter geometry, with the valve's starts and scales.

pub mod geometry;
pub mod model;
pub mod shape;
pub mod studies;
pub mod units;

pub use model::{Valve, ValveParams};
pub use shape::LiftShape;
