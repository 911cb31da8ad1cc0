//! Figures drawn from poppet's results: PNG and SVG, one module per kind of figure, with an
//! embedded font so that no system font library is needed, and the one palette of classes and
//! curve styles (also sent to the explorer). It depends on the library alone: the command
//! line, the report and the explorer call it, and it calls none of them.

pub mod bands;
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

pub use bands::Bands;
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

pub use plotters::style::RGBColor;

/// A figure that could not be drawn or written, as one line for the user.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderError(pub String);

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RenderError {}

impl From<std::io::Error> for RenderError {
    fn from(e: std::io::Error) -> Self {
        RenderError(format!("i/o: {e}"))
    }
}

/// The result of drawing a figure.
pub type RenderResult<T> = Result<T, RenderError>;
