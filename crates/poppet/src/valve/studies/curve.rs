//! One two-parameter curve of the valve in (q, δ), as a study: the grazing curve of the Hopf
//! cycle, the period-doubling curve of an impacting orbit, the fold of cycles or the end of
//! sticking, each started where the one-parameter tools find its special point at the
//! model's δ. The starts here are the ones the stability chart uses.

use super::chart::{curve_settings, sticking_onset};
use crate::cont::{BranchStop, Settings, Special, Watch};
use crate::equilibria::hopf_curve::{hopf_curve, HopfCurve};
use crate::model::Parameters;
use crate::orbits::branch::{continue_orbit_to, hopf_cycle_grazing};
use crate::orbits::curves::{curve, fold_of_hopf_cycles, Condition, CurvePoint};
use crate::orbits::periodic::PeriodicOrbit;
use crate::orbits::{attracting_orbit, OrbitKind, OrbitPoint, Section};
use crate::sim::SimOptions;
use crate::study::Observer;
use crate::sweep::WindowSettings;
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};

/// The largest δ a curve may run to (the chart's curves grow like δ^{3/2} in q; beyond this
/// a run would take minutes without telling anything new).
pub const MAX_DELTA: f64 = 1e4;

/// Which curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CurveKind {
    /// Where the cycle born at the Hopf point grazes the seat.
    Grazing,
    /// Where the attracting impacting orbit doubles its period.
    PeriodDoubling,
    /// Where smooth cycles fold (above the Bautin point).
    Fold,
    /// Where sticking ends, located at 40 values of δ.
    StickingOnset,
}

impl CurveKind {
    /// The special point the curve is made of.
    pub fn special(self) -> Special {
        match self {
            CurveKind::Grazing => Special::Grazing,
            CurveKind::PeriodDoubling => Special::PeriodDoubling,
            CurveKind::Fold => Special::Fold,
            CurveKind::StickingOnset => Special::StickingOnset,
        }
    }
}

/// Which way in q to look for a period doubling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Towards {
    /// Towards smaller q.
    Down,
    /// Towards larger q.
    Up,
}

/// The recipe of one curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveStudy {
    /// The curve.
    pub kind: CurveKind,
    /// The δ range the curve is followed over (it must contain the model's δ).
    pub delta_range: (f64, f64),
    /// Where to look for the period doubling (period-doubling curves).
    pub towards: Towards,
    /// Integration tolerance.
    pub tol: f64,
    /// Also compute the Hopf curve over the range (for figures).
    pub with_hopf_curve: bool,
}

/// A computed curve.
#[derive(Debug, Clone, Serialize)]
pub struct CurveResult {
    /// The study as run.
    pub study: CurveStudy,
    /// poppet's version.
    pub poppet_version: &'static str,
    /// The model's parameters where the curve starts.
    pub parameters: Vec<(&'static str, f64)>,
    /// The curve's points (labelled where special).
    pub points: Vec<CurvePoint>,
    /// The Hopf curve over the range (with `with_hopf_curve`).
    pub hopf: Option<HopfCurve>,
}

impl CurveStudy {
    /// The δ range of a curve unless told otherwise.
    pub const DEFAULT_DELTA_RANGE: (f64, f64) = (1.0, 30.0);

    /// The integration tolerance of a curve unless told otherwise.
    pub const DEFAULT_TOL: f64 = 1e-10;

    /// The curve of `kind` over δ in `delta_range`.
    pub fn new(kind: CurveKind, delta_range: (f64, f64)) -> Self {
        CurveStudy {
            kind,
            delta_range,
            towards: Towards::Down,
            tol: CurveStudy::DEFAULT_TOL,
            with_hopf_curve: false,
        }
    }

    /// Checks the recipe against the model it starts from.
    pub fn validate(&self, model: &Valve) -> Result<(), Error> {
        let (lo, hi) = self.delta_range;
        if !(lo.is_finite() && lo > 0.0) {
            return Err(Error::setting("delta-min", lo, "must be finite and > 0"));
        }
        if !(hi.is_finite() && hi <= MAX_DELTA) {
            return Err(Error::setting(
                "delta-max",
                hi,
                &format!("must be finite and at most {MAX_DELTA}"),
            ));
        }
        let d = model.p.delta;
        if !(lo < hi && lo <= d && d <= hi) {
            return Err(Error::setting(
                "delta",
                d,
                &format!("must lie in the δ range [{lo}, {hi}] (with min < max)"),
            ));
        }
        if !(self.tol > 0.0 && self.tol < 1e-3) {
            return Err(Error::setting("tol", self.tol, "must lie in (0, 1e-3)"));
        }
        Ok(())
    }

    /// Computes the curve from `model`'s (q, δ).
    pub fn compute(&self, model: &Valve, obs: &dyn Observer) -> Result<CurveResult, Error> {
        self.validate(model)?;
        let o = SimOptions::at_tolerance(self.tol);
        let watch = obs.watch();
        obs.progress("curve", 0, 2);
        let points = match self.kind {
            CurveKind::StickingOnset => sticking_onset(model, self.delta_range, 40, &o)?
                .into_iter()
                .map(|(q, d)| CurvePoint {
                    p1: q,
                    p2: d,
                    state: Vec::new(),
                    label: None,
                })
                .collect(),
            CurveKind::Grazing => {
                let g = grazing_start(model, &o)?;
                smooth_curve(model, Condition::Grazing, &g, self.delta_range, &o, &watch)?
            }
            CurveKind::Fold => {
                let f = fold_of_hopf_cycles(&model.with_param("q", 1e-3)?, "q", 1e4, &o)
                    .map_err(|_| {
                        Error::NoSolution(format!(
                            "no fold of cycles on the branch from the Hopf point at δ = {} (they exist above the Bautin point, δ ≈ 30.33 for the reference valve)",
                            model.p.delta
                        ))
                    })?;
                smooth_curve(model, Condition::Fold, &f, self.delta_range, &o, &watch)?
            }
            CurveKind::PeriodDoubling => {
                let orb =
                    attracting_orbit(model, model.default_start(), &o, &WindowSettings::default())?;
                if orb.sticks || orb.section != Section::Impact {
                    return Err(Error::NoSolution(
                        "period-doubling curves start from an impacting orbit: choose q, δ where the attractor impacts".into(),
                    ));
                }
                let (m, pd) =
                    period_doubling_search(model, &orb, self.towards, MAX_DELTA, &o, &watch)?
                        .found()?;
                curve(
                    &model.with_param("q", pd.param)?,
                    OrbitKind::Impacting(m),
                    Condition::PeriodDoubling,
                    &[pd.state[0], pd.state[1], pd.state[2]],
                    "q",
                    "delta",
                    (0.0, MAX_DELTA),
                    self.delta_range,
                    &o,
                    &curve_settings(&watch),
                )?
            }
        };
        obs.progress("curve", 1, 2);
        let hopf = if self.with_hopf_curve {
            Some(hopf_curve(
                &model.with_param("q", 1e-3)?,
                "q",
                "delta",
                (0.0, MAX_DELTA),
                self.delta_range,
                &Settings {
                    watch: watch.clone(),
                    ..Settings::default()
                },
            )?)
        } else {
            None
        };
        obs.progress("curve", 2, 2);
        Ok(CurveResult {
            study: self.clone(),
            poppet_version: env!("CARGO_PKG_VERSION"),
            parameters: model.param_list(),
            points,
            hopf,
        })
    }
}

/// The grazing cycle of the branch born at the Hopf point at `model`'s δ (the Hopf point
/// searched in q from 10⁻³ up).
pub fn grazing_start(model: &Valve, o: &SimOptions) -> Result<OrbitPoint, Error> {
    hopf_cycle_grazing(&model.with_param("q", 1e-3)?, "q", 1e4, 1e-3, o)
}

/// Most points of the branch a period-doubling search continues before it gives up (the
/// reference valve's searches take 21 points down and 122 up from q = 2.44 at δ = 10.5; an
/// undamped valve's branch has no period doubling up to q = 10⁴, and its 10 000 points took
/// minutes per search).
pub const PD_SEARCH_POINTS: usize = 1500;

/// What a period-doubling search found.
#[derive(Debug, Clone)]
pub enum PdSearch {
    /// The number of impacts per period and the located doubling.
    Found(usize, OrbitPoint),
    /// No doubling: the branch searched, how it ended, and the error saying so.
    NotFound {
        /// The points of the branch, from the start.
        points: Vec<OrbitPoint>,
        /// Why the branch ended.
        stop: BranchStop,
        /// What [`PdSearch::found`] reports.
        error: Error,
    },
}

impl PdSearch {
    /// The number of impacts per period and the located doubling, or the error saying why
    /// there is none.
    pub fn found(self) -> Result<(usize, OrbitPoint), Error> {
        match self {
            PdSearch::Found(m, p) => Ok((m, p)),
            PdSearch::NotFound { error, .. } => Err(error),
        }
    }
}

/// The first period doubling of the impacting orbit `orb` of `model`, continued in q
/// `towards` one end (down to q = 10⁻³, or up to `q_max`, at most [`PD_SEARCH_POINTS`]
/// points), with the branch searched when it holds no doubling ([`PdSearch::found`] for the
/// doubling alone).
pub fn period_doubling_search(
    model: &Valve,
    orb: &PeriodicOrbit,
    towards: Towards,
    q_max: f64,
    o: &SimOptions,
    watch: &Watch,
) -> Result<PdSearch, Error> {
    let to = match towards {
        Towards::Down => 1e-3,
        Towards::Up => q_max.min(MAX_DELTA),
    };
    if !(to.is_finite() && to > 0.0) {
        return Err(Error::setting("q_max", q_max, "must be finite and > 0"));
    }
    let s = Settings {
        step: 0.02,
        max_step: 0.2,
        max_points: PD_SEARCH_POINTS,
        stop_at: vec![Special::PeriodDoubling],
        watch: watch.clone(),
        ..Settings::default()
    };
    let m = orb.impacts_per_period;
    let b = continue_orbit_to(
        model,
        OrbitKind::Impacting(m),
        &[orb.point[0], orb.point[1], orb.point[2]],
        "q",
        to,
        o,
        &s,
    )?;
    // The doubling ends the branch, but a bound met within the same step is its last point.
    if let Some(pd) = b
        .points
        .iter()
        .find(|p| p.label == Some(Special::PeriodDoubling))
    {
        return Ok(PdSearch::Found(m, pd.clone()));
    }
    let reached = b.points.last().map_or(model.p.q, |p| p.param);
    let why = match b.stop {
        BranchStop::MaxPoints => format!(" (stopped after {PD_SEARCH_POINTS} points)"),
        BranchStop::Interrupted => " (interrupted)".to_string(),
        _ => String::new(),
    };
    let error = Error::NoSolution(format!(
        "no period doubling on the branch {} in q from q = {} to q = {reached}{why}",
        match towards {
            Towards::Down => "down",
            Towards::Up => "up",
        },
        model.p.q
    ));
    Ok(PdSearch::NotFound {
        points: b.points,
        stop: b.stop,
        error,
    })
}

/// Whether the section point `y` at flow `q` lies on the branch `points` (within 1% of the
/// state's size, between two of its points in q: a coexisting orbit of the same kind lies
/// far off).
pub fn on_branch(points: &[OrbitPoint], q: f64, y: &[f64]) -> bool {
    let size = 1.0 + y.iter().map(|v| v.abs()).fold(0.0, f64::max);
    points.windows(2).any(|w| {
        let (a, b) = (&w[0], &w[1]);
        let (lo, hi) = (a.param.min(b.param), a.param.max(b.param));
        if !(q >= lo && q <= hi) || a.state.len() != y.len() || b.state.len() != y.len() {
            return false;
        }
        let s = if hi > lo {
            (q - a.param) / (b.param - a.param)
        } else {
            0.0
        };
        (0..y.len())
            .all(|i| (a.state[i] + s * (b.state[i] - a.state[i]) - y[i]).abs() <= 0.01 * size)
    })
}

/// The two-parameter curve in (q, δ) of `condition` for smooth cycles, started from the
/// one-parameter point `p` of `v`'s branch, over δ ∈ `range`.
pub(super) fn smooth_curve(
    v: &Valve,
    condition: Condition,
    p: &OrbitPoint,
    range: (f64, f64),
    o: &SimOptions,
    watch: &Watch,
) -> Result<Vec<CurvePoint>, Error> {
    curve(
        &v.with_param("q", p.param)?,
        OrbitKind::Smooth,
        condition,
        &[p.state[0], p.state[1], p.state[2]],
        "q",
        "delta",
        (0.0, MAX_DELTA),
        range,
        o,
        &curve_settings(watch),
    )
}

impl crate::study::Study for CurveStudy {
    type Model = Valve;
    type Output = CurveResult;
    const KIND: &'static str = "curve";

    fn execute(&self, valve: &Valve, control: &dyn Observer) -> Result<CurveResult, Error> {
        self.compute(valve, control)
    }
}
