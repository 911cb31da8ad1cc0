//! `poppet hopf` (the Hopf point(s) for fixed δ) and `poppet hopf-curve` (the Hopf curve in
//! the (q, δ) plane with its Bautin point, as CSV, JSON and a figure).

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, Table};
use crate::render as figures;
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::cont::Settings;
use poppet::equilibria::hopf::{hopf_points, HopfPoint};
use poppet::equilibria::hopf_curve::hopf_curve;
use poppet::model::Parameters;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// Flags of `poppet hopf`.
#[derive(Args, Debug, Clone)]
pub struct HopfArgs {
    /// Valve parameters (q is ignored: it is swept).
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Smallest flow rate of the sweep.
    #[arg(long, default_value_t = 1e-3)]
    pub q_min: f64,
    /// Largest flow rate of the sweep.
    #[arg(long, default_value_t = 1e3)]
    pub q_max: f64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Flags of `poppet hopf-curve`.
#[derive(Args, Debug, Clone)]
pub struct HopfCurveArgs {
    /// Valve parameters (q is swept; δ is where the curve starts, moved into the range).
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Lower end of the δ range.
    #[arg(long, default_value_t = 0.001, allow_negative_numbers = true)]
    pub delta_min: f64,
    /// Upper end of the δ range.
    #[arg(long, default_value_t = 50.0, allow_negative_numbers = true)]
    pub delta_max: f64,
    /// Largest flow rate followed.
    #[arg(long, default_value_t = 1e4)]
    pub q_max: f64,
    /// Output folder (hopf_curve.csv, summary.json, hopf_curve.png/svg).
    #[arg(long, default_value = "out/hopf-curve")]
    pub out: PathBuf,
    /// Skip the figure.
    #[arg(long)]
    pub no_figures: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn point_json(p: &HopfPoint) -> serde_json::Value {
    json!({"q": p.param("q"), "delta": p.param("delta"), "omega": p.omega, "l1": p.l1,
           "kind": p.kind.name(), "y": p.y})
}

fn check_range(name: &str, lo: f64, hi: f64) -> CliResult<()> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(CliError(format!(
            "{name}: need finite values with min < max, got {lo} and {hi}"
        )));
    }
    Ok(())
}

/// Checks the flags of `poppet hopf`, without computing.
pub fn check_points(a: &HopfArgs) -> CliResult<()> {
    check_range("q range", a.q_min, a.q_max)?;
    a.valve
        .valve()?
        .with_param("q", a.q_min)?
        .with_param("q", a.q_max)?;
    Ok(())
}

/// Checks the flags of `poppet hopf-curve` and its output folder, without computing.
pub fn check_curve(a: &HopfCurveArgs) -> CliResult<()> {
    curve_plan(a)?;
    crate::output::check_writable(&a.out)
}

/// The validated start of the Hopf curve.
fn curve_plan(a: &HopfCurveArgs) -> CliResult<(poppet::valve::Valve, poppet::valve::Valve)> {
    check_range("δ range", a.delta_min, a.delta_max)?;
    if a.delta_min <= 0.0 {
        return Err(CliError(format!("--delta-min {} must be > 0", a.delta_min)));
    }
    if a.delta_max > poppet::valve::model::MAX_DELTA {
        return Err(CliError(format!(
            "--delta-max {} must be at most {:e}",
            a.delta_max,
            poppet::valve::model::MAX_DELTA
        )));
    }
    if !(a.q_max.is_finite() && a.q_max > 0.0 && a.q_max <= poppet::valve::model::MAX_Q) {
        return Err(CliError(format!(
            "--q-max {} must be finite, > 0 and at most {:e}",
            a.q_max,
            poppet::valve::model::MAX_Q
        )));
    }
    let base = a.valve.valve()?;
    let d0 = base.p.delta.clamp(a.delta_min, a.delta_max);
    let start = base.with_param("delta", d0)?.with_param("q", 1e-3)?;
    Ok((base, start))
}

/// Runs `poppet hopf`.
pub fn run_points(a: &HopfArgs) -> CliResult<()> {
    check_points(a)?;
    let valve = a.valve.valve()?.with_param("q", a.q_min)?;
    let settings = Settings::spanning(a.q_min, a.q_max, 0.01);
    let (points, _) = hopf_points(&valve, "q", a.q_max, None, &settings)?;
    let delta = valve.p.delta;
    let mut out = json!({"delta": delta, "q_range": [a.q_min, a.q_max],
                         "points": points.iter().map(point_json).collect::<Vec<_>>()});
    crate::physical::attach(&mut out, &a.valve, |u| {
        json!({"points": points.iter().map(|p| json!({
            "flow_l_per_min": u.l_per_min(p.param("q")),
            "set_pressure_bar": u.bar(p.param("delta")),
            "frequency_hz": u.hz(p.omega),
        })).collect::<Vec<_>>()})
    })?;
    if a.json {
        println!("{out}");
    } else if points.is_empty() {
        println!(
            "no Hopf point for δ = {delta} with q in [{}, {}]",
            a.q_min, a.q_max
        );
    } else {
        for p in &points {
            println!(
                "Hopf point at q = {:.12}, δ = {delta}: ω = {:.9}, l1 = {:.6e} ({})",
                p.param("q"),
                p.omega,
                p.l1,
                p.kind.name()
            );
        }
        if let Some(ph) = out.get("physical") {
            for p in ph["points"].as_array().into_iter().flatten() {
                println!(
                    "  physical: flow {:.4} l/min, set pressure {:.4} bar, frequency {:.4} Hz",
                    p["flow_l_per_min"].as_f64().unwrap_or(f64::NAN),
                    p["set_pressure_bar"].as_f64().unwrap_or(f64::NAN),
                    p["frequency_hz"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
    }
    Ok(())
}

/// Runs `poppet hopf-curve`.
pub fn run_curve(a: &HopfCurveArgs) -> CliResult<()> {
    execute_curve(a, true).map(|_| ())
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute_curve(a: &HopfCurveArgs, print: bool) -> CliResult<serde_json::Value> {
    let (base, start) = curve_plan(a)?;
    prepare_dir(&a.out)?;
    let clock = Instant::now();
    let curve = hopf_curve(
        &start,
        "q",
        "delta",
        (0.0, a.q_max),
        (a.delta_min, a.delta_max),
        &Settings::default(),
    )?;
    let wall = clock.elapsed().as_secs_f64();
    let mut t = Table::create(
        &a.out.join("hopf_curve.csv"),
        &["q", "delta", "y1", "y2", "y3", "omega", "l1", "kind"],
    )?;
    for p in &curve.points {
        t.row([
            p.param("q").to_string(),
            p.param("delta").to_string(),
            p.y[0].to_string(),
            p.y[1].to_string(),
            p.y[2].to_string(),
            p.omega.to_string(),
            p.l1.to_string(),
            p.kind.name().to_string(),
        ])?;
    }
    t.finish()?;
    let pair = |ps: &[(String, f64)]| {
        let get = |n: &str| {
            ps.iter()
                .find(|(k, _)| k == n)
                .map(|v| v.1)
                .unwrap_or(f64::NAN)
        };
        json!({"q": get("q"), "delta": get("delta")})
    };
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": base.param_list().into_iter().filter(|(n, _)| *n != "q" && *n != "delta")
            .collect::<std::collections::BTreeMap<_, _>>(),
        "delta_range": [a.delta_min, a.delta_max], "q_max": a.q_max, "wall_s": wall,
        "points": curve.points.iter().map(point_json).collect::<Vec<_>>(),
        "bautin": curve.bautin.iter().map(|b| json!({"q": b.param("q"), "delta": b.param("delta"), "omega": b.omega})).collect::<Vec<_>>(),
        "ends": curve.ends.iter().map(|ps| pair(ps)).collect::<Vec<_>>(),
        "folds": curve.folds.iter().map(|ps| pair(ps)).collect::<Vec<_>>(),
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if !a.no_figures {
        figures::hopf_curve(&a.out, &base, &curve)?;
    }
    if print && a.json {
        println!("{summary}");
    } else if print {
        println!(
            "Hopf curve: {} points for δ in [{}, {}] in {:.3} s, written to {}",
            curve.points.len(),
            a.delta_min,
            a.delta_max,
            wall,
            a.out.display()
        );
        for b in &curve.bautin {
            println!(
                "  Bautin point at q = {:.9}, δ = {:.9}",
                b.param("q"),
                b.param("delta")
            );
        }
        for e in &curve.ends {
            println!("  end at {}", pair(e));
        }
    }
    Ok(summary)
}
