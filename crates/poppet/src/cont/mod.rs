//! The continuation engine, one for every branch in poppet: equilibria, Hopf curves and, later,
//! periodic orbits and two-parameter curves.
//!
//! * [`problem`]: a zero problem `F(x) = 0`, `F: R^(n+1) -> R^n`, with its Jacobian (analytic or
//!   by finite differences) and named monitor functions (observables whose zeros are events);
//! * [`engine`]: pseudo-arclength predictor–corrector with Newton, adaptive steps, bounds, and
//!   events located on the branch by a root finder;
//! * [`branch`]: the recorded branch: points with monitors, special points with labels, and
//!   why it stopped;
//! * [`special`]: the kinds of special point ([`Special`]), one enum for every branch.

pub mod branch;
pub mod engine;
pub mod problem;
pub mod special;

pub use branch::{Branch, BranchStop, Point, SpecialPoint};
pub use engine::{continuation, correct, Settings, Watch};
pub use problem::{fd_jacobian, ZeroProblem};
pub use special::Special;
