//! `poppet chart`: the designer's stability chart in (q, δ): the Hopf curve (super- and
//! subcritical parts), the grazing curve and the period-doubling curves of the period-1
//! impacting orbit, over the brute-force map with coexistence probed, with regions labelled.

use crate::error::{CliError, CliResult};
use crate::flags::{range, range_text};
use crate::map_files;
use crate::output::{prepare_dir, Table};
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::model::Parameters;
use poppet::valve::studies::stability_chart::MAX_N;
use poppet::valve::studies::{Chart, ChartStudy};
use poppet::valve::Valve;
use poppet_render as figures;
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
        default_value_t = range_text(ChartStudy::DEFAULT_Q_RANGE),
        allow_hyphen_values = true
    )]
    pub q_range: String,
    /// Precompression range C:D.
    #[arg(
        long = "delta-range",
        default_value_t = range_text(ChartStudy::DEFAULT_DELTA_RANGE),
        allow_hyphen_values = true
    )]
    pub delta_range: String,
    /// Map resolution (n × n points).
    #[arg(long, default_value_t = ChartStudy::DEFAULT_N)]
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

/// Runs `poppet chart`.
pub fn run(a: &ChartArgs) -> CliResult<()> {
    execute(a, true).map(|_| ())
}

/// Checks the flags, the study and the output folder, without computing.
pub fn check(a: &ChartArgs) -> CliResult<()> {
    plan(a)?;
    crate::output::check_writable(&a.out)
}

/// The flags as the library's chart study, with the valve it runs on (checked whole).
pub fn plan(a: &ChartArgs) -> CliResult<(Valve, ChartStudy)> {
    let q = range(&a.q_range, "q-range")?;
    let d = range(&a.delta_range, "delta-range")?;
    if a.n < 2 || a.n > MAX_N {
        return Err(CliError(format!("--n {}: choose 2 to {MAX_N}", a.n)));
    }
    let base = a.valve.valve()?;
    let study = ChartStudy::new(q, d, a.n);
    study.validate(&base)?;
    Ok((base, study))
}

/// Runs `study` on `base` into `out`: the map's cells into `out/map` as they are computed,
/// then the curves table and the figure. Returns the chart and its summary (without the
/// physical block).
pub fn compute_into(
    out: &std::path::Path,
    base: &Valve,
    study: &ChartStudy,
    quiet: bool,
) -> CliResult<(Chart, serde_json::Value)> {
    prepare_dir(out)?;
    let _lock = crate::output::FolderLock::take(out)?;
    let mut folder = map_files::MapFolder::create(&out.join("map"), &study.map_study(base)?)?;
    let pb = crate::progress::bar(1, "chart", quiet);
    let result = study.run_into(base, &mut folder, &crate::progress::BarObserver(pb.clone()))?;
    pb.finish_and_clear();
    folder.finish()?;
    let summary = write_files(out, base, &result)?;
    Ok((result, summary))
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute(a: &ChartArgs, print: bool) -> CliResult<serde_json::Value> {
    let (base, study) = plan(a)?;
    let (result, summary) = compute_into(&a.out, &base, &study, a.quiet)?;
    report(a, &result, summary, print)
}

/// The curves table and the figure of a computed chart in `out`, and its summary.
fn write_files(
    out: &std::path::Path,
    base: &Valve,
    result: &Chart,
) -> CliResult<serde_json::Value> {
    let (q0, q1) = result.study.q_range;
    let (d0, d1) = result.study.delta_range;
    let empty = Vec::new();
    let curves = result.curves.as_ref().map_or(&empty, |c| &c.curves);
    let (failures, notes) = match &result.curves {
        Some(c) => (c.failures.clone(), c.notes.clone()),
        None => (Vec::new(), Vec::new()),
    };
    // `part` numbers the curves, so two curves of one kind stay apart.
    let mut t = Table::create(&out.join("curves.csv"), &["curve", "q", "delta", "part"])?;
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
    figures::chart(
        out,
        &result.map,
        &result.classes,
        curves,
        (q0, q1),
        (d0, d1),
    )?;
    Ok(json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": base.param_list().into_iter().filter(|(n, _)| *n != "q" && *n != "delta").collect::<std::collections::BTreeMap<_, _>>(),
        "q_range": [q0, q1], "delta_range": [d0, d1], "n": result.study.n,
        "curves_wall_s": result.curves_wall_s, "wall_s": result.wall_s,
        "curves": curves.iter().map(|c| json!({
            "kind": c.kind.family(),
            "part": c.kind.name(),
            "points": c.points.iter().map(|(q, d)| json!({"q": q, "delta": d})).collect::<Vec<_>>(),
            "special": c.special.iter().map(|s| json!({"kind": s.kind.name(), "q": s.q, "delta": s.delta})).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "failures": failures,
        "map_failed": result.map_failed, "map_first_failure": result.map_first_failure,
        "notes": notes,
        "study": result.curves.as_ref().map(|c| &c.study),
        "chart_study": result.study,
        "interrupted": result.interrupted,
    }))
}

/// Adds the physical block, prints, and turns what is missing into the exit code.
fn report(
    a: &ChartArgs,
    result: &Chart,
    mut summary: serde_json::Value,
    print: bool,
) -> CliResult<serde_json::Value> {
    let curves_n = result.curves.as_ref().map_or(0, |c| c.curves.len());
    let notes = result
        .curves
        .as_ref()
        .map(|c| c.notes.clone())
        .unwrap_or_default();
    let (curves_wall, wall) = (result.curves_wall_s, result.wall_s);
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if print && a.json {
        println!("{summary}");
    } else if print {
        println!(
            "chart: {} curves in {curves_wall:.2} s, map {}×{} in {:.2} s, written to {}",
            curves_n,
            result.study.n,
            result.study.n,
            wall - curves_wall,
            a.out.display()
        );
        for n in &notes {
            println!("  note: {n}");
        }
    }
    let list = result.missing();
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
