//! `poppet curve grazing|period-doubling|fold`: a two-parameter curve in (q, δ) started from the
//! special point located by one-parameter continuation at the given δ, as CSV, JSON and a
//! figure with the Hopf curve for reference.

use crate::error::{CliError, CliResult};
use crate::figures;
use crate::output::{prepare_dir, Table};
use crate::valve_args::ValveArgs;
use clap::{Args, ValueEnum};
use poppet::cont::Settings;
use poppet::cont::Special;
use poppet::equilibria::hopf_curve::hopf_curve;
use poppet::model::Parameters;
use poppet::orbits::branch::hopf_cycle_grazing;
use poppet::orbits::curves::{curve, Condition, CurvePoint};
use poppet::orbits::{attracting_orbit, continue_orbit, OrbitKind, Section};
use poppet::sim::SimOptions;
use poppet::sweep::WindowSettings;
use serde_json::json;
use std::path::PathBuf;

/// The largest δ a curve may run to (the chart's curves grow like δ^{3/2} in q; beyond this
/// a run would take minutes without telling anything new).
const MAX_DELTA: f64 = 1e4;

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
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub delta_min: f64,
    /// Upper end of the δ range.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub delta_max: f64,
    /// Integration tolerance.
    #[arg(long, default_value_t = 1e-10)]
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

/// Runs `poppet curve`.
pub fn run(a: &CurveArgs) -> CliResult<()> {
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
    let valve = valve;
    let d0 = valve.p.delta;
    if !["down", "up"].contains(&a.direction.as_str()) {
        return Err(CliError(format!(
            "--direction {}: choose down or up",
            a.direction
        )));
    }
    if !(a.delta_min.is_finite() && a.delta_min > 0.0) {
        return Err(CliError(format!(
            "--delta-min {}: must be finite and > 0",
            a.delta_min
        )));
    }
    if !(a.delta_max.is_finite() && a.delta_max <= MAX_DELTA) {
        return Err(CliError(format!(
            "--delta-max {}: must be finite and at most {MAX_DELTA}",
            a.delta_max
        )));
    }
    if !(a.delta_min < a.delta_max && a.delta_min <= d0 && d0 <= a.delta_max) {
        return Err(CliError(format!(
            "δ range: need delta-min <= δ = {d0} <= delta-max with min < max"
        )));
    }
    if !(a.tol > 0.0 && a.tol < 1.0) {
        return Err(CliError(format!("--tol {} must lie in (0, 1)", a.tol)));
    }
    let o = SimOptions::at_tolerance(a.tol);
    let clock = std::time::Instant::now();
    if a.kind == CurveKind::StickingOnset {
        let pts = poppet::study::chart::sticking_onset(&valve, (a.delta_min, a.delta_max), 40, &o)?;
        let c: Vec<CurvePoint> = pts
            .iter()
            .map(|&(q, d)| CurvePoint {
                p1: q,
                p2: d,
                state: Vec::new(),
                label: None,
            })
            .collect();
        return finish(
            a,
            &valve,
            d0,
            "sticking-onset",
            &c,
            clock.elapsed().as_secs_f64(),
        );
    }
    let (start, kind, condition, y) = match a.kind {
        CurveKind::Grazing => {
            let g = hopf_cycle_grazing(&valve.with_param("q", 1e-3)?, "q", 1e3, 1e-3, &o)?;
            (
                valve.with_param("q", g.param)?,
                OrbitKind::Smooth,
                Condition::Grazing,
                [g.state[0], g.state[1], g.state[2]],
            )
        }
        CurveKind::PeriodDoubling => {
            let orb = attracting_orbit(&valve, [0.1, 0.0, d0], &o, &WindowSettings::default())?;
            if orb.sticks || orb.section != Section::Impact {
                return Err(CliError("period-doubling curves start from an impacting orbit: choose q, δ where the attractor impacts".into()));
            }
            let to = match a.direction.as_str() {
                "down" => 1e-3,
                "up" => 1e3,
                d => return Err(CliError(format!("--direction {d}: choose down or up"))),
            };
            let s = Settings {
                step: 0.02,
                max_step: 0.2,
                stop_at: vec![Special::PeriodDoubling],
                ..Settings::default()
            };
            let m = orb.impacts_per_period;
            let b = continue_orbit(
                &valve,
                OrbitKind::Impacting(m),
                &[orb.point[0], orb.point[1], orb.point[2]],
                "q",
                to,
                &o,
                &s,
            )?;
            let pd = b
                .last()
                .filter(|p| p.label == Some(Special::PeriodDoubling))
                .ok_or_else(|| {
                    CliError("no period doubling on the branch in that direction".into())
                })?;
            (
                valve.with_param("q", pd.param)?,
                OrbitKind::Impacting(m),
                Condition::PeriodDoubling,
                [pd.state[0], pd.state[1], pd.state[2]],
            )
        }
        CurveKind::StickingOnset => {
            return Err(CliError(
                "sticking-onset curves are located point by point".into(),
            ))
        }
        CurveKind::Fold => {
            let f = poppet::orbits::curves::fold_of_hopf_cycles(&valve.with_param("q", 1e-3)?, "q", 1e3, &o)
                .map_err(|_| {
                    CliError(format!(
                        "no fold of cycles on the branch from the Hopf point at δ = {d0} (they exist above the Bautin point, δ ≈ 30.33 for the reference valve)"
                    ))
                })?;
            (
                valve.with_param("q", f.param)?,
                OrbitKind::Smooth,
                Condition::Fold,
                [f.state[0], f.state[1], f.state[2]],
            )
        }
    };
    prepare_dir(&a.out)?;
    let settings = Settings {
        step: 0.05,
        max_step: 1.0,
        ..Settings::default()
    };
    let c = curve(
        &start,
        kind,
        condition,
        &y,
        "q",
        "delta",
        (0.0, 1e4),
        (a.delta_min, a.delta_max),
        &o,
        &settings,
    )?;
    let wall = clock.elapsed().as_secs_f64();
    let name = match condition {
        Condition::Grazing => "grazing",
        Condition::PeriodDoubling => "period-doubling",
        Condition::Fold => "fold",
    };
    finish(a, &valve, d0, name, &c, wall)
}

/// Writes a curve (CSV, summary, figure) and prints its line.
fn finish(
    a: &CurveArgs,
    valve: &poppet::model::Valve,
    d0: f64,
    name: &str,
    c: &[CurvePoint],
    wall: f64,
) -> CliResult<()> {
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
        "parameters": valve.param_list().into_iter().collect::<std::collections::BTreeMap<_, _>>(),
        "kind": name, "delta_range": [a.delta_min, a.delta_max], "wall_s": wall,
        "points": c.iter().map(|p| json!({"q": p.p1, "delta": p.p2})).collect::<Vec<_>>(),
        "special": special,
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if !a.no_figures {
        let hopf = hopf_curve(
            &valve.with_param("q", 1e-3)?,
            "q",
            "delta",
            (0.0, 1e4),
            (a.delta_min.min(d0), a.delta_max),
            &Settings::default(),
        )
        .ok();
        figures::curves(&a.out, name, c, hopf.as_ref())?;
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
