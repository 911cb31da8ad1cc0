//! The compiled part of the `poppet` Python package: every function parses its arguments,
//! calls the library, and hands the result back (numpy arrays for trajectories, JSON text
//! that the Python layer turns into result objects for the rest). Long calls run on a worker
//! thread with the GIL released; the calling thread checks for Ctrl-C every 50 ms and, on
//! one, stops the worker through the library's cancellation flag.

use numpy::{PyArray1, PyArrayMethods};
use poppet::cont::Special;
use poppet::model::Parameters;
use poppet::sim::{ChatterMode, Event, Observer, Sampling, SimOptions, Stop};
use poppet::study::Deadline;
use poppet::valve::studies::{HopfCurveStudy, HopfScan, OrbitStudy};
use poppet::valve::units::physical::PhysicalValve;
use poppet::valve::{Valve, ValveParams};
use poppet::Error;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Deserialize;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

create_exception!(
    _poppet,
    NoSolution,
    PyException,
    "A valid computation that found no answer (no periodic orbit, no convergence, a budget)."
);

/// A library error as a Python exception: bad input is `ValueError`, a cancelled run
/// `KeyboardInterrupt`, anything else `poppet.NoSolution`.
fn py_err(e: Error) -> PyErr {
    match e {
        Error::Interrupted(_) => PyKeyboardInterrupt::new_err(e.to_string()),
        e if e.is_bad_input() => PyValueError::new_err(e.to_string()),
        e => NoSolution::new_err(e.to_string()),
    }
}

fn bad(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// Runs `work` on a worker thread with the GIL released. Every 50 ms the calling thread
/// checks for signals; on Ctrl-C it raises the flag `work` watches, waits for it to stop and
/// raises `KeyboardInterrupt`.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(Arc<AtomicBool>) -> Result<T, Error> + Send,
) -> PyResult<T> {
    let flag = Arc::new(AtomicBool::new(false));
    let worker_flag = flag.clone();
    let finished = AtomicBool::new(false);
    std::thread::scope(|s| {
        let finished = &finished;
        let handle = s.spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(worker_flag)));
            finished.store(true, Ordering::Release);
            r
        });
        loop {
            // Up to 50 ms without the GIL, waking every 2 ms to see whether the work is done.
            let done = py.detach(|| {
                for _ in 0..25 {
                    if finished.load(Ordering::Acquire) {
                        return true;
                    }
                    std::thread::sleep(Duration::from_millis(2));
                }
                finished.load(Ordering::Acquire)
            });
            if done {
                break;
            }
            if let Err(e) = py.check_signals() {
                flag.store(true, Ordering::Relaxed);
                let _ = py.detach(|| handle.join());
                return Err(e);
            }
        }
        match py.detach(|| handle.join()) {
            Ok(Ok(r)) => r.map_err(py_err),
            _ => Err(PyRuntimeError::new_err(
                "internal error in poppet (please report it)",
            )),
        }
    })
}

/// The valve a call is about: dimensionless parameters over a physical valve's (a TOML text
/// or a JSON object with unit strings), or over the defaults.
#[derive(Deserialize)]
struct Spec {
    #[serde(default)]
    params: BTreeMap<String, f64>,
    #[serde(default)]
    physical: Option<Value>,
    #[serde(default)]
    physical_toml: Option<String>,
}

fn physical_of(spec: &Spec) -> PyResult<Option<PhysicalValve>> {
    let v: Option<PhysicalValve> = match (&spec.physical_toml, &spec.physical) {
        (Some(text), _) => {
            Some(toml::from_str(text).map_err(|e| bad(format!("valve file: {}", e.message())))?)
        }
        (None, Some(v)) => {
            Some(serde_json::from_value(v.clone()).map_err(|e| bad(format!("valve: {e}")))?)
        }
        (None, None) => None,
    };
    if let Some(v) = &v {
        v.validate().map_err(py_err)?;
    }
    Ok(v)
}

fn valve_of(spec: &str) -> PyResult<(Valve, Option<PhysicalValve>)> {
    let spec: Spec = serde_json::from_str(spec).map_err(|e| bad(format!("valve: {e}")))?;
    let physical = physical_of(&spec)?;
    let base = match &physical {
        Some(p) => p.dimensionless().map_err(py_err)?.0,
        None => ValveParams::default(),
    };
    let mut v = Valve::new(base).map_err(py_err)?;
    for (k, x) in &spec.params {
        v = v.with_param(k, *x).map_err(py_err)?;
    }
    Ok((v, physical))
}

fn to_json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Records a run into flat columns and stops it once `flag` is raised.
struct Columns {
    flag: Arc<AtomicBool>,
    t: Vec<f64>,
    y: Vec<f64>,
    kind: Vec<&'static str>,
    et: Vec<f64>,
    ey: Vec<f64>,
}

impl Observer<3> for Columns {
    fn event(&mut self, e: &Event<3>) {
        let (t, y) = e.time_state();
        self.kind.push(e.kind());
        self.et.push(t);
        self.ey.extend_from_slice(&y);
    }
    fn sample(&mut self, t: f64, y: &[f64; 3]) {
        self.t.push(t);
        self.y.extend_from_slice(y);
    }
    fn stop_requested(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }
}

/// Simulates the valve (see `poppet.simulate`).
#[pyfunction]
#[pyo3(signature = (spec, y0, t_end, rtol, atol, dt, max_steps, resolve_chatter, samples, points_per_step))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    spec: &str,
    y0: Option<[f64; 3]>,
    t_end: f64,
    rtol: f64,
    atol: f64,
    dt: Option<f64>,
    max_steps: u64,
    resolve_chatter: bool,
    samples: bool,
    points_per_step: u32,
) -> PyResult<Bound<'py, PyDict>> {
    let (valve, _) = valve_of(spec)?;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(bad(format!("t_end {t_end} must be finite and > 0")));
    }
    let mut opts = SimOptions::at_tolerance(rtol);
    opts.stepper.atol = atol;
    opts.max_steps = max_steps;
    opts.sampling = match (samples, dt) {
        (false, _) => Sampling::None,
        (true, Some(dt)) => Sampling::Every(dt),
        (true, None) if points_per_step == 1 => Sampling::Steps,
        (true, None) => Sampling::Dense(points_per_step),
    };
    if resolve_chatter {
        opts.chatter = ChatterMode::Resolve;
    }
    // The library's simulation study, as `poppet simulate` runs it.
    let study = poppet::valve::studies::SimulationStudy {
        y0,
        t_end,
        options: opts,
    };
    study.validate(&valve).map_err(py_err)?;
    let y0 = study.start(&valve);
    let (stats, cols) = interruptible(py, |flag| {
        let mut c = Columns {
            flag,
            t: Vec::new(),
            y: Vec::new(),
            kind: Vec::new(),
            et: Vec::new(),
            ey: Vec::new(),
        };
        let stats = study.run_into(&valve, &mut c)?;
        if let Stop::Failed(e @ Error::Interrupted(_)) = &stats.stop {
            return Err(e.clone());
        }
        Ok((stats, c))
    })?;
    let d = PyDict::new(py);
    let n = cols.t.len();
    let m = cols.et.len();
    d.set_item("t", PyArray1::from_vec(py, cols.t))?;
    d.set_item("y", PyArray1::from_vec(py, cols.y).reshape([n, 3])?)?;
    d.set_item("event_kind", cols.kind)?;
    d.set_item("event_t", PyArray1::from_vec(py, cols.et))?;
    d.set_item("event_y", PyArray1::from_vec(py, cols.ey).reshape([m, 3])?)?;
    d.set_item("y_end", PyArray1::from_vec(py, stats.y_end.to_vec()))?;
    let error = match &stats.stop {
        Stop::Failed(e) => Some(e.to_string()),
        _ => None,
    };
    let summary = json!({
        "parameters": valve.param_list().into_iter().collect::<BTreeMap<_, _>>(),
        "y0": y0, "t_end": stats.t_end, "completed": error.is_none(), "error": error,
        "nfev": stats.nfev, "steps": stats.steps, "rejected": stats.rejected,
        "impacts": stats.impacts, "impacts_summed": stats.impacts_summed,
        "grazes": stats.grazes, "chatters": stats.chatters, "sticks": stats.sticks,
        "releases": stats.releases, "maxima": stats.maxima,
        "max_chatter_error": stats.max_chatter_error,
    });
    d.set_item("summary", to_json(&summary)?)?;
    Ok(d)
}

/// The Hopf points of the equilibrium for q in [q_min, q_max] (see `poppet.hopf`).
#[pyfunction]
fn hopf(py: Python<'_>, spec: &str, q_min: f64, q_max: f64) -> PyResult<String> {
    let (valve, _) = valve_of(spec)?;
    let scan = HopfScan { q_min, q_max };
    scan.validate(&valve).map_err(py_err)?;
    let points = interruptible(py, |_| scan.compute(&valve))?;
    let out: Vec<Value> = points
        .iter()
        .map(|p| {
            json!({"q": p.param("q"), "delta": p.param("delta"), "omega": p.omega,
               "l1": p.l1, "kind": p.kind.name(), "y": p.y})
        })
        .collect();
    to_json(&out)
}

/// The Hopf curve in (q, δ) (see `poppet.hopf_curve`).
#[pyfunction]
fn hopf_curve(
    py: Python<'_>,
    spec: &str,
    delta_min: f64,
    delta_max: f64,
    q_max: f64,
) -> PyResult<String> {
    let (valve, _) = valve_of(spec)?;
    let study = HopfCurveStudy {
        delta_min,
        delta_max,
        q_max,
    };
    study.start(&valve).map_err(py_err)?;
    let c = interruptible(py, |_| study.compute(&valve))?;
    let pt = |p: &poppet::equilibria::hopf::HopfPoint| {
        json!({"q": p.param("q"), "delta": p.param("delta"), "omega": p.omega, "l1": p.l1,
           "kind": p.kind.name()})
    };
    to_json(&json!({
        "points": c.points.iter().map(pt).collect::<Vec<_>>(),
        "bautin": c.bautin.iter().map(pt).collect::<Vec<_>>(),
    }))
}

/// The attracting periodic orbit reached from `y0` (see `poppet.orbit`).
#[pyfunction]
fn orbit(
    py: Python<'_>,
    spec: &str,
    y0: Option<[f64; 3]>,
    transient: f64,
    window: f64,
) -> PyResult<String> {
    let (valve, _) = valve_of(spec)?;
    let study = OrbitStudy {
        y0,
        transient,
        window,
    };
    study.plan(&valve).map_err(py_err)?;
    let orb = interruptible(py, |_| study.compute(&valve))?;
    to_json(&json!({
        "q": valve.p.q, "delta": valve.p.delta, "period": orb.period,
        "impacts_per_period": orb.impacts_per_period, "sticks": orb.sticks,
        "multipliers": orb.multipliers, "stable": orb.stable, "point": orb.point,
    }))
}

/// A branch of periodic orbits (see `poppet.continue_orbit`).
#[pyfunction]
#[pyo3(signature = (spec, start, param, to, tol, stop_at, switch, through_grazing))]
#[allow(clippy::too_many_arguments)]
fn continue_orbit(
    py: Python<'_>,
    spec: &str,
    start: &str,
    param: &str,
    to: Option<f64>,
    tol: f64,
    stop_at: Vec<String>,
    switch: bool,
    through_grazing: bool,
) -> PyResult<String> {
    use poppet::valve::studies::{BranchStart, BranchStudy};
    let (valve, _) = valve_of(spec)?;
    let start = match start {
        "hopf" => BranchStart::Hopf,
        "orbit" => BranchStart::Orbit,
        s => return Err(bad(format!("start '{s}': use \"hopf\" or \"orbit\""))),
    };
    let stop_at = stop_at
        .iter()
        .map(|s| s.parse::<Special>().map_err(py_err))
        .collect::<PyResult<Vec<_>>>()?;
    let study = BranchStudy {
        tol,
        stop_at,
        switch,
        through_grazing,
        ..BranchStudy::new(start, param, to)
    };
    study.validate(&valve).map_err(py_err)?;
    let r = interruptible(py, |flag| study.compute(&valve, &Deadline::on(flag)))?;
    let special = r.special(&valve).map_err(py_err)?;
    to_json(&json!({"result": r, "special": special}))
}

/// A brute-force sweep in one parameter (see `poppet.sweep`).
#[pyfunction]
#[pyo3(signature = (spec, param, start, end, n, directions, y0, transient, window, tol))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    spec: &str,
    param: &str,
    start: f64,
    end: f64,
    n: usize,
    directions: Vec<String>,
    y0: Option<[f64; 3]>,
    transient: f64,
    window: f64,
    tol: f64,
) -> PyResult<String> {
    use poppet::sweep::{Direction, WindowSettings};
    use poppet::valve::studies::SweepStudy;
    let (valve, _) = valve_of(spec)?;
    valve.param(param).map_err(py_err)?;
    let dirs = directions
        .iter()
        .map(|d| match d.as_str() {
            "up" => Ok(Direction::Up),
            "down" => Ok(Direction::Down),
            "fresh" => Ok(Direction::Fresh),
            d => Err(bad(format!(
                "direction '{d}': use \"up\", \"down\", \"both\" or \"fresh\""
            ))),
        })
        .collect::<PyResult<Vec<_>>>()?;
    // The library's sweep study, as `poppet sweep` runs it.
    let study = SweepStudy {
        n,
        directions: dirs.clone(),
        y0,
        window: WindowSettings {
            transient,
            window,
            ..WindowSettings::DEFAULT
        },
        tol,
        ..SweepStudy::new(param, start, end)
    };
    study.validate(&valve).map_err(py_err)?;
    let points = interruptible(py, |flag| {
        let control = Deadline::on(flag);
        // Directions run side by side, each on its own thread, each as the study of that
        // direction alone.
        let runs: Vec<Result<Vec<Value>, Error>> = std::thread::scope(|s| {
            let hs: Vec<_> = dirs
                .iter()
                .map(|d| {
                    let (control, valve) = (&control, &valve);
                    let one = SweepStudy {
                        directions: vec![*d],
                        ..study.clone()
                    };
                    s.spawn(move || {
                        let mut out = Vec::new();
                        one.run_each(valve, control, &mut |p| {
                            out.push(json!({"value": p.value, "direction": p.direction.name(),
                                "class": p.attractor.class.name(), "attractor": p.attractor}))
                        })
                        .map(|_| out)
                    })
                })
                .collect();
            hs.into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(Error::NoSolution("internal error in the sweep".into()))
                    })
                })
                .collect()
        });
        let mut all = Vec::new();
        for r in runs {
            all.extend(r?);
        }
        Ok(all)
    })?;
    to_json(&points)
}

/// The brute-force (q, δ) map (see `poppet.map`): the library's map study of the valve, q
/// the slow axis.
#[pyfunction]
#[pyo3(signature = (spec, q, delta, nq, ndelta, tol, probe, transient, window))]
#[allow(clippy::too_many_arguments)]
fn map(
    py: Python<'_>,
    spec: &str,
    q: (f64, f64),
    delta: (f64, f64),
    nq: usize,
    ndelta: usize,
    tol: f64,
    probe: bool,
    transient: f64,
    window: f64,
) -> PyResult<String> {
    use poppet::sweep::{Axis, Grid, WindowSettings};
    use poppet::valve::studies::MapStudy;
    let (valve, _) = valve_of(spec)?;
    let grid = Grid::new(
        Axis::new("q", q.0, q.1, nq).map_err(py_err)?,
        Axis::new("delta", delta.0, delta.1, ndelta).map_err(py_err)?,
    )
    .map_err(py_err)?;
    let study = MapStudy {
        window: WindowSettings {
            transient,
            window,
            ..MapStudy::DEFAULT_WINDOW
        },
        tol,
        ..MapStudy::over(&valve, grid, probe)
    };
    study.validate().map_err(py_err)?;
    let cells = interruptible(py, |flag| {
        let cells = study.compute(&Deadline::on(flag.clone()))?;
        if flag.load(Ordering::Relaxed) {
            return Err(Error::Interrupted("during the map".into()));
        }
        Ok(cells)
    })?;
    let out: Vec<Value> = cells
        .iter()
        .flatten()
        .map(|c| {
            json!({"q": c.at.0, "delta": c.at.1, "class": c.class(),
               "coexistence": c.coexistence(), "index": c.index})
        })
        .collect();
    to_json(&out)
}

/// The stability chart (see `poppet.chart`): the library's chart study, the one `poppet
/// chart` and the explorer run, its map's classes in grid order (δ slow, q fast).
#[pyfunction]
#[pyo3(signature = (spec, q, delta, n, curves, tol))]
fn chart(
    py: Python<'_>,
    spec: &str,
    q: (f64, f64),
    delta: (f64, f64),
    n: usize,
    curves: bool,
    tol: f64,
) -> PyResult<String> {
    use poppet::valve::studies::ChartStudy;
    let (valve, _) = valve_of(spec)?;
    let study = ChartStudy {
        curves,
        curve_tol: tol,
        ..ChartStudy::new(q, delta, n)
    };
    study.validate(&valve).map_err(py_err)?;
    let r = interruptible(py, |flag| {
        let mut none = |_: usize, _: poppet::valve::studies::MapCell| Ok(());
        let r = study.run_into(&valve, &mut none, &Deadline::on(flag.clone()))?;
        if r.interrupted {
            return Err(Error::Interrupted("during the chart".into()));
        }
        Ok(r)
    })?;
    let len = r.map.grid.len();
    let mut v = serde_json::to_value(&r).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    v["q"] = json!((0..n)
        .map(|i| r.map.grid.second.value(i))
        .collect::<Vec<_>>());
    v["delta"] = json!((0..n)
        .map(|i| r.map.grid.first.value(i))
        .collect::<Vec<_>>());
    v["classes"] = json!((0..len)
        .map(|i| r.class(i).unwrap_or("failed"))
        .collect::<Vec<_>>());
    v["coexistence"] = json!(r.classes.coexists);
    v["missing"] = json!(r.missing());
    to_json(&v)
}

/// The library's defaults of every keyword the package exposes, by function (the Python
/// signatures are tested against them).
#[pyfunction]
fn defaults() -> PyResult<String> {
    use poppet::flow::StepperOptions;
    use poppet::sweep::WindowSettings;
    use poppet::valve::studies::geometry as geo;
    use poppet::valve::studies::{BranchStudy, ChartStudy, CheckStudy, MapStudy, Thresholds};
    let st = StepperOptions::default();
    let orbit = OrbitStudy::default();
    let check = CheckStudy::default();
    let th = Thresholds::default();
    to_json(&json!({
        "simulate": {"t_end": poppet::valve::studies::SimulationStudy::DEFAULT_T_END, "rtol": st.rtol,
                     "atol": st.atol, "max_steps": SimOptions::DEFAULT_MAX_STEPS,
                     "points_per_step": Sampling::DEFAULT_POINTS_PER_STEP},
        "hopf": {"q_min": HopfScan::DEFAULT.q_min, "q_max": HopfScan::DEFAULT.q_max},
        "hopf_curve": {"delta_min": HopfCurveStudy::DEFAULT.delta_min,
                       "delta_max": HopfCurveStudy::DEFAULT.delta_max,
                       "q_max": HopfCurveStudy::DEFAULT.q_max},
        "orbit": {"transient": orbit.transient, "window": orbit.window},
        "continue_orbit": {"tol": BranchStudy::DEFAULT_TOL},
        "sweep": {"n": poppet::sweep::sweep1d::DEFAULT_POINTS,
                  "transient": WindowSettings::DEFAULT.transient,
                  "window": WindowSettings::DEFAULT.window,
                  "tol": poppet::sweep::sweep1d::DEFAULT_TOL},
        "map": {"q": ChartStudy::DEFAULT_Q_RANGE, "delta": ChartStudy::DEFAULT_DELTA_RANGE,
                "tol": MapStudy::DEFAULT_TOL, "transient": MapStudy::DEFAULT_WINDOW.transient,
                "window": MapStudy::DEFAULT_WINDOW.window},
        "chart": {"q": ChartStudy::DEFAULT_Q_RANGE, "delta": ChartStudy::DEFAULT_DELTA_RANGE,
                  "n": ChartStudy::DEFAULT_N, "tol": ChartStudy::DEFAULT_CURVE_TOL},
        "preimages": {"k": geo::DEFAULT_ORDER, "samples": geo::DEFAULT_SAMPLES},
        "check": {"points": check.points, "max_overpressure": th.max_overpressure_percent,
                  "blowdown_band": th.blowdown_percent},
    }))
}

/// Pre-images of the grazing set (see `poppet.preimages`).
#[pyfunction]
fn preimages(
    py: Python<'_>,
    spec: &str,
    k: usize,
    y3_max: Option<f64>,
    samples: usize,
    section: &str,
) -> PyResult<String> {
    use poppet::valve::geometry::preimages::{preimages as pre, Section};
    use poppet::valve::studies::geometry::preimage_settings;
    let (valve, _) = valve_of(spec)?;
    let section = match section {
        "impact" => Section::Impact,
        "velocity-zero" => Section::VelocityZero,
        s => {
            return Err(bad(format!(
                "section '{s}': use \"impact\" or \"velocity-zero\""
            )))
        }
    };
    let s = preimage_settings(&valve, k, y3_max, samples, section);
    s.validate(&valve).map_err(py_err)?;
    let pts = interruptible(py, |_| pre(&valve, &s))?;
    to_json(&pts)
}

/// The designer's check of a physical valve (see `poppet.check`).
#[pyfunction]
#[pyo3(signature = (spec, rated_lpm, flow_range, points, lift_limit, max_overpressure, blowdown_band))]
#[allow(clippy::too_many_arguments)]
fn check(
    py: Python<'_>,
    spec: &str,
    rated_lpm: Option<f64>,
    flow_range: Option<(f64, f64)>,
    points: usize,
    lift_limit: Option<f64>,
    max_overpressure: f64,
    blowdown_band: (f64, f64),
) -> PyResult<String> {
    use poppet::valve::studies::{CheckStudy, Thresholds};
    let (valve, physical) = valve_of(spec)?;
    let physical = physical.ok_or_else(|| bad("check needs a physical valve (valve=...)"))?;
    // The keywords' dimensionless overrides, back in the physical valve.
    let physical = physical.with_dimensionless(&valve.p).map_err(py_err)?;
    let study = CheckStudy {
        rated_flow_lpm: rated_lpm,
        flow_range_lpm: flow_range,
        points,
        lift_limit,
        thresholds: Thresholds {
            max_overpressure_percent: max_overpressure,
            blowdown_percent: [blowdown_band.0, blowdown_band.1],
        },
        ..CheckStudy::default()
    };
    study.validate(&physical).map_err(py_err)?;
    let r = interruptible(py, |flag| study.compute(&physical, &Deadline::on(flag)))?;
    to_json(&r)
}

/// The dimensionless parameters and reference scales of a physical valve (see
/// `poppet.units`).
#[pyfunction]
fn units(spec: &str) -> PyResult<String> {
    let spec: Spec = serde_json::from_str(spec).map_err(|e| bad(format!("valve: {e}")))?;
    let v = physical_of(&spec)?.ok_or_else(|| bad("units needs a physical valve"))?;
    let (p, sc) = v.dimensionless().map_err(py_err)?;
    to_json(&json!({
        "dimensionless": {"kappa": p.kappa, "delta": p.delta, "beta": p.beta, "q": p.q, "r": p.r},
        "scales": {
            "lift_m": sc.lift.value(), "pressure_pa": sc.pressure.value(), "time_s": sc.time.value(),
            "velocity_m_per_s": sc.velocity.value(), "flow_m3_per_s": sc.flow.value(),
            "frequency_hz": sc.frequency.value(),
        },
        "set_pressure_pa": v.set_pressure().value(),
    }))
}

/// The compiled core of the `poppet` package.
#[pymodule]
fn _poppet(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NoSolution", m.py().get_type::<NoSolution>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(hopf, m)?)?;
    m.add_function(wrap_pyfunction!(hopf_curve, m)?)?;
    m.add_function(wrap_pyfunction!(orbit, m)?)?;
    m.add_function(wrap_pyfunction!(continue_orbit, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(map, m)?)?;
    m.add_function(wrap_pyfunction!(chart, m)?)?;
    m.add_function(wrap_pyfunction!(preimages, m)?)?;
    m.add_function(wrap_pyfunction!(units, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    m.add("MAX_FILE_BYTES", poppet::valve::units::MAX_FILE_BYTES)?;
    Ok(())
}
