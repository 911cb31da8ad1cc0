//! `poppet chart`: the designer's stability chart in (q, δ): the Hopf curve (super- and
//! subcritical parts), the grazing curve and the period-doubling curves of the period-1
//! impacting orbit, over the brute-force map with coexistence probed, with regions labelled.

use crate::error::{CliError, CliResult};
use crate::map::{self, MapArgs};
use crate::output::{prepare_dir, Table};
use crate::render as figures;
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::model::Parameters;
use poppet::study::Quiet;
use poppet::valve::studies::ChartCurvesStudy;
use poppet::valve::Valve;
use serde_json::json;
use std::path::PathBuf;

/// Flags of `poppet chart`.
#[derive(Args, Debug, Clone)]
pub struct ChartArgs {
    /// Valve parameters (κ, β, r; q and δ are the chart's axes).
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Flow range A:B.
    #[arg(
        long = "q-range",
        default_value = "0.05:12",
        allow_hyphen_values = true
    )]
    pub q_range: String,
    /// Precompression range C:D.
    #[arg(
        long = "delta-range",
        default_value = "1:20",
        allow_hyphen_values = true
    )]
    pub delta_range: String,
    /// Map resolution (n × n points).
    #[arg(long, default_value_t = 100)]
    pub n: usize,
    /// Output folder (chart.png/svg, curves CSV, summary.json, the map in map/).
    #[arg(long, default_value = "out/chart")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Exit 0 even when a curve or map points could not be computed (they are still listed
    /// in summary.json under `failures` and `map_failed`, and named on stderr).
    #[arg(long)]
    pub allow_missing: bool,
}

/// A range flag `A:B` with finite `A < B` (`name` is the flag, for the message).
pub(crate) fn range(s: &str, name: &str) -> CliResult<(f64, f64)> {
    let bad = || CliError(format!("--{name} '{s}': expected A:B with A < B"));
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(bad());
    }
    Ok((a, b))
}

/// Runs `poppet chart`.
pub fn run(a: &ChartArgs) -> CliResult<()> {
    execute(a, true).map(|_| ())
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
/// Checks the flags, the curve study, the map study and the output folder, without computing.
pub fn check(a: &ChartArgs) -> CliResult<()> {
    plan(a)?;
    crate::output::check_writable(&a.out)
}

/// The validated chart: ranges, valve, curve study and the map's flags.
struct Plan {
    q: (f64, f64),
    d: (f64, f64),
    base: Valve,
    study: ChartCurvesStudy,
    map: MapArgs,
}

fn plan(a: &ChartArgs) -> CliResult<Plan> {
    let (q0, q1) = range(&a.q_range, "q-range")?;
    let (d0, d1) = range(&a.delta_range, "delta-range")?;
    if a.n < 2 || a.n > 2000 {
        return Err(CliError(format!("--n {}: choose 2 to 2000", a.n)));
    }
    let base = a.valve.valve()?;
    let study = ChartCurvesStudy {
        q_range: (q0, q1),
        delta_range: (d0, d1),
        ..ChartCurvesStudy::default()
    };
    study.validate()?;
    let m = MapArgs {
        valve: None,
        q: Some(format!("{q0}:{q1}:{}", a.n)),
        delta: Some(format!("{d0}:{d1}:{}", a.n)),
        kappa: Some(base.p.kappa.to_string()),
        beta: Some(base.p.beta.to_string()),
        r: Some(base.p.r.to_string()),
        extras: crate::valve_args::ValveExtras::of(&base.p),
        transient: 100.0,
        window: 50.0,
        tol: 1e-8,
        probe: true,
        shard: None,
        out: a.out.join("map"),
        quiet: a.quiet,
        no_figures: true,
        json: false,
        allow_missing: a.allow_missing,
    };
    map::check(&m)?;
    Ok(Plan {
        q: (q0, q1),
        d: (d0, d1),
        base,
        study,
        map: m,
    })
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute(a: &ChartArgs, print: bool) -> CliResult<serde_json::Value> {
    let Plan {
        q: (q0, q1),
        d: (d0, d1),
        base,
        study,
        map: m,
    } = plan(a)?;
    prepare_dir(&a.out)?;
    let clock = std::time::Instant::now();
    let result = study.compute(&base, &Quiet)?;
    let curves = &result.curves;
    let curves_wall = clock.elapsed().as_secs_f64();
    let map_dir = m.out.clone();
    let map_run = map::compute_map(&m)?;
    let (map_study, cells) = map::load(&map_dir)?;
    let wall = clock.elapsed().as_secs_f64();
    // `part` numbers the curves, so two curves of one kind stay apart.
    let mut t = Table::create(&a.out.join("curves.csv"), &["curve", "q", "delta", "part"])?;
    for (k, c) in curves.iter().enumerate() {
        for (q, d) in &c.points {
            t.row([
                c.kind.name().to_string(),
                q.to_string(),
                d.to_string(),
                k.to_string(),
            ])?;
        }
    }
    t.finish()?;
    figures::chart(&a.out, &map_study, &cells, curves, (q0, q1), (d0, d1))?;
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": base.param_list().into_iter().filter(|(n, _)| *n != "q" && *n != "delta").collect::<std::collections::BTreeMap<_, _>>(),
        "q_range": [q0, q1], "delta_range": [d0, d1], "n": a.n,
        "curves_wall_s": curves_wall, "wall_s": wall,
        "curves": curves.iter().map(|c| json!({
            "kind": c.kind.family(),
            "part": c.kind.name(),
            "points": c.points.iter().map(|(q, d)| json!({"q": q, "delta": d})).collect::<Vec<_>>(),
            "special": c.special.iter().map(|s| json!({"kind": s.kind.name(), "q": s.q, "delta": s.delta})).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "failures": result.failures,
        "map_failed": map_run.failed, "map_first_failure": map_run.first_failure,
        "notes": result.notes,
        "study": result.study,
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if print && a.json {
        println!("{summary}");
    } else if print {
        println!(
            "chart: {} curves in {curves_wall:.2} s, map {}×{} in {:.2} s, written to {}",
            curves.len(),
            a.n,
            a.n,
            wall - curves_wall,
            a.out.display()
        );
        for n in &result.notes {
            println!("  note: {n}");
        }
    }
    let mut list: Vec<String> = result
        .failures
        .iter()
        .map(|f| format!("no {} curve ({})", f.curve.name(), f.error))
        .collect();
    list.extend(map_run.failure_line());
    if !list.is_empty() {
        if a.allow_missing {
            for l in list.iter().filter(|_| print) {
                eprintln!("poppet: missing: {l}");
            }
        } else {
            return Err(CliError(format!(
                "{} (the rest is written to {}; --allow-missing to accept)",
                list.join("; "),
                a.out.display()
            )));
        }
    }
    Ok(summary)
}
