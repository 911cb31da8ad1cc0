//! The explorer's API: request and response types and the computations behind them, as plain
//! synchronous functions over the library. Every request is validated with the library's
//! parameter checks and bounded (horizon, samples, grid size, a deadline) before any work.

use poppet::cont::Special;
use poppet::sim::{Event, Observer, Sampling, SimOptions, Stop};
use poppet::study::Deadline;
use poppet::sweep::{attractor, Class, Direction, SampleKind, WindowSettings};
use poppet::valve::studies::{ChartStudy, DiagramStudy, SimulationStudy};
use poppet::valve::{Valve, ValveParams};
use poppet_render::thin;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// Limits on one request's work.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Limits {
    /// Longest simulated time.
    pub t_end: f64,
    /// Most trajectory samples returned.
    pub samples: usize,
    /// Most events returned.
    pub events: usize,
    /// Largest chart resolution (n × n points).
    pub chart_n: usize,
    /// Most sweep values in a bifurcation diagram.
    pub sweep_n: usize,
    /// Wall-time limit of one request.
    pub seconds: f64,
    /// Step budget of one simulation (a server's bound, tighter than the library's default).
    pub max_steps: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            t_end: 2000.0,
            samples: 20_000,
            events: 20_000,
            chart_n: 128,
            sweep_n: 400,
            seconds: 60.0,
            max_steps: 5_000_000,
        }
    }
}

/// A TOML error on one line: `valve file:line:column: what` (the parser's own text spans
/// several lines with a picture of the source).
fn toml_line(text: &str, e: &toml::de::Error) -> String {
    let at = e.span().map(|s| s.start).unwrap_or(0).min(text.len());
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    let what = e.message().lines().next().unwrap_or("invalid TOML").trim();
    format!("valve file:{line}:{col}: {what}")
}

/// A request error: HTTP status and a one-line message.
#[derive(Debug)]
pub struct ApiError {
    /// 400 for bad input, 422 when no answer exists, 504 past the deadline.
    pub status: u16,
    /// What went wrong.
    pub message: String,
}

impl ApiError {
    fn bad(m: impl Into<String>) -> Self {
        ApiError {
            status: 400,
            message: m.into(),
        }
    }
    fn timeout() -> Self {
        ApiError {
            status: 504,
            message:
                "time limit of the request exceeded: ask for less (a shorter run, a coarser grid)"
                    .into(),
        }
    }
}

impl From<poppet::Error> for ApiError {
    fn from(e: poppet::Error) -> Self {
        // Bad input is 400; a valid request whose computation failed is 422.
        let status = if e.is_bad_input() { 400 } else { 422 };
        ApiError {
            status,
            message: e.to_string(),
        }
    }
}

type ApiResult<T> = Result<T, ApiError>;

/// The valve's parameters in a request (the reference values when absent).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamsReq {
    /// Flow rate.
    #[serde(default = "d_q")]
    pub q: f64,
    /// Precompression.
    #[serde(default = "d_delta")]
    pub delta: f64,
    /// Damping.
    #[serde(default = "d_kappa")]
    pub kappa: f64,
    /// Compressibility.
    #[serde(default = "d_beta")]
    pub beta: f64,
    /// Restitution.
    #[serde(default = "d_r")]
    pub r: f64,
    /// Upper lift stop (0 or absent: none).
    #[serde(default)]
    pub lift_max: f64,
    /// Restitution at the upper stop (absent: the seat's).
    #[serde(default)]
    pub r_stop: Option<f64>,
    /// Lift-dependent area coefficients `[a1, a2]` (absent: constant area).
    #[serde(default)]
    pub area: Option<[f64; 2]>,
    /// Lift-dependent discharge coefficients `[c1, c2]` (absent: constant).
    #[serde(default)]
    pub discharge: Option<[f64; 2]>,
}

// The reference valve's values, from the library (one home for the paper's parameters).
fn d_q() -> f64 {
    ValveParams::default().q
}
fn d_delta() -> f64 {
    ValveParams::default().delta
}
fn d_kappa() -> f64 {
    ValveParams::default().kappa
}
fn d_beta() -> f64 {
    ValveParams::default().beta
}
fn d_r() -> f64 {
    ValveParams::default().r
}

impl ParamsReq {
    /// The valve asked for, validated (the stop and the shape included).
    pub fn valve(&self) -> ApiResult<Valve> {
        let mut p = ValveParams::new(self.kappa, self.delta, self.beta, self.q, self.r)?;
        if self.lift_max != 0.0 {
            p = p.with_lift_max(self.lift_max)?;
        }
        p.r_stop = self.r_stop;
        if self.area.is_some() || self.discharge.is_some() {
            p.shape = Some(poppet::valve::LiftShape {
                area: self.area.unwrap_or([0.0, 0.0]),
                discharge: self.discharge.unwrap_or([0.0, 0.0]),
            });
        }
        p.validate()?;
        Ok(Valve::new(p)?)
    }
}

fn check_range(name: &str, r: [f64; 2], lo: f64, hi: f64) -> ApiResult<(f64, f64)> {
    if !(r[0].is_finite() && r[1].is_finite() && r[0] >= lo && r[0] < r[1] && r[1] <= hi) {
        return Err(ApiError::bad(format!(
            "{name} range [{:e}, {:e}]: need {lo} <= min < max <= {hi:e}",
            r[0], r[1]
        )));
    }
    Ok((r[0], r[1]))
}

/// `POST /api/simulate`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateReq {
    /// Parameters.
    #[serde(flatten)]
    pub p: ParamsReq,
    /// Initial state (default `(0.1, 0, δ)`).
    #[serde(default)]
    pub y0: Option<[f64; 3]>,
    /// End time (default 200).
    #[serde(default = "d_t_end")]
    pub t_end: f64,
    /// Trajectory samples (default 2000), spread over `window`.
    #[serde(default = "d_samples")]
    pub samples: usize,
    /// The part of the run `[from, to]` that the samples cover (default the whole run): zoom
    /// and a dropped transient. Events are returned over the whole run.
    #[serde(default)]
    pub window: Option<[f64; 2]>,
}

fn d_t_end() -> f64 {
    200.0
}
fn d_samples() -> usize {
    2000
}

/// One event for the plots.
#[derive(Debug, Clone, Serialize)]
pub struct EventOut {
    /// `impact`, `graze`, `chatter`, `stick`, `release`.
    pub kind: &'static str,
    /// Time (the start for a chatter sequence).
    pub t: f64,
    /// End time of a chatter sequence (else equal to `t`).
    pub t_end: f64,
    /// State.
    pub y: [f64; 3],
}

/// The regime the motion settles on.
#[derive(Debug, Clone, Serialize)]
pub struct Regime {
    /// Class name (`equilibrium`, `periodic`, `impacting-periodic-k`, `chatter-sticking`,
    /// `irregular`).
    pub class: String,
    /// A sentence for the readout.
    pub label: String,
    /// Period, when periodic.
    pub period: Option<f64>,
}

/// The answer to `/api/simulate`.
#[derive(Debug, Clone, Serialize)]
pub struct SimulateResp {
    /// Sample times: uniform, plus the states at events (both sides of each impact), in order.
    pub t: Vec<f64>,
    /// Samples `[y1, y2, y3]`.
    pub y: Vec<[f64; 3]>,
    /// Events (at most the limit; `events_dropped` counts the rest).
    pub events: Vec<EventOut>,
    /// Events not returned.
    pub events_dropped: u64,
    /// The regime.
    pub regime: Regime,
    /// Counts.
    pub impacts: u64,
    /// Impacts summed inside chatter sequences.
    pub impacts_summed: u64,
    /// Sticking intervals.
    pub sticks: u64,
    /// Wall time of the request's computation, ms.
    pub wall_ms: f64,
}

struct Collect {
    /// Samples are kept inside this time window only.
    from: f64,
    to: f64,
    t: Vec<f64>,
    y: Vec<[f64; 3]>,
    events: Vec<EventOut>,
    cap: usize,
    dropped: u64,
}

impl Observer<3> for Collect {
    fn sample(&mut self, t: f64, y: &[f64; 3]) {
        if t >= self.from && t <= self.to {
            self.t.push(t);
            self.y.push(*y);
        }
    }
    fn event(&mut self, e: &Event<3>) {
        // The states at events join the samples, so the curves reach the seat exactly.
        let out = match e {
            Event::Impact {
                t, before, after, ..
            } => {
                self.sample(*t, before);
                self.sample(*t, after);
                Some(("impact", *t, *t, *before))
            }
            Event::Graze { t, y } => Some(("graze", *t, *t, *y)),
            Event::Chatter {
                t_first, t_end, y, ..
            } => {
                self.sample(*t_end, y);
                Some(("chatter", *t_first, *t_end, *y))
            }
            Event::Stick { t, y, .. } => Some(("stick", *t, *t, *y)),
            Event::Release { t, y } => Some(("release", *t, *t, *y)),
            _ => None,
        };
        if let Some((kind, t, _, y)) = out {
            if kind != "impact" && kind != "chatter" {
                self.sample(t, &y);
            }
        }
        if let Some((kind, t, t_end, y)) = out {
            if self.events.len() < self.cap {
                self.events.push(EventOut { kind, t, t_end, y });
            } else {
                self.dropped += 1;
            }
        }
    }
}

fn regime_label(a: &poppet::sweep::Attractor) -> String {
    use poppet::valve::studies::Regime;
    let (class, period) = (a.class, a.period);
    if Regime::of(a) == Regime::Closed && class != Class::Equilibrium {
        return "closed: the valve stays shut on its seat".into();
    }
    let per = period
        .map(|p| format!(", period {p:.4}"))
        .unwrap_or_default();
    match class {
        Class::Equilibrium => "stable equilibrium: the valve settles open".into(),
        Class::Periodic => format!("oscillation without impacts{per}"),
        Class::ImpactingPeriodic(k) => format!(
            "impacting orbit with {k} impact{} per period{per}",
            if k == 1 { "" } else { "s" }
        ),
        Class::ChatterSticking => format!("chatter with sticking on the seat{per}"),
        Class::Pinned => "pinned open against the upper stop".into(),
        Class::ImpactingStop(k) => format!(
            "bouncing on the upper stop, {k} impact{} per period{per}",
            if k == 1 { "" } else { "s" }
        ),
        Class::Irregular => "irregular motion (no period found)".into(),
    }
}

/// Runs one simulation and classifies where it settles.
pub fn simulate(req: &SimulateReq, lim: &Limits) -> ApiResult<SimulateResp> {
    let clock = Instant::now();
    let valve = req.p.valve()?;
    if !(req.t_end.is_finite() && req.t_end > 0.0 && req.t_end <= lim.t_end) {
        return Err(ApiError::bad(format!(
            "t_end {} must lie in (0, {}]",
            req.t_end, lim.t_end
        )));
    }
    if req.samples < 2 || req.samples > lim.samples {
        return Err(ApiError::bad(format!(
            "samples {} must lie in [2, {}]",
            req.samples, lim.samples
        )));
    }
    let (from, to) = match req.window {
        None => (0.0, req.t_end),
        Some([a, b]) => {
            // At most 2000 windows of the run: the samples before the window are computed and
            // dropped, so their number stays bounded.
            if !(a.is_finite() && b.is_finite() && 0.0 <= a && a < b && b <= req.t_end)
                || b - a < req.t_end / 2000.0
            {
                return Err(ApiError::bad(format!(
                    "window [{a}, {b}] must lie in [0, t_end = {}] and span at least t_end / 2000",
                    req.t_end
                )));
            }
            (a, b)
        }
    };
    // The library's simulation study, as `poppet simulate` runs it: the page's samples spaced
    // for the window, from t = 0 (the sampler's origin), and the server's step budget.
    let study = SimulationStudy {
        y0: req.y0,
        t_end: req.t_end,
        options: SimOptions {
            sampling: Sampling::Every((to - from) / (req.samples - 1) as f64),
            max_steps: lim.max_steps,
            ..SimOptions::default()
        },
    };
    let mut c = Collect {
        from,
        to,
        t: Vec::with_capacity(req.samples + 1),
        y: Vec::with_capacity(req.samples + 1),
        events: Vec::new(),
        cap: lim.events,
        dropped: 0,
    };
    let stats = study.run_into(&valve, &mut c)?;
    if let Stop::Failed(e) = &stats.stop {
        return Err(ApiError::bad(format!(
            "the run stopped at t = {}: {e}",
            stats.t_end
        )));
    }
    // Where the motion settles: classified from the end of this run, so the readout describes
    // the long-time behaviour and costs one window.
    let window = WindowSettings::readout(60.0);
    let base = SimOptions {
        max_steps: lim.max_steps,
        max_events: 5_000_000,
        ..SimOptions::default()
    };
    let regime = match attractor(&valve, stats.y_end, &base, &window) {
        Ok(a) => Regime {
            class: a.class.name(),
            label: regime_label(&a),
            period: a.period,
        },
        Err(e) => Regime {
            class: "unknown".into(),
            label: format!("not classified: {e}"),
            period: None,
        },
    };
    // Samples inside a summed chatter sequence arrive after its events: put them in order
    // (a stable sort keeps the two sides of an impact in their order).
    let mut order: Vec<usize> = (0..c.t.len()).collect();
    order.sort_by(|&a, &b| c.t[a].total_cmp(&c.t[b]));
    let t = order.iter().map(|&i| c.t[i]).collect();
    let y = order.iter().map(|&i| c.y[i]).collect();
    Ok(SimulateResp {
        t,
        y,
        events: c.events,
        events_dropped: c.dropped,
        regime,
        impacts: stats.impacts,
        impacts_summed: stats.impacts_summed,
        sticks: stats.sticks,
        wall_ms: clock.elapsed().as_secs_f64() * 1e3,
    })
}

/// `POST /api/chart`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChartReq {
    /// Parameters other than q and δ (their q and δ are ignored).
    #[serde(flatten)]
    pub p: ParamsReq,
    /// q range.
    pub q_range: [f64; 2],
    /// δ range.
    pub delta_range: [f64; 2],
    /// Resolution n (n × n points).
    pub n: usize,
    /// Also compute the curves (Hopf, grazing, period doubling).
    #[serde(default)]
    pub curves: bool,
    /// Probe coexistence with a second start per point.
    #[serde(default = "d_true")]
    pub probe: bool,
}

fn d_true() -> bool {
    true
}

/// A chart curve.
#[derive(Debug, Clone, Serialize)]
pub struct CurveOut {
    /// `hopf-supercritical`, `hopf-subcritical`, `grazing`, `period-doubling`.
    pub kind: String,
    /// Points `[q, δ]`.
    pub points: Vec<[f64; 2]>,
    /// Special points.
    pub special: Vec<SpecialOut>,
}

/// A labelled point.
#[derive(Debug, Clone, Serialize)]
pub struct SpecialOut {
    /// Kind.
    pub kind: String,
    /// x (q).
    pub x: f64,
    /// y (δ, or the plotted value).
    pub y: f64,
}

/// The answer to `/api/chart`.
#[derive(Debug, Clone, Serialize)]
pub struct ChartResp {
    /// Resolution.
    pub n: usize,
    /// q values of the columns.
    pub q: Vec<f64>,
    /// δ values of the rows.
    pub delta: Vec<f64>,
    /// Class names, row by row (δ slow, q fast).
    pub classes: Vec<String>,
    /// Coexistence marks, same order.
    pub coexistence: Vec<bool>,
    /// Curves, when asked for.
    pub curves: Vec<CurveOut>,
    /// Curves that could not be computed.
    pub warnings: Vec<String>,
    /// Wall time, ms.
    pub wall_ms: f64,
}

/// The request as the library's chart study (the same value `poppet chart` builds from its
/// flags), with the valve it runs on.
pub fn chart_study(req: &ChartReq, lim: &Limits) -> ApiResult<(poppet::valve::Valve, ChartStudy)> {
    let (q0, q1) = check_range("q", req.q_range, 0.0, poppet::valve::model::MAX_Q)?;
    let (d0, d1) = check_range(
        "delta",
        req.delta_range,
        0.0,
        poppet::valve::model::MAX_DELTA,
    )?;
    if d0 <= 0.0 {
        return Err(ApiError::bad("delta range must start above 0"));
    }
    if req.n < 2 || req.n > lim.chart_n {
        return Err(ApiError::bad(format!(
            "n {} must lie in [2, {}]",
            req.n, lim.chart_n
        )));
    }
    let base = req.p.valve()?;
    let study = ChartStudy {
        probe: req.probe,
        curves: req.curves,
        ..ChartStudy::new((q0, q1), (d0, d1), req.n)
    };
    study.validate(&base)?;
    Ok((base, study))
}

/// Computes the chart (the map, and the curves when asked) under the server's deadline.
pub fn chart(req: &ChartReq, lim: &Limits) -> ApiResult<ChartResp> {
    let clock = Instant::now();
    let deadline = clock + Duration::from_secs_f64(lim.seconds);
    let (base, study) = chart_study(req, lim)?;
    let mut none = |_: usize, _: poppet::valve::studies::MapCell| Ok(());
    let r = study.run_into(&base, &mut none, &Deadline::at(deadline))?;
    if r.interrupted || Instant::now() > deadline {
        return Err(ApiError::timeout());
    }
    let len = r.map.grid.len();
    let classes = (0..len)
        .map(|i| r.class(i).unwrap_or("failed").to_string())
        .collect();
    let coexistence = r.classes.coexists.clone();
    // A curve that could not be computed is named in the answer (the page shows it), and so
    // are failed cells.
    let warnings = r.missing();
    let curves = r
        .curves
        .iter()
        .flat_map(|c| &c.curves)
        .map(|c| CurveOut {
            kind: c.kind.name().to_string(),
            points: c.points.iter().map(|&(q, d)| [q, d]).collect(),
            special: c
                .special
                .iter()
                .map(|s| SpecialOut {
                    kind: s.kind.name().to_string(),
                    x: s.q,
                    y: s.delta,
                })
                .collect(),
        })
        .collect();
    Ok(ChartResp {
        n: study.n,
        q: (0..study.n).map(|i| r.map.grid.second.value(i)).collect(),
        delta: (0..study.n).map(|i| r.map.grid.first.value(i)).collect(),
        classes,
        coexistence,
        curves,
        warnings,
        wall_ms: clock.elapsed().as_secs_f64() * 1e3,
    })
}

/// `POST /api/diagram`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramReq {
    /// Parameters (q is where the impacting branch is looked for first).
    #[serde(flatten)]
    pub p: ParamsReq,
    /// q range.
    pub q_range: [f64; 2],
    /// Sweep values.
    #[serde(default = "d_sweep_n")]
    pub n: usize,
}

fn d_sweep_n() -> usize {
    DiagramStudy::DEFAULT_N
}

/// A branch for the diagram: points `[q, value, stable (0/1)]`.
#[derive(Debug, Clone, Serialize)]
pub struct BranchOut {
    /// Legend.
    pub label: String,
    /// `equilibrium` and `smooth` go in the lift panel, `impacting` in the impact panel.
    pub panel: &'static str,
    /// Points.
    pub points: Vec<[f64; 3]>,
    /// Special points (`x` = q, `y` = plotted value).
    pub special: Vec<SpecialOut>,
}

/// The answer to `/api/diagram`.
#[derive(Debug, Clone, Serialize)]
pub struct DiagramResp {
    /// Brute-force lift maxima `[q, y1, direction]` (direction 0 up, 1 down; thinned to the
    /// plot's pixels).
    pub cloud_max: Vec<[f64; 3]>,
    /// Brute-force impact speeds `[q, |y2|, direction]`.
    pub cloud_impact: Vec<[f64; 3]>,
    /// Continuation branches.
    pub branches: Vec<BranchOut>,
    /// What could not be computed.
    pub warnings: Vec<String>,
    /// Wall time, ms.
    pub wall_ms: f64,
}

/// The request as the library's diagram study (the value `poppet diagram` builds from its
/// flags), with the valve it runs on.
pub fn diagram_study(req: &DiagramReq, lim: &Limits) -> ApiResult<(Valve, DiagramStudy)> {
    let (q0, q1) = check_range("q", req.q_range, 0.0, poppet::valve::model::MAX_Q)?;
    if req.n < 2 || req.n > lim.sweep_n {
        return Err(ApiError::bad(format!(
            "n {} must lie in [2, {}]",
            req.n, lim.sweep_n
        )));
    }
    let valve = req.p.valve()?;
    // With the doubled branch from the first period doubling, as the report draws it.
    let study = DiagramStudy {
        switch: true,
        ..DiagramStudy::new((q0, q1), req.n)
    };
    study.validate()?;
    Ok((valve, study))
}

/// The one-parameter diagram in q at the request's δ.
pub fn diagram(req: &DiagramReq, lim: &Limits) -> ApiResult<DiagramResp> {
    let clock = Instant::now();
    let deadline = clock + Duration::from_secs_f64(lim.seconds);
    let (valve, study) = diagram_study(req, lim)?;
    let (q0, q1) = study.q_range;
    let d = study.compute(&valve, &Deadline::at(deadline))?;
    if d.interrupted {
        return Err(ApiError::timeout());
    }
    let pick = |kind: SampleKind, dir: Direction| -> Vec<(f64, f64)> {
        d.samples
            .iter()
            .filter(|s| s.kind == kind && s.direction == dir)
            .map(|s| (s.q, s.value))
            .collect()
    };
    let ymax = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(1e-9, f64::max) * 1.05;
    // Each sweep direction thinned on its own, so that both stay visible.
    let cloud = |kind: SampleKind| -> Vec<[f64; 3]> {
        let all: Vec<(f64, f64)> = [Direction::Up, Direction::Down]
            .into_iter()
            .flat_map(|dir| pick(kind, dir))
            .collect();
        let top = ymax(&all);
        [Direction::Up, Direction::Down]
            .into_iter()
            .enumerate()
            .flat_map(|(i, dir)| {
                thin(&pick(kind, dir), (q0, q1), (0.0, top))
                    .map(|p| [p.0, p.1, i as f64])
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let cloud_max = cloud(SampleKind::Maximum);
    let cloud_impact = cloud(SampleKind::Impact);
    let mut branches = Vec::new();
    if !d.equilibrium.is_empty() {
        branches.push(BranchOut {
            label: "equilibrium".into(),
            panel: "equilibrium",
            points: d
                .equilibrium
                .iter()
                .map(|p| [p.q, p.y[0], f64::from(u8::from(p.stable))])
                .collect(),
            special: d
                .equilibrium
                .iter()
                .filter(|p| p.label == Some(Special::Hopf))
                .map(|p| SpecialOut {
                    kind: Special::Hopf.to_string(),
                    x: p.q,
                    y: p.y[0],
                })
                .collect(),
        });
    }
    let to_branch =
        |label: &str, panel: &'static str, pts: &[poppet::orbits::OrbitPoint]| BranchOut {
            label: label.into(),
            panel,
            points: pts
                .iter()
                .map(|p| [p.param, p.amplitude, f64::from(u8::from(p.stable))])
                .collect(),
            special: pts
                .iter()
                .filter_map(|p| {
                    let l = p.label?;
                    (l != Special::Boundary).then(|| SpecialOut {
                        kind: l.to_string(),
                        x: p.param,
                        y: p.amplitude,
                    })
                })
                .collect(),
        };
    if !d.smooth.is_empty() {
        branches.push(to_branch("smooth cycle (max lift)", "smooth", &d.smooth));
    }
    if let Some((k, pts)) = &d.impacting {
        let label = format!(
            "impacting orbit, {k} impact{}",
            if *k == 1 { "" } else { "s" }
        );
        branches.push(to_branch(&label, "impacting", pts));
    }
    if let Some((k, pts)) = &d.doubled {
        let label = format!("doubled orbit, {k} impacts");
        branches.push(to_branch(&label, "impacting", pts));
    }
    let warnings = d
        .failures
        .iter()
        .map(|f| format!("no {} ({})", f.part.name(), f.error))
        .collect();
    Ok(DiagramResp {
        cloud_max,
        cloud_impact,
        branches,
        warnings,
        wall_ms: clock.elapsed().as_secs_f64() * 1e3,
    })
}

/// `POST /api/units`: a physical valve file's text.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitsReq {
    /// The valve file (TOML with units).
    pub toml: String,
}

/// The answer to `/api/units`.
#[derive(Debug, Clone, Serialize)]
pub struct UnitsResp {
    /// Dimensionless parameters.
    pub kappa: f64,
    /// δ.
    pub delta: f64,
    /// β.
    pub beta: f64,
    /// q.
    pub q: f64,
    /// r.
    pub r: f64,
    /// The upper lift stop (0: none).
    pub lift_max: f64,
    /// Restitution at the upper stop (none: the seat's).
    pub r_stop: Option<f64>,
    /// Lift-dependent area coefficients `[a1, a2]` (none: constant area).
    pub area: Option<[f64; 2]>,
    /// Lift-dependent discharge coefficients `[c1, c2]` (none: constant).
    pub discharge: Option<[f64; 2]>,
    /// mm per unit of y1.
    pub lift_mm: f64,
    /// bar per unit of y3 (and of δ).
    pub pressure_bar: f64,
    /// ms per unit of time.
    pub time_ms: f64,
    /// m/s per unit of y2.
    pub velocity_m_per_s: f64,
    /// l/min per unit of q.
    pub flow_l_per_min: f64,
    /// Hz per unit of angular frequency.
    pub frequency_hz: f64,
    /// The valve's name.
    pub name: Option<String>,
}

/// Converts a physical valve.
pub fn units(req: &UnitsReq) -> ApiResult<UnitsResp> {
    if req.toml.len() > 16_384 {
        return Err(ApiError::bad("valve file longer than 16 KiB"));
    }
    let v: poppet::valve::units::PhysicalValve =
        toml::from_str(&req.toml).map_err(|e| ApiError::bad(toml_line(&req.toml, &e)))?;
    v.validate()?;
    let (p, sc) = v.dimensionless()?;
    Ok(UnitsResp {
        kappa: p.kappa,
        delta: p.delta,
        beta: p.beta,
        q: p.q,
        r: p.r,
        lift_max: p.lift_max.unwrap_or(0.0),
        r_stop: p.r_stop,
        area: p.shape.map(|s| s.area),
        discharge: p.shape.map(|s| s.discharge),
        lift_mm: sc.lift.value() * 1e3,
        pressure_bar: sc.pressure.value() / 1e5,
        time_ms: sc.time.value() * 1e3,
        velocity_m_per_s: sc.velocity.value(),
        flow_l_per_min: sc.flow.value() * 6e4,
        frequency_hz: sc.frequency.value(),
        name: v.name,
    })
}
