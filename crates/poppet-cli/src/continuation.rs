//! `poppet continue`: a branch of periodic orbits in one parameter, from the Hopf point (the
//! small cycle it gives birth to) or from the attracting orbit, with located special points,
//! written as CSV and JSON with the one-parameter bifurcation diagram.

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, Table};
use crate::valve_args::ValveArgs;
use clap::{Args, ValueEnum};
use poppet::cont::Special;
use poppet::equilibria;
use poppet::model::Parameters;
use poppet::orbits::OrbitKind;
use poppet::study::Quiet;
use poppet::valve::studies::{BranchFamily, BranchResult, BranchStart, BranchStudy};
use poppet::valve::Valve;
use poppet_render as figures;
use serde_json::json;
use std::path::PathBuf;

/// Where a branch starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum From {
    /// The cycle born at the Hopf point (found by sweeping the parameter).
    Hopf,
    /// The attracting orbit at the given parameters.
    Orbit,
}

/// Flags of `poppet continue`.
#[derive(Args, Debug, Clone)]
pub struct ContinueArgs {
    /// Valve parameters (the start for --from orbit).
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Start from the Hopf cycle or from the attracting orbit.
    #[arg(long, value_enum, default_value_t = From::Orbit)]
    pub from: From,
    /// The continued parameter.
    #[arg(long, default_value = "q")]
    pub param: String,
    /// End value of the parameter (required with --from orbit; with --from hopf the branch
    /// follows the cycle to its grazing whichever way it runs, and --to only bounds it).
    #[arg(long, allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// Also end the branch at these events (comma-separated: fold, period-doubling, torus).
    #[arg(long, default_value = "")]
    pub stop_at: String,
    /// At the first period doubling, switch to the doubled branch and continue it as well
    /// (branch-doubled.csv).
    #[arg(long)]
    pub switch: bool,
    /// At the grazing point of a smooth cycle, go on along the impacting orbit born there
    /// (branch-impacting.csv).
    #[arg(long)]
    pub through_grazing: bool,
    /// Integration tolerance.
    #[arg(long, default_value_t = BranchStudy::DEFAULT_TOL)]
    pub tol: f64,
    /// Output folder (branch.csv, summary.json, branch.png/svg).
    #[arg(long, default_value = "out/continue")]
    pub out: PathBuf,
    /// Skip the figure.
    #[arg(long)]
    pub no_figures: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Parses the flags into the study (checked before any work).
pub fn study(a: &ContinueArgs) -> CliResult<BranchStudy> {
    if a.from == From::Orbit && a.to.is_none() {
        return Err(CliError("--to is needed with --from orbit".into()));
    }
    if let Some(to) = a.to {
        if !to.is_finite() {
            return Err(CliError(format!("--to {to} must be finite")));
        }
    }
    if !(a.tol > 0.0 && a.tol < 1e-3) {
        return Err(CliError(format!("--tol {} must lie in (0, 1e-3)", a.tol)));
    }
    let mut stop_at = Vec::new();
    for e in a
        .stop_at
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let k: Special = e
            .parse()
            .ok()
            .filter(|k| {
                [
                    Special::Fold,
                    Special::PeriodDoubling,
                    Special::Torus,
                    Special::Grazing,
                ]
                .contains(k)
            })
            .ok_or_else(|| {
                CliError(format!(
                    "--stop-at: unknown event '{e}' (one of fold, period-doubling, torus, grazing)"
                ))
            })?;
        stop_at.push(k);
    }
    let start = match a.from {
        From::Hopf => BranchStart::Hopf,
        From::Orbit => BranchStart::Orbit,
    };
    Ok(BranchStudy {
        tol: a.tol,
        stop_at,
        switch: a.switch,
        through_grazing: a.through_grazing,
        with_equilibrium: !a.no_figures,
        ..BranchStudy::new(start, &a.param, a.to)
    })
}

/// Checks the flags, the study and the output folder, without computing.
pub fn check(a: &ContinueArgs) -> CliResult<()> {
    let valve = a.valve.valve()?;
    study(a)?.validate(&valve)?;
    crate::output::check_writable(&a.out)
}

/// Computes the branch of `poppet continue`: the model, the result and the wall time.
pub fn compute(a: &ContinueArgs) -> CliResult<(Valve, BranchResult, f64)> {
    let valve = a.valve.valve()?;
    valve.param(&a.param)?;
    let study = study(a)?;
    study.validate(&valve)?;
    let clock = std::time::Instant::now();
    let r = study.compute(&valve, &Quiet)?;
    Ok((valve, r, clock.elapsed().as_secs_f64()))
}

/// Runs `poppet continue`.
pub fn run(a: &ContinueArgs) -> CliResult<()> {
    let (valve, r, wall) = compute(a)?;
    let summary = write(a, &valve, &r, wall)?;
    if a.json {
        println!("{summary}");
    } else {
        let what = if r.family == BranchFamily::Sticking {
            "orbits with sticking"
        } else {
            "orbits"
        };
        println!(
            "{} {what} in {wall:.2} s, written to {}",
            r.len(),
            a.out.display()
        );
        for s in summary["special"].as_array().into_iter().flatten() {
            println!("  {s}");
        }
    }
    Ok(())
}

/// Writes a computed branch into `--out` (tables, summary, figures) and returns the summary.
pub fn write(
    a: &ContinueArgs,
    valve: &Valve,
    r: &BranchResult,
    wall: f64,
) -> CliResult<serde_json::Value> {
    prepare_dir(&a.out)?;
    // Files of an earlier run in this folder that this run does not write are removed.
    let mut stale: Vec<&str> = Vec::new();
    if r.doubled.is_none() {
        stale.push("branch-doubled.csv");
    }
    if r.impacting.is_none() || a.no_figures {
        stale.extend(["branch-through-grazing.png", "branch-through-grazing.svg"]);
    }
    if r.impacting.is_none() {
        stale.push("branch-impacting.csv");
    }
    if a.no_figures || r.family == BranchFamily::Sticking {
        stale.extend(["branch.png", "branch.svg"]);
    }
    crate::output::remove_stale(&a.out, &stale)?;
    let special = r.special(valve)?;
    let of = |on: &str| -> Vec<serde_json::Value> {
        special
            .iter()
            .filter(|p| p.on == on)
            .map(|p| json!({"kind": p.kind, "q": p.q, "delta": p.delta, a.param.as_str(): p.param, "period": p.period}))
            .collect()
    };
    let parameters: std::collections::BTreeMap<_, _> = r.parameters.iter().copied().collect();
    let mut t = branch_table(a)?;
    if r.family == BranchFamily::Sticking {
        for p in &r.sticking {
            t.row([
                p.param.to_string(),
                p.period.to_string(),
                p.max_position.to_string(),
                "0".into(),
                p.impacts.to_string(),
                "0".into(),
                "0".into(),
                "0".into(),
                "0".into(),
                "true".into(),
                p.label.map(|l| l.to_string()).unwrap_or_default(),
            ])?;
        }
        t.finish()?;
        let mut summary = json!({
            "poppet_version": env!("CARGO_PKG_VERSION"),
            "study": r.study,
            "parameters": parameters,
            "from": "orbit", "param": a.param, "to": a.to, "kind": "sticking",
            "points": r.sticking.len(), "special": of("main"), "wall_s": wall,
            "note": "orbits with sticking all leave from the release point: the section map is constant, multipliers 0",
        });
        crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
        return Ok(summary);
    }
    let impacts = match r.family {
        BranchFamily::Impacting(m) => m,
        _ => 0,
    };
    for p in &r.points {
        let mu = |i: usize, k: usize| {
            p.multipliers
                .get(i)
                .map(|m| m[k].to_string())
                .unwrap_or_default()
        };
        let min_y1 = if r.family == BranchFamily::Smooth {
            p.min_position.to_string()
        } else {
            "0".into()
        };
        t.row([
            p.param.to_string(),
            p.period.to_string(),
            p.amplitude.to_string(),
            min_y1,
            impacts.to_string(),
            mu(0, 0),
            mu(0, 1),
            mu(1, 0),
            mu(1, 1),
            p.stable.to_string(),
            p.label.map(|l| l.to_string()).unwrap_or_default(),
        ])?;
    }
    t.finish()?;
    if let Some(d) = &r.doubled {
        write_orbit_table(&a.out.join("branch-doubled.csv"), a, d, 2 * impacts)?;
    }
    if let Some(b) = &r.impacting {
        write_orbit_table(&a.out.join("branch-impacting.csv"), a, b, 1)?;
    }
    let kind = match r.family {
        BranchFamily::Impacting(m) => OrbitKind::Impacting(m),
        _ => OrbitKind::Smooth,
    };
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "study": r.study,
        "parameters": parameters,
        "from": format!("{:?}", a.from).to_lowercase(), "param": a.param, "to": a.to,
        "kind": kind, "points": r.points.len(), "stop": r.stop, "special": of("main"), "doubled_special": of("doubled"),
        "impacting_special": of("impacting"),
        "wall_s": wall,
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if !a.no_figures {
        figures::branch_diagram(&a.out, &a.param, &r.points, r.equilibrium.as_ref())?;
        if let Some(imp) = &r.impacting {
            through_grazing_figure(a, valve, &r.points, imp, r.equilibrium.as_ref())?;
        }
    }
    Ok(summary)
}

/// `branch.csv` with its header (the continued parameter under its own name).
fn branch_table(a: &ContinueArgs) -> CliResult<Table> {
    Table::create(
        &a.out.join("branch.csv"),
        &[
            a.param.as_str(),
            "period",
            "amplitude",
            "min_y1",
            "impacts_per_period",
            "mu1_re",
            "mu1_im",
            "mu2_re",
            "mu2_im",
            "stable",
            "label",
        ],
    )
}

/// Writes an orbit branch as CSV (parameter, period, amplitude, impacts per period,
/// multipliers, stability, label).
fn write_orbit_table(
    path: &std::path::Path,
    a: &ContinueArgs,
    points: &[poppet::orbits::OrbitPoint],
    impacts: usize,
) -> CliResult<()> {
    let mut t = Table::create(
        path,
        &[
            a.param.as_str(),
            "period",
            "amplitude",
            "impacts_per_period",
            "mu1_re",
            "mu1_im",
            "mu2_re",
            "mu2_im",
            "stable",
            "label",
        ],
    )?;
    for p in points {
        let mu = |i: usize, k: usize| {
            p.multipliers
                .get(i)
                .map(|m| m[k].to_string())
                .unwrap_or_default()
        };
        t.row([
            p.param.to_string(),
            p.period.to_string(),
            p.amplitude.to_string(),
            impacts.to_string(),
            mu(0, 0),
            mu(0, 1),
            mu(1, 0),
            mu(1, 1),
            p.stable.to_string(),
            p.label.map(|l| l.to_string()).unwrap_or_default(),
        ])?;
    }
    t.finish()?;
    Ok(())
}

/// `branch-through-grazing.{png,svg}`: the smooth cycle (with the equilibrium) and the
/// impacting orbit born at its grazing point, in the two panels of a bifurcation diagram.
fn through_grazing_figure(
    a: &ContinueArgs,
    model: &poppet::valve::Valve,
    smooth: &[poppet::orbits::OrbitPoint],
    impacting: &[poppet::orbits::OrbitPoint],
    eq: Option<&poppet::cont::Branch>,
) -> CliResult<()> {
    use poppet_render::diagram::{self, Curve, Diagram, Mark};
    use poppet_render::RGBColor;
    let curve = |label: &str, pts: &[poppet::orbits::OrbitPoint], colour| Curve {
        label: label.into(),
        points: pts
            .iter()
            .map(|p| (p.param, p.amplitude, p.stable))
            .collect(),
        colour,
    };
    let mut top = vec![curve(
        "smooth cycle (max lift)",
        smooth,
        RGBColor(31, 119, 180),
    )];
    let (lo, hi) = smooth
        .iter()
        .chain(impacting)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.param), h.max(p.param))
        });
    if let Some(b) = eq {
        let mut points = Vec::new();
        for p in b.points.iter().filter(|p| p.x[3] >= lo && p.x[3] <= hi) {
            let y = [p.x[0], p.x[1], p.x[2]];
            let stable = model
                .with_param(&a.param, p.x[3])
                .map(|m| equilibria::analyse(&m, &y).stable)
                .unwrap_or(false);
            points.push((p.x[3], p.x[0], stable));
        }
        top.insert(
            0,
            Curve {
                label: "equilibrium".into(),
                points,
                colour: RGBColor(40, 40, 40),
            },
        );
    }
    let bottom = vec![curve(
        "impacting orbit born at grazing",
        impacting,
        RGBColor(214, 39, 40),
    )];
    let marks: Vec<Mark> = smooth
        .iter()
        .map(|p| (p, 0))
        .chain(impacting.iter().map(|p| (p, 1)))
        .filter_map(|(p, panel)| {
            let l = p.label?;
            (l != Special::Boundary).then(|| Mark {
                x: p.param,
                y: p.amplitude,
                label: format!("{l} {:.4}", p.param),
                panel,
            })
        })
        .collect();
    diagram::write(
        &a.out,
        "branch-through-grazing",
        &Diagram {
            param: &a.param,
            cloud_max: &[],
            cloud_impact: &[],
            top: &top,
            bottom: &bottom,
            marks: &marks,
            captions: [
                "the smooth cycle from the Hopf point to grazing (max lift), with the equilibrium",
                "the impacting orbit born at grazing (impact speed)",
            ],
        },
    )?;
    Ok(())
}
