//! A branch of periodic orbits in one parameter, as a study: started from the cycle born at
//! the Hopf point or from the valve's attracting orbit (smooth, impacting, or sticking), with
//! the optional switch to the doubled branch at the first period doubling, the impacting
//! branch born at grazing, and the equilibrium over the same range (for diagrams).

use super::chart::valve_release;
use crate::cont::{Branch, BranchStop, Settings, Special};
use crate::equilibria::{self, hopf::HopfPoint};
use crate::model::Parameters;
use crate::orbits::branch::{continue_orbit_to, impacting_from_grazing, switch_at_period_doubling};
use crate::orbits::sticking::{continue_sticking, StickingOrbit};
use crate::orbits::{attracting_orbit, OrbitKind, OrbitPoint, Section};
use crate::sim::SimOptions;
use crate::study::HopfCycleStudy;
use crate::study::Observer;
use crate::sweep::WindowSettings;
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};

/// Where a branch starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BranchStart {
    /// The cycle born at the first Hopf point met sweeping `param` up from 10⁻³.
    Hopf,
    /// The attracting orbit at the model's parameters, reached from (0.1, 0, δ).
    Orbit,
}

/// The kind of orbit a branch follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BranchFamily {
    /// Smooth cycles (no impact), on the section of maxima.
    Smooth,
    /// Impacting orbits with this many impacts per period, on the impact section.
    Impacting(usize),
    /// Orbits with complete chatter and sticking (release to release).
    Sticking,
}

/// The recipe of a branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BranchStudy {
    /// Where the branch starts.
    pub start: BranchStart,
    /// The continued parameter.
    pub param: String,
    /// End value of the parameter: required from an orbit; from the Hopf point the branch
    /// follows the cycle to its grazing whichever way it runs, and `to` only bounds it.
    pub to: Option<f64>,
    /// Integration tolerance.
    pub tol: f64,
    /// Further events that end the branch.
    pub stop_at: Vec<Special>,
    /// At the first period doubling of an impacting branch, also follow the doubled branch.
    pub switch: bool,
    /// At the grazing of a smooth cycle, also follow the impacting orbit born there to `to`.
    pub through_grazing: bool,
    /// Also compute the equilibrium over the branches' range of `q` (for diagrams).
    pub with_equilibrium: bool,
}

/// A computed branch with its companions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchResult {
    /// The study as run.
    pub study: BranchStudy,
    /// poppet's version.
    pub poppet_version: &'static str,
    /// The model's parameters at the start of the branch.
    pub parameters: Vec<(&'static str, f64)>,
    /// The kind of orbit followed.
    pub family: BranchFamily,
    /// The Hopf point (from the Hopf start).
    pub hopf: Option<HopfPoint>,
    /// The orbits (smooth or impacting families).
    pub points: Vec<OrbitPoint>,
    /// The orbits with sticking (sticking family).
    pub sticking: Vec<StickingOrbit>,
    /// Why the branch ended (none for the sticking family, which runs to `to` or to the end
    /// of sticking).
    pub stop: Option<BranchStop>,
    /// The doubled branch from the first period doubling (with `switch`).
    pub doubled: Option<Vec<OrbitPoint>>,
    /// The impacting branch born at grazing (with `through_grazing`).
    pub impacting: Option<Vec<OrbitPoint>>,
    /// The equilibrium over the branches' range of `q` (with `with_equilibrium`, when the
    /// parameter is `q`).
    pub equilibrium: Option<Branch>,
}

/// A labelled point of a result, located in (q, δ).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchSpecial {
    /// What it is.
    pub kind: Special,
    /// Which branch it is on: `main`, `doubled` or `impacting`.
    pub on: &'static str,
    /// The continued parameter's value.
    pub param: f64,
    /// Flow rate there.
    pub q: f64,
    /// Precompression there.
    pub delta: f64,
    /// Period of the orbit there.
    pub period: f64,
}

impl BranchStudy {
    /// The integration tolerance of a branch unless told otherwise.
    pub const DEFAULT_TOL: f64 = 1e-10;

    /// A branch in `param` from `start` to `to`, with no companions.
    pub fn new(start: BranchStart, param: &str, to: Option<f64>) -> Self {
        BranchStudy {
            start,
            param: param.to_string(),
            to,
            tol: BranchStudy::DEFAULT_TOL,
            stop_at: Vec::new(),
            switch: false,
            through_grazing: false,
            with_equilibrium: false,
        }
    }

    /// Checks the recipe against `model`.
    pub fn validate(&self, model: &Valve) -> Result<(), Error> {
        model.param(&self.param)?;
        if self.start == BranchStart::Orbit && self.to.is_none() {
            return Err(Error::InvalidRequest(
                "a branch from an orbit needs its end value (--to)".into(),
            ));
        }
        if self.through_grazing && self.to.is_none() {
            return Err(Error::InvalidRequest(
                "through grazing needs the end value of the impacting branch (--to)".into(),
            ));
        }
        if let Some(to) = self.to {
            if !to.is_finite() {
                return Err(Error::setting("to", to, "must be finite"));
            }
            // The end of the branch must be a valid model too.
            model.with_param(&self.param, to)?;
            if self.start == BranchStart::Orbit && to == model.param(&self.param)? {
                return Err(Error::setting(
                    "to",
                    to,
                    "is the start itself: the branch would be empty",
                ));
            }
        }
        if !(self.tol > 0.0 && self.tol < 1e-3) {
            return Err(Error::setting("tol", self.tol, "must lie in (0, 1e-3)"));
        }
        let allowed = [
            Special::Fold,
            Special::PeriodDoubling,
            Special::Torus,
            Special::Grazing,
        ];
        if let Some(k) = self.stop_at.iter().find(|k| !allowed.contains(k)) {
            return Err(Error::InvalidRequest(format!(
                "a branch cannot stop at '{k}' (fold, period-doubling, torus or grazing)"
            )));
        }
        Ok(())
    }

    fn settings(&self, obs: &dyn Observer) -> Settings {
        Settings {
            step: 0.02,
            max_step: 0.2,
            stop_at: self.stop_at.clone(),
            watch: obs.watch(),
            ..Settings::default()
        }
    }

    /// Computes the branch of `model` (its parameters are the start for an orbit; from the
    /// Hopf point, the search starts at `param` = 10⁻³).
    pub fn compute(&self, model: &Valve, obs: &dyn Observer) -> Result<BranchResult, Error> {
        self.validate(model)?;
        let o = SimOptions::at_tolerance(self.tol);
        let s = self.settings(obs);
        let mut r = BranchResult {
            study: self.clone(),
            poppet_version: env!("CARGO_PKG_VERSION"),
            parameters: model.param_list(),
            family: BranchFamily::Smooth,
            hopf: None,
            points: Vec::new(),
            sticking: Vec::new(),
            stop: None,
            doubled: None,
            impacting: None,
            equilibrium: None,
        };
        obs.progress("branch", 0, 3);
        let start = match self.start {
            BranchStart::Hopf => {
                let lo = model.with_param(&self.param, 1e-3)?;
                let study = HopfCycleStudy {
                    tol: self.tol,
                    stop_at: self.stop_at.clone(),
                    ..HopfCycleStudy::new(&self.param, 1e4, self.to)
                };
                let hc = study.compute(&lo, obs)?;
                let first = hc.points.first().ok_or_else(|| {
                    Error::NoSolution("the branch from the Hopf point has no point".into())
                })?;
                let start = model.with_param(&self.param, first.param)?;
                r.parameters = start.param_list();
                r.hopf = Some(hc.hopf);
                r.points = hc.points;
                r.stop = Some(hc.stop);
                start
            }
            BranchStart::Orbit => {
                let to = self.to.unwrap_or(f64::NAN);
                let orb =
                    attracting_orbit(model, model.default_start(), &o, &WindowSettings::default())?;
                if orb.sticks {
                    r.family = BranchFamily::Sticking;
                    r.sticking =
                        continue_sticking(model, &self.param, to, 100, &valve_release, &o, 1e4)?;
                    return Ok(r);
                }
                r.family = match orb.section {
                    Section::Impact => BranchFamily::Impacting(orb.impacts_per_period),
                    Section::Maximum => BranchFamily::Smooth,
                };
                let kind = match r.family {
                    BranchFamily::Impacting(m) => OrbitKind::Impacting(m),
                    _ => OrbitKind::Smooth,
                };
                let y0 = [orb.point[0], orb.point[1], orb.point[2]];
                let b = continue_orbit_to(model, kind, &y0, &self.param, to, &o, &s)?;
                r.points = b.points;
                r.stop = Some(b.stop);
                *model
            }
        };
        obs.progress("branch", 1, 3);
        if self.switch {
            let pd = r
                .points
                .iter()
                .find(|p| p.label == Some(Special::PeriodDoubling));
            match (r.family, pd) {
                (BranchFamily::Impacting(m), Some(pd)) => {
                    let (m2, y2) = switch_at_period_doubling(&start, pd, m, &self.param, 0.02, &o)?;
                    let to = self.to.unwrap_or(f64::NAN);
                    let d = continue_orbit_to(
                        &m2,
                        OrbitKind::Impacting(2 * m),
                        &y2,
                        &self.param,
                        to,
                        &o,
                        &s,
                    )?;
                    r.doubled = Some(d.points);
                }
                (BranchFamily::Impacting(_), None) => {
                    return Err(Error::NoSolution(
                        "switch: no period doubling on this branch".into(),
                    ))
                }
                _ => {
                    return Err(Error::InvalidRequest(
                        "switch: branch switching is implemented for impacting orbits only".into(),
                    ))
                }
            }
        }
        if self.through_grazing {
            let g = r.points.iter().find(|p| p.label == Some(Special::Grazing));
            match (r.family, g) {
                (BranchFamily::Smooth, Some(g)) => {
                    let to = self.to.unwrap_or(f64::NAN);
                    r.impacting = Some(impacting_from_grazing(&start, g, &self.param, to, &o, &s)?);
                }
                _ => {
                    return Err(Error::NoSolution(
                        "through grazing: this branch has no grazing point of a smooth cycle"
                            .into(),
                    ))
                }
            }
        }
        obs.progress("branch", 2, 3);
        if self.with_equilibrium && self.param == "q" {
            // Over the branches' range and the Hopf point (a subcritical cycle starts on its
            // far side), a tenth wider each way, so the equilibrium's change of stability is
            // drawn.
            let all = r
                .points
                .iter()
                .chain(r.impacting.iter().flatten())
                .map(|p| p.param)
                .chain(r.hopf.as_ref().map(|h| h.param("q")));
            let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p), h.max(p))
            });
            if lo.is_finite() && hi > lo {
                let pad = 0.1 * (hi - lo);
                let m = start.with_param("q", (lo - pad).max(1e-3))?;
                let es = Settings {
                    watch: obs.watch(),
                    ..Settings::with_largest_step((hi - lo) / 30.0, 0.0)
                };
                r.equilibrium = Some(equilibria::branch(&m, "q", hi + pad, None, &es)?);
            }
        }
        obs.progress("branch", 3, 3);
        Ok(r)
    }
}

impl BranchResult {
    /// The labelled points of every branch (the Hopf point first), located in (q, δ).
    pub fn special(&self, model: &Valve) -> Result<Vec<BranchSpecial>, Error> {
        let mut out = Vec::new();
        let param = &self.study.param;
        if let Some(h) = &self.hopf {
            let m = model.with_param(param, h.param(param))?;
            out.push(BranchSpecial {
                kind: Special::Hopf,
                on: "main",
                param: h.param(param),
                q: m.p.q,
                delta: m.p.delta,
                period: 2.0 * std::f64::consts::PI / h.omega,
            });
        }
        let lists: [(&'static str, &[OrbitPoint]); 3] = [
            ("main", &self.points),
            ("doubled", self.doubled.as_deref().unwrap_or(&[])),
            ("impacting", self.impacting.as_deref().unwrap_or(&[])),
        ];
        for (on, pts) in lists {
            for p in pts {
                if let Some(kind) = p.label {
                    let m = model.with_param(param, p.param)?;
                    out.push(BranchSpecial {
                        kind,
                        on,
                        param: p.param,
                        q: m.p.q,
                        delta: m.p.delta,
                        period: p.period,
                    });
                }
            }
        }
        for p in &self.sticking {
            if let Some(kind) = p.label {
                let m = model.with_param(param, p.param)?;
                out.push(BranchSpecial {
                    kind,
                    on: "main",
                    param: p.param,
                    q: m.p.q,
                    delta: m.p.delta,
                    period: p.period,
                });
            }
        }
        Ok(out)
    }

    /// Number of orbits on the main branch.
    pub fn len(&self) -> usize {
        self.points.len() + self.sticking.len()
    }

    /// Whether the main branch has no orbit.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl crate::study::Study for BranchStudy {
    type Model = Valve;
    type Output = BranchResult;
    const KIND: &'static str = "branch";

    fn execute(&self, valve: &Valve, control: &dyn Observer) -> Result<BranchResult, Error> {
        self.compute(valve, control)
    }

    fn interrupted(out: &BranchResult) -> bool {
        out.stop == Some(BranchStop::Interrupted)
    }
}
