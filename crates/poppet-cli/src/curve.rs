//! `poppet curve grazing|period-doubling|fold`: a two-parameter curve in (q, δ) started from the
//! special point located by one-parameter continuation at the given δ, as CSV, JSON and a
//! figure with the Hopf curve for reference.

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, Table};
use crate::valve_args::ValveArgs;
use clap::{Args, ValueEnum};
use poppet::model::Parameters;
use poppet::study::Quiet;
use poppet::valve::studies::{CurveKind as LibKind, CurveResult, CurveStudy, Towards};
use poppet_render as figures;
use serde_json::json;
use std::path::PathBuf;

/// Which curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CurveKind {
    /// Where the cycle born at the Hopf point grazes the seat.
    Grazing,
    /// Where the attracting impacting orbit (at the given q, δ) doubles its period.
    PeriodDoubling,
    /// Where sticking ends (chatter accumulating exactly at release), located at 40 values of
    /// δ: a curve of located points, since past it the accumulation point no longer exists.
    StickingOnset,
    /// Where smooth cycles fold (multiplier +1): the fold of the branch from the Hopf point
    /// at the given δ (subcritical side of the Bautin point, where the small unstable cycle
    /// meets the large stable one).
    Fold,
}

/// Flags of `poppet curve`.
#[derive(Args, Debug, Clone)]
pub struct CurveArgs {
    /// The curve.
    #[arg(value_enum)]
    pub kind: CurveKind,
    /// Valve parameters: δ is where the curve starts; q is the attracting orbit's flow for
    /// period-doubling curves.
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Where the curve starts: `hopf` (the cycle born at the Hopf point at δ: grazing and
    /// fold curves), `orbit` (the attracting orbit at q, δ: period-doubling curves), or a
    /// point `Q,DELTA` (sets q and δ for either). Default: the one that fits the curve.
    #[arg(long, value_name = "LABEL|Q,DELTA")]
    pub from: Option<String>,
    /// Look for the period doubling towards smaller (down) or larger (up) q.
    #[arg(long, default_value = "down")]
    pub direction: String,
    /// Lower end of the δ range.
    #[arg(long, default_value_t = CurveStudy::DEFAULT_DELTA_RANGE.0, allow_negative_numbers = true)]
    pub delta_min: f64,
    /// Upper end of the δ range.
    #[arg(long, default_value_t = CurveStudy::DEFAULT_DELTA_RANGE.1, allow_negative_numbers = true)]
    pub delta_max: f64,
    /// Integration tolerance.
    #[arg(long, default_value_t = CurveStudy::DEFAULT_TOL)]
    pub tol: f64,
    /// Output folder (curve.csv, summary.json, curve.png/svg).
    #[arg(long, default_value = "out/curve")]
    pub out: PathBuf,
    /// Skip the figure.
    #[arg(long)]
    pub no_figures: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Checks the flags, the study and the output folder, without computing.
pub fn check(a: &CurveArgs) -> CliResult<()> {
    plan(a)?;
    crate::output::check_writable(&a.out)
}

/// Runs `poppet curve`.
pub fn run(a: &CurveArgs) -> CliResult<()> {
    let (valve, study) = plan(a)?;
    let clock = std::time::Instant::now();
    let r = study.compute(&valve, &Quiet)?;
    finish(a, &valve, &r, clock.elapsed().as_secs_f64())
}

/// The validated start and study.
fn plan(a: &CurveArgs) -> CliResult<(poppet::valve::Valve, CurveStudy)> {
    let mut valve = a.valve.valve()?;
    match a.from.as_deref().map(str::trim) {
        None => {}
        Some("hopf") if matches!(a.kind, CurveKind::Grazing | CurveKind::Fold) => {}
        Some("orbit") if a.kind == CurveKind::PeriodDoubling => {}
        Some(l @ ("hopf" | "orbit")) => {
            return Err(CliError(format!(
                "--from {l} does not start a {} curve (grazing and fold curves start from hopf, period-doubling curves from orbit)",
                match a.kind {
                    CurveKind::Grazing => "grazing",
                    CurveKind::PeriodDoubling => "period-doubling",
                    CurveKind::Fold => "fold",
                    CurveKind::StickingOnset => "sticking-onset",
                }
            )))
        }
        Some(point) => {
            let parts: Vec<&str> = point.split(',').map(str::trim).collect();
            let bad = || {
                CliError(format!(
                    "--from '{point}': give hopf, orbit or a point Q,DELTA"
                ))
            };
            if parts.len() != 2 {
                return Err(bad());
            }
            let q: f64 = parts[0].parse().map_err(|_| bad())?;
            let d: f64 = parts[1].parse().map_err(|_| bad())?;
            valve = valve.with_param("q", q)?.with_param("delta", d)?;
        }
    }
    let towards = match a.direction.as_str() {
        "down" => Towards::Down,
        "up" => Towards::Up,
        d => {
            return Err(CliError(format!("--direction {d}: choose down or up")));
        }
    };
    let kind = match a.kind {
        CurveKind::Grazing => LibKind::Grazing,
        CurveKind::PeriodDoubling => LibKind::PeriodDoubling,
        CurveKind::Fold => LibKind::Fold,
        CurveKind::StickingOnset => LibKind::StickingOnset,
    };
    let study = CurveStudy {
        towards,
        tol: a.tol,
        with_hopf_curve: !a.no_figures && kind != LibKind::StickingOnset,
        ..CurveStudy::new(kind, (a.delta_min, a.delta_max))
    };
    study.validate(&valve)?;
    Ok((valve, study))
}

/// Writes a curve (CSV, summary, figure) and prints its line.
fn finish(
    a: &CurveArgs,
    valve: &poppet::valve::Valve,
    r: &CurveResult,
    wall: f64,
) -> CliResult<()> {
    let c = &r.points;
    let name = r.study.kind.special().name();
    prepare_dir(&a.out)?;
    let mut t = Table::create(&a.out.join("curve.csv"), &["q", "delta", "label"])?;
    for p in c {
        t.row([
            p.p1.to_string(),
            p.p2.to_string(),
            p.label.map(|l| l.to_string()).unwrap_or_default(),
        ])?;
    }
    t.finish()?;
    let special: Vec<serde_json::Value> = c
        .iter()
        .filter_map(|p| {
            p.label
                .as_ref()
                .map(|l| json!({"kind": l, "q": p.p1, "delta": p.p2}))
        })
        .collect();
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "study": r.study,
        "parameters": valve.param_list().into_iter().collect::<std::collections::BTreeMap<_, _>>(),
        "kind": name, "delta_range": [a.delta_min, a.delta_max], "wall_s": wall,
        "points": c.iter().map(|p| json!({"q": p.p1, "delta": p.p2})).collect::<Vec<_>>(),
        "special": special,
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if !a.no_figures {
        figures::curves(&a.out, name, c, r.hopf.as_ref())?;
    }
    if a.json {
        println!("{summary}");
    } else {
        println!(
            "{name} curve: {} points for δ in [{}, {}] in {wall:.2} s, written to {}",
            c.len(),
            a.delta_min,
            a.delta_max,
            a.out.display()
        );
    }
    Ok(())
}
