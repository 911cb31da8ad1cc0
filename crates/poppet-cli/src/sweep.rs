//! `poppet sweep`: a one-parameter brute-force bifurcation diagram (up, down or both with the
//! state carried; or fresh starts in parallel), with section samples, classes and a figure.

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, Table};
use crate::progress;
use crate::valve_args::ValveArgs;
use clap::{Args, ValueEnum};
use poppet::model::Parameters;
use poppet::sweep::{Direction, SampleKind, SweepPoint, WindowSettings};
use poppet::valve::studies::SweepStudy;
use poppet_render as figures;
use serde_json::json;
use std::path::PathBuf;

/// Sweep directions on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Dir {
    /// Increasing values.
    Up,
    /// Decreasing values.
    Down,
    /// Up, then down.
    Both,
}

/// Flags of `poppet sweep`.
#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// Valve parameters (the swept one is overridden).
    #[command(flatten)]
    pub valve: ValveArgs,
    /// The swept parameter.
    #[arg(long, default_value = "q")]
    pub param: String,
    /// First value.
    #[arg(long, allow_negative_numbers = true)]
    pub from: f64,
    /// Last value.
    #[arg(long, allow_negative_numbers = true)]
    pub to: f64,
    /// Number of values.
    #[arg(long, default_value_t = poppet::sweep::sweep1d::DEFAULT_POINTS)]
    pub n: usize,
    /// Direction (the state of one value starts the next).
    #[arg(long, value_enum, default_value_t = Dir::Both)]
    pub direction: Dir,
    /// Start every value from the same state instead (runs in parallel).
    #[arg(long)]
    pub fresh: bool,
    /// Initial state y1,y2,y3 (default 0.1,0,δ).
    #[arg(long, allow_hyphen_values = true)]
    pub y0: Option<String>,
    /// Time discarded before recording.
    #[arg(long, default_value_t = WindowSettings::DEFAULT.transient)]
    pub transient: f64,
    /// Length of the recorded window.
    #[arg(long, default_value_t = WindowSettings::DEFAULT.window)]
    pub window: f64,
    /// Relative and absolute integration tolerance.
    #[arg(long, default_value_t = poppet::sweep::sweep1d::DEFAULT_TOL)]
    pub tol: f64,
    /// Output folder (samples.csv, classes.csv, summary.json, sweep.png/svg).
    #[arg(long, default_value = "out/sweep")]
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
}

/// Checks the flags and the output folder, without running.
pub fn check(a: &SweepArgs) -> CliResult<()> {
    plan(a)?;
    crate::output::check_writable(&a.out)
}

/// The flags as the library's sweep study, with the valve it runs on (checked whole).
fn plan(a: &SweepArgs) -> CliResult<(poppet::valve::Valve, SweepStudy)> {
    let valve = a.valve.valve()?;
    if !(a.tol > 0.0 && a.tol < 1.0) {
        return Err(CliError(format!("--tol {} must lie in (0, 1)", a.tol)));
    }
    let directions = if a.fresh {
        vec![Direction::Fresh]
    } else {
        match a.direction {
            Dir::Up => vec![Direction::Up],
            Dir::Down => vec![Direction::Down],
            Dir::Both => vec![Direction::Up, Direction::Down],
        }
    };
    let y0 = match &a.y0 {
        Some(s) => Some(crate::flags::parse_state(s)?),
        None => None,
    };
    let study = SweepStudy {
        n: a.n,
        directions,
        y0,
        window: WindowSettings {
            transient: a.transient,
            window: a.window,
            ..WindowSettings::DEFAULT
        },
        tol: a.tol,
        ..SweepStudy::new(&a.param, a.from, a.to)
    };
    study.validate(&valve)?;
    Ok((valve, study))
}

/// Runs `poppet sweep`.
pub fn run(a: &SweepArgs) -> CliResult<()> {
    let (valve, study) = plan(a)?;
    let (window, y0) = (study.window, study.start(&valve)?);
    prepare_dir(&a.out)?;
    let mut samples = Table::create(
        &a.out.join("samples.csv"),
        &[a.param.as_str(), "direction", "kind", "t", "value", "y3"],
    )?;
    let mut classes = Table::create(
        &a.out.join("classes.csv"),
        &[
            a.param.as_str(),
            "class",
            "period",
            "direction",
            "amplitude",
            "max_impact_velocity",
        ],
    )?;
    let mut plot: Vec<(f64, &'static str, f64)> = Vec::new();
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    let mut err = None;
    let mut write = |p: &SweepPoint| {
        let a = &p.attractor;
        let dir = p.direction.name();
        *counts.entry(a.class.name()).or_default() += 1;
        let r = classes.row([
            p.value.to_string(),
            a.class.name(),
            a.period.map(|v| v.to_string()).unwrap_or_default(),
            dir.to_string(),
            a.amplitude.to_string(),
            a.max_impact_velocity.to_string(),
        ]);
        if let Err(e) = r {
            err.get_or_insert(e);
        }
        let has_impacts = a.impacts > 0;
        for s in &a.samples {
            let kind = s.kind.name();
            let r = samples.row([
                p.value.to_string(),
                dir.to_string(),
                kind.to_string(),
                s.t.to_string(),
                s.value.to_string(),
                s.last.to_string(),
            ]);
            if let Err(e) = r {
                err.get_or_insert(e);
            }
            if s.kind == SampleKind::Impact {
                plot.push((p.value, dir, s.value.abs()));
            }
        }
        if !has_impacts {
            plot.push((p.value, dir, 0.0));
        }
    };
    let runs = study.directions.clone();
    let pb = progress::bar((a.n * runs.len()) as u64, "sweep", a.quiet);
    let clock = std::time::Instant::now();
    study.run_each(&valve, &poppet::study::Quiet, &mut |p| {
        write(p);
        pb.inc(1);
    })?;
    pb.finish_and_clear();
    let wall = clock.elapsed().as_secs_f64();
    if let Some(e) = err {
        return Err(e);
    }
    samples.finish()?;
    classes.finish()?;
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": valve.param_list().into_iter().filter(|(n, _)| *n != a.param).collect::<std::collections::BTreeMap<_, _>>(),
        "param": a.param, "from": a.from, "to": a.to, "n": a.n,
        "directions": runs.iter().map(|d| d.name()).collect::<Vec<_>>(),
        "window": window, "tol": a.tol, "y0": y0, "wall_s": wall, "classes": counts,
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if !a.no_figures {
        figures::sweep(&a.out, &a.param, &plot)?;
    }
    if a.json {
        println!("{summary}");
    } else {
        println!(
            "{} values × {} sweep(s) in {wall:.2} s, written to {}",
            a.n,
            runs.len(),
            a.out.display()
        );
    }
    Ok(())
}
