//! A brute-force sweep of one parameter, as a study: the attractor at each value, carried from
//! value to value up, down (hysteresis shows) or from the same start every time (fresh), each
//! direction in turn. `poppet sweep` and Python's `sweep` run it.

use crate::model::Parameters;
use crate::sim::{SimOptions, Simulator};
use crate::study::{Observer, Study};
use crate::sweep::{sweep_watched, Axis, Direction, SweepPoint, WindowSettings};
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};

/// The recipe of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepStudy {
    /// The swept parameter.
    pub param: String,
    /// One end of the range.
    pub from: f64,
    /// The other end.
    pub to: f64,
    /// Values, ends included.
    pub n: usize,
    /// The sweeps, in turn.
    pub directions: Vec<Direction>,
    /// The start (`None`: the valve's default start at `from`).
    pub y0: Option<[f64; 3]>,
    /// The classification window at each value.
    pub window: WindowSettings,
    /// Integration tolerance.
    pub tol: f64,
}

impl SweepStudy {
    /// A sweep of `param` between `from` and `to`, up then down, with the defaults.
    pub fn new(param: &str, from: f64, to: f64) -> Self {
        SweepStudy {
            param: param.to_string(),
            from,
            to,
            n: crate::sweep::sweep1d::DEFAULT_POINTS,
            directions: vec![Direction::Up, Direction::Down],
            y0: None,
            window: WindowSettings::DEFAULT,
            tol: crate::sweep::sweep1d::DEFAULT_TOL,
        }
    }

    /// The axis, in increasing order (the direction says which way it is run).
    pub fn axis(&self) -> Result<Axis, Error> {
        Axis::new(
            &self.param,
            self.from.min(self.to),
            self.from.max(self.to),
            self.n,
        )
    }

    /// The start of every direction: `y0`, or the default start of the valve at `from`.
    pub fn start(&self, valve: &Valve) -> Result<[f64; 3], Error> {
        match self.y0 {
            Some(y) => Ok(y),
            None => Ok(valve.with_param(&self.param, self.from)?.default_start()),
        }
    }

    /// Checks the whole recipe against `valve` before any work: the axis, both ends valid
    /// valves, the window, the tolerance, the start.
    pub fn validate(&self, valve: &Valve) -> Result<(), Error> {
        self.axis()?;
        let first = valve.with_param(&self.param, self.from)?;
        valve.with_param(&self.param, self.to)?;
        self.window.validate()?;
        if !(self.tol > 0.0 && self.tol < 1.0) {
            return Err(Error::setting("tol", self.tol, "must lie in (0, 1)"));
        }
        if self.directions.is_empty() {
            return Err(Error::InvalidRequest("a sweep needs a direction".into()));
        }
        Simulator::new(&first, SimOptions::at_tolerance(self.tol))?.check_start(
            0.0,
            self.start(valve)?,
            1.0,
        )
    }

    /// Runs every direction in turn on `valve`, each value handed to `each` as it is
    /// classified; stopped by `control` between values.
    pub fn run_each(
        &self,
        valve: &Valve,
        control: &dyn Observer,
        each: &mut dyn FnMut(&SweepPoint),
    ) -> Result<(), Error> {
        self.validate(valve)?;
        let axis = self.axis()?;
        let o = SimOptions::at_tolerance(self.tol);
        let watch = control.watch();
        let y0 = self.start(valve)?;
        for d in &self.directions {
            // The sweep sets the parameter at every value itself.
            sweep_watched(valve, &axis, *d, y0, &o, &self.window, &watch, each)?;
        }
        Ok(())
    }
}

impl Study for SweepStudy {
    type Model = Valve;
    type Output = Vec<SweepPoint>;
    const KIND: &'static str = "sweep";

    fn execute(&self, valve: &Valve, control: &dyn Observer) -> Result<Vec<SweepPoint>, Error> {
        let mut out = Vec::new();
        self.run_each(valve, control, &mut |p| out.push(p.clone()))?;
        Ok(out)
    }
}
