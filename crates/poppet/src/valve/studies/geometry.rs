//! The geometry of chatter, as a study: the fate of every state just before an impact on a
//! grid of the impact section (complete chatter and sticking, incomplete chatter, none), with
//! the pre-images of the grazing set up to an order drawn over it.

use crate::model::Parameters;
use crate::study::Observer;
use crate::sweep::{run_grid, Axis, GridJob};
use crate::valve::geometry::basins::{fate, BasinCell};
use crate::valve::geometry::preimages::{preimages, PreimagePoint, PreimageSettings, Section};
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The largest pre-image order (each order doubles the work, roughly).
pub const MAX_ORDER: usize = 12;

/// The most cells a basin picture may have (a 2000 × 2000 grid).
pub const MAX_CELLS: usize = 4_000_000;

/// The recipe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChatterGeometryStudy {
    /// Velocities just before an impact (negative).
    pub y2: Axis,
    /// Pressures at impact (positive); none: 200 values from 0.5 δ to δ.
    pub y3: Option<Axis>,
    /// The pre-images drawn over the basins, up to this order (0: none).
    pub preimages: usize,
    /// Integration tolerance.
    pub tol: f64,
}

/// The result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChatterGeometry {
    /// The study as run.
    pub study: ChatterGeometryStudy,
    /// poppet's version.
    pub poppet_version: &'static str,
    /// The valve's parameters.
    pub parameters: Vec<(&'static str, f64)>,
    /// The y3 axis used.
    pub y3: Axis,
    /// The cells, in grid order (y2 slow, y3 fast).
    pub cells: Vec<BasinCell>,
    /// Cells per fate.
    pub counts: BTreeMap<&'static str, usize>,
    /// The pre-images of the grazing set on the impact section.
    pub preimages: Vec<PreimagePoint>,
    /// Whether the observer stopped the study (cells not computed are left out).
    pub interrupted: bool,
}

impl ChatterGeometryStudy {
    /// The y3 axis for `valve`.
    pub fn y3_axis(&self, valve: &Valve) -> Result<Axis, Error> {
        match &self.y3 {
            Some(a) => Ok(a.clone()),
            None => Axis::new("y3", 0.5 * valve.p.delta, valve.p.delta, 200),
        }
    }

    /// Checks the recipe.
    pub fn validate(&self, valve: &Valve) -> Result<(), Error> {
        if self.y2.from.max(self.y2.to) >= 0.0 {
            return Err(Error::setting(
                "y2",
                self.y2.from.max(self.y2.to),
                "velocities just before an impact must be negative",
            ));
        }
        let y3 = self.y3_axis(valve)?;
        if self.y2.n.saturating_mul(y3.n) > MAX_CELLS {
            return Err(Error::setting(
                "basin cells",
                self.y2.n.saturating_mul(y3.n) as f64,
                &format!(
                    "{} × {} exceeds the largest picture, {MAX_CELLS} cells",
                    self.y2.n, y3.n
                ),
            ));
        }
        if y3.from.min(y3.to) <= 0.0 {
            return Err(Error::setting(
                "y3",
                y3.from.min(y3.to),
                "pressures must be positive",
            ));
        }
        if self.preimages > MAX_ORDER {
            return Err(Error::setting(
                "preimages",
                self.preimages as f64,
                &format!("choose an order from 0 to {MAX_ORDER}"),
            ));
        }
        if !(self.tol > 0.0 && self.tol < 1e-3) {
            return Err(Error::setting("tol", self.tol, "must lie in (0, 1e-3)"));
        }
        Ok(())
    }

    /// Computes the basins (in parallel, reporting each finished cell) and the pre-images.
    pub fn compute(&self, valve: &Valve, obs: &dyn Observer) -> Result<ChatterGeometry, Error> {
        self.validate(valve)?;
        let (ax, ay) = (&self.y2, self.y3_axis(valve)?);
        let n = ax.n * ay.n;
        // The cells through the grid executor (in grid order, stopped by the observer).
        let compute = |idx: usize| {
            let (i, j) = (idx / ay.n, idx % ay.n);
            let (y2, y3) = (ax.value(i), ay.value(j));
            fate(valve, y2, y3, self.tol).map(|fate| BasinCell { i, j, y2, y3, fate })
        };
        let mut cells = Vec::with_capacity(n);
        let mut keep = |_: usize, c: Result<BasinCell, Error>| -> Result<(), Error> {
            cells.push(c?);
            Ok(())
        };
        let outcome = run_grid(GridJob::all(n), &compute, &mut keep, obs, "basins")?;
        let interrupted = outcome.interrupted;
        let mut counts = BTreeMap::new();
        for c in &cells {
            *counts.entry(c.fate.name()).or_insert(0) += 1;
        }
        let pts = if self.preimages > 0 && !interrupted {
            obs.progress("pre-images", 0, 1);
            preimages(
                valve,
                &preimage_settings(
                    valve,
                    self.preimages,
                    None,
                    DEFAULT_SAMPLES,
                    Section::Impact,
                ),
            )?
        } else {
            Vec::new()
        };
        Ok(ChatterGeometry {
            study: self.clone(),
            poppet_version: env!("CARGO_PKG_VERSION"),
            parameters: valve.param_list(),
            y3: ay,
            cells,
            counts,
            preimages: pts,
            interrupted,
        })
    }
}

/// The highest pre-image order unless told otherwise (`poppet preimages --k`, the basins'
/// overlay).
pub const DEFAULT_ORDER: usize = 5;

/// Initial points on the grazing set unless told otherwise.
pub const DEFAULT_SAMPLES: usize = 200;

/// The basins' impact velocities unless told otherwise: 200 values from −1 to −0.005.
pub const DEFAULT_Y2: (f64, f64, usize) = (-1.0, -0.005, 200);

/// The basins' integration tolerance unless told otherwise.
pub const DEFAULT_TOL: f64 = 1e-10;

/// The pre-image settings of the geometry: orders up to `k`, the grazing set up to `y3_max`
/// (default 1.5 δ), `samples` initial points on it, on `section`.
pub fn preimage_settings(
    valve: &Valve,
    k: usize,
    y3_max: Option<f64>,
    samples: usize,
    section: Section,
) -> PreimageSettings {
    PreimageSettings {
        k_max: k,
        y3_max: y3_max.unwrap_or(1.5 * valve.p.delta),
        samples,
        section,
        ..PreimageSettings::for_delta(valve.p.delta)
    }
}

impl crate::study::Study for ChatterGeometryStudy {
    type Model = Valve;
    type Output = ChatterGeometry;
    const KIND: &'static str = "basins";

    fn execute(&self, valve: &Valve, control: &dyn Observer) -> Result<ChatterGeometry, Error> {
        self.compute(valve, control)
    }

    fn interrupted(out: &ChatterGeometry) -> bool {
        out.interrupted
    }
}
