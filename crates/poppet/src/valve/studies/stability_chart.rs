//! The valve's stability chart in (q, δ) as one study: the brute-force map of attractor
//! classes (with coexistence probed) and, on request, the curves (Hopf, grazing, period
//! doubling, fold, end of sticking, the pinned border) over the same ranges. `poppet chart`,
//! the report's chart, the explorer's chart and Python's `chart` all build this value and run
//! it, so they classify every cell alike; they differ only in the sink the cells go to and
//! the observer that may stop them.

use super::chart::{ChartCurves, ChartCurvesStudy};
use super::map::{MapCell, MapClasses, MapStudy};
use crate::study::{Observer, Study};
use crate::sweep::{Axis, Grid, GridJob, Sink, WindowSettings};
use crate::valve::model::{MAX_DELTA, MAX_Q};
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The largest chart resolution, `n` × `n` cells.
pub const MAX_N: usize = 2000;

/// The recipe of a stability chart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChartStudy {
    /// Flow range of the map (the curves' points may leave it; figures clip them).
    pub q_range: (f64, f64),
    /// Precompression range.
    pub delta_range: (f64, f64),
    /// Resolution: `n` values of each axis, ends included.
    pub n: usize,
    /// The classification window of every cell.
    pub window: WindowSettings,
    /// Integration tolerance of the map's cells.
    pub tol: f64,
    /// Probe coexistence with a second start beside the equilibrium.
    pub probe: bool,
    /// Also compute the curves.
    pub curves: bool,
    /// Integration tolerance of the curves.
    pub curve_tol: f64,
}

impl ChartStudy {
    /// The flow range when none is given.
    pub const DEFAULT_Q_RANGE: (f64, f64) = (0.05, 12.0);
    /// The precompression range when none is given.
    pub const DEFAULT_DELTA_RANGE: (f64, f64) = (1.0, 20.0);
    /// The resolution when none is given.
    pub const DEFAULT_N: usize = 100;
    /// The curves' tolerance when none is given.
    pub const DEFAULT_CURVE_TOL: f64 = 1e-10;

    /// A chart over these ranges at resolution `n`, with every other setting its default
    /// (the map's window and tolerance, probing on, the curves on).
    pub fn new(q_range: (f64, f64), delta_range: (f64, f64), n: usize) -> Self {
        ChartStudy {
            q_range,
            delta_range,
            n,
            window: MapStudy::DEFAULT_WINDOW,
            tol: MapStudy::DEFAULT_TOL,
            probe: true,
            curves: true,
            curve_tol: ChartStudy::DEFAULT_CURVE_TOL,
        }
    }

    /// The curve study over the chart's ranges.
    pub fn curves_study(&self) -> ChartCurvesStudy {
        ChartCurvesStudy {
            q_range: self.q_range,
            delta_range: self.delta_range,
            tol: self.curve_tol,
            ..ChartCurvesStudy::default()
        }
    }

    /// The map study of `valve` (its κ, β, r, stop and shape) over the chart's grid: δ the
    /// slow axis, q the fast one.
    pub fn map_study(&self, valve: &Valve) -> Result<MapStudy, Error> {
        let grid = Grid::new(
            Axis::new("delta", self.delta_range.0, self.delta_range.1, self.n)?,
            Axis::new("q", self.q_range.0, self.q_range.1, self.n)?,
        )?;
        Ok(MapStudy {
            window: self.window,
            tol: self.tol,
            ..MapStudy::over(valve, grid, self.probe)
        })
    }

    /// Checks the whole recipe against `valve`, before any work.
    pub fn validate(&self, valve: &Valve) -> Result<(), Error> {
        let (q0, q1) = self.q_range;
        let (d0, d1) = self.delta_range;
        if !(q0.is_finite() && q1.is_finite() && q0 >= 0.0 && q0 < q1 && q1 <= MAX_Q) {
            return Err(Error::InvalidRequest(format!(
                "q range {q0} to {q1}: need 0 <= low < high <= {MAX_Q:e}"
            )));
        }
        if !(d0.is_finite() && d1.is_finite() && d0 > 0.0 && d0 < d1 && d1 <= MAX_DELTA) {
            return Err(Error::InvalidRequest(format!(
                "δ range {d0} to {d1}: need 0 < low < high <= {MAX_DELTA:e}"
            )));
        }
        if self.n < 2 || self.n > MAX_N {
            return Err(Error::setting(
                "n",
                self.n as f64,
                &format!("choose 2 to {MAX_N}"),
            ));
        }
        if !(self.curve_tol > 0.0 && self.curve_tol < 1e-3) {
            return Err(Error::setting(
                "curve_tol",
                self.curve_tol,
                "must lie in (0, 1e-3)",
            ));
        }
        self.curves_study().validate()?;
        self.map_study(valve)?.validate()
    }

    /// Runs the chart on `valve`: the curves first (when asked for), then the map, every cell
    /// handed to `sink` in grid order as well as kept as its class (the cells' full results go
    /// to the sink only; [`Study::run`] keeps the classes). Stops when `obs` says so,
    /// with the result marked `interrupted`.
    pub fn run_into(
        &self,
        valve: &Valve,
        sink: &mut dyn Sink<MapCell>,
        obs: &dyn Observer,
    ) -> Result<Chart, Error> {
        self.validate(valve)?;
        let map = self.map_study(valve)?;
        let clock = Instant::now();
        let curves = if self.curves {
            Some(self.curves_study().compute(valve, obs)?)
        } else {
            None
        };
        let curves_wall_s = clock.elapsed().as_secs_f64();
        let mut classes = MapClasses::new(map.grid.len());
        let mut failed = 0;
        let mut first_failure = None;
        let mut keep = |i: usize, c: MapCell| -> Result<(), Error> {
            let class = c.class();
            if class == "failed" {
                failed += 1;
                if first_failure.is_none() {
                    first_failure = Some(format!("point {i}: {}", c.failure().unwrap_or_default()));
                }
            }
            classes.set(i, &class, c.coexistence());
            sink.put(i, c)
        };
        // Stopped during the curves: the map is not started.
        let interrupted = curves.as_ref().is_some_and(|c| c.interrupted)
            || map
                .run(GridJob::all(map.grid.len()), &mut keep, obs)?
                .interrupted;
        Ok(Chart {
            study: self.clone(),
            poppet_version: env!("CARGO_PKG_VERSION"),
            map,
            classes,
            map_failed: failed,
            map_first_failure: first_failure,
            curves,
            interrupted,
            curves_wall_s,
            wall_s: clock.elapsed().as_secs_f64(),
        })
    }
}

/// A computed stability chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chart {
    /// The study as run.
    pub study: ChartStudy,
    /// poppet's version.
    pub poppet_version: &'static str,
    /// The map study the cells were computed with (its grid: δ slow, q fast).
    pub map: MapStudy,
    /// The class of every cell, with coexistence marks.
    #[serde(skip)]
    pub classes: MapClasses,
    /// Cells whose class is `failed`.
    pub map_failed: usize,
    /// The first failed cell in grid order, as `point i: why`.
    pub map_first_failure: Option<String>,
    /// The curves, with their failures and notes (when asked for).
    pub curves: Option<ChartCurves>,
    /// Whether the observer stopped the chart before every cell was computed.
    pub interrupted: bool,
    /// Wall time of the curves, seconds.
    pub curves_wall_s: f64,
    /// Wall time of the whole chart, seconds.
    pub wall_s: f64,
}

impl Chart {
    /// The class name of cell `i` (`None` if it was not computed).
    pub fn class(&self, i: usize) -> Option<&str> {
        let code = *self.classes.code.get(i)?;
        self.classes.classes.get(code as usize).map(String::as_str)
    }

    /// Everything that could not be computed, one line each: the curves' failures and the
    /// map's failed cells.
    pub fn missing(&self) -> Vec<String> {
        let mut list: Vec<String> = self
            .curves
            .iter()
            .flat_map(|c| &c.failures)
            .map(|f| format!("no {} curve ({})", f.curve.name(), f.error))
            .collect();
        if self.map_failed > 0 {
            list.push(format!(
                "{} of {} map points failed{}",
                self.map_failed,
                self.map.grid.len(),
                self.map_first_failure
                    .as_ref()
                    .map(|f| format!(", first {f}"))
                    .unwrap_or_default()
            ));
        }
        list
    }
}

impl Study for ChartStudy {
    type Model = Valve;
    type Output = Chart;
    const KIND: &'static str = "chart";

    fn execute(&self, valve: &Valve, control: &dyn Observer) -> Result<Chart, Error> {
        self.run_into(valve, &mut |_: usize, _: MapCell| Ok(()), control)
    }

    fn failures(out: &Chart) -> Vec<String> {
        out.missing()
    }

    fn interrupted(out: &Chart) -> bool {
        out.interrupted
    }
}
