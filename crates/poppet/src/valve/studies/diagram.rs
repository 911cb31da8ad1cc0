//! The valve's one-parameter bifurcation diagram in q, as a study: brute-force sweeps up and
//! down (where the motion settles), the equilibrium branch with its Hopf point, the smooth
//! cycle from the Hopf point to grazing, the impacting orbit continued both ways from the
//! first flow where one attracts, and (optionally) the doubled branch from its first period
//! doubling. A part that cannot be computed is a failure of the result.

use super::equilibrium::EquilibriumBranchStudy;
use crate::cont::{Settings, Special};
use crate::model::Parameters;
use crate::orbits::branch::{continue_orbit, switch_at_period_doubling};
use crate::orbits::{attracting_orbit, OrbitKind, OrbitPoint, Section};
use crate::sim::SimOptions;
use crate::study::HopfCycleStudy;
use crate::study::Observer;
use crate::sweep::{sweep_watched, Axis, Direction, SampleKind, WindowSettings};
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};

/// A part of the diagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DiagramPart {
    /// The brute-force sweeps.
    Sweep,
    /// The equilibrium branch.
    Equilibrium,
    /// The smooth cycle from the Hopf point.
    SmoothCycle,
    /// The impacting orbit.
    Impacting,
    /// The doubled impacting orbit.
    Doubled,
}

impl DiagramPart {
    /// The part's kebab-case name (as in JSON).
    pub fn name(self) -> &'static str {
        match self {
            DiagramPart::Sweep => "sweep",
            DiagramPart::Equilibrium => "equilibrium",
            DiagramPart::SmoothCycle => "smooth-cycle",
            DiagramPart::Impacting => "impacting",
            DiagramPart::Doubled => "doubled",
        }
    }
}

/// A part that could not be computed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiagramFailure {
    /// Which part.
    pub part: DiagramPart,
    /// Why.
    pub error: String,
}

/// The recipe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiagramStudy {
    /// The range of q.
    pub q_range: (f64, f64),
    /// Values of q in each brute-force sweep.
    pub n: usize,
    /// The impacting orbit is continued over this range (default: `q_range`).
    pub impacting_range: Option<(f64, f64)>,
    /// Flows at which an attracting impacting orbit is looked for, in order (default: the
    /// model's q, then 0.3, 0.2 and 0.5 of the range's sum).
    pub impacting_starts: Vec<f64>,
    /// Also follow the doubled branch from the first period doubling.
    pub switch: bool,
    /// Integration tolerance (at 10⁻⁹ the impacting branch was seen to wander past its
    /// grazing end instead of stopping there).
    pub tol: f64,
    /// Transient and window of each brute-force value.
    pub window: WindowSettings,
}

/// One point of the equilibrium branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EquilibriumPoint {
    /// Flow rate.
    pub q: f64,
    /// The equilibrium's state.
    pub y: [f64; 3],
    /// Whether it is stable.
    pub stable: bool,
    /// Its label (the Hopf point).
    pub label: Option<Special>,
}

/// A brute-force sample: the flow, what was sampled, its value (the lift at a maximum, the
/// impact speed |y2| at an impact).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiagramSample {
    /// Flow rate.
    pub q: f64,
    /// Direction of the sweep it came from.
    pub direction: Direction,
    /// Maximum or impact.
    pub kind: SampleKind,
    /// Lift at a maximum, impact speed at an impact.
    pub value: f64,
}

/// The diagram.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagram {
    /// The study as run.
    pub study: DiagramStudy,
    /// poppet's version.
    pub poppet_version: &'static str,
    /// The model's parameters.
    pub parameters: Vec<(&'static str, f64)>,
    /// Brute-force samples, both sweeps.
    pub samples: Vec<DiagramSample>,
    /// The equilibrium branch over the range.
    pub equilibrium: Vec<EquilibriumPoint>,
    /// The smooth cycle from the Hopf point (to grazing or the range's end).
    pub smooth: Vec<OrbitPoint>,
    /// Impacts per period of the impacting orbit continued, and its branch in increasing q.
    pub impacting: Option<(usize, Vec<OrbitPoint>)>,
    /// The doubled branch from the first period doubling (with `switch`).
    pub doubled: Option<(usize, Vec<OrbitPoint>)>,
    /// What could not be computed.
    pub failures: Vec<DiagramFailure>,
    /// Whether the observer stopped the study early.
    pub interrupted: bool,
}

impl DiagramStudy {
    /// The flow range of a diagram unless told otherwise.
    pub const DEFAULT_Q_RANGE: (f64, f64) = (0.05, 10.0);

    /// Values of q in each sweep unless told otherwise.
    pub const DEFAULT_N: usize = 300;

    /// The most values of q in each sweep.
    pub const MAX_N: usize = 5000;

    /// The diagram over `q_range` with `n` sweep values.
    pub fn new(q_range: (f64, f64), n: usize) -> Self {
        DiagramStudy {
            q_range,
            n,
            impacting_range: None,
            impacting_starts: Vec::new(),
            switch: false,
            tol: 1e-10,
            window: WindowSettings {
                transient: 60.0,
                window: 40.0,
                ..WindowSettings::default()
            },
        }
    }

    /// Checks the recipe.
    pub fn validate(&self) -> Result<(), Error> {
        let (q0, q1) = self.q_range;
        if !(q0.is_finite() && q1.is_finite() && q0 > 0.0 && q0 < q1) {
            return Err(Error::setting("q_range", q0, "needs finite 0 < low < high"));
        }
        if let Some((a, b)) = self.impacting_range {
            if !(a.is_finite() && b.is_finite() && a > 0.0 && a < b) {
                return Err(Error::setting(
                    "impacting_range",
                    a,
                    "needs finite 0 < low < high",
                ));
            }
        }
        if self.n < 2 || self.n > DiagramStudy::MAX_N {
            return Err(Error::setting(
                "n",
                self.n as f64,
                &format!("choose 2 to {}", DiagramStudy::MAX_N),
            ));
        }
        if !(self.tol > 0.0 && self.tol < 1e-3) {
            return Err(Error::setting("tol", self.tol, "must lie in (0, 1e-3)"));
        }
        self.window.validate()
    }

    /// Computes the diagram of `valve` (its δ and other parameters; q is the first start of
    /// the impacting orbit unless `impacting_starts` is given).
    pub fn compute(&self, valve: &Valve, obs: &dyn Observer) -> Result<Diagram, Error> {
        self.validate()?;
        let (q0, q1) = self.q_range;
        let o = SimOptions::at_tolerance(self.tol);
        let watch = obs.watch();
        let mut d = Diagram {
            study: self.clone(),
            poppet_version: env!("CARGO_PKG_VERSION"),
            parameters: valve.param_list(),
            samples: Vec::new(),
            equilibrium: Vec::new(),
            smooth: Vec::new(),
            impacting: None,
            doubled: None,
            failures: Vec::new(),
            interrupted: false,
        };
        let fail = |d: &mut Diagram, part, e: String| {
            d.failures.push(DiagramFailure { part, error: e });
        };
        let steps = 2 * self.n + 3;
        let mut done = 0;
        // Brute force, up and down.
        let axis = Axis::new("q", q0, q1, self.n)?;
        for dir in [Direction::Up, Direction::Down] {
            let mut samples = Vec::new();
            // The sweep sets q at every value itself.
            let r = sweep_watched(
                valve,
                &axis,
                dir,
                valve.default_start(),
                &o,
                &self.window,
                &watch,
                &mut |p| {
                    for s in &p.attractor.samples {
                        samples.push(DiagramSample {
                            q: p.value,
                            direction: dir,
                            kind: s.kind,
                            value: match s.kind {
                                SampleKind::Maximum => s.value,
                                SampleKind::Impact | SampleKind::StopImpact => s.value.abs(),
                            },
                        });
                    }
                    done += 1;
                    obs.progress("sweep", done, steps);
                },
            );
            d.samples.extend(samples);
            match r {
                // A stop is the diagram's outcome (marked below), not a failure of its sweep.
                Err(Error::Interrupted(_)) => {}
                Err(e) => fail(&mut d, DiagramPart::Sweep, e.to_string()),
                Ok(()) => {}
            }
            if watch.stopped() {
                d.interrupted = true;
                return Ok(d);
            }
        }
        // The equilibrium branch.
        obs.progress("equilibrium", done, steps);
        let equilibrium = EquilibriumBranchStudy {
            param: "q".into(),
            to: q1,
        };
        match equilibrium.compute(&valve.with_param("q", q0)?, obs) {
            Ok(b) => d
                .equilibrium
                .extend(b.points.into_iter().map(|p| EquilibriumPoint {
                    q: p.value,
                    y: p.y,
                    stable: p.stable,
                    label: p.label,
                })),
            Err(e) => fail(&mut d, DiagramPart::Equilibrium, e.to_string()),
        }
        // The smooth cycle from the Hopf point, to grazing.
        obs.progress("smooth cycle", done + 1, steps);
        let hopf = HopfCycleStudy {
            tol: self.tol,
            ..HopfCycleStudy::new("q", q1.max(q0 + 1e-3) * 10.0, Some(q0))
        };
        match valve
            .with_param("q", q0.max(1e-3))
            .and_then(|lo| hopf.compute(&lo, obs))
        {
            Ok(h) => d.smooth = h.points,
            Err(e) => fail(&mut d, DiagramPart::SmoothCycle, e.to_string()),
        }
        if watch.stopped() {
            d.interrupted = true;
            return Ok(d);
        }
        // The impacting orbit at the first start where one attracts, both ways.
        obs.progress("impacting orbit", done + 2, steps);
        let orbit_settings = Settings {
            step: 0.02,
            max_step: 0.2,
            watch: watch.clone(),
            ..Settings::default()
        };
        let (i0, i1) = self.impacting_range.unwrap_or(self.q_range);
        let starts = if self.impacting_starts.is_empty() {
            vec![valve.p.q, 0.3 * (q0 + q1), 0.2 * (q0 + q1), 0.5 * (q0 + q1)]
        } else {
            self.impacting_starts.clone()
        };
        let mut last = String::from("no start inside the range");
        for qt in starts.into_iter().filter(|q| *q > i0 && *q < i1) {
            let m = valve.with_param("q", qt)?;
            let orb = match attracting_orbit(&m, m.default_start(), &o, &WindowSettings::default())
            {
                Ok(orb) => orb,
                Err(e) => {
                    last = e.to_string();
                    continue;
                }
            };
            if orb.sticks || orb.section != Section::Impact {
                last = format!("the attractor at q = {qt} does not impact periodically");
                continue;
            }
            let k = orb.impacts_per_period;
            let y0 = [orb.point[0], orb.point[1], orb.point[2]];
            let mut pts = Vec::new();
            for to in [i0, i1] {
                match continue_orbit(
                    &m,
                    OrbitKind::Impacting(k),
                    &y0,
                    "q",
                    to,
                    &o,
                    &orbit_settings,
                ) {
                    Ok(mut b) => {
                        if to == i0 {
                            b.reverse();
                        } else if !pts.is_empty() {
                            b.remove(0);
                        }
                        pts.extend(b);
                    }
                    Err(e) => last = e.to_string(),
                }
            }
            if pts.is_empty() {
                continue;
            }
            if self.switch {
                match pts
                    .iter()
                    .find(|p| p.label == Some(Special::PeriodDoubling))
                {
                    Some(pd) => {
                        let doubled = switch_at_period_doubling(&m, pd, k, "q", 0.02, &o).and_then(
                            |(m2, y2)| doubled_branch(&m2, &y2, pd, 2 * k, i0, &o, &orbit_settings),
                        );
                        match doubled {
                            Ok(b) => d.doubled = Some((2 * k, b)),
                            Err(e) => fail(&mut d, DiagramPart::Doubled, e.to_string()),
                        }
                    }
                    None => fail(
                        &mut d,
                        DiagramPart::Doubled,
                        "no period doubling on the impacting branch".into(),
                    ),
                }
            }
            d.impacting = Some((k, pts));
            break;
        }
        if d.impacting.is_none() {
            fail(
                &mut d,
                DiagramPart::Impacting,
                format!("no impacting periodic orbit found to continue ({last})"),
            );
        }
        obs.progress("done", steps, steps);
        d.interrupted = watch.stopped();
        Ok(d)
    }
}

/// The doubled branch through the switch point `(m2, y2)`: from the period doubling `pd`
/// (where it meets the single branch, traversed twice) down to `to`. The piece between the
/// switch point and the doubling is continued too, so that the branch joins its doubling.
fn doubled_branch(
    m2: &Valve,
    y2: &[f64; 3],
    pd: &OrbitPoint,
    k2: usize,
    to: f64,
    o: &SimOptions,
    settings: &Settings,
) -> Result<Vec<OrbitPoint>, Error> {
    let kind = OrbitKind::Impacting(k2);
    let away = continue_orbit(m2, kind, y2, "q", to, o, settings)?;
    let fine = Settings {
        step: settings.step * 0.1,
        max_step: settings.step,
        ..settings.clone()
    };
    let mut pts = continue_orbit(m2, kind, y2, "q", pd.param, o, &fine).unwrap_or_default();
    pts.reverse();
    pts.pop();
    // Its end at the doubling is the doubling of the single branch, marked there.
    if let Some(end) = pts.first_mut() {
        end.label = None;
    }
    pts.extend(away);
    Ok(pts)
}

impl crate::study::Study for DiagramStudy {
    type Model = Valve;
    type Output = Diagram;
    const KIND: &'static str = "diagram";

    fn execute(&self, valve: &Valve, control: &dyn Observer) -> Result<Diagram, Error> {
        self.compute(valve, control)
    }

    fn failures(out: &Diagram) -> Vec<String> {
        out.failures
            .iter()
            .map(|f| format!("{}: {}", f.part.name(), f.error))
            .collect()
    }

    fn interrupted(out: &Diagram) -> bool {
        out.interrupted
    }
}
