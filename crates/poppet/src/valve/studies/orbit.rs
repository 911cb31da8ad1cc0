//! The valve's attracting periodic orbit: simulated from a start (by default
//! [`Valve::default_start`]) through a transient, classified over a window, and refined by
//! Newton's method on its section map at tolerance 10⁻¹¹.

use crate::orbits::{attracting_orbit, PeriodicOrbit};
use crate::sim::{SimOptions, Simulator};
use crate::sweep::WindowSettings;
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};

/// The integration tolerance of the orbit's simulation and Newton solve.
pub const ORBIT_TOL: f64 = 1e-11;

/// The periodic orbit the valve settles on from `y0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrbitStudy {
    /// The start (`None`: the valve's default start).
    pub y0: Option<[f64; 3]>,
    /// Time simulated before the window.
    pub transient: f64,
    /// Time over which the motion is classified.
    pub window: f64,
}

impl Default for OrbitStudy {
    fn default() -> Self {
        let w = WindowSettings::default();
        OrbitStudy {
            y0: None,
            transient: w.transient,
            window: w.window,
        }
    }
}

impl OrbitStudy {
    /// The start, options and window, checked against `valve`.
    pub fn plan(&self, valve: &Valve) -> Result<([f64; 3], SimOptions, WindowSettings), Error> {
        let y0 = self.y0.unwrap_or_else(|| valve.default_start());
        let o = SimOptions::at_tolerance(ORBIT_TOL);
        let w = WindowSettings {
            transient: self.transient,
            window: self.window,
            ..WindowSettings::default()
        };
        w.validate()?;
        Simulator::new(valve, o)?.check_start(0.0, y0, 1.0)?;
        Ok((y0, o, w))
    }

    /// The orbit (an error where the motion settles on no periodic orbit).
    pub fn compute(&self, valve: &Valve) -> Result<PeriodicOrbit, Error> {
        let (y0, o, w) = self.plan(valve)?;
        attracting_orbit(valve, y0, &o, &w)
    }
}

impl crate::study::Study for OrbitStudy {
    type Model = Valve;
    type Output = PeriodicOrbit;
    const KIND: &'static str = "orbit";

    fn execute(
        &self,
        valve: &Valve,
        _: &dyn crate::study::Observer,
    ) -> Result<PeriodicOrbit, Error> {
        self.compute(valve)
    }
}
