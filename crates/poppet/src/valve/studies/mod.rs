//! The valve's studies: the analyses a user names, with the valve's starts, seeds and scales
//! (the Hopf search from q = 10⁻³, the attracting orbit from (0.1, 0, δ), release at (0, 0, δ),
//! small flows relative to δ for the end of sticking).
//!
//! * [`branch`]: a branch of periodic orbits from the Hopf point or the attracting orbit, with
//!   its doubled and grazing-born companions;
//! * [`equilibrium`]: the equilibrium followed in one parameter;
//! * [`hopf`]: the Hopf points at one δ and the Hopf curve in (q, δ);
//! * [`orbit`]: the attracting periodic orbit from a start;
//! * [`simulation`]: one run from a start to an end time;
//! * [`curve`]: one two-parameter curve in (q, δ) from its special point at one δ;
//! * [`diagram`]: the one-parameter bifurcation diagram in q (sweeps and branches);
//! * [`sweep`]: a brute-force sweep of one parameter (up, down, fresh);
//! * [`map`]: the brute-force map over two parameters (cells one by one or all at once);
//! * [`geometry`]: the geometry of chatter (basins of complete chatter, pre-images of the
//!   grazing set);
//! * [`chart`]: the curves of the stability chart in (q, δ);
//! * [`stability_chart`]: the stability chart as one study (the map and the curves);
//! * [`convergence`]: the paper's located points located again at several tolerances;
//! * [`check`]: the designer's check of a physical valve (regimes over a flow range both
//!   ways, margins, overpressure, blowdown, verdicts, and the same with the lift limited).

pub mod branch;
pub mod chart;
pub mod check;
pub mod convergence;
pub mod curve;
pub mod diagram;
pub mod equilibrium;
pub mod geometry;
pub mod hopf;
pub mod map;
pub mod orbit;
pub mod simulation;
pub mod stability_chart;
pub mod sweep;

pub use branch::{BranchFamily, BranchResult, BranchSpecial, BranchStart, BranchStudy};
pub use chart::{ChartCurves, ChartCurvesStudy};
pub use check::{Check, CheckStudy, Regime, Thresholds};
pub use convergence::{Convergence, ConvergenceStudy, LocatedPoint};
pub use curve::{CurveKind, CurveResult, CurveStudy, Towards};
pub use diagram::{Diagram, DiagramPart, DiagramStudy};
pub use equilibrium::{EquilibriumBranch, EquilibriumBranchStudy, EquilibriumPoint};
pub use geometry::{ChatterGeometry, ChatterGeometryStudy};
pub use hopf::{HopfCurveStudy, HopfScan};
pub use map::{MapCell, MapClasses, MapStudy};
pub use orbit::OrbitStudy;
pub use simulation::SimulationStudy;
pub use stability_chart::{Chart, ChartStudy};
pub use sweep::SweepStudy;
