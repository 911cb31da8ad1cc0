//! The located special points of the paper located again at several integration tolerances:
//! the grazing of the Hopf cycle and the period doublings of the period-1 impacting orbit at
//! one δ, the end of sticking at another. How much a value moves between tolerances is the
//! accuracy a reader can give it.

use crate::cont::Watch;
use crate::model::Parameters;
use crate::orbits::{attracting_orbit, Section};
use crate::sim::SimOptions;
use crate::sweep::WindowSettings;
use crate::valve::studies::chart::sticking_onset_at;
use crate::valve::studies::curve::{grazing_start, period_doubling_search, Towards, MAX_DELTA};
use crate::valve::Valve;
use crate::Error;
use serde::Serialize;

/// A point located at every tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LocatedPoint {
    /// The smooth cycle born at the Hopf point touches the seat.
    HopfCycleGrazing,
    /// The first period doubling of the period-1 impacting orbit below its start flow.
    PeriodDoublingBelow,
    /// The first period doubling above its start flow.
    PeriodDoublingAbove,
    /// Sticking ends: above this flow the chatter no longer accumulates.
    StickingEnd,
}

impl LocatedPoint {
    /// Every point, in the order of the table.
    pub const ALL: [LocatedPoint; 4] = [
        LocatedPoint::HopfCycleGrazing,
        LocatedPoint::PeriodDoublingBelow,
        LocatedPoint::PeriodDoublingAbove,
        LocatedPoint::StickingEnd,
    ];

    /// What a table calls it.
    pub fn describe(self) -> &'static str {
        match self {
            LocatedPoint::HopfCycleGrazing => "grazing of the Hopf cycle",
            LocatedPoint::PeriodDoublingBelow => "period doubling of the period-1 orbit (lower)",
            LocatedPoint::PeriodDoublingAbove => "period doubling of the period-1 orbit (upper)",
            LocatedPoint::StickingEnd => "end of sticking",
        }
    }
}

/// The recipe.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvergenceStudy {
    /// δ of the grazing and the period doublings.
    pub delta: f64,
    /// δ of the end of sticking.
    pub sticking_delta: f64,
    /// Flow at which the attracting period-1 impacting orbit is taken (between the doublings).
    pub orbit_q: f64,
    /// Integration tolerances, each used for every point.
    pub tolerances: Vec<f64>,
}

impl Default for ConvergenceStudy {
    /// The paper's values: δ = 10 (the orbit at q = 2), sticking at δ = 20, tolerances 10⁻⁸
    /// and 10⁻¹⁰.
    fn default() -> Self {
        ConvergenceStudy {
            delta: 10.0,
            sticking_delta: 20.0,
            orbit_q: 2.0,
            tolerances: vec![1e-8, 1e-10],
        }
    }
}

/// One point at every tolerance: the flow located, or why it could not be.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvergenceRow {
    /// Which point.
    pub point: LocatedPoint,
    /// Its δ.
    pub delta: f64,
    /// The flow q at each tolerance of the study, in order.
    pub q: Vec<Result<f64, String>>,
}

impl ConvergenceRow {
    /// The largest change of q between tolerances (None unless every tolerance located it).
    pub fn spread(&self) -> Option<f64> {
        let v: Vec<f64> = self
            .q
            .iter()
            .filter_map(|r| r.as_ref().ok().copied())
            .collect();
        if v.len() < self.q.len() || v.is_empty() {
            return None;
        }
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(hi - lo)
    }
}

/// The study's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Convergence {
    /// The study as run.
    pub study: ConvergenceStudy,
    /// One row per point of [`LocatedPoint::ALL`].
    pub rows: Vec<ConvergenceRow>,
}

impl ConvergenceStudy {
    /// Checks the recipe.
    pub fn validate(&self) -> Result<(), Error> {
        if self.tolerances.is_empty() || self.tolerances.len() > 4 {
            return Err(Error::InvalidRequest(
                "convergence: give 1 to 4 tolerances".into(),
            ));
        }
        for &t in &self.tolerances {
            if !(1e-13..=1e-4).contains(&t) {
                return Err(Error::setting("tolerance", t, "must lie in [1e-13, 1e-4]"));
            }
        }
        for (name, v) in [
            ("delta", self.delta),
            ("sticking_delta", self.sticking_delta),
            ("orbit_q", self.orbit_q),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::setting(name, v, "must be finite and positive"));
            }
        }
        Ok(())
    }

    /// Locates every point at every tolerance (a point that fails at one tolerance is an
    /// error in its row, not a missing row).
    pub fn compute(&self, valve: &Valve) -> Result<Convergence, Error> {
        self.validate()?;
        let at_delta = valve.with_param("delta", self.delta)?;
        let sticky = valve.with_param("delta", self.sticking_delta)?;
        let mut rows: Vec<ConvergenceRow> = LocatedPoint::ALL
            .iter()
            .map(|&point| ConvergenceRow {
                point,
                delta: if point == LocatedPoint::StickingEnd {
                    self.sticking_delta
                } else {
                    self.delta
                },
                q: Vec::new(),
            })
            .collect();
        for &tol in &self.tolerances {
            let o = SimOptions::at_tolerance(tol);
            let grazing = grazing_start(&at_delta, &o).map(|p| p.param);
            let orbit = at_delta.with_param("q", self.orbit_q).and_then(|m| {
                let orb = attracting_orbit(&m, m.default_start(), &o, &WindowSettings::default())?;
                if orb.sticks || orb.section != Section::Impact {
                    return Err(Error::NoSolution(format!(
                        "the attractor at q = {} is not an impacting orbit",
                        self.orbit_q
                    )));
                }
                Ok((m, orb))
            });
            let pd = |towards| {
                let (m, orb) = orbit.as_ref().map_err(|e| e.to_string())?;
                period_doubling_search(m, orb, towards, MAX_DELTA, &o, &Watch::default())
                    .and_then(|s| s.found())
                    .map(|(_, p)| p.param)
                    .map_err(|e| e.to_string())
            };
            let below = pd(Towards::Down);
            let above = pd(Towards::Up);
            let sticking = sticking_end(&sticky, &o);
            for (row, r) in rows.iter_mut().zip([
                grazing.map_err(|e| e.to_string()),
                below,
                above,
                sticking.map_err(|e| e.to_string()),
            ]) {
                row.q.push(r);
            }
        }
        Ok(Convergence {
            study: self.clone(),
            rows,
        })
    }
}

/// The end of sticking at the model's δ, by the chart's recipe.
fn sticking_end(model: &Valve, o: &SimOptions) -> Result<f64, Error> {
    let d = model.p.delta;
    sticking_onset_at(model, &[d], o)?
        .first()
        .map(|p| p.0)
        .ok_or_else(|| Error::NoSolution(format!("no end of sticking found at δ = {d}")))
}
