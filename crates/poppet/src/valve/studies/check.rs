//! The valve designer's check, as a study: a physical valve swept over a flow range in both
//! directions, its regimes with their flow ranges and hysteresis, the stability margins (the
//! Hopf point with its kind, grazing, the border of the pinned state), overpressure at the
//! rated flow, blowdown, peak pressure and impact velocity, and pass/fail verdicts against
//! named thresholds; optionally the same check with the lift limited ("what if").
//!
//! Every number is computed in the dimensionless model and reported in physical units (bar,
//! l/min, mm, m/s) through the valve's scales. A part that cannot be computed is a failure of
//! the result (and its verdict has no value), never left out.

use crate::equilibria::hopf::HopfKind;
use crate::equilibria::pseudo_branch;
use crate::model::Parameters;
use crate::sim::SimOptions;
use crate::study::{HopfCycleStudy, Observer};
use crate::sweep::{attractor, Attractor, Class, Direction, WindowSettings};
use crate::valve::studies::HopfScan;
use crate::valve::units::{FlowRate, PhysicalValve, Scales};
use crate::valve::{Valve, ValveParams};
use crate::Error;
use serde::{Deserialize, Serialize};

/// What the valve does at one flow, in a designer's words.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regime {
    /// Held on the seat throughout (no flow through the valve).
    Closed,
    /// Open at a stable equilibrium.
    StableOpen,
    /// Pinned open against the upper lift stop.
    Pinned,
    /// Oscillating without impacts.
    Oscillating,
    /// Oscillating with impacts (on the seat or the upper stop), periodic or not.
    Impacting,
    /// Chatter with sticking on the seat.
    Chatter,
    /// Irregular motion without impacts.
    Irregular,
    /// The simulation failed at this flow (the error is among the check's failures).
    Failed,
}

impl Regime {
    /// The regime's kebab-case name (as in JSON).
    pub fn name(self) -> &'static str {
        match self {
            Regime::Closed => "closed",
            Regime::StableOpen => "stable-open",
            Regime::Pinned => "pinned",
            Regime::Oscillating => "oscillating",
            Regime::Impacting => "impacting",
            Regime::Chatter => "chatter",
            Regime::Irregular => "irregular",
            Regime::Failed => "failed",
        }
    }

    /// The regime of a classified attractor.
    pub fn of(a: &Attractor) -> Regime {
        match a.class {
            Class::Equilibrium if a.y_end.first().is_some_and(|y| *y > 0.0) => Regime::StableOpen,
            Class::Equilibrium => Regime::Closed,
            Class::Pinned => Regime::Pinned,
            Class::Periodic => Regime::Oscillating,
            Class::ImpactingPeriodic(_) | Class::ImpactingStop(_) => Regime::Impacting,
            // Held on the seat with no release in the window: shut.
            Class::ChatterSticking if a.period.is_none() && a.impacts == 0 => Regime::Closed,
            Class::ChatterSticking => Regime::Chatter,
            Class::Irregular if a.impacts > 0 => Regime::Impacting,
            Class::Irregular => Regime::Irregular,
        }
    }

    /// Whether a designer would call it a vibration (oscillating, impacting, chatter,
    /// irregular).
    pub fn vibrates(self) -> bool {
        !matches!(
            self,
            Regime::Closed | Regime::StableOpen | Regime::Pinned | Regime::Failed
        )
    }
}

/// Thresholds of the verdicts, each with its default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Thresholds {
    /// Largest overpressure at the rated flow, % of the set pressure (default 10).
    pub max_overpressure_percent: f64,
    /// Accepted blowdown band, % of the set pressure (default 2 to 20).
    pub blowdown_percent: [f64; 2],
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            max_overpressure_percent: 10.0,
            blowdown_percent: [2.0, 20.0],
        }
    }
}

/// The recipe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckStudy {
    /// Rated flow (default: the valve file's pump flow).
    pub rated_flow_lpm: Option<f64>,
    /// Flow range in l/min (default: 0 to 1.2 × rated).
    pub flow_range_lpm: Option<(f64, f64)>,
    /// Flows in each sweep (the rated flow is added).
    pub points: usize,
    /// Also check with the lift limited to this fraction of the full lift (the valve's
    /// `max_lift`, or else the equilibrium lift at the top of the range).
    pub lift_limit: Option<f64>,
    /// Verdict thresholds.
    pub thresholds: Thresholds,
    /// Transient and window of each flow.
    pub window: WindowSettings,
    /// Integration tolerance.
    pub tol: f64,
}

/// Most flows per sweep.
pub const MAX_POINTS: usize = 400;

impl Default for CheckStudy {
    fn default() -> Self {
        CheckStudy {
            rated_flow_lpm: None,
            flow_range_lpm: None,
            points: 40,
            lift_limit: None,
            thresholds: Thresholds::default(),
            window: WindowSettings::default(),
            tol: 1e-10,
        }
    }
}

/// One flow of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CheckPoint {
    /// Pump flow, l/min.
    pub flow_lpm: f64,
    /// Dimensionless flow q.
    pub q: f64,
    /// Sweep direction.
    pub direction: Direction,
    /// What the valve does.
    pub regime: Regime,
    /// Time-averaged chamber pressure, bar: the equilibrium's where the valve settles open
    /// (NaN, null in JSON, at zero flow and where the run failed).
    pub mean_pressure_bar: f64,
    /// Largest chamber pressure of the settled motion, bar (NaN likewise).
    pub peak_pressure_bar: f64,
    /// Largest chamber pressure of the transient from the previous flow of the sweep, bar
    /// (NaN at the sweep's first flow, after a failed one and at zero flow: no transient
    /// between flows).
    pub transient_peak_pressure_bar: f64,
    /// Largest impact velocity, m/s (0 without impacts).
    pub impact_velocity_m_s: f64,
    /// Largest lift, mm.
    pub max_lift_mm: f64,
}

/// A range of flows with one regime in one sweep direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlowRange {
    /// First flow of the range, l/min.
    pub from_lpm: f64,
    /// Last flow of the range, l/min.
    pub to_lpm: f64,
    /// The regime.
    pub regime: Regime,
    /// The sweep direction.
    pub direction: Direction,
}

/// The Hopf point of the open equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HopfMargin {
    /// Flow, l/min.
    pub flow_lpm: f64,
    /// Dimensionless q.
    pub q: f64,
    /// Super- or subcritical.
    pub kind: HopfKind,
    /// Whether the equilibrium there lies below the upper stop (else the stop takes over).
    pub below_stop: bool,
}

/// A flow at which something happens (grazing, the pinned state's border).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlowMark {
    /// Flow, l/min.
    pub flow_lpm: f64,
    /// Dimensionless q.
    pub q: f64,
}

/// A verdict's threshold: an upper bound, a band, or none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Threshold {
    /// At most this.
    AtMost(f64),
    /// Within `[lo, hi]`.
    Within([f64; 2]),
    /// No number: the verdict is a property.
    Property(Option<f64>),
}

/// One pass/fail verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// `overpressure`, `blowdown`, `no-chatter`, `stable-at-rated-flow`.
    pub name: &'static str,
    /// The threshold and how it was chosen.
    pub threshold: Threshold,
    /// The measured value (none where it could not be computed or does not apply).
    pub value: Option<f64>,
    /// Pass or fail (none where it could not be judged or does not apply).
    pub pass: Option<bool>,
    /// Whether the verdict applies to this valve (blowdown does not to a constant area); one
    /// that does not is left out of the overall verdict.
    pub applies: bool,
    /// The lowest flow at which the verdict fails, l/min, located within
    /// `first_failure_tol_lpm` (none: it does not fail, or has no flow).
    pub first_failure_lpm: Option<f64>,
    /// How closely `first_failure_lpm` is located, l/min (zero: at a flow of the sweep, not
    /// bisected).
    pub first_failure_tol_lpm: Option<f64>,
    /// One line a designer reads.
    pub note: String,
}

/// A term of the check and what it means here: each is printed once (on the page, in
/// `--help` and under `definitions` in the JSON).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Definition {
    /// The term.
    pub term: &'static str,
    /// Its meaning in this check.
    pub meaning: &'static str,
}

/// The check's terms (after API 520 / ASME VIII usage).
pub const DEFINITIONS: [Definition; 8] = [
    Definition {
        term: "set pressure",
        meaning: "the chamber pressure at which the valve lifts off its seat (the spring's \
                  preload over the seat area), bar",
    },
    Definition {
        term: "overpressure (mean)",
        meaning: "the time-averaged chamber pressure of the settled motion above the set \
                  pressure, % of set pressure",
    },
    Definition {
        term: "overpressure (peak)",
        meaning: "the highest chamber pressure of the settled motion above the set pressure, \
                  % of set pressure",
    },
    Definition {
        term: "overpressure (transient)",
        meaning: "the highest chamber pressure on the way from the previous flow of the sweep to \
                  the settled motion, above the set pressure, % of set pressure",
    },
    Definition {
        term: "overpressure verdict",
        meaning: "judged on the conservative quantity: the highest of the peak and transient \
                  overpressures at every flow checked, in both sweeps; it fails at the lowest \
                  flow where that exceeds the limit, located on the rising sweep by bisection",
    },
    Definition {
        term: "blowdown",
        meaning: "set pressure minus the reseat pressure (the mean pressure at the lowest flow \
                  the falling sweep holds open before the valve first touches its seat), % of \
                  set pressure",
    },
    Definition {
        term: "chatter",
        meaning: "any vibration (oscillation, impacts, chatter with sticking, irregular motion) \
                  at any flow checked fails the no-chatter verdict",
    },
    Definition {
        term: "overall verdict",
        meaning: "passes only if every verdict that applies passes over the whole flow range \
                  checked and every part of the check was computed",
    },
];

/// Bisections that locate the first failing flow between two flows of the rising sweep
/// (the bracket shrinks to 1/64 of their spacing).
pub const FIRST_FAILURE_BISECTIONS: u32 = 6;

/// The check of one valve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// The study as run.
    pub study: CheckStudy,
    /// poppet's version.
    pub poppet_version: &'static str,
    /// The valve's label.
    pub name: Option<String>,
    /// The dimensionless parameters.
    pub parameters: Vec<(&'static str, f64)>,
    /// Set (lift-off) pressure, bar.
    pub set_pressure_bar: f64,
    /// Rated flow, l/min.
    pub rated_flow_lpm: f64,
    /// The checked flow range, l/min.
    pub flow_range_lpm: (f64, f64),
    /// Upper lift stop, mm (none: no stop).
    pub max_lift_mm: Option<f64>,
    /// The regimes by flow range, up then down.
    pub ranges: Vec<FlowRange>,
    /// Flow ranges where the up and down sweeps differ, l/min.
    pub hysteresis: Vec<(f64, f64)>,
    /// The Hopf point in the range (none: no Hopf point there).
    pub hopf: Option<HopfMargin>,
    /// Where the cycle born at the Hopf point grazes the seat.
    pub grazing: Option<FlowMark>,
    /// From this flow up, the valve can rest pinned on its upper stop (the border of the
    /// pseudo-equilibria).
    pub pinned_from: Option<FlowMark>,
    /// The terms of the check and their meanings.
    pub definitions: Vec<Definition>,
    /// Overpressure (mean) at the rated flow on the rising sweep, %.
    pub overpressure_mean_percent: Option<f64>,
    /// Overpressure (peak) at the rated flow on the rising sweep, %.
    pub overpressure_peak_percent: Option<f64>,
    /// Overpressure (transient) at the rated flow on the rising sweep, %.
    pub overpressure_transient_percent: Option<f64>,
    /// Set pressure minus the reseat pressure on the falling sweep (the mean pressure at the
    /// lowest flow the valve stays open before it first touches its seat), % of set pressure
    /// (none for a valve with constant area, which reseats at its set pressure).
    pub blowdown_percent: Option<f64>,
    /// Highest chamber pressure at any flow checked, settled or transient, bar.
    pub peak_pressure_bar: Option<f64>,
    /// Largest impact velocity in the range, m/s.
    pub peak_impact_velocity_m_s: Option<f64>,
    /// Pass/fail verdicts.
    pub verdicts: Vec<Verdict>,
    /// The overall verdict: passes only if every verdict that applies passes and every part
    /// was computed.
    pub overall: Verdict,
    /// Every flow of both sweeps.
    pub points: Vec<CheckPoint>,
    /// What could not be computed.
    pub failures: Vec<String>,
    /// Whether the observer stopped the check before every flow was run (its verdicts are
    /// then not given).
    pub interrupted: bool,
    /// The same check with the lift limited (with `lift_limit`).
    pub what_if: Option<Box<Check>>,
}

impl CheckStudy {
    /// Checks the recipe against the valve before any work.
    pub fn validate(&self, valve: &PhysicalValve) -> Result<(), Error> {
        self.window.validate()?;
        if !(2..=MAX_POINTS).contains(&self.points) {
            return Err(Error::setting(
                "points",
                self.points as f64,
                &format!("must lie in [2, {MAX_POINTS}]"),
            ));
        }
        let rated = self.rated(valve)?;
        let (lo, hi) = self.range(rated)?;
        let (p, sc) = valve.dimensionless()?;
        let v = Valve::new(p)?;
        v.with_param("q", sc.q_of(flow(lo)))?
            .with_param("q", sc.q_of(flow(hi)))?;
        if let Some(f) = self.lift_limit {
            if !(f.is_finite() && f > 0.0 && f <= 1.0) {
                return Err(Error::setting("lift_limit", f, "must lie in (0, 1]"));
            }
            // The limited lift must itself be a valid upper stop.
            Self::limited(valve, f, hi)?;
        }
        let t = &self.thresholds;
        let [b0, b1] = t.blowdown_percent;
        if !(t.max_overpressure_percent.is_finite() && t.max_overpressure_percent >= 0.0) {
            return Err(Error::setting(
                "max_overpressure_percent",
                t.max_overpressure_percent,
                "must be finite and >= 0",
            ));
        }
        if !(b0.is_finite() && b1.is_finite() && b0 <= b1) {
            return Err(Error::InvalidRequest(format!(
                "blowdown band: need finite lo <= hi, got {b0} and {b1}"
            )));
        }
        if !(self.tol > 0.0 && self.tol < 1e-3) {
            return Err(Error::setting("tol", self.tol, "must lie in (0, 1e-3)"));
        }
        Ok(())
    }

    /// The valve's dimensionless parameters with the lift limited to `f` of its full lift:
    /// its upper stop, or the equilibrium lift at the top of the flow range (`top` l/min).
    fn limited(valve: &PhysicalValve, f: f64, top: f64) -> Result<ValveParams, Error> {
        let (p, sc) = valve.dimensionless()?;
        let full = match p.lift_max {
            Some(y) => y,
            None => Valve::new(p)?
                .with_param("q", sc.q_of(flow(top)))?
                .equilibrium_lift(),
        };
        p.with_lift_max(f * full)
    }

    fn rated(&self, valve: &PhysicalValve) -> Result<f64, Error> {
        let r = match self.rated_flow_lpm {
            Some(r) => r,
            None => valve.pump.flow.in_unit("l/min")?,
        };
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::setting(
                "rated_flow_lpm",
                r,
                "must be finite and > 0",
            ));
        }
        Ok(r)
    }

    fn range(&self, rated: f64) -> Result<(f64, f64), Error> {
        let (lo, hi) = self.flow_range_lpm.unwrap_or((0.0, 1.2 * rated));
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
            return Err(Error::InvalidRequest(format!(
                "flow range: need finite 0 <= from < to, got {lo} and {hi} l/min"
            )));
        }
        if rated < lo || rated > hi {
            return Err(Error::InvalidRequest(format!(
                "the rated flow {rated} l/min lies outside the flow range [{lo}, {hi}] l/min"
            )));
        }
        Ok((lo, hi))
    }

    /// Runs the check (and the lift-limited one with `lift_limit`).
    pub fn compute(&self, valve: &PhysicalValve, obs: &dyn Observer) -> Result<Check, Error> {
        self.validate(valve)?;
        let mut check = self.one(valve, obs)?;
        if let Some(f) = self.lift_limit.filter(|_| !check.interrupted) {
            let limited =
                valve.with_dimensionless(&Self::limited(valve, f, check.flow_range_lpm.1)?)?;
            let mut study = self.clone();
            study.lift_limit = None;
            check.what_if = Some(Box::new(study.one(&limited, obs)?));
        }
        Ok(check)
    }

    fn one(&self, physical: &PhysicalValve, obs: &dyn Observer) -> Result<Check, Error> {
        let (p, sc) = physical.dimensionless()?;
        let valve = Valve::new(p)?;
        let rated = self.rated(physical)?;
        let (lo, hi) = self.range(rated)?;
        let q_of = |lpm: f64| sc.q_of(flow(lpm));
        let lpm = |q: f64| lpm_of(&sc, q);
        let mut failures = Vec::new();
        // The flows: evenly spaced, with the rated flow among them.
        let mut qs: Vec<f64> = (0..self.points)
            .map(|i| q_of(lo + (hi - lo) * i as f64 / (self.points - 1) as f64))
            .collect();
        let q_rated = q_of(rated);
        if !qs.iter().any(|q| (q - q_rated).abs() <= 1e-12 * q_rated) {
            qs.push(q_rated);
            qs.sort_by(f64::total_cmp);
        }
        let opts = SimOptions::at_tolerance(self.tol);
        let total = 2 * qs.len();
        let done = std::sync::atomic::AtomicUsize::new(0);
        // One sweep: carried from flow to flow; a flow whose run fails is recorded as failed
        // (the next starts afresh). At zero flow the valve is shut by definition: with no
        // inflow an open valve drains the chamber to zero pressure in finite time (the
        // outflow's square root), where the model ends.
        type Swept = (Vec<CheckPoint>, Vec<String>, Vec<Vec<f64>>);
        let sweep = |dir: Direction| -> Result<Swept, Error> {
            let order: Vec<f64> = match dir {
                Direction::Down => qs.iter().rev().copied().collect(),
                _ => qs.clone(),
            };
            let mut y = valve.default_start();
            let mut out = Vec::with_capacity(order.len());
            let mut failed = Vec::new();
            // Each flow's start (the previous flow's end state), for locating failures.
            let mut starts = Vec::with_capacity(order.len());
            // Whether the run starts from the default state (no transient between flows).
            let mut fresh = true;
            for q in order {
                // Stopped: the sweep keeps the flows it has (the check is marked interrupted).
                if obs.watch().stopped() {
                    break;
                }
                let v = valve.with_param("q", q)?;
                starts.push(y.to_vec());
                let point =
                    |regime, [mean, peak, transient]: [f64; 3], speed: f64, lift: f64| CheckPoint {
                        flow_lpm: lpm(q),
                        q,
                        direction: dir,
                        regime,
                        mean_pressure_bar: bar(&sc, mean),
                        peak_pressure_bar: bar(&sc, peak),
                        transient_peak_pressure_bar: bar(&sc, transient),
                        impact_velocity_m_s: sc.velocity_of(speed).value(),
                        max_lift_mm: sc.lift_of(lift).value() * 1e3,
                    };
                let none = [f64::NAN; 3];
                if q == 0.0 {
                    out.push(point(Regime::Closed, none, 0.0, 0.0));
                    y = valve.default_start();
                    fresh = true;
                } else {
                    match attractor(&v, y, &opts, &self.window) {
                        Ok(a) => {
                            y.copy_from_slice(&a.y_end);
                            let transient = if fresh {
                                f64::NAN
                            } else {
                                a.max_last_transient
                            };
                            fresh = false;
                            let regime = Regime::of(&a);
                            // Settling on a stable equilibrium, the mean pressure is the
                            // equilibrium's (the window may still hold the decay towards it).
                            let at_rest = match regime {
                                Regime::StableOpen => crate::equilibria::find(&v, &y).ok(),
                                _ => None,
                            };
                            let (mean, peak) = match at_rest {
                                Some(e) => (e[2], e[2]),
                                None => (a.mean_last, a.max_last),
                            };
                            out.push(point(
                                regime,
                                [mean, peak, transient],
                                a.max_impact_velocity,
                                a.max_position,
                            ));
                        }
                        Err(e) => {
                            failed.push(format!(
                                "at {:.4} l/min (flow {}): {e}",
                                lpm(q),
                                dir.name()
                            ));
                            out.push(point(Regime::Failed, none, 0.0, f64::NAN));
                            y = valve.default_start();
                            fresh = true;
                        }
                    }
                }
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                obs.progress("sweeps", n, total);
            }
            if dir == Direction::Down {
                out.reverse();
                starts.reverse();
            }
            Ok((out, failed, starts))
        };
        let (up, down) = rayon::join(|| sweep(Direction::Up), || sweep(Direction::Down));
        let ((up, f_up, up_starts), (down, f_down, _)) = (up?, down?);
        failures.extend(f_up);
        failures.extend(f_down);
        // A sweep stopped by the observer has fewer points than flows.
        let interrupted = up.len() < qs.len() || down.len() < qs.len();
        if interrupted {
            failures.push(
                "interrupted: the check stopped before every flow was run; no verdict is given"
                    .into(),
            );
        }
        let ranges: Vec<FlowRange> = runs(&up).into_iter().chain(runs(&down)).collect();
        let hysteresis = differ(&up, &down);
        // Stability margins.
        obs.progress("hopf", 0, 1);
        // The Hopf search starts at 10⁻³ (or the range's low end), and always below the top of
        // the range: a range that ends below 10⁻³ is searched from half its top.
        let q_low = q_of(lo).max(1e-3).min(0.5 * q_of(hi));
        let scan = HopfScan {
            q_min: q_low,
            q_max: q_of(hi),
        };
        let hopf = if interrupted {
            None
        } else {
            match scan.compute(&valve) {
                Ok(h) => h.first().map(|h| {
                    let q = h.param("q");
                    HopfMargin {
                        flow_lpm: lpm(q),
                        q,
                        kind: h.kind,
                        below_stop: valve.p.lift_max.is_none_or(|top| h.y[0] < top),
                    }
                }),
                Err(e) => {
                    failures.push(format!("Hopf point: {e}"));
                    None
                }
            }
        };
        let grazing = match &hopf {
            Some(h) => {
                let study = HopfCycleStudy {
                    tol: self.tol,
                    ..HopfCycleStudy::new("q", q_of(hi) * 10.0, Some(q_low))
                };
                match valve
                    .with_param("q", q_low.min(h.q))
                    .and_then(|m| study.compute(&m, obs))
                {
                    Ok(c) => c.grazing.map(|g| FlowMark {
                        flow_lpm: lpm(g.param),
                        q: g.param,
                    }),
                    Err(e) => {
                        failures.push(format!("grazing of the Hopf cycle: {e}"));
                        None
                    }
                }
            }
            None => None,
        };
        let pinned_from = match valve.p.lift_max.filter(|_| !interrupted) {
            Some(top) => {
                let vals: Vec<f64> = qs.iter().copied().filter(|q| *q > 0.0).collect();
                let guess = [top, 0.0, top + valve.p.delta];
                match pseudo_branch(&valve, 1, "q", &vals, &guess) {
                    Ok(b) => b.borders.first().map(|&q| FlowMark {
                        flow_lpm: lpm(q),
                        q,
                    }),
                    Err(e) => {
                        failures.push(format!("pseudo-equilibria on the upper stop: {e}"));
                        None
                    }
                }
            }
            None => None,
        };
        // Pressures.
        let set = bar(&sc, valve.p.delta);
        let over = |bar: f64| 100.0 * (bar - set) / set;
        let at_rated = up.iter().find(|c| c.q == q_rated).copied();
        let at_rated_down = down.iter().find(|c| c.q == q_rated).copied();
        let finite = |x: f64| x.is_finite().then_some(x);
        let overpressure_mean = at_rated.and_then(|c| finite(over(c.mean_pressure_bar)));
        let overpressure_peak = at_rated.and_then(|c| finite(over(c.peak_pressure_bar)));
        let overpressure_transient =
            at_rated.and_then(|c| finite(over(c.transient_peak_pressure_bar)));
        let blowdown = valve
            .p
            .shape
            .and(reseat(&down))
            .map(|r| 100.0 * (set - r) / set);
        let peak_pressure = up
            .iter()
            .chain(&down)
            .filter_map(|c| finite(highest(c)))
            .reduce(f64::max);
        let peak_impact = up
            .iter()
            .chain(&down)
            .map(|c| c.impact_velocity_m_s)
            .filter(|v| *v > 0.0)
            .reduce(f64::max);
        // The first flow of the rising sweep whose highest pressure is over the limit,
        // located between it and the flow before by bisection from that flow's end state.
        let limit = set * (1.0 + self.thresholds.max_overpressure_percent / 100.0);
        let first_over = match up.iter().position(|c| highest(c) > limit) {
            Some(0) => Some((up[0].flow_lpm, 0.0)),
            Some(i) if !interrupted => {
                let (mut a, mut b) = (up[i - 1].q, up[i].q);
                let mut start = [0.0; 3];
                start.copy_from_slice(&up_starts[i]);
                for _ in 0..FIRST_FAILURE_BISECTIONS {
                    let mid = 0.5 * (a + b);
                    let v = valve.with_param("q", mid)?;
                    match attractor(&v, start, &opts, &self.window) {
                        Ok(r) => {
                            let high = bar(&sc, r.max_last.max(r.max_last_transient));
                            if high > limit {
                                b = mid;
                            } else {
                                a = mid;
                            }
                        }
                        Err(e) => {
                            failures.push(format!(
                                "locating the first flow over the overpressure limit at \
                                 {:.4} l/min: {e}",
                                lpm(mid)
                            ));
                            break;
                        }
                    }
                }
                Some((lpm(b), lpm(b) - lpm(a)))
            }
            // Over the limit on the falling sweep only: its lowest such flow, not bisected.
            None => down
                .iter()
                .find(|c| c.q > 0.0 && highest(c) > limit)
                .map(|c| (c.flow_lpm, 0.0)),
            _ => None,
        };
        let worst = up
            .iter()
            .chain(&down)
            .filter(|c| c.q > 0.0)
            .filter_map(|c| finite(highest(c)))
            .reduce(f64::max)
            .map(over);
        let mut verdicts = verdicts(
            &self.thresholds,
            worst,
            first_over,
            valve.p.shape.is_some(),
            blowdown,
            &up,
            &down,
            [at_rated, at_rated_down],
        );
        if interrupted {
            for v in &mut verdicts {
                v.pass = None;
                v.note = "not judged: the check was interrupted".into();
            }
        }
        let overall = overall(&verdicts, interrupted, failures.len());
        let mut points = up;
        points.extend(down);
        Ok(Check {
            study: self.clone(),
            poppet_version: env!("CARGO_PKG_VERSION"),
            name: physical.name.clone(),
            parameters: valve.param_list(),
            set_pressure_bar: set,
            rated_flow_lpm: rated,
            flow_range_lpm: (lo, hi),
            max_lift_mm: valve.p.lift_max.map(|y| sc.lift_of(y).value() * 1e3),
            ranges,
            hysteresis,
            hopf,
            grazing,
            pinned_from,
            definitions: DEFINITIONS.to_vec(),
            overpressure_mean_percent: overpressure_mean,
            overpressure_peak_percent: overpressure_peak,
            overpressure_transient_percent: overpressure_transient,
            blowdown_percent: blowdown,
            peak_pressure_bar: peak_pressure,
            peak_impact_velocity_m_s: peak_impact,
            verdicts,
            overall,
            points,
            failures,
            interrupted,
            what_if: None,
        })
    }
}

fn flow(lpm: f64) -> FlowRate {
    FlowRate::si(lpm * 1e-3 / 60.0)
}

fn lpm_of(sc: &Scales, q: f64) -> f64 {
    sc.flow_of(q).value() * 60.0 * 1e3
}

fn bar(sc: &Scales, y3: f64) -> f64 {
    sc.pressure_of(y3).value() * 1e-5
}

/// Contiguous flows of one regime, in increasing flow.
fn runs(points: &[CheckPoint]) -> Vec<FlowRange> {
    let mut out: Vec<FlowRange> = Vec::new();
    for c in points {
        match out.last_mut() {
            Some(r) if r.regime == c.regime => r.to_lpm = c.flow_lpm,
            _ => out.push(FlowRange {
                from_lpm: c.flow_lpm,
                to_lpm: c.flow_lpm,
                regime: c.regime,
                direction: c.direction,
            }),
        }
    }
    out
}

/// Flow ranges where the two sweeps (same flows, increasing) settle on different regimes.
fn differ(up: &[CheckPoint], down: &[CheckPoint]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut open = false;
    for (u, d) in up.iter().zip(down) {
        if u.regime != d.regime {
            match out.last_mut() {
                Some(r) if open => r.1 = u.flow_lpm,
                _ => out.push((u.flow_lpm, u.flow_lpm)),
            }
            open = true;
        } else {
            open = false;
        }
    }
    out
}

/// The reseat pressure on the falling sweep: the mean pressure at the lowest flow of the open
/// run (stable, pinned, or oscillating clear of the seat) that the falling sweep holds before
/// the valve first touches its seat (impacts, chatter, shuts).
fn reseat(down: &[CheckPoint]) -> Option<f64> {
    let mut last_open = None;
    for c in down.iter().rev() {
        match c.regime {
            Regime::StableOpen | Regime::Pinned | Regime::Oscillating => {
                last_open = Some(c.mean_pressure_bar)
            }
            Regime::Closed | Regime::Chatter | Regime::Impacting => return last_open,
            Regime::Irregular | Regime::Failed => {}
        }
    }
    last_open
}

/// The highest chamber pressure at a flow: the settled motion's peak or the transient's from
/// the previous flow, whichever is higher (NaN where neither was computed).
fn highest(c: &CheckPoint) -> f64 {
    match (c.peak_pressure_bar, c.transient_peak_pressure_bar) {
        (p, t) if t.is_nan() => p,
        (p, t) if p.is_nan() => t,
        (p, t) => p.max(t),
    }
}

/// A verdict that applies, with no failing flow.
fn verdict(
    name: &'static str,
    threshold: Threshold,
    value: Option<f64>,
    pass: Option<bool>,
    note: String,
) -> Verdict {
    Verdict {
        name,
        threshold,
        value,
        pass,
        applies: true,
        first_failure_lpm: None,
        first_failure_tol_lpm: None,
        note,
    }
}

#[allow(clippy::too_many_arguments)]
fn verdicts(
    t: &Thresholds,
    worst_overpressure: Option<f64>,
    first_over: Option<(f64, f64)>,
    shaped: bool,
    blowdown: Option<f64>,
    up: &[CheckPoint],
    down: &[CheckPoint],
    at_rated: [Option<CheckPoint>; 2],
) -> Vec<Verdict> {
    let max_o = t.max_overpressure_percent;
    let [b0, b1] = t.blowdown_percent;
    let vibrating: Vec<&CheckPoint> = up
        .iter()
        .chain(down)
        .filter(|c| c.q > 0.0 && c.regime.vibrates())
        .collect();
    let first_vib = vibrating.iter().map(|c| c.flow_lpm).reduce(f64::min);
    let last_vib = vibrating.iter().map(|c| c.flow_lpm).reduce(f64::max);
    let mut overpressure = verdict(
        "overpressure",
        Threshold::AtMost(max_o),
        worst_overpressure,
        worst_overpressure.map(|o| o <= max_o),
        match worst_overpressure {
            Some(o) => format!(
                "highest pressure (peaks of the settled motion and of the transients between \
                 flows) {:.1} % {} set pressure over the flows checked (at most {max_o} % above)",
                o.abs(),
                if o < 0.0 { "below" } else { "above" }
            ),
            None => "no overpressure: no flow was computed".into(),
        },
    );
    if overpressure.pass == Some(false) {
        if let Some((flow, tol)) = first_over {
            overpressure.first_failure_lpm = Some(flow);
            overpressure.first_failure_tol_lpm = Some(tol);
            overpressure.note +=
                &format!("; first over the limit at {flow:.4} l/min (± {tol:.2e})");
        }
    }
    let mut blow = verdict(
        "blowdown",
        Threshold::Within([b0, b1]),
        blowdown,
        blowdown.map(|b| (b0..=b1).contains(&b)),
        match blowdown {
            Some(b) => format!("reseats {b:.1} % below set pressure (band {b0} to {b1} %)"),
            None if shaped => {
                "not computed: the falling sweep never holds the valve open before it \
                               touches its seat"
                    .into()
            }
            None => "not applicable: with a constant area the valve reseats at its set \
                     pressure (give seat.lift_dependence)"
                .into(),
        },
    );
    blow.applies = shaped;
    let mut chatter = verdict(
        "no-chatter",
        Threshold::Property(None),
        Some(vibrating.len() as f64),
        Some(vibrating.is_empty()),
        match (first_vib, last_vib) {
            (Some(a), Some(b)) => format!(
                "vibrates (oscillation, impacts or chatter) at {} of the flows checked, \
                 between {a:.3} and {b:.3} l/min",
                vibrating.len()
            ),
            _ => "no oscillation, impacts or chatter at any flow checked".into(),
        },
    );
    if let Some(a) = first_vib {
        chatter.first_failure_lpm = Some(a);
        chatter.first_failure_tol_lpm = Some(0.0);
    }
    let held =
        |c: &Option<CheckPoint>| c.map(|c| matches!(c.regime, Regime::StableOpen | Regime::Pinned));
    let stable = match (held(&at_rated[0]), held(&at_rated[1])) {
        (Some(a), Some(b)) => Some(a && b),
        _ => None,
    };
    let name = |c: &Option<CheckPoint>| c.map_or("not computed", |c| c.regime.name());
    let rated = verdict(
        "stable-at-rated-flow",
        Threshold::Property(None),
        None,
        stable,
        format!(
            "at the rated flow the valve is {} on the rising sweep and {} on the falling one \
             (passes only at rest: a stable open equilibrium or pinned on its stop, both ways)",
            name(&at_rated[0]),
            name(&at_rated[1])
        ),
    );
    vec![overpressure, blow, chatter, rated]
}

/// The overall verdict: fails if any verdict that applies fails; passes if every one passes
/// and every part of the check was computed; else not judged.
fn overall(verdicts: &[Verdict], interrupted: bool, failures: usize) -> Verdict {
    let applying: Vec<&Verdict> = verdicts.iter().filter(|v| v.applies).collect();
    let failed: Vec<&str> = applying
        .iter()
        .filter(|v| v.pass == Some(false))
        .map(|v| v.name)
        .collect();
    let unjudged = applying.iter().any(|v| v.pass.is_none());
    let (pass, note) = if interrupted {
        (None, "not judged: the check was interrupted".to_string())
    } else if !failed.is_empty() {
        (Some(false), format!("fails: {}", failed.join(", ")))
    } else if unjudged || failures > 0 {
        (
            None,
            format!(
                "not judged: {} part(s) could not be computed",
                failures.max(usize::from(unjudged))
            ),
        )
    } else {
        (
            Some(true),
            "every verdict that applies passes over the flows checked".into(),
        )
    };
    let mut v = verdict("overall", Threshold::Property(None), None, pass, note);
    v.first_failure_lpm = applying
        .iter()
        .filter_map(|v| v.first_failure_lpm)
        .reduce(f64::min);
    v
}

impl crate::study::Described for PhysicalValve {
    fn described(&self) -> Vec<(String, f64)> {
        match self.dimensionless() {
            Ok((p, _)) => Valve::new(p)
                .map(|v| crate::study::Described::described(&v))
                .unwrap_or_default(),
            Err(_) => Vec::new(),
        }
    }
}

impl crate::study::Study for CheckStudy {
    type Model = PhysicalValve;
    type Output = Check;
    const KIND: &'static str = "check";

    fn execute(&self, valve: &PhysicalValve, control: &dyn Observer) -> Result<Check, Error> {
        self.compute(valve, control)
    }

    fn failures(out: &Check) -> Vec<String> {
        let mut all = out.failures.clone();
        if let Some(w) = &out.what_if {
            all.extend(w.failures.iter().map(|f| format!("lift-limited: {f}")));
        }
        all
    }

    fn interrupted(out: &Check) -> bool {
        out.interrupted
    }
}
