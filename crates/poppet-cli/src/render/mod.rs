//! Rendering: figures (PNG and SVG) drawn from results, one module per kind of figure, with
//! an embedded font so that no system font library is needed. Rendering imports no command
//! module; commands, the report and the explorer call it.

pub mod branch;
pub mod chart;
pub mod check;
pub mod common;
pub mod curves;
pub mod diagram;
pub mod geometry;
pub mod hopf_curve;
pub mod key;
pub mod map;
pub mod palette;
pub mod simulation;
pub mod sweep;

pub use branch::branch_diagram;
pub use chart::chart;
pub use check::check;
pub use common::thin;
pub use curves::curves;
pub use geometry::geometry;
pub use hopf_curve::hopf_curve;
pub use map::map;
pub use simulation::simulation;
pub use sweep::sweep;
