//! The valve's equilibrium followed in one parameter, as a study: every point with its
//! eigenvalues and stability, the special points (Hopf, folds) located on the way. `poppet
//! equilibrium --param` and the report run it.

use crate::cont::{BranchStop, Settings, Special};
use crate::equilibria::{self, analyse};
use crate::model::Parameters;
use crate::study::{Observer, Study};
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};

/// The recipe: the parameter and where the branch ends (it starts at the valve's value).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EquilibriumBranchStudy {
    /// The continued parameter.
    pub param: String,
    /// Its end value.
    pub to: f64,
}

/// One equilibrium of the branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EquilibriumPoint {
    /// The parameter's value.
    pub value: f64,
    /// The state.
    pub y: [f64; 3],
    /// Eigenvalues `[re, im]`, by decreasing real part.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Whether every eigenvalue has a negative real part.
    pub stable: bool,
    /// What is special here, if anything.
    pub label: Option<Special>,
}

/// A computed branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EquilibriumBranch {
    /// The parameter's start value (the valve's).
    pub from: f64,
    /// The points in order, special ones labelled.
    pub points: Vec<EquilibriumPoint>,
    /// Why the branch ended.
    pub stop: BranchStop,
    /// The continuation settings used.
    pub settings: Settings,
}

impl EquilibriumBranch {
    /// The labelled points.
    pub fn special(&self) -> impl Iterator<Item = &EquilibriumPoint> {
        self.points.iter().filter(|p| p.label.is_some())
    }
}

impl EquilibriumBranchStudy {
    /// Checks the recipe against `valve`: a parameter it has, a finite end that is a valid
    /// valve and differs from the start. Returns the start value.
    pub fn validate(&self, valve: &Valve) -> Result<f64, Error> {
        let from = valve.param(&self.param)?;
        if !self.to.is_finite() {
            return Err(Error::setting("to", self.to, "must be finite"));
        }
        valve.with_param(&self.param, self.to)?;
        if self.to == from {
            return Err(Error::InvalidRequest(format!(
                "to {}: the branch would be empty ({} is already {from})",
                self.to, self.param
            )));
        }
        Ok(from)
    }

    /// Follows the equilibrium of `valve` to `to`, stopped by `obs` between points.
    pub fn compute(&self, valve: &Valve, obs: &dyn Observer) -> Result<EquilibriumBranch, Error> {
        let from = self.validate(valve)?;
        let settings = Settings {
            watch: obs.watch(),
            ..Settings::spanning(from, self.to, 1e-3)
        };
        let branch = equilibria::branch(valve, &self.param, self.to, None, &settings)?;
        let mut points = Vec::with_capacity(branch.points.len());
        for p in &branch.points {
            let m = valve.with_param(&self.param, p.x[3])?;
            let y = [p.x[0], p.x[1], p.x[2]];
            let e = analyse(&m, &y);
            points.push(EquilibriumPoint {
                value: p.x[3],
                y,
                eigenvalues: e.eigenvalues,
                stable: e.stable,
                label: p.label,
            });
        }
        Ok(EquilibriumBranch {
            from,
            points,
            stop: branch.stop,
            settings,
        })
    }
}

impl Study for EquilibriumBranchStudy {
    type Model = Valve;
    type Output = EquilibriumBranch;
    const KIND: &'static str = "equilibrium-branch";

    fn execute(&self, valve: &Valve, control: &dyn Observer) -> Result<EquilibriumBranch, Error> {
        self.compute(valve, control)
    }

    fn interrupted(out: &EquilibriumBranch) -> bool {
        out.stop == BranchStop::Interrupted
    }
}
