//! `poppet diagram`: the one-parameter bifurcation diagram in q of the library's diagram
//! study: brute-force sweeps up and down, the equilibrium with its Hopf point, the smooth
//! cycle to its grazing, the impacting orbit both ways with its period doublings and the
//! doubled branch; CSV per part, summary.json, the figure. The report draws the same.

use crate::error::{CliError, CliResult};
use crate::flags::range;
use crate::output::{prepare_dir, write_json, Table};
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::cont::Special;
use poppet::orbits::OrbitPoint;
use poppet::sweep::SampleKind;
use poppet::valve::studies::{Diagram, DiagramStudy};
use poppet_render as figures;
use poppet_render::diagram::{Curve, Diagram as DiagramFigure, Mark};
use poppet_render::RGBColor;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Flags of `poppet diagram`.
#[derive(Args, Debug, Clone)]
pub struct DiagramArgs {
    /// Valve parameters (q is the diagram's axis; the model's q is the first impacting start).
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Flow range A:B.
    #[arg(
        long = "q-range",
        default_value_t = crate::flags::range_text(DiagramStudy::DEFAULT_Q_RANGE),
        allow_hyphen_values = true
    )]
    pub q_range: String,
    /// Values of q in each brute-force sweep.
    #[arg(long, default_value_t = DiagramStudy::DEFAULT_N)]
    pub n: usize,
    /// Range A:B over which the impacting orbit is continued (default: the q range).
    #[arg(long = "impacting-range", allow_hyphen_values = true)]
    pub impacting_range: Option<String>,
    /// Flows at which an attracting impacting orbit is looked for, in order (default: the
    /// model's q, then 0.3, 0.2 and 0.5 of the range's sum).
    #[arg(long = "impacting-start", value_delimiter = ',')]
    pub impacting_starts: Vec<f64>,
    /// Do not follow the doubled branch from the first period doubling.
    #[arg(long)]
    pub no_switch: bool,
    /// Output folder (CSV per part, summary.json, diagram.png/svg).
    #[arg(long, default_value = "out/diagram")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Skip the figure.
    #[arg(long)]
    pub no_figures: bool,
    /// Print the JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
    /// Exit 0 even when a part could not be computed (it is still listed under `failures`).
    #[arg(long)]
    pub allow_missing: bool,
}

/// The flags as the library's diagram study, with the valve it runs on (checked whole).
pub fn plan(a: &DiagramArgs) -> CliResult<(poppet::valve::Valve, DiagramStudy)> {
    let valve = a.valve.valve()?;
    if a.n < 2 || a.n > DiagramStudy::MAX_N {
        return Err(CliError(format!(
            "--n {}: choose 2 to {}",
            a.n,
            DiagramStudy::MAX_N
        )));
    }
    let study = DiagramStudy {
        impacting_range: a
            .impacting_range
            .as_deref()
            .map(|s| range(s, "impacting-range"))
            .transpose()?,
        impacting_starts: a.impacting_starts.clone(),
        switch: !a.no_switch,
        ..DiagramStudy::new(range(&a.q_range, "q-range")?, a.n)
    };
    study.validate()?;
    Ok((valve, study))
}

/// Checks the flags and the output folder, without computing.
pub fn check(a: &DiagramArgs) -> CliResult<()> {
    plan(a)?;
    crate::output::check_writable(&a.out)
}

/// Runs `poppet diagram`.
pub fn run(a: &DiagramArgs) -> CliResult<()> {
    let (valve, study) = plan(a)?;
    prepare_dir(&a.out)?;
    let pb = crate::progress::bar(1, "diagram", a.quiet);
    let clock = std::time::Instant::now();
    let d = study.compute(&valve, &crate::progress::BarObserver(pb.clone()))?;
    pb.finish_and_clear();
    let specials = write(&a.out, &d, !a.no_figures)?;
    let wall = clock.elapsed().as_secs_f64();
    if a.json {
        println!("{}", summary(&d));
    } else {
        println!(
            "diagram: {} values each way, {} special points in {wall:.2} s, written to {}",
            a.n,
            specials.len(),
            a.out.display()
        );
        for s in &specials {
            println!("  {}: {} at q = {}", s[0], s[1], s[2]);
        }
    }
    if !d.failures.is_empty() {
        let list: Vec<String> = d
            .failures
            .iter()
            .map(|f| format!("no {} ({})", f.part.name(), f.error))
            .collect();
        if a.allow_missing {
            for l in &list {
                eprintln!("poppet: missing (--allow-missing): {l}");
            }
        } else {
            return Err(CliError(format!(
                "{} (the rest is in {}; --allow-missing to exit 0)",
                list.join("; "),
                a.out.display()
            )));
        }
    }
    Ok(())
}

/// A branch as a diagram curve: (q, amplitude, stable).
fn branch_curve(pts: &[OrbitPoint], label: &str, colour: RGBColor) -> Curve {
    Curve {
        label: label.to_string(),
        points: pts
            .iter()
            .map(|p| (p.param, p.amplitude, p.stable))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect(),
        colour,
    }
}

/// Writes a branch of the diagram as CSV.
fn branch_table(path: &Path, pts: &[OrbitPoint], impacts: usize) -> CliResult<()> {
    let mut t = Table::create(
        path,
        &[
            "q",
            "period",
            "amplitude",
            "impacts_per_period",
            "stable",
            "label",
        ],
    )?;
    for p in pts {
        t.row([
            p.param.to_string(),
            p.period.to_string(),
            p.amplitude.to_string(),
            impacts.to_string(),
            p.stable.to_string(),
            p.label.map(|l| l.to_string()).unwrap_or_default(),
        ])?;
    }
    t.finish()
}

/// The diagram's `summary.json`: version, study, parameters, sample count, failures.
fn summary(d: &Diagram) -> serde_json::Value {
    json!({
        "poppet_version": d.poppet_version, "study": d.study,
        "parameters": d.parameters.iter().copied().collect::<BTreeMap<_, _>>(),
        "samples": d.samples.len(), "failures": d.failures, "interrupted": d.interrupted,
    })
}

/// Writes the diagram's data (CSV, summary) and, when `figure`, its figure into `dir` (which
/// must exist) and returns the table of its special points: branch, point, q, period.
pub fn write(dir: &Path, d: &Diagram, figure: bool) -> CliResult<Vec<Vec<String>>> {
    let mut t = Table::create(
        &dir.join("samples.csv"),
        &["q", "direction", "kind", "value"],
    )?;
    for p in &d.samples {
        t.row([
            p.q.to_string(),
            p.direction.name().to_string(),
            p.kind.name().to_string(),
            p.value.to_string(),
        ])?;
    }
    t.finish()?;
    let mut t = Table::create(
        &dir.join("equilibrium.csv"),
        &["q", "y1", "y2", "y3", "stable", "label"],
    )?;
    for p in &d.equilibrium {
        t.row([
            p.q.to_string(),
            p.y[0].to_string(),
            p.y[1].to_string(),
            p.y[2].to_string(),
            p.stable.to_string(),
            p.label.map(|l| l.to_string()).unwrap_or_default(),
        ])?;
    }
    t.finish()?;
    branch_table(&dir.join("smooth-cycle.csv"), &d.smooth, 0)?;
    // A branch this diagram does not have leaves no file of an earlier diagram behind.
    let mut stale = Vec::new();
    match &d.impacting {
        Some((k, pts)) => branch_table(&dir.join("impacting.csv"), pts, *k)?,
        None => stale.push("impacting.csv"),
    }
    match &d.doubled {
        Some((k, pts)) => branch_table(&dir.join("doubled.csv"), pts, *k)?,
        None => stale.push("doubled.csv"),
    }
    if !figure {
        stale.extend(["diagram.png", "diagram.svg"]);
    }
    crate::output::remove_stale(dir, &stale)?;
    write_json(&dir.join("summary.json"), &summary(d))?;
    let pick = |kind: SampleKind| -> Vec<(f64, f64)> {
        d.samples
            .iter()
            .filter(|s| s.kind == kind)
            .map(|s| (s.q, s.value))
            .collect()
    };
    let (cloud_max, cloud_impact) = (pick(SampleKind::Maximum), pick(SampleKind::Impact));
    let mut specials = Vec::new();
    let mut marks = Vec::new();
    let marked = |l: Option<Special>| {
        l.filter(|l| {
            matches!(
                l,
                Special::Hopf
                    | Special::Grazing
                    | Special::PeriodDoubling
                    | Special::Fold
                    | Special::Torus
            )
        })
    };
    for p in &d.equilibrium {
        if let Some(l) = marked(p.label) {
            marks.push(Mark {
                x: p.q,
                y: p.y[0],
                label: format!("{l} {:.4}", p.q),
                panel: 0,
            });
            specials.push(vec![
                "equilibrium".into(),
                l.to_string(),
                format!("{:.6}", p.q),
                String::new(),
            ]);
        }
    }
    let mut note = |pts: &[OrbitPoint], what: &str, panel: usize| {
        for p in pts {
            if let Some(l) = marked(p.label) {
                marks.push(Mark {
                    x: p.param,
                    y: p.amplitude,
                    label: format!("{l} {:.4}", p.param),
                    panel,
                });
                specials.push(vec![
                    what.to_string(),
                    l.to_string(),
                    format!("{:.6}", p.param),
                    p.period.to_string(),
                ]);
            }
        }
    };
    note(&d.smooth, "smooth cycle", 0);
    if let Some((k, pts)) = &d.impacting {
        note(pts, &format!("period-{k} impacting"), 1);
    }
    if let Some((k, pts)) = &d.doubled {
        note(pts, &format!("period-{k} impacting"), 1);
    }
    let top = vec![
        Curve {
            label: "equilibrium".into(),
            points: d
                .equilibrium
                .iter()
                .map(|p| (p.q, p.y[0], p.stable))
                .collect(),
            colour: RGBColor(40, 40, 40),
        },
        branch_curve(&d.smooth, "smooth cycle (max lift)", RGBColor(31, 119, 180)),
    ];
    let mut bottom = Vec::new();
    if let Some((k, pts)) = &d.impacting {
        bottom.push(branch_curve(
            pts,
            &format!("period-{k} impacting orbit"),
            RGBColor(214, 39, 40),
        ));
    }
    if let Some((k, pts)) = &d.doubled {
        bottom.push(branch_curve(
            pts,
            &format!("period-{k} impacting orbit"),
            RGBColor(44, 160, 44),
        ));
    }
    if !figure {
        return Ok(specials);
    }
    figures::diagram::write(
        dir,
        "diagram",
        &DiagramFigure {
            param: "q",
            cloud_max: &cloud_max,
            cloud_impact: &cloud_impact,
            top: &top,
            bottom: &bottom,
            marks: &marks,
            captions: [
                "lift: maxima of y1 (brute force, dots) with the equilibrium and the smooth cycle",
                "impacts: |y2| at impact (brute force, dots) with the impacting orbits",
            ],
        },
    )?;
    Ok(specials)
}
