//! The curves of the valve's stability chart in (q, δ), as a study: the Hopf curve (super- and
//! subcritical parts, Bautin points), the grazing curve of the Hopf cycle, the
//! period-doubling curves of the period-1 impacting orbit, the fold of cycles above the
//! Bautin point and the end of sticking. Each curve is started where the one-parameter tools
//! find its special point; a start that fails is tried again elsewhere in the range, and
//! pieces are joined until the range is covered. A curve that cannot be computed is a
//! [`Failure`] of the result, never a silent omission.

use super::curve::{
    grazing_start, on_branch, period_doubling_search, smooth_curve, PdSearch, Towards, MAX_DELTA,
};
use crate::cont::Special;
use crate::cont::{BranchStop, Settings};
use crate::equilibria::hopf::HopfKind;
use crate::equilibria::hopf_curve::hopf_curve;
use crate::model::Parameters;
use crate::orbits::curves::{crossings, curve, fold_of_hopf_cycles, Condition, CurvePoint};
use crate::orbits::{attracting_orbit, OrbitKind, OrbitPoint, Section};
use crate::sim::SimOptions;
use crate::study::Observer;
use crate::sweep::WindowSettings;
use crate::valve::Valve;
use crate::Error;
use serde::Serialize;

/// Which curve of the chart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChartCurveKind {
    /// Hopf points with l1 < 0.
    HopfSupercritical,
    /// Hopf points with l1 > 0.
    HopfSubcritical,
    /// The cycle born at the Hopf point touches the seat.
    Grazing,
    /// The period-1 impacting orbit has a multiplier −1.
    PeriodDoubling,
    /// Smooth cycles fold (multiplier +1), above the Bautin point.
    Fold,
    /// Chatter accumulates exactly at release: where sticking ends.
    StickingOnset,
    /// With an upper lift stop: above this flow the valve can rest pinned on the stop (the
    /// force on it through zero at the pseudo-equilibrium).
    PinnedBorder,
}

impl ChartCurveKind {
    /// The kebab-case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            ChartCurveKind::HopfSupercritical => "hopf-supercritical",
            ChartCurveKind::HopfSubcritical => "hopf-subcritical",
            ChartCurveKind::Grazing => "grazing",
            ChartCurveKind::PeriodDoubling => "period-doubling",
            ChartCurveKind::Fold => "fold",
            ChartCurveKind::StickingOnset => "sticking-onset",
            ChartCurveKind::PinnedBorder => "pinned-border",
        }
    }

    /// `hopf` for both Hopf parts, else the name.
    pub fn family(&self) -> &'static str {
        match self {
            ChartCurveKind::HopfSupercritical | ChartCurveKind::HopfSubcritical => "hopf",
            k => k.name(),
        }
    }
}

/// A special point on a chart curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChartSpecialKind {
    /// l1 = 0 on the Hopf curve.
    Bautin,
    /// The grazing curve meets the Hopf curve: beyond it a large impacting oscillation
    /// coexists with the stable equilibrium.
    HopfGrazing,
    /// The fold of cycles ends where its cycles vanish, at the Bautin point.
    FoldEndsAtBautin,
}

impl ChartSpecialKind {
    /// The kebab-case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            ChartSpecialKind::Bautin => "bautin",
            ChartSpecialKind::HopfGrazing => "hopf-grazing",
            ChartSpecialKind::FoldEndsAtBautin => "fold-ends-at-bautin",
        }
    }
}

/// A labelled point of a chart curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChartSpecial {
    /// What it is.
    pub kind: ChartSpecialKind,
    /// Flow.
    pub q: f64,
    /// Precompression.
    pub delta: f64,
}

/// One continuous piece of a chart curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChartCurve {
    /// Which curve.
    pub kind: ChartCurveKind,
    /// Points (q, δ) in order along the piece.
    pub points: Vec<(f64, f64)>,
    /// Its special points.
    pub special: Vec<ChartSpecial>,
}

/// A curve the study could not compute, with why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failure {
    /// The curve.
    pub curve: ChartCurveKind,
    /// The last error met (one line).
    pub error: String,
}

/// The recipe: ranges, tolerance, how hard to try.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChartCurvesStudy {
    /// Flow range (the curves' points may leave it; the chart clips them).
    pub q_range: (f64, f64),
    /// Precompression range the curves cover.
    pub delta_range: (f64, f64),
    /// Integration tolerance.
    pub tol: f64,
    /// Starts tried per curve before it is a failure.
    pub starts: usize,
    /// Values of δ at which the end of sticking is located.
    pub sticking_values: usize,
}

impl Default for ChartCurvesStudy {
    fn default() -> Self {
        ChartCurvesStudy {
            q_range: (0.05, 12.0),
            delta_range: (1.0, 20.0),
            tol: 1e-10,
            starts: 6,
            sticking_values: 16,
        }
    }
}

/// The result: curves, failures, and the recipe that made them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChartCurves {
    /// The study as run.
    pub study: ChartCurvesStudy,
    /// poppet's version.
    pub poppet_version: &'static str,
    /// The valve's other parameters.
    pub parameters: Vec<(String, f64)>,
    /// The curves, piece by piece.
    pub curves: Vec<ChartCurve>,
    /// The curves that could not be computed.
    pub failures: Vec<Failure>,
    /// What was left out and why (with an upper stop: points of the Hopf-cycle family whose
    /// equilibrium lies beyond it).
    pub notes: Vec<String>,
    /// Whether the observer stopped the study before every curve was tried.
    pub interrupted: bool,
}

/// Settings of the two-parameter continuations.
pub(super) fn curve_settings(watch: &crate::cont::Watch) -> Settings {
    Settings {
        step: 0.05,
        max_step: 1.0,
        watch: watch.clone(),
        ..Settings::default()
    }
}

/// The δ sub-intervals of `range` not yet covered by `parts`, longest first.
fn uncovered(range: (f64, f64), parts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut gaps = vec![range];
    for &(lo, hi) in parts {
        gaps = gaps
            .into_iter()
            .flat_map(|(a, b)| {
                let mut v = Vec::new();
                if lo > a {
                    v.push((a, lo.min(b)));
                }
                if hi < b {
                    v.push((hi.max(a), b));
                }
                v
            })
            .filter(|(a, b)| b > a)
            .collect();
    }
    let tiny = 1e-3 * (range.1 - range.0);
    gaps.retain(|(a, b)| b - a > tiny);
    gaps.sort_by(|x, y| (y.1 - y.0).total_cmp(&(x.1 - x.0)));
    gaps
}

/// Starts `piece` at δ values in the uncovered part of `range` until it is covered or the
/// starts run out; returns the pieces and the last error if nothing was found.
fn cover(
    range: (f64, f64),
    starts: usize,
    obs: &dyn Observer,
    part: &str,
    piece: &dyn Fn(f64) -> Result<Vec<CurvePoint>, Error>,
) -> (Vec<Vec<CurvePoint>>, Option<Error>) {
    let mut pieces: Vec<Vec<CurvePoint>> = Vec::new();
    let mut spans: Vec<(f64, f64)> = Vec::new();
    let mut last = None;
    // Within a gap, try its middle first, then its quarters.
    let mut tried = 0;
    'outer: while tried < starts {
        let gaps = uncovered(range, &spans);
        let Some(&(a, b)) = gaps.first() else { break };
        let mut progressed = false;
        for f in [0.5, 0.25, 0.75] {
            if tried >= starts || obs.watch().stopped() {
                break 'outer;
            }
            tried += 1;
            obs.progress(part, tried, starts);
            let d = a + f * (b - a);
            match piece(d) {
                Ok(c) if c.len() >= 2 => {
                    let lo = c.iter().map(|p| p.p2).fold(f64::INFINITY, f64::min);
                    let hi = c.iter().map(|p| p.p2).fold(f64::NEG_INFINITY, f64::max);
                    // A piece that ends inside the range ends there for a reason (a fold in δ
                    // at its end, a Bautin point): what it spans counts as covered.
                    spans.push((lo.min(d), hi.max(d)));
                    pieces.push(c);
                    progressed = true;
                    break;
                }
                Ok(_) => {
                    last = Some(Error::NoSolution(format!(
                        "the curve started at δ = {d} has no second point"
                    )))
                }
                Err(e) => last = Some(e),
            }
        }
        if !progressed {
            // This gap resists: mark it as tried so the next start goes elsewhere.
            spans.push((a, b));
        }
    }
    let err = if pieces.is_empty() { last } else { None };
    (pieces, err)
}

impl ChartCurvesStudy {
    /// Checks the recipe.
    pub fn validate(&self) -> Result<(), Error> {
        let (q0, q1) = self.q_range;
        let (d0, d1) = self.delta_range;
        if !(q0.is_finite() && q1.is_finite() && q0 >= 0.0 && q0 < q1) {
            return Err(Error::setting("q_range", q0, "need 0 <= A < B, finite"));
        }
        if !(d0.is_finite() && d1.is_finite() && d0 > 0.0 && d0 < d1) {
            return Err(Error::setting("delta_range", d0, "need 0 < C < D, finite"));
        }
        if !(self.tol > 0.0 && self.tol < 1e-3) {
            return Err(Error::setting("tol", self.tol, "must lie in (0, 1e-3)"));
        }
        if self.starts == 0 || self.starts > 100 {
            return Err(Error::setting(
                "starts",
                self.starts as f64,
                "choose 1 to 100",
            ));
        }
        if self.sticking_values > 1000 {
            return Err(Error::setting(
                "sticking_values",
                self.sticking_values as f64,
                "choose 0 to 1000",
            ));
        }
        Ok(())
    }

    /// Computes the curves for the valve `base` (its κ, β, r; q and δ are the axes).
    pub fn compute(&self, base: &Valve, obs: &dyn Observer) -> Result<ChartCurves, Error> {
        self.validate()?;
        let (q0, q1) = self.q_range;
        let (d0, d1) = self.delta_range;
        let o = SimOptions::at_tolerance(self.tol);
        let watch = obs.watch();
        let mut curves: Vec<ChartCurve> = Vec::new();
        let mut failures: Vec<Failure> = Vec::new();
        let fail = |f: &mut Vec<Failure>, curve, e: String| f.push(Failure { curve, error: e });

        // The Hopf curve, split into super- and subcritical parts.
        obs.progress("hopf", 0, 1);
        let dm = 0.5 * (d0 + d1);
        let mut bautin = Vec::new();
        match hopf_curve(
            &base.with_param("delta", dm)?.with_param("q", 1e-3)?,
            "q",
            "delta",
            (0.0, 1e4),
            (d0, d1),
            &Settings {
                watch: watch.clone(),
                ..Settings::default()
            },
        ) {
            Ok(hc) => {
                bautin = hc
                    .bautin
                    .iter()
                    .map(|b| ChartSpecial {
                        kind: ChartSpecialKind::Bautin,
                        q: b.param("q"),
                        delta: b.param("delta"),
                    })
                    .collect();
                for (name, kind) in [
                    (ChartCurveKind::HopfSupercritical, HopfKind::Supercritical),
                    (ChartCurveKind::HopfSubcritical, HopfKind::Subcritical),
                ] {
                    let pts: Vec<(f64, f64)> = hc
                        .points
                        .iter()
                        .filter(|p| p.kind == kind)
                        .map(|p| (p.param("q"), p.param("delta")))
                        .collect();
                    if !pts.is_empty() {
                        curves.push(ChartCurve {
                            kind: name,
                            points: pts,
                            special: bautin.clone(),
                        });
                    }
                }
                if !curves.iter().any(|c| c.kind.family() == "hopf") {
                    fail(
                        &mut failures,
                        ChartCurveKind::HopfSupercritical,
                        "the Hopf curve has no point in the range".into(),
                    );
                }
            }
            Err(e) => fail(
                &mut failures,
                ChartCurveKind::HopfSupercritical,
                e.to_string(),
            ),
        }

        // The grazing curve of the Hopf cycle, from as many starts as it takes.
        let graze = |d: f64| -> Result<Vec<CurvePoint>, Error> {
            let v = base.with_param("delta", d)?;
            let g = grazing_start(&v, &o)?;
            smooth_curve(&v, Condition::Grazing, &g, (d0, d1), &o, &watch)
        };
        let (pieces, err) = cover((d0, d1), self.starts, obs, "grazing", &graze);
        for c in pieces {
            curves.push(piece(ChartCurveKind::Grazing, &c, Vec::new()));
        }
        if let Some(e) = err {
            fail(&mut failures, ChartCurveKind::Grazing, e.to_string());
        }

        // Period-doubling curves of the period-1 impacting orbit. A start whose branch was
        // searched both ways to the ends of the range without a doubling settles the starts
        // on that branch: they are not searched again (an undamped valve's six starts at
        // each δ searched the same branch six times).
        let pd = |d: f64| -> Result<Vec<Vec<CurvePoint>>, Error> {
            let v = base.with_param("delta", d)?;
            let mut last = Error::NoSolution(format!(
                "no period-1 impacting orbit at δ = {d} for q in the range"
            ));
            let mut searched: Vec<Vec<OrbitPoint>> = Vec::new();
            for f in [0.2, 0.3, 0.15, 0.4, 0.1, 0.05] {
                let m = v.with_param("q", q0 + f * (q1 - q0))?;
                let orb =
                    match attracting_orbit(&m, m.default_start(), &o, &WindowSettings::default()) {
                        Ok(orb) => orb,
                        Err(e) => {
                            last = e;
                            continue;
                        }
                    };
                if orb.sticks || orb.section != Section::Impact || orb.impacts_per_period != 1 {
                    continue;
                }
                if searched.iter().any(|b| on_branch(b, m.p.q, &orb.point)) {
                    continue;
                }
                let mut out = Vec::new();
                // The branches searched without a doubling (down, then up), each in its own
                // order (a fold in q would interleave two merged ones).
                let mut bare = Vec::new();
                let mut ends = 0;
                for towards in [Towards::Down, Towards::Up] {
                    // Up to twice the chart's top flow: a period doubling far above the
                    // chart draws no curve in it.
                    let q_max = 2.0 * q1;
                    let p = match period_doubling_search(&m, &orb, towards, q_max, &o, &watch) {
                        Ok(PdSearch::Found(_, p)) => p,
                        Ok(PdSearch::NotFound {
                            points,
                            stop,
                            error,
                        }) => {
                            ends += usize::from(stop == BranchStop::Boundary);
                            bare.push(points);
                            last = error;
                            continue;
                        }
                        Err(e) => {
                            last = e;
                            continue;
                        }
                    };
                    match curve(
                        &v.with_param("q", p.param)?,
                        OrbitKind::Impacting(1),
                        Condition::PeriodDoubling,
                        &[p.state[0], p.state[1], p.state[2]],
                        "q",
                        "delta",
                        (0.0, MAX_DELTA),
                        (d0, d1),
                        &o,
                        &curve_settings(&watch),
                    ) {
                        Ok(c) if c.len() >= 2 => out.push(c),
                        Ok(_) => {}
                        Err(e) => last = e,
                    }
                }
                if !out.is_empty() {
                    return Ok(out);
                }
                if ends == 2 {
                    searched.extend(bare);
                }
            }
            Err(last)
        };
        obs.progress("period-doubling", 0, self.starts);
        let mut pd_err = None;
        let mut found = false;
        let mut tried = Vec::new();
        for (k, f) in [0.5, 0.25, 0.75, 0.1, 0.9, 0.4]
            .iter()
            .take(self.starts)
            .enumerate()
        {
            if watch.stopped() {
                break;
            }
            obs.progress("period-doubling", k + 1, self.starts);
            let d = d0 + f * (d1 - d0);
            tried.push(d);
            match pd(d) {
                Ok(cs) => {
                    for c in cs {
                        curves.push(piece(ChartCurveKind::PeriodDoubling, &c, Vec::new()));
                    }
                    found = true;
                    break;
                }
                Err(e) => pd_err = Some(e),
            }
        }
        if !found {
            fail(
                &mut failures,
                ChartCurveKind::PeriodDoubling,
                match pd_err {
                    // Every start's search named, the last one's reason in full.
                    Some(e) if tried.len() > 1 => format!(
                        "none from {} starts (δ = {}); at the last: {e}",
                        tried.len(),
                        tried
                            .iter()
                            .map(|d| format!("{}", (d * 1e6).round() / 1e6))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    Some(e) => e.to_string(),
                    None => "not tried".into(),
                },
            );
        }

        // The fold of cycles, above each Bautin point in the range (where the Hopf point
        // turns subcritical and the branch of cycles folds back).
        for b in bautin.iter().filter(|b| b.delta < d1) {
            let lo = b.delta.max(d0);
            let fold = |d: f64| -> Result<Vec<CurvePoint>, Error> {
                let v = base.with_param("delta", d)?;
                let f = fold_of_hopf_cycles(&v.with_param("q", 1e-3)?, "q", 1e4, &o)?;
                smooth_curve(&v, Condition::Fold, &f, (d0, d1), &o, &watch)
            };
            // Start in the upper part of the subcritical side, away from the Bautin point
            // where the fold's cycles vanish.
            let (pieces, err) = cover((lo + 0.1 * (d1 - lo), d1), self.starts, obs, "fold", &fold);
            for c in pieces {
                let sp = c
                    .iter()
                    .filter(|p| p.label == Some(Special::Bautin))
                    .map(|p| ChartSpecial {
                        kind: ChartSpecialKind::FoldEndsAtBautin,
                        q: p.p1,
                        delta: p.p2,
                    })
                    .collect();
                curves.push(piece(ChartCurveKind::Fold, &c, sp));
            }
            if let Some(e) = err {
                fail(&mut failures, ChartCurveKind::Fold, e.to_string());
            }
        }

        // Where sticking ends: located at values of δ over the range; values where no start
        // sticks are left out.
        if self.sticking_values >= 2 && !watch.stopped() {
            obs.progress("sticking-onset", 0, 1);
            match sticking_onset(base, (d0, d1), self.sticking_values, &o) {
                Ok(pts) if pts.len() >= 2 => curves.push(ChartCurve {
                    kind: ChartCurveKind::StickingOnset,
                    points: pts,
                    special: Vec::new(),
                }),
                Ok(_) => fail(
                    &mut failures,
                    ChartCurveKind::StickingOnset,
                    "sticking found at fewer than two values of δ".into(),
                ),
                Err(e) => fail(&mut failures, ChartCurveKind::StickingOnset, e.to_string()),
            }
        }

        // With an upper stop: the border of the pinned state.
        if base.p.lift_max.is_some() && !watch.stopped() {
            obs.progress("pinned-border", 0, 1);
            match pinned_border(base, (q0, q1), (d0, d1), 64) {
                Ok(pts) if pts.len() >= 2 => curves.push(ChartCurve {
                    kind: ChartCurveKind::PinnedBorder,
                    points: pts,
                    special: Vec::new(),
                }),
                Ok(_) => fail(
                    &mut failures,
                    ChartCurveKind::PinnedBorder,
                    "the border lies in the flow range at fewer than two values of δ".into(),
                ),
                Err(e) => fail(&mut failures, ChartCurveKind::PinnedBorder, e.to_string()),
            }
        }

        // With an upper stop, the Hopf point and the cycle born there exist only where the
        // open equilibrium lies below the stop: their curves keep those points (in pieces).
        let mut notes = Vec::new();
        if let Some(top) = base.p.lift_max {
            let below = |q: f64, d: f64| {
                base.with_param("delta", d)
                    .and_then(|m| m.with_param("q", q))
                    .is_ok_and(|m| m.equilibrium_lift() < top)
            };
            let mut kept = Vec::new();
            for c in std::mem::take(&mut curves) {
                let family = c.kind.family();
                if !(family == "hopf"
                    || c.kind == ChartCurveKind::Grazing
                    || c.kind == ChartCurveKind::Fold)
                {
                    kept.push(c);
                    continue;
                }
                let mut dropped = 0;
                let mut run: Vec<(f64, f64)> = Vec::new();
                let mut pieces = Vec::new();
                for &(q, d) in &c.points {
                    if below(q, d) {
                        run.push((q, d));
                    } else {
                        dropped += 1;
                        if run.len() >= 2 {
                            pieces.push(std::mem::take(&mut run));
                        }
                        run.clear();
                    }
                }
                if run.len() >= 2 {
                    pieces.push(run);
                }
                if dropped > 0 {
                    notes.push(format!(
                        "{}: {dropped} of {} points left out, where the open equilibrium lies \
                         beyond the upper stop",
                        c.kind.name(),
                        c.points.len()
                    ));
                }
                for points in pieces {
                    let special = c
                        .special
                        .iter()
                        .copied()
                        .filter(|sp| below(sp.q, sp.delta))
                        .collect();
                    kept.push(ChartCurve {
                        kind: c.kind,
                        points,
                        special,
                    });
                }
            }
            curves = kept;
        }

        // Where the grazing curve meets the Hopf curve.
        let mut hopf_sorted: Vec<(f64, f64)> = curves
            .iter()
            .filter(|c| c.kind.family() == "hopf")
            .flat_map(|c| c.points.iter().copied())
            .collect();
        hopf_sorted.sort_by(|a, b| a.1.total_cmp(&b.1));
        for c in curves
            .iter_mut()
            .filter(|c| c.kind == ChartCurveKind::Grazing)
        {
            for (q, d) in crossings(&c.points, &hopf_sorted) {
                c.special.push(ChartSpecial {
                    kind: ChartSpecialKind::HopfGrazing,
                    q,
                    delta: d,
                });
            }
        }
        let interrupted = watch.stopped();
        Ok(ChartCurves {
            study: self.clone(),
            poppet_version: env!("CARGO_PKG_VERSION"),
            parameters: base
                .param_list()
                .into_iter()
                .filter(|(n, _)| *n != "q" && *n != "delta")
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
            curves,
            failures,
            notes,
            interrupted,
        })
    }
}

/// The valve's end of sticking in (q, δ) at `n` values of δ over `range`: located from the
/// first of three small flows (relative to δ) at which the orbit sticks, up to q = 0.05 δ.
/// Values of δ where none sticks are left out.
pub fn sticking_onset(
    base: &Valve,
    (d0, d1): (f64, f64),
    n: usize,
    o: &SimOptions,
) -> Result<Vec<(f64, f64)>, Error> {
    let values: Vec<f64> = (0..n)
        .map(|i| d0 + (d1 - d0) * i as f64 / (n.max(2) - 1) as f64)
        .collect();
    sticking_onset_at(base, &values, o)
}

/// The valve's end of sticking at each δ of `values`, as (q, δ); values where none of the
/// starts sticks are left out.
pub fn sticking_onset_at(
    base: &Valve,
    values: &[f64],
    o: &SimOptions,
) -> Result<Vec<(f64, f64)>, Error> {
    crate::orbits::sticking::sticking_onset_curve(
        base,
        "q",
        "delta",
        values,
        // Small flows relative to δ (sticking ends near q ≈ 0.005 δ), up to 0.05 δ.
        &|d| vec![0.0025 * d, 0.001 * d, 0.0005 * d],
        &|d| 0.05 * d,
        &valve_release,
        o,
    )
}

/// The border of the pinned state on the upper stop at `n` values of δ: at each, the
/// pseudo-equilibria followed in q over `q_range` (200 values) and the flow where the force
/// on the stop passes through zero. Values of δ whose border lies outside the range are left
/// out.
pub fn pinned_border(
    base: &Valve,
    (q0, q1): (f64, f64),
    (d0, d1): (f64, f64),
    n: usize,
) -> Result<Vec<(f64, f64)>, Error> {
    let top = base.p.lift_max.ok_or_else(|| {
        Error::InvalidRequest("the pinned border needs an upper stop (lift_max)".into())
    })?;
    let qs: Vec<f64> = (0..200)
        .map(|i| q0.max(1e-6) + (q1 - q0.max(1e-6)) * i as f64 / 199.0)
        .collect();
    let mut out = Vec::new();
    for i in 0..n {
        let d = d0 + (d1 - d0) * i as f64 / (n.max(2) - 1) as f64;
        let m = base.with_param("delta", d)?;
        let b = crate::equilibria::pseudo_branch(&m, 1, "q", &qs, &[top, 0.0, top + d])?;
        if let Some(&q) = b.borders.first() {
            out.push((q, d));
        }
    }
    Ok(out)
}

/// The valve's release point: on the seat at rest, the pressure at the opening value δ.
pub fn valve_release(m: &Valve) -> [f64; 3] {
    [0.0, 0.0, m.p.delta]
}

fn piece(kind: ChartCurveKind, c: &[CurvePoint], special: Vec<ChartSpecial>) -> ChartCurve {
    ChartCurve {
        kind,
        points: c.iter().map(|p| (p.p1, p.p2)).collect(),
        special,
    }
}
