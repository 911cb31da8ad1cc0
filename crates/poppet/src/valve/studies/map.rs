//! The brute-force map of the valve over two parameters, as a study: at every grid point the
//! attractor reached from a large excursion and, with probing, the class reached from beside
//! the equilibrium (coexistence where the equilibrium is stable and the other start
//! oscillates). The study is the part every shard of a map shares; cells can be computed one
//! by one (for sharded, resumable runs) or all at once under an observer.

use crate::model::Parameters;
use crate::sim::SimOptions;
use crate::study::Observer;
use crate::sweep::{
    probe, run_grid, Collect, Grid, GridJob, GridOutcome, Probe, Sink, WindowSettings,
};
use crate::valve::{Valve, ValveParams};
use crate::Error;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The valve's two probe starts: closed at half the opening pressure (a large excursion), and
/// just beside the equilibrium.
pub fn valve_starts(v: &Valve) -> ([f64; 3], [f64; 3]) {
    let delta = v.p.delta;
    let y1 = v.equilibrium_lift();
    // Beside the equilibrium, or on the upper stop when the equilibrium lies beyond it.
    let near =
        v.p.lift_max
            .map_or(y1 * 1.001 + 1e-4, |top| (y1 * 1.001 + 1e-4).min(top));
    ([0.0, 0.0, 0.5 * delta], [near, 0.0, y1 + delta])
}

/// Parameters beyond the paper's five that a map's valve carries as fixed values: the upper
/// stop and its restitution, the lift shape's coefficients.
pub const EXTRA_NAMES: [&str; 6] = ["lift_max", "r_stop", "area1", "area2", "cd1", "cd2"];

/// The fixed values of [`EXTRA_NAMES`] that `p` has (none for the paper's valve).
pub fn extras(p: &ValveParams) -> Vec<(&'static str, f64)> {
    let mut out = Vec::new();
    if let Some(y) = p.lift_max {
        out.push(("lift_max", y));
        out.push(("r_stop", p.stop_restitution()));
    }
    if let Some(sh) = p.shape {
        out.extend([
            ("area1", sh.area[0]),
            ("area2", sh.area[1]),
            ("cd1", sh.discharge[0]),
            ("cd2", sh.discharge[1]),
        ]);
    }
    out
}

/// The valve's parameter names, in the order of [`ValveParams::new`].
pub const NAMES: [&str; 5] = ["q", "delta", "kappa", "beta", "r"];

/// Everything that determines a map's results (shards of one study share it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapStudy {
    /// Version of poppet that computed it.
    pub poppet_version: String,
    /// Fixed parameters.
    pub fixed: BTreeMap<String, f64>,
    /// The grid.
    pub grid: Grid,
    /// Classification window.
    pub window: WindowSettings,
    /// Integration tolerance.
    pub tol: f64,
    /// Two starts per point.
    pub probe: bool,
}

/// One computed grid point.
#[derive(Debug)]
pub struct MapCell {
    /// Grid index.
    pub index: usize,
    /// The two axis values.
    pub at: (f64, f64),
    /// The probe, or why the point is not a valid valve.
    pub probe: Result<Probe, Error>,
}

impl MapCell {
    /// The class name of the far start (`failed` where it could not be computed).
    pub fn class(&self) -> String {
        match &self.probe {
            Ok(p) => p
                .far
                .as_ref()
                .map(|a| a.class.name())
                .unwrap_or_else(|_| "failed".into()),
            Err(_) => "failed".into(),
        }
    }

    /// Why the far start could not be classified (`None` when it was).
    pub fn failure(&self) -> Option<String> {
        match &self.probe {
            Ok(p) => p.far.as_ref().err().map(|e| e.to_string()),
            Err(e) => Some(e.to_string()),
        }
    }

    /// Whether a stable equilibrium coexists with an oscillation here.
    pub fn coexistence(&self) -> bool {
        self.probe.as_ref().is_ok_and(|p| p.coexistence())
    }
}

/// The classes of a map, one code per grid point (for figures).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MapClasses {
    /// Class names; `code[i]` indexes into them (`u8::MAX`: no result).
    pub classes: Vec<String>,
    /// Class code of every grid point.
    pub code: Vec<u8>,
    /// Coexistence marks (probe runs).
    pub coexists: Vec<bool>,
}

impl MapClasses {
    /// An empty map of `len` points.
    pub fn new(len: usize) -> Self {
        MapClasses {
            classes: Vec::new(),
            code: vec![u8::MAX; len],
            coexists: vec![false; len],
        }
    }

    /// Records point `i`'s class and coexistence mark.
    pub fn set(&mut self, i: usize, class: &str, coexists: bool) {
        let code = match self.classes.iter().position(|c| c == class) {
            Some(k) => k,
            None => {
                self.classes.push(class.to_string());
                self.classes.len() - 1
            }
        };
        if i < self.code.len() {
            self.code[i] = code.min(254) as u8;
            self.coexists[i] = coexists;
        }
    }
}

impl MapStudy {
    /// The window a map classifies every cell with unless told otherwise (`poppet map`,
    /// `poppet chart`, the explorer's chart, Python's `map` and `chart`): 100 time units of
    /// transient, 50 classified.
    pub const DEFAULT_WINDOW: WindowSettings = WindowSettings {
        transient: 100.0,
        window: 50.0,
        ..WindowSettings::DEFAULT
    };

    /// The integration tolerance of a map's cells unless told otherwise.
    pub const DEFAULT_TOL: f64 = 1e-8;

    /// A map of `valve` over `grid` with the default window and tolerance: the valve's
    /// parameters that are not axes (and its stop and shape) are the fixed values.
    pub fn over(valve: &Valve, grid: Grid, probe: bool) -> MapStudy {
        let p = &valve.p;
        let axes = [grid.first.name.as_str(), grid.second.name.as_str()];
        let fixed = NAMES
            .iter()
            .copied()
            .zip([p.q, p.delta, p.kappa, p.beta, p.r])
            .filter(|(n, _)| !axes.contains(n))
            .chain(extras(p))
            .map(|(n, v)| (n.to_string(), v))
            .collect();
        MapStudy {
            poppet_version: env!("CARGO_PKG_VERSION").into(),
            fixed,
            grid,
            window: MapStudy::DEFAULT_WINDOW,
            tol: MapStudy::DEFAULT_TOL,
            probe,
        }
    }

    /// Checks the study: window, tolerance, and every corner of the grid a valid valve.
    pub fn validate(&self) -> Result<(), Error> {
        self.window.validate()?;
        Grid::new(self.grid.first.clone(), self.grid.second.clone())?;
        if !(self.tol > 0.0 && self.tol < 1e-3) {
            return Err(Error::setting("tol", self.tol, "must lie in (0, 1e-3)"));
        }
        for n in [&self.grid.first.name, &self.grid.second.name] {
            if !NAMES.contains(&n.as_str()) {
                return Err(Error::UnknownParameter {
                    name: n.clone(),
                    known: NAMES.join(", "),
                });
            }
        }
        let (f, s) = (&self.grid.first, &self.grid.second);
        for x in [f.from, f.to] {
            for y in [s.from, s.to] {
                self.valve_with(x, y)?;
            }
        }
        Ok(())
    }

    fn valve_with(&self, x: f64, y: f64) -> Result<Valve, Error> {
        let get = |n: &str| -> f64 {
            if self.grid.first.name == n {
                x
            } else if self.grid.second.name == n {
                y
            } else {
                self.fixed.get(n).copied().unwrap_or(f64::NAN)
            }
        };
        let mut v = Valve::new(ValveParams::new(
            get("kappa"),
            get("delta"),
            get("beta"),
            get("q"),
            get("r"),
        )?)?;
        for name in EXTRA_NAMES {
            if let Some(&value) = self.fixed.get(name) {
                v = v.with_param(name, value)?;
            }
        }
        Ok(v)
    }

    /// The valve at grid point `index`.
    pub fn valve_at(&self, index: usize) -> Result<Valve, Error> {
        let (x, y) = self.grid.point(index);
        self.valve_with(x, y)
    }

    /// Computes grid point `index`.
    pub fn cell(&self, index: usize) -> MapCell {
        let at = self.grid.point(index);
        let mut o = SimOptions::at_tolerance(self.tol);
        o.max_steps = 20_000_000;
        let probe = self.valve_at(index).map(|v| {
            let (far, near) = valve_starts(&v);
            probe(&v, far, self.probe.then_some(near), &o, &self.window)
        });
        MapCell { index, at, probe }
    }

    /// Computes the cells of `job` (a shard, the cells already done skipped) through the grid
    /// executor, handing each to `sink` in grid order; stops when the observer says so.
    pub fn run(
        &self,
        job: GridJob<'_>,
        sink: &mut dyn Sink<MapCell>,
        obs: &dyn Observer,
    ) -> Result<GridOutcome, Error> {
        self.validate()?;
        if job.len != self.grid.len() {
            return Err(Error::InvalidRequest(format!(
                "a run of {} cells for a map of {}",
                job.len,
                self.grid.len()
            )));
        }
        run_grid(job, &|i| self.cell(i), sink, obs, "map")
    }

    /// Computes every grid point in parallel. Points not computed once the observer stops the
    /// study are left out (`None`).
    pub fn compute(&self, obs: &dyn Observer) -> Result<Vec<Option<MapCell>>, Error> {
        let mut all = Collect::new(self.grid.len());
        self.run(GridJob::all(self.grid.len()), &mut all, obs)?;
        Ok(all.0)
    }
}
