//! `poppet hopf` (the Hopf point(s) for fixed δ) and `poppet hopf-curve` (the Hopf curve in
//! the (q, δ) plane with its Bautin point, as CSV, JSON and a figure).

use crate::error::CliResult;
use crate::output::{prepare_dir, Table};
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::equilibria::hopf::HopfPoint;
use poppet::equilibria::hopf_curve::HopfCurve;
use poppet::model::Parameters;
use poppet::valve::studies::{HopfCurveStudy, HopfScan};
use poppet_render as figures;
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
    #[arg(long, default_value_t = HopfScan::DEFAULT.q_min)]
    pub q_min: f64,
    /// Largest flow rate of the sweep.
    #[arg(long, default_value_t = HopfScan::DEFAULT.q_max)]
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
    #[arg(long, default_value_t = HopfCurveStudy::DEFAULT.delta_min, allow_negative_numbers = true)]
    pub delta_min: f64,
    /// Upper end of the δ range.
    #[arg(long, default_value_t = HopfCurveStudy::DEFAULT.delta_max, allow_negative_numbers = true)]
    pub delta_max: f64,
    /// Largest flow rate followed.
    #[arg(long, default_value_t = HopfCurveStudy::DEFAULT.q_max)]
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

fn scan(a: &HopfArgs) -> HopfScan {
    HopfScan {
        q_min: a.q_min,
        q_max: a.q_max,
    }
}

fn curve_study(a: &HopfCurveArgs) -> HopfCurveStudy {
    HopfCurveStudy {
        delta_min: a.delta_min,
        delta_max: a.delta_max,
        q_max: a.q_max,
    }
}

pub fn check_points(a: &HopfArgs) -> CliResult<()> {
    scan(a).validate(&a.valve.valve()?)?;
    Ok(())
}

pub fn check_curve(a: &HopfCurveArgs) -> CliResult<()> {
    curve_study(a).start(&a.valve.valve()?)?;
    crate::output::check_writable(&a.out)
}

pub fn run_points(a: &HopfArgs) -> CliResult<()> {
    let valve = a.valve.valve()?;
    let points = scan(a).compute(&valve)?;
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

/// Writes a computed Hopf curve into `out` (`hopf_curve.csv`, the figure) and returns its
/// summary (without the physical block).
pub fn write_curve(
    out: &std::path::Path,
    base: &poppet::valve::Valve,
    study: &HopfCurveStudy,
    curve: &HopfCurve,
    wall: f64,
    figures: bool,
) -> CliResult<serde_json::Value> {
    prepare_dir(out)?;
    let mut t = Table::create(
        &out.join("hopf_curve.csv"),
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
    let summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": base.param_list().into_iter().filter(|(n, _)| *n != "q" && *n != "delta")
            .collect::<std::collections::BTreeMap<_, _>>(),
        "delta_range": [study.delta_min, study.delta_max], "q_max": study.q_max, "wall_s": wall,
        "points": curve.points.iter().map(point_json).collect::<Vec<_>>(),
        "bautin": curve.bautin.iter().map(|b| json!({"q": b.param("q"), "delta": b.param("delta"), "omega": b.omega})).collect::<Vec<_>>(),
        "ends": curve.ends.iter().map(|ps| pair(ps)).collect::<Vec<_>>(),
        "folds": curve.folds.iter().map(|ps| pair(ps)).collect::<Vec<_>>(),
    });
    if figures {
        figures::hopf_curve(out, base, curve)?;
    }
    Ok(summary)
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute_curve(a: &HopfCurveArgs, print: bool) -> CliResult<serde_json::Value> {
    let base = a.valve.valve()?;
    let study = curve_study(a);
    study.start(&base)?;
    let clock = Instant::now();
    let curve = study.compute(&base)?;
    let wall = clock.elapsed().as_secs_f64();
    let mut summary = write_curve(&a.out, &base, &study, &curve, wall, !a.no_figures)?;
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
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
        for e in summary["ends"].as_array().into_iter().flatten() {
            println!("  end at {e}");
        }
    }
    Ok(summary)
}
