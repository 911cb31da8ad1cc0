//! Brute-force analyses built on the simulator: the attractor reached from a start, classified
//! from its section records; one-parameter sweeps (with or without carrying the state, for
//! hysteresis); and parameter grids split into deterministic shards for parallel or cluster runs.
//!
//! * [`classify`]: run a transient and a window, record impacts, maxima and sticking, classify;
//! * [`grid`]: axes `A:B:N`, grid points in a fixed order, shards `i/n`;
//! * [`executor`]: a grid's cells in parallel, delivered in order to a sink, resumable and
//!   stoppable;
//! * [`sweep1d`]: up, down and fresh sweeps of one parameter.

pub mod classify;
pub mod executor;
pub mod grid;
pub mod probe;
pub mod sweep1d;

pub use classify::{
    attractor, Attractor, Class, SampleKind, SectionSample, WindowSettings, MAX_SPAN,
    STATISTICS_MIN_LIFT,
};
pub use executor::{run_grid, Collect, GridJob, GridOutcome, Sink};
pub use grid::{Axis, Grid, Shard};
pub use probe::{probe, Probe};
pub use sweep1d::{sweep, sweep_watched, Direction, SweepPoint};
