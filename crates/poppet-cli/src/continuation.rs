//! `poppet continue`: a branch of periodic orbits in one parameter, from the Hopf point (the
//! small cycle it gives birth to) or from the attracting orbit, with located special points,
//! written as CSV and JSON with the one-parameter bifurcation diagram.

use crate::error::{CliError, CliResult};
use crate::figures;
use crate::output::{prepare_dir, Table};
use crate::valve_args::ValveArgs;
use clap::{Args, ValueEnum};
use poppet::cont::Settings;
use poppet::equilibria;
use poppet::model::Parameters;
use poppet::orbits::branch::{impacting_from_grazing, switch_at_period_doubling};
use poppet::orbits::{attracting_orbit, continue_orbit, OrbitKind, Section};
use poppet::sim::SimOptions;
use poppet::sweep::WindowSettings;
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
    #[arg(long, default_value_t = 1e-10)]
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

/// Runs `poppet continue`.
pub fn run(a: &ContinueArgs) -> CliResult<()> {
    let valve = a.valve.valve()?;
    valve.param(&a.param)?;
    if a.from == From::Orbit && a.to.is_none() {
        return Err(CliError("--to is needed with --from orbit".into()));
    }
    if let Some(to) = a.to {
        if !to.is_finite() {
            return Err(CliError(format!("--to {to} must be finite")));
        }
    }
    if !(a.tol > 0.0 && a.tol < 1.0) {
        return Err(CliError(format!("--tol {} must lie in (0, 1)", a.tol)));
    }
    let o = SimOptions::at_tolerance(a.tol);
    let mut settings = Settings {
        step: 0.02,
        max_step: 0.2,
        ..Settings::default()
    };
    for e in a
        .stop_at
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        if !["fold", "period-doubling", "torus", "grazing"].contains(&e) {
            return Err(CliError(format!("--stop-at: unknown event '{e}'")));
        }
        settings.stop_at.push(e.to_string());
    }
    let mut hopf_at = None;
    let mut hopf_branch = None;
    let (start, kind, y0) = match a.from {
        From::Hopf => {
            // The Hopf point is searched from a small value of the parameter upwards; the
            // branch is bounded by --to when given.
            let lo = valve.with_param(&a.param, 1e-3)?;
            let study = poppet::study::HopfCycleStudy {
                tol: a.tol,
                stop_at: settings.stop_at.clone(),
                ..poppet::study::HopfCycleStudy::new(&a.param, 1e4, a.to)
            };
            let hc = study.compute(&lo, &poppet::study::Quiet)?;
            let h = &hc.hopf;
            let m = valve.with_param(&a.param, h.param(&a.param))?;
            hopf_at = Some((m.p.q, m.p.delta, 2.0 * std::f64::consts::PI / h.omega));
            let first = hc
                .points
                .first()
                .ok_or_else(|| CliError("the branch from the Hopf point has no point".into()))?;
            let m1 = valve.with_param(&a.param, first.param)?;
            let y = [first.state[0], first.state[1], first.state[2]];
            hopf_branch = Some(hc);
            (m1, OrbitKind::Smooth, y)
        }
        From::Orbit => {
            let orb = attracting_orbit(
                &valve,
                [0.1, 0.0, valve.p.delta],
                &o,
                &WindowSettings::default(),
            )?;
            if orb.sticks {
                return run_sticking(a, &valve, &o);
            }
            let kind = match orb.section {
                Section::Impact => OrbitKind::Impacting(orb.impacts_per_period),
                Section::Maximum => OrbitKind::Smooth,
            };
            (valve, kind, [orb.point[0], orb.point[1], orb.point[2]])
        }
    };
    prepare_dir(&a.out)?;
    let clock = std::time::Instant::now();
    let to = a.to.unwrap_or(f64::NAN);
    let b = match hopf_branch {
        Some(hc) => poppet::orbits::OrbitBranch {
            points: hc.points,
            stop: hc.stop,
        },
        None => poppet::orbits::branch::continue_orbit_to(
            &start, kind, &y0, &a.param, to, &o, &settings,
        )?,
    };
    let (branch, stop) = (b.points, b.stop);
    let wall = clock.elapsed().as_secs_f64();
    let impacts = match kind {
        OrbitKind::Impacting(m) => m,
        OrbitKind::Smooth => 0,
    };
    let mut t = branch_table(a)?;
    let mut special = Vec::new();
    for p in &branch {
        let mu = |i: usize, k: usize| {
            p.multipliers
                .get(i)
                .map(|m| m[k].to_string())
                .unwrap_or_default()
        };
        let min_y1 = if kind == OrbitKind::Smooth {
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
            p.label.clone().unwrap_or_default(),
        ])?;
        if let Some(l) = &p.label {
            let m = start.with_param(&a.param, p.param)?;
            special.push(json!({"kind": l, "q": m.p.q, "delta": m.p.delta, a.param.as_str(): p.param, "period": p.period}));
        }
    }
    t.finish()?;
    if let Some((q, delta, period)) = hopf_at {
        // The Hopf point itself: the period is 2π/ω there.
        special.insert(
            0,
            json!({"kind": "hopf", "q": q, "delta": delta, "period": period}),
        );
    }
    let mut doubled_special = Vec::new();
    if a.switch {
        let pd = branch
            .iter()
            .find(|p| p.label.as_deref() == Some("period-doubling"));
        match (kind, pd) {
            (OrbitKind::Impacting(m), Some(pd)) => {
                let (m2, y2) = switch_at_period_doubling(&start, pd, m, &a.param, 0.02, &o)?;
                let d = continue_orbit(
                    &m2,
                    OrbitKind::Impacting(2 * m),
                    &y2,
                    &a.param,
                    to,
                    &o,
                    &settings,
                )?;
                doubled_special =
                    write_orbit_table(&a.out.join("branch-doubled.csv"), a, &m2, &d, 2 * m)?;
            }
            (OrbitKind::Smooth, Some(_)) => {
                return Err(CliError(
                    "--switch: branch switching is implemented for impacting orbits only".into(),
                ))
            }
            (_, None) => {
                return Err(CliError(
                    "--switch: no period doubling on this branch".into(),
                ))
            }
        }
    }
    let mut impacting_special = Vec::new();
    let mut impacting_branch = None;
    if a.through_grazing {
        let g = branch
            .iter()
            .find(|p| p.label.as_deref() == Some("grazing"));
        match (kind, g) {
            (OrbitKind::Smooth, Some(g)) => {
                let Some(to) = a.to else {
                    return Err(CliError(
                        "--through-grazing needs --to (where the impacting branch ends)".into(),
                    ));
                };
                let b = impacting_from_grazing(&start, g, &a.param, to, &o, &settings)?;
                impacting_special =
                    write_orbit_table(&a.out.join("branch-impacting.csv"), a, &start, &b, 1)?;
                impacting_branch = Some(b);
            }
            _ => {
                return Err(CliError(
                    "--through-grazing: this branch has no grazing point of a smooth cycle".into(),
                ))
            }
        }
    }
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": start.param_list().into_iter().collect::<std::collections::BTreeMap<_, _>>(),
        "from": format!("{:?}", a.from).to_lowercase(), "param": a.param, "to": a.to,
        "kind": kind, "points": branch.len(), "stop": stop, "special": special, "doubled_special": doubled_special,
        "impacting_special": impacting_special,
        "wall_s": wall,
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if !a.no_figures {
        let lo = branch.iter().map(|p| p.param).fold(f64::INFINITY, f64::min);
        let hi = branch
            .iter()
            .map(|p| p.param)
            .fold(f64::NEG_INFINITY, f64::max);
        let eq = if a.param == "q" && lo.is_finite() && hi > lo {
            let m = start.with_param("q", lo.max(1e-3))?;
            equilibria::branch(
                &m,
                "q",
                hi * 1.1,
                None,
                &Settings {
                    max_step: (hi - lo) / 30.0,
                    ..Settings::default()
                },
            )
            .ok()
        } else {
            None
        };
        figures::branch_diagram(&a.out, &a.param, &branch, eq.as_ref())?;
        if let Some(imp) = &impacting_branch {
            through_grazing_figure(a, &start, &branch, imp, eq.as_ref())?;
        }
    }
    if a.json {
        println!("{summary}");
    } else {
        println!(
            "{} orbits in {wall:.2} s, written to {}",
            branch.len(),
            a.out.display()
        );
        for s in &special {
            println!("  {s}");
        }
    }
    Ok(())
}

/// `poppet continue` for an orbit with sticking: one release-to-release cycle per value.
fn run_sticking(a: &ContinueArgs, valve: &poppet::model::Valve, o: &SimOptions) -> CliResult<()> {
    use poppet::orbits::sticking::continue_sticking;
    prepare_dir(&a.out)?;
    let clock = std::time::Instant::now();
    let release = |m: &poppet::model::Valve| [0.0, 0.0, m.p.delta];
    let to =
        a.to.ok_or_else(|| CliError("--to is needed with --from orbit".into()))?;
    let branch = continue_sticking(valve, &a.param, to, 100, &release, o, 1e4)?;
    let wall = clock.elapsed().as_secs_f64();
    let mut t = branch_table(a)?;
    let mut special = Vec::new();
    for p in &branch {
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
            p.label.clone().unwrap_or_default(),
        ])?;
        if let Some(l) = &p.label {
            let m = valve.with_param(&a.param, p.param)?;
            special.push(json!({"kind": l, "q": m.p.q, "delta": m.p.delta, "period": p.period}));
        }
    }
    t.finish()?;
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": valve.param_list().into_iter().collect::<std::collections::BTreeMap<_, _>>(),
        "from": "orbit", "param": a.param, "to": to, "kind": "sticking",
        "points": branch.len(), "special": special, "wall_s": wall,
        "note": "orbits with sticking all leave from the release point: the section map is constant, multipliers 0",
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if a.json {
        println!("{summary}");
    } else {
        println!(
            "{} orbits with sticking in {wall:.2} s, written to {}",
            branch.len(),
            a.out.display()
        );
        for s in &special {
            println!("  {s}");
        }
    }
    Ok(())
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
/// multipliers, stability, label) and returns its labelled points for the summary.
fn write_orbit_table(
    path: &std::path::Path,
    a: &ContinueArgs,
    model: &poppet::model::Valve,
    points: &[poppet::orbits::OrbitPoint],
    impacts: usize,
) -> CliResult<Vec<serde_json::Value>> {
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
    let mut special = Vec::new();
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
            p.label.clone().unwrap_or_default(),
        ])?;
        if let Some(l) = &p.label {
            let mm = model.with_param(&a.param, p.param)?;
            special.push(json!({"kind": l, "q": mm.p.q, "delta": mm.p.delta, "period": p.period}));
        }
    }
    t.finish()?;
    Ok(special)
}

/// `branch-through-grazing.{png,svg}`: the smooth cycle (with the equilibrium) and the
/// impacting orbit born at its grazing point, in the two panels of a bifurcation diagram.
fn through_grazing_figure(
    a: &ContinueArgs,
    model: &poppet::model::Valve,
    smooth: &[poppet::orbits::OrbitPoint],
    impacting: &[poppet::orbits::OrbitPoint],
    eq: Option<&poppet::cont::Branch>,
) -> CliResult<()> {
    use crate::report::diagram::{self, Curve, Diagram, Mark};
    use plotters::style::RGBColor;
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
    // The equilibrium over the whole range of both branches (the one passed in covers the
    // smooth branch only).
    let wide = (a.param == "q" && hi > lo)
        .then(|| {
            equilibria::branch(
                &model.with_param("q", lo.max(1e-3)).ok()?,
                "q",
                hi * 1.1,
                None,
                &Settings {
                    max_step: (hi - lo) / 30.0,
                    ..Settings::default()
                },
            )
            .ok()
        })
        .flatten();
    if let Some(b) = wide.as_ref().or(eq) {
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
            let l = p.label.as_deref()?;
            (l != "boundary").then(|| Mark {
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
    )
}
