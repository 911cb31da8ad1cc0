//! The cycle born at a Hopf point, as a study: the Hopf point is found on the equilibrium
//! branch, the cycle is seeded at a small fixed amplitude (so super- and subcritical points,
//! Bautin points and folding branches need no hint of direction) and followed with its
//! amplitude growing until it grazes the seat.

use super::observer::Observer;
use crate::cont::{BranchStop, Settings, Special};
use crate::equilibria::hopf::HopfPoint;
use crate::model::ImpactingSystem;
use crate::orbits::branch::first_hopf;
use crate::orbits::from_hopf::{branch_settings, grazing_of, hopf_cycle_branch};
use crate::orbits::OrbitPoint;
use crate::sim::SimOptions;
use crate::Error;
use serde::Serialize;

/// The recipe: the parameter, where to look for the Hopf point, the range of the branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HopfCycleStudy {
    /// The continued parameter.
    pub param: String,
    /// The Hopf point is the first met from the model's value of `param` to this value.
    pub search_to: f64,
    /// Where the branch ends if it has not grazed: it stays on the Hopf point's side of this
    /// value of `param` (none: anywhere).
    pub to: Option<f64>,
    /// Integration tolerance.
    pub tol: f64,
    /// Further events (fold, period doubling, torus) that end the branch.
    pub stop_at: Vec<Special>,
}

/// The result: the Hopf point, the branch, why it ended, and its grazing point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HopfCycle {
    /// The study as run.
    pub study: HopfCycleStudy,
    /// poppet's version.
    pub poppet_version: &'static str,
    /// The Hopf point the cycle is born at.
    pub hopf: HopfPoint,
    /// The cycles, from the small seed to the end.
    pub points: Vec<OrbitPoint>,
    /// Why the branch ended ([`BranchStop::Event`]: at grazing).
    pub stop: BranchStop,
    /// The grazing cycle, where the branch reached it.
    pub grazing: Option<OrbitPoint>,
}

impl HopfCycleStudy {
    /// The cycle in `param`, the Hopf point searched up to `search_to`, the branch bounded
    /// by `to` if given.
    pub fn new(param: &str, search_to: f64, to: Option<f64>) -> Self {
        HopfCycleStudy {
            param: param.to_string(),
            search_to,
            to,
            tol: 1e-10,
            stop_at: Vec::new(),
        }
    }

    /// Checks the recipe.
    pub fn validate(&self) -> Result<(), Error> {
        if !self.search_to.is_finite() {
            return Err(Error::setting(
                "search_to",
                self.search_to,
                "must be finite",
            ));
        }
        if let Some(to) = self.to {
            if !to.is_finite() {
                return Err(Error::setting("to", to, "must be finite"));
            }
        }
        if !(self.tol > 0.0 && self.tol < 1e-3) {
            return Err(Error::setting("tol", self.tol, "must lie in (0, 1e-3)"));
        }
        Ok(())
    }

    /// Computes the branch for `model` (its value of `param` is where the Hopf search starts).
    pub fn compute<M: ImpactingSystem<N>, const N: usize>(
        &self,
        model: &M,
        obs: &dyn Observer,
    ) -> Result<HopfCycle, Error> {
        self.validate()?;
        obs.progress("hopf", 0, 2);
        let hopf = first_hopf(model, &self.param, self.search_to)?;
        obs.progress("cycle", 1, 2);
        let o = SimOptions::at_tolerance(self.tol);
        let s = Settings {
            watch: obs.watch(),
            stop_at: self.stop_at.clone(),
            ..branch_settings()
        };
        let at = hopf.param(&self.param);
        let range = match self.to {
            Some(to) if to > at => (f64::NEG_INFINITY, to),
            Some(to) if to < at => (to, f64::INFINITY),
            Some(to) => {
                return Err(Error::setting(
                    "to",
                    to,
                    "is the Hopf point itself: the branch would be empty",
                ))
            }
            None => (f64::NEG_INFINITY, f64::INFINITY),
        };
        let b = hopf_cycle_branch(model, &hopf, &self.param, range, &o, &s)?;
        let grazing = grazing_of(&b).cloned();
        Ok(HopfCycle {
            study: self.clone(),
            poppet_version: env!("CARGO_PKG_VERSION"),
            hopf,
            points: b.points,
            stop: b.stop,
            grazing,
        })
    }
}
