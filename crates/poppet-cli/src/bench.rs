//! `poppet bench`: wall time, events/s and evaluations for the reference cases of the README.

use crate::error::{CliError, CliResult};
use clap::Args;
use poppet::sim::{Discard, SimOptions, Simulator, Stop};
use poppet::valve::{Valve, ValveParams};
use serde_json::json;
use std::time::Instant;

/// Flags of `poppet bench`.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Repetitions of each case (the fastest is reported).
    #[arg(long, default_value_t = 5)]
    pub repeat: u32,
    /// Print one JSON line per case instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Run only this case (a, b, c, d, e or f).
    #[arg(long)]
    pub case: Option<String>,
    /// Sum every chatter sequence afresh (no reuse of recurring sequences).
    #[arg(long)]
    pub no_chatter_reuse: bool,
    /// Stepper of the free flights (as for `simulate`).
    #[arg(long, value_enum, default_value_t = crate::flags::Flights::Auto)]
    pub flights: crate::flags::Flights,
}

struct Case {
    name: &'static str,
    what: &'static str,
    q: f64,
    delta: f64,
    t_end: f64,
}

const CASES: &[Case] = &[
    Case {
        name: "a",
        what: "impacting periodic motion",
        q: 2.0,
        delta: 10.0,
        t_end: 2000.0,
    },
    Case {
        name: "b",
        what: "chatter with sticking",
        q: 0.1,
        delta: 20.0,
        t_end: 2000.0,
    },
];

/// Case (c): the Hopf curve with l1 over δ ∈ [0.01, 100]; best wall time of `repeat` runs.
fn hopf_curve_case(a: &BenchArgs) -> CliResult<()> {
    use poppet::cont::Settings;
    use poppet::equilibria::hopf_curve::hopf_curve;
    let start = Valve::new(ValveParams {
        q: 1e-3,
        delta: 1.0,
        ..ValveParams::default()
    })?;
    let mut best = f64::INFINITY;
    let mut n = 0;
    for _ in 0..a.repeat.max(1) {
        let clock = Instant::now();
        let c = hopf_curve(
            &start,
            "q",
            "delta",
            (0.0, 1e4),
            (0.01, 100.0),
            &Settings::default(),
        )?;
        best = best.min(clock.elapsed().as_secs_f64());
        n = c.points.len();
    }
    if a.json {
        println!(
            "{}",
            json!({"case": "c", "what": "Hopf curve with l1, delta in [0.01, 100]", "wall_s": best, "points": n})
        );
    } else {
        println!(
            "{:<4} {:<28} {:>10.5} {:>10} points",
            "c", "Hopf curve, δ in [0.01,100]", best, n
        );
    }
    Ok(())
}

/// Case (d): the peer's `w2` brute-force workload: 200 values of q in [0.5, 10], δ = 10, each
/// from (0.1, 0, δ), transient 300 then a window of 200, tolerance 1e-8, in parallel.
fn w2_case(a: &BenchArgs) -> CliResult<()> {
    use poppet::sweep::{attractor, Axis, WindowSettings};
    use rayon::prelude::*;
    let axis = Axis::new("q", 0.5, 10.0, 200)?;
    let w = WindowSettings {
        transient: 300.0,
        window: 200.0,
        ..WindowSettings::default()
    };
    let mut o = SimOptions::at_tolerance(1e-8);
    o.flights = a.flights.method();
    let mut best = f64::INFINITY;
    let mut impacts = 0;
    for _ in 0..a.repeat.max(1) {
        let clock = Instant::now();
        let r: Result<Vec<usize>, poppet::Error> = (0..axis.n)
            .into_par_iter()
            .map(|i| {
                let v = Valve::new(ValveParams {
                    q: axis.value(i),
                    delta: 10.0,
                    ..ValveParams::default()
                })?;
                Ok(attractor(&v, [0.1, 0.0, 10.0], &o, &w)?.impacts)
            })
            .collect();
        best = best.min(clock.elapsed().as_secs_f64());
        impacts = r?.iter().sum();
    }
    let threads = rayon::current_num_threads();
    if a.json {
        println!(
            "{}",
            json!({"case": "d", "what": "peer w2: 200 q values, t = 500, window 200", "wall_s": best, "threads": threads, "window_impacts": impacts})
        );
    } else {
        println!(
            "{:<4} {:<28} {:>10.5} {:>10} threads, {impacts} impacts in windows",
            "d", "w2 sweep, 200 q values", best, threads
        );
    }
    Ok(())
}

/// Case (e): chatter geometry at q = 0.1, δ = 10: pre-images up to k = 5 and a 400 × 400 basin
/// grid on the impact section, in parallel.
fn geometry_case(a: &BenchArgs) -> CliResult<()> {
    use poppet::valve::geometry::basins::fate;
    use poppet::valve::geometry::preimages::{preimages, PreimageSettings};
    use rayon::prelude::*;
    let v = Valve::new(ValveParams {
        q: 0.1,
        delta: 10.0,
        ..ValveParams::default()
    })?;
    let clock = Instant::now();
    let pts = preimages(&v, &PreimageSettings::for_delta(10.0))?;
    let pre = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let n = 400;
    let fates: Result<Vec<_>, poppet::Error> = (0..n * n)
        .into_par_iter()
        .map(|idx| {
            let (i, j) = (idx / n, idx % n);
            let y2 = -0.7 + (0.7 - 0.002) * i as f64 / (n - 1) as f64;
            let y3 = 7.0 + 3.0 * j as f64 / (n - 1) as f64;
            fate(&v, y2, y3, 1e-10)
        })
        .collect();
    fates?;
    let basins = clock.elapsed().as_secs_f64();
    if a.json {
        println!(
            "{}",
            json!({"case": "e", "what": "pre-images k <= 5 and 400 x 400 basins", "preimages_s": pre, "basins_s": basins, "wall_s": pre + basins, "preimage_points": pts.len()})
        );
    } else {
        println!(
            "{:<4} {:<28} {:>10.3} s ({pre:.2} s pre-images, {basins:.2} s basins)",
            "e",
            "chatter geometry",
            pre + basins
        );
    }
    Ok(())
}

/// Case (f): the whole period-1 impacting branch at δ = 10, from the attracting orbit at
/// q = 2 up to its grazing end and down to q = 0.3 (through both period doublings), with
/// multipliers and located special points; best wall time of `repeat` runs.
fn branch_case(a: &BenchArgs) -> CliResult<()> {
    use poppet::cont::Settings;
    use poppet::orbits::{attracting_orbit, continue_orbit, OrbitKind};
    use poppet::sweep::WindowSettings;
    let v = Valve::new(ValveParams {
        q: 2.0,
        delta: 10.0,
        ..ValveParams::default()
    })?;
    let o = SimOptions::at_tolerance(1e-10);
    let settings = Settings {
        step: 0.02,
        max_step: 0.2,
        ..Settings::default()
    };
    let (mut best, mut points, mut special) = (f64::INFINITY, 0, Vec::new());
    for _ in 0..a.repeat.max(1) {
        let clock = Instant::now();
        let orb = attracting_orbit(&v, [0.1, 0.0, 10.0], &o, &WindowSettings::default())?;
        let y0 = [orb.point[0], orb.point[1], orb.point[2]];
        let up = continue_orbit(&v, OrbitKind::Impacting(1), &y0, "q", 10.0, &o, &settings)?;
        let down = continue_orbit(&v, OrbitKind::Impacting(1), &y0, "q", 0.3, &o, &settings)?;
        best = best.min(clock.elapsed().as_secs_f64());
        points = up.len() + down.len();
        special = up
            .iter()
            .chain(&down)
            .filter_map(|p| Some(format!("{} {:.6}", p.label?, p.param)))
            .collect();
    }
    if a.json {
        println!(
            "{}",
            json!({"case": "f", "what": "period-1 impacting branch, delta = 10", "wall_s": best, "points": points, "special": special})
        );
    } else {
        println!(
            "{:<4} {:<28} {:>10.3} s, {points} orbits: {}",
            "f",
            "period-1 impacting branch",
            best,
            special.join(", ")
        );
    }
    Ok(())
}

/// Checks the flags, without running.
pub fn check(a: &BenchArgs) -> CliResult<()> {
    if let Some(c) = a.case.as_deref() {
        if !["a", "b", "c", "d", "e", "f"].contains(&c) {
            return Err(CliError(format!(
                "--case {c}: choose one of a, b, c, d, e, f"
            )));
        }
    }
    if a.repeat == 0 {
        return Err(CliError("--repeat 0: run each case at least once".into()));
    }
    Ok(())
}

/// Runs the benchmark cases.
pub fn run(a: &BenchArgs) -> CliResult<()> {
    check(a)?;
    if !a.json {
        println!(
            "{:<4} {:<28} {:>10} {:>10} {:>9} {:>9} {:>12} {:>12}",
            "case", "what", "wall_s", "nfev", "impacts", "sticks", "events/s", "impacts/s"
        );
    }
    for c in CASES {
        if a.case.as_deref().is_some_and(|n| n != c.name) {
            continue;
        }
        let valve = Valve::new(ValveParams {
            q: c.q,
            delta: c.delta,
            ..ValveParams::default()
        })?;
        let mut opts = SimOptions::at_tolerance(1e-10);
        opts.maxima = false;
        opts.reuse_chatter = !a.no_chatter_reuse;
        opts.flights = a.flights.method();
        let sim = Simulator::new(&valve, opts)?;
        let y0 = [0.1, 0.0, c.delta];
        let mut best = f64::INFINITY;
        let mut stats = None;
        for _ in 0..a.repeat.max(1) {
            let start = Instant::now();
            let s = sim.run(0.0, y0, c.t_end, &mut Discard)?;
            best = best.min(start.elapsed().as_secs_f64());
            if let Stop::Failed(e) = &s.stop {
                return Err(e.clone().into());
            }
            stats = Some(s);
        }
        let Some(s) = stats else { continue };
        let events = s.impacts + s.impacts_summed + s.sticks + s.releases + s.grazes;
        if a.json {
            println!(
                "{}",
                json!({
                    "case": c.name, "what": c.what, "q": c.q, "delta": c.delta,
                    "t_end": c.t_end, "rtol": 1e-10, "atol": 1e-10, "wall_s": best,
                    "nfev": s.nfev, "steps": s.steps, "impacts": s.impacts,
                    "impacts_summed": s.impacts_summed, "sticks": s.sticks,
                    "chatters_reused": s.chatters_reused,
                    "events_per_s": events as f64 / best, "y_end": s.y_end,
                })
            );
        } else {
            println!(
                "{:<4} {:<28} {:>10.5} {:>10} {:>9} {:>9} {:>12.0} {:>12.0}",
                c.name,
                c.what,
                best,
                s.nfev,
                s.impacts,
                s.sticks,
                events as f64 / best,
                s.impacts as f64 / best
            );
        }
    }
    if a.case.as_deref().is_none_or(|n| n == "c") {
        hopf_curve_case(a)?;
    }
    if a.case.as_deref().is_none_or(|n| n == "d") {
        w2_case(a)?;
    }
    if a.case.as_deref().is_none_or(|n| n == "e") {
        geometry_case(a)?;
    }
    if a.case.as_deref().is_none_or(|n| n == "f") {
        branch_case(a)?;
    }
    Ok(())
}
