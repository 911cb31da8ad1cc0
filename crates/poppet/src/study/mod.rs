//! Studies: the analyses a user names, as values with `compute`, holding the recipe that makes
//! them work (where to start, which seeds and settings, what to try when a start fails).
//! Each returns a typed, serialisable result carrying its settings and version, reports to an
//! [`Observer`] that can also stop it, and lists a part it could not compute as a failure of
//! the result instead of leaving it out.
//!
//! * [`hopf_cycle`]: the cycle born at a Hopf point, followed to grazing (any model);
//! * [`branch`]: a branch of periodic orbits from the Hopf point or the attracting orbit, with
//!   its doubled and grazing-born companions;
//! * [`curve`]: one two-parameter curve in (q, δ) from its special point at one δ;
//! * [`diagram`]: the one-parameter bifurcation diagram in q (sweeps and branches);
//! * [`map`]: the brute-force map over two parameters (cells one by one or all at once);
//! * [`geometry`]: the geometry of chatter (basins of complete chatter, pre-images of the
//!   grazing set);
//! * [`chart`]: the curves of the valve's stability chart in (q, δ).

pub mod branch;
pub mod chart;
pub mod curve;
pub mod diagram;
pub mod geometry;
pub mod hopf_cycle;
pub mod map;
pub mod observer;

pub use branch::{BranchFamily, BranchResult, BranchSpecial, BranchStart, BranchStudy};
pub use chart::{ChartCurves, ChartCurvesStudy};
pub use curve::{CurveKind, CurveResult, CurveStudy, Towards};
pub use diagram::{Diagram, DiagramPart, DiagramStudy};
pub use geometry::{ChatterGeometry, ChatterGeometryStudy};
pub use hopf_cycle::{HopfCycle, HopfCycleStudy};
pub use map::{MapCell, MapClasses, MapStudy};
pub use observer::{Deadline, Observer, Quiet};
