//! `poppet preimages` and `poppet basins`: the chatter geometry on the impact section, as CSV,
//! JSON and figures (with the pre-image curves over the basins).

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, Table};
use crate::progress;
use crate::render as figures;
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::geometry::basins::{fate, BasinCell};
use poppet::geometry::preimages::{preimages, PreimagePoint, PreimageSettings, Section};
use poppet::model::{Parameters, Valve};
use poppet::sweep::Axis;
use rayon::prelude::*;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Flags of `poppet preimages`.
#[derive(Args, Debug, Clone)]
pub struct PreimageArgs {
    /// Valve parameters.
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Highest pre-image order k.
    #[arg(long, default_value_t = 5)]
    pub k: usize,
    /// Section: `impact` (states just before an impact, coordinates (y2, y3)) or `y2=0`
    /// (maxima of the lift, coordinates (y1, y3)).
    #[arg(long, default_value = "impact")]
    pub section: String,
    /// Upper end of the grazing set parametrisation (default 1.5 δ).
    #[arg(long)]
    pub y3_max: Option<f64>,
    /// Initial number of points on the grazing set (refined adaptively).
    #[arg(long, default_value_t = 200)]
    pub samples: usize,
    /// Output folder (preimages.csv, summary.json, preimages.png/svg).
    #[arg(long, default_value = "out/preimages")]
    pub out: PathBuf,
    /// Skip the figure.
    #[arg(long)]
    pub no_figures: bool,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Flags of `poppet basins`.
#[derive(Args, Debug, Clone)]
pub struct BasinArgs {
    /// Valve parameters.
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Velocity just before impact, axis A:B:N (negative values).
    #[arg(long, default_value = "-1:-0.005:200", allow_hyphen_values = true)]
    pub y2: String,
    /// Pressure at impact, axis A:B:N (default 0.5 δ to δ).
    #[arg(long, allow_hyphen_values = true)]
    pub y3: Option<String>,
    /// Overlay the pre-images up to this order (0: none).
    #[arg(long, default_value_t = 5)]
    pub preimages: usize,
    /// Integration tolerance.
    #[arg(long, default_value_t = 1e-10)]
    pub tol: f64,
    /// Output folder (basins.csv, summary.json, basins.png/svg, preimages.csv).
    #[arg(long, default_value = "out/basins")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Skip the figure.
    #[arg(long)]
    pub no_figures: bool,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

fn compute_preimages(
    valve: &Valve,
    k: usize,
    y3_max: Option<f64>,
    samples: usize,
    section: Section,
) -> CliResult<Vec<PreimagePoint>> {
    if k == 0 || k > 12 {
        return Err(CliError(format!("--k {k}: choose an order from 1 to 12")));
    }
    let s = PreimageSettings {
        k_max: k,
        y3_max: y3_max.unwrap_or(1.5 * valve.p.delta),
        samples,
        section,
        ..PreimageSettings::for_delta(valve.p.delta)
    };
    Ok(preimages(valve, &s)?)
}

fn write_preimages(path: &std::path::Path, pts: &[PreimagePoint]) -> CliResult<()> {
    let mut t = Table::create(path, &["k", "branch", "y1", "y2", "y3"])?;
    for p in pts {
        t.row([
            p.k.to_string(),
            p.branch.to_string(),
            p.y[0].to_string(),
            p.y[1].to_string(),
            p.y[2].to_string(),
        ])?;
    }
    t.finish()
}

fn per_k(pts: &[PreimagePoint]) -> BTreeMap<usize, usize> {
    let mut m = BTreeMap::new();
    for p in pts {
        *m.entry(p.k).or_insert(0) += 1;
    }
    m
}

/// Runs `poppet preimages`.
pub fn run_preimages(a: &PreimageArgs) -> CliResult<()> {
    execute_preimages(a, true).map(|_| ())
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute_preimages(a: &PreimageArgs, print: bool) -> CliResult<serde_json::Value> {
    let section = match a.section.as_str() {
        "impact" => Section::Impact,
        "y2=0" => Section::VelocityZero,
        other => {
            return Err(CliError(format!(
                "--section {other}: choose impact (states just before an impact) or y2=0"
            )))
        }
    };
    let valve = a.valve.valve()?;
    prepare_dir(&a.out)?;
    let clock = std::time::Instant::now();
    let pts = compute_preimages(&valve, a.k, a.y3_max, a.samples, section)?;
    let wall = clock.elapsed().as_secs_f64();
    write_preimages(&a.out.join("preimages.csv"), &pts)?;
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": valve.param_list().into_iter().collect::<BTreeMap<_, _>>(),
        "section": a.section, "k": a.k, "points_per_k": per_k(&pts), "wall_s": wall,
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if !a.no_figures {
        figures::geometry(
            &a.out,
            "preimages",
            &valve,
            None,
            &pts,
            section == Section::VelocityZero,
        )?;
    }
    if print && a.json {
        println!("{summary}");
    } else if print {
        println!(
            "{} pre-image points (k <= {}) in {wall:.2} s, written to {}",
            pts.len(),
            a.k,
            a.out.display()
        );
    }
    Ok(summary)
}

/// Runs `poppet basins`.
pub fn run_basins(a: &BasinArgs) -> CliResult<()> {
    execute_basins(a, true).map(|_| ())
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute_basins(a: &BasinArgs, print: bool) -> CliResult<serde_json::Value> {
    let valve = a.valve.valve()?;
    let d = valve.p.delta;
    let ax = Axis::parse("y2", &a.y2)?;
    let ay = Axis::parse(
        "y3",
        &a.y3.clone().unwrap_or(format!("{}:{}:200", 0.5 * d, d)),
    )?;
    if ax.from.max(ax.to) >= 0.0 {
        return Err(CliError(
            "--y2: velocities just before an impact must be negative".into(),
        ));
    }
    if ay.from.min(ay.to) <= 0.0 {
        return Err(CliError("--y3: pressures must be positive".into()));
    }
    if !(a.tol > 0.0 && a.tol < 1.0) {
        return Err(CliError(format!("--tol {} must lie in (0, 1)", a.tol)));
    }
    prepare_dir(&a.out)?;
    let n = ax.n * ay.n;
    let pb = progress::bar(n as u64, "basins", a.quiet);
    let clock = std::time::Instant::now();
    // Rows are streamed to basins.csv.part as points finish (renamed when complete).
    let mut t = Table::create(&a.out.join("basins.csv"), &["y2", "y3", "fate", "impacts"])?;
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut cells: Vec<BasinCell> = Vec::with_capacity(n);
    let (tx, rx) = std::sync::mpsc::channel::<CliResult<BasinCell>>();
    let mut failure = None;
    std::thread::scope(|scope| {
        let (ax, ay, valve) = (&ax, &ay, &valve);
        scope.spawn(move || {
            (0..n).into_par_iter().for_each_with(tx, |tx, idx| {
                let (i, j) = (idx / ay.n, idx % ay.n);
                let (y2, y3) = (ax.value(i), ay.value(j));
                let r = fate(valve, y2, y3, a.tol)
                    .map(|fate| BasinCell { i, j, y2, y3, fate })
                    .map_err(CliError::from);
                let _ = tx.send(r);
            });
        });
        for r in rx {
            match r {
                Ok(c) => {
                    if let Err(e) = t.row([
                        c.y2.to_string(),
                        c.y3.to_string(),
                        c.fate.name().to_string(),
                        c.fate.impacts().to_string(),
                    ]) {
                        failure.get_or_insert(e);
                    }
                    *counts.entry(c.fate.name()).or_insert(0) += 1;
                    cells.push(c);
                }
                Err(e) => {
                    failure.get_or_insert(e);
                }
            }
            pb.inc(1);
        }
    });
    pb.finish_and_clear();
    if let Some(e) = failure {
        return Err(e);
    }
    t.finish()?;
    let basin_wall = clock.elapsed().as_secs_f64();
    let clock = std::time::Instant::now();
    let pts = if a.preimages > 0 {
        compute_preimages(&valve, a.preimages, None, 200, Section::Impact)?
    } else {
        Vec::new()
    };
    let pre_wall = clock.elapsed().as_secs_f64();
    if !pts.is_empty() {
        write_preimages(&a.out.join("preimages.csv"), &pts)?;
    }
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": valve.param_list().into_iter().collect::<BTreeMap<_, _>>(),
        "y2": ax, "y3": ay, "tol": a.tol, "counts": counts,
        "points_per_k": per_k(&pts), "basins_wall_s": basin_wall, "preimages_wall_s": pre_wall,
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if !a.no_figures {
        figures::geometry(
            &a.out,
            "basins",
            &valve,
            Some((&ax, &ay, &cells)),
            &pts,
            false,
        )?;
    }
    if print && a.json {
        println!("{summary}");
    } else if print {
        println!(
            "{n} basin cells in {basin_wall:.2} s and {} pre-image points in {pre_wall:.2} s, written to {}",
            pts.len(),
            a.out.display()
        );
    }
    Ok(summary)
}
