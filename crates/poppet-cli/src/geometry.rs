//! `poppet preimages` and `poppet basins`: the chatter geometry on the impact section, as CSV,
//! JSON and figures (with the pre-image curves over the basins).

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, Table};
use crate::progress;
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::model::Parameters;
use poppet::sweep::Axis;
use poppet::valve::geometry::preimages::{preimages, PreimagePoint, Section};
use poppet::valve::studies::geometry::{preimage_settings, MAX_ORDER};
use poppet::valve::studies::{ChatterGeometry, ChatterGeometryStudy};
use poppet::valve::Valve;
use poppet_render as figures;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::PathBuf;

use poppet::valve::studies::geometry as geometry_defaults;

/// An axis as its flag's text, `A:B:N`.
fn axis_text((a, b, n): (f64, f64, usize)) -> String {
    format!("{a}:{b}:{n}")
}

/// Flags of `poppet preimages`.
#[derive(Args, Debug, Clone)]
pub struct PreimageArgs {
    /// Valve parameters.
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Highest pre-image order k.
    #[arg(long, default_value_t = geometry_defaults::DEFAULT_ORDER)]
    pub k: usize,
    /// Section: `impact` (states just before an impact, coordinates (y2, y3)) or `y2=0`
    /// (maxima of the lift, coordinates (y1, y3)).
    #[arg(long, default_value = "impact")]
    pub section: String,
    /// Upper end of the grazing set parametrisation (default 1.5 δ).
    #[arg(long)]
    pub y3_max: Option<f64>,
    /// Initial number of points on the grazing set (refined adaptively).
    #[arg(long, default_value_t = geometry_defaults::DEFAULT_SAMPLES)]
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
    #[arg(long, default_value_t = axis_text(geometry_defaults::DEFAULT_Y2), allow_hyphen_values = true)]
    pub y2: String,
    /// Pressure at impact, axis A:B:N (default 0.5 δ to δ).
    #[arg(long, allow_hyphen_values = true)]
    pub y3: Option<String>,
    /// Overlay the pre-images up to this order (0: none).
    #[arg(long, default_value_t = geometry_defaults::DEFAULT_ORDER)]
    pub preimages: usize,
    /// Integration tolerance.
    #[arg(long, default_value_t = geometry_defaults::DEFAULT_TOL)]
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

pub fn compute_preimages(
    valve: &Valve,
    k: usize,
    y3_max: Option<f64>,
    samples: usize,
    section: Section,
) -> CliResult<Vec<PreimagePoint>> {
    if k == 0 || k > MAX_ORDER {
        return Err(CliError(format!(
            "--k {k}: choose an order from 1 to {MAX_ORDER}"
        )));
    }
    Ok(preimages(
        valve,
        &preimage_settings(valve, k, y3_max, samples, section),
    )?)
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

/// Checks the flags of `poppet preimages` and its output folder, without computing.
pub fn check_preimages(a: &PreimageArgs) -> CliResult<()> {
    let section = preimage_section(a)?;
    let valve = a.valve.valve()?;
    if a.k == 0 || a.k > MAX_ORDER {
        return Err(CliError(format!(
            "--k {}: choose an order from 1 to {MAX_ORDER}",
            a.k
        )));
    }
    preimage_settings(&valve, a.k, a.y3_max, a.samples, section).validate(&valve)?;
    crate::output::check_writable(&a.out)
}

fn preimage_section(a: &PreimageArgs) -> CliResult<Section> {
    match a.section.as_str() {
        "impact" => Ok(Section::Impact),
        "y2=0" => Ok(Section::VelocityZero),
        other => Err(CliError(format!(
            "--section {other}: choose impact (states just before an impact) or y2=0"
        ))),
    }
}

/// Checks the flags of `poppet basins` and its output folder, without computing.
pub fn check_basins(a: &BasinArgs) -> CliResult<()> {
    let (valve, study) = basins_plan(a)?;
    study.validate(&valve)?;
    crate::output::check_writable(&a.out)
}

fn basins_plan(a: &BasinArgs) -> CliResult<(Valve, ChatterGeometryStudy)> {
    let valve = a.valve.valve()?;
    let study = ChatterGeometryStudy {
        y2: Axis::parse("y2", &a.y2)?,
        y3: a.y3.as_deref().map(|s| Axis::parse("y3", s)).transpose()?,
        preimages: a.preimages,
        tol: a.tol,
    };
    Ok((valve, study))
}

/// Runs `poppet preimages`.
pub fn run_preimages(a: &PreimageArgs) -> CliResult<()> {
    execute_preimages(a, true).map(|_| ())
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute_preimages(a: &PreimageArgs, print: bool) -> CliResult<serde_json::Value> {
    let section = preimage_section(a)?;
    let valve = a.valve.valve()?;
    let clock = std::time::Instant::now();
    let pts = compute_preimages(&valve, a.k, a.y3_max, a.samples, section)?;
    let wall = clock.elapsed().as_secs_f64();
    let mut summary =
        write_preimage_files(&a.out, &valve, &pts, section, a.k, wall, !a.no_figures)?;
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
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

/// Writes computed pre-images into `out` (`preimages.csv`, the figure) and returns their
/// summary (without the physical block).
pub fn write_preimage_files(
    out: &std::path::Path,
    valve: &Valve,
    pts: &[PreimagePoint],
    section: Section,
    k: usize,
    wall: f64,
    figures: bool,
) -> CliResult<serde_json::Value> {
    prepare_dir(out)?;
    write_preimages(&out.join("preimages.csv"), pts)?;
    let name = match section {
        Section::Impact => "impact",
        Section::VelocityZero => "y2=0",
    };
    if figures {
        figures::geometry(
            out,
            "preimages",
            valve,
            None,
            pts,
            section == Section::VelocityZero,
        )?;
    }
    Ok(json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": valve.param_list().into_iter().collect::<BTreeMap<_, _>>(),
        "section": name, "k": k, "points_per_k": per_k(pts), "wall_s": wall,
    }))
}

/// Writes computed basins into `out` (`basins.csv`, the pre-images, the figure) and returns
/// their summary (without the physical block).
pub fn write_basins(
    out: &std::path::Path,
    valve: &Valve,
    g: &ChatterGeometry,
    wall: f64,
    figures: bool,
) -> CliResult<serde_json::Value> {
    prepare_dir(out)?;
    let (ax, ay, cells, pts, counts) = (&g.study.y2, &g.y3, &g.cells, &g.preimages, &g.counts);
    let mut t = Table::create(&out.join("basins.csv"), &["y2", "y3", "fate", "impacts"])?;
    for c in cells {
        t.row([
            c.y2.to_string(),
            c.y3.to_string(),
            c.fate.name().to_string(),
            c.fate.impacts().to_string(),
        ])?;
    }
    t.finish()?;
    if !pts.is_empty() {
        write_preimages(&out.join("preimages.csv"), pts)?;
    }
    if figures {
        figures::geometry(out, "basins", valve, Some((ax, ay, cells)), pts, false)?;
    }
    Ok(json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": valve.param_list().into_iter().collect::<BTreeMap<_, _>>(),
        "y2": ax, "y3": ay, "tol": g.study.tol, "counts": counts,
        "points_per_k": per_k(pts), "wall_s": wall, "study": g.study,
    }))
}

/// Runs `poppet basins`.
pub fn run_basins(a: &BasinArgs) -> CliResult<()> {
    execute_basins(a, true).map(|_| ())
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute_basins(a: &BasinArgs, print: bool) -> CliResult<serde_json::Value> {
    let (valve, study) = basins_plan(a)?;
    study.validate(&valve)?;
    prepare_dir(&a.out)?;
    let pb = progress::bar(0, "basins", a.quiet);
    let clock = std::time::Instant::now();
    let g = study.compute(&valve, &progress::BarObserver(pb.clone()))?;
    pb.finish_and_clear();
    let wall = clock.elapsed().as_secs_f64();
    let (n, pts) = (g.cells.len(), &g.preimages);
    let mut summary = write_basins(&a.out, &valve, &g, wall, !a.no_figures)?;
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if print && a.json {
        println!("{summary}");
    } else if print {
        println!(
            "{n} basin cells and {} pre-image points in {wall:.2} s, written to {}",
            pts.len(),
            a.out.display()
        );
    }
    Ok(summary)
}
