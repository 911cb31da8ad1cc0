//! A computed branch: plain data, serialisable, enough to restart from any point.

use super::Special;
use serde::Serialize;

/// One point of a branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// The solution `x` (unknowns in the problem's order).
    pub x: Vec<f64>,
    /// Unit tangent of the branch at `x` (the direction of continuation).
    pub tangent: Vec<f64>,
    /// Monitor values at `x`.
    pub monitors: Vec<f64>,
    /// Arclength from the start.
    pub s: f64,
    /// Label of a special point (also listed in [`Branch::special`]).
    pub label: Option<Special>,
}

/// A located special point: an event of a monitor, a fold, or a boundary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpecialPoint {
    /// What it is: a monitor's event, a fold, or a boundary.
    pub kind: Special,
    /// Index of the point in [`Branch::points`].
    pub index: usize,
    /// The located solution.
    pub x: Vec<f64>,
}

/// Why a branch ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BranchStop {
    /// A bound on an unknown was reached (the boundary point is the last point).
    Boundary,
    /// The maximum number of points was computed.
    MaxPoints,
    /// The corrector failed even at the smallest step.
    StepTooSmall,
    /// An event listed in `Settings::stop_at` was reached (it is the last point).
    Event,
    /// The run's watch (deadline or cancellation) stopped it; the points so far are kept.
    Interrupted,
}

/// A continued branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Branch {
    /// Names of the unknowns.
    pub unknowns: Vec<String>,
    /// Names of the monitors.
    pub monitor_names: Vec<Special>,
    /// The points in order of arclength (special points included).
    pub points: Vec<Point>,
    /// The special points in order.
    pub special: Vec<SpecialPoint>,
    /// Why the branch ended.
    pub stop: BranchStop,
}

impl Branch {
    /// The special points of one kind.
    pub fn special_of(&self, kind: Special) -> Vec<&SpecialPoint> {
        self.special.iter().filter(|s| s.kind == kind).collect()
    }

    /// One unknown along the branch.
    pub fn column(&self, index: usize) -> Vec<f64> {
        self.points.iter().map(|p| p.x[index]).collect()
    }
}
