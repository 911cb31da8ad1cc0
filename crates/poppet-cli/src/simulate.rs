//! `poppet simulate`: one run of the valve with its data files, summary and figures.

use crate::error::{CliError, CliResult};
use crate::flags::{parse_state, Flights};
use crate::output::{prepare_dir, write_json, Table};
use crate::run_writer::{RunTables, RunWriter};
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::flow::StepperOptions;
use poppet::model::{Parameters, VectorField};
use poppet::sim::{ChatterMode, ChatterSamples, EventKind, RunStats, Sampling, SimOptions, Stop};
use poppet::valve::studies::SimulationStudy;
use poppet::valve::Valve;
use poppet_render as figures;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// Flags of `poppet simulate`.
#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    /// Valve parameters.
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Initial state y1,y2,y3 (default 0.1,0,δ).
    #[arg(long, value_name = "Y1,Y2,Y3", allow_hyphen_values = true)]
    pub y0: Option<String>,
    /// End time.
    #[arg(long, default_value_t = poppet::valve::studies::SimulationStudy::DEFAULT_T_END, allow_negative_numbers = true)]
    pub t_end: f64,
    /// Relative tolerance in (0, 1).
    #[arg(long, default_value_t = StepperOptions::default().rtol, allow_negative_numbers = true)]
    pub rtol: f64,
    /// Absolute tolerance in (0, 1).
    #[arg(long, default_value_t = StepperOptions::default().atol, allow_negative_numbers = true)]
    pub atol: f64,
    /// Sample spacing of trajectory.csv and the figures (default: every step and both sides
    /// of every event, with --points-per-step inside each step).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Without --dt: points per step, the step end and this many less one inside it from
    /// the dense output (1: step ends only), so that curves are smooth at any zoom. Inside
    /// summed chatter, at least 4 points along each flight.
    #[arg(long, default_value_t = Sampling::DEFAULT_POINTS_PER_STEP)]
    pub points_per_step: u32,
    /// How samples show summed chatter: `motion` (the bounces, down to --min-lift of the
    /// first) or `seat` (the compact form: the whole sequence drawn on the seat).
    #[arg(long, value_enum, default_value_t = ChatterForm::Motion)]
    pub chatter_samples: ChatterForm,
    /// Lowest bounce of a summed chatter sequence that samples show, relative to its first
    /// (lower ones are drawn on the seat).
    #[arg(long, default_value_t = ChatterSamples::DEFAULT_MIN_LIFT, allow_negative_numbers = true)]
    pub min_lift: f64,
    /// Largest integrator step.
    #[arg(long, allow_negative_numbers = true)]
    pub max_step: Option<f64>,
    /// Resolve every chatter impact down to the velocity floor instead of summing the sequence.
    #[arg(long)]
    pub resolve_chatter: bool,
    /// Sum every chatter sequence afresh instead of taking one that recurs from the last
    /// nearby one (with its linearisation error in the estimate).
    #[arg(long)]
    pub no_chatter_reuse: bool,
    /// Stepper of the free flights: `auto` (Taylor steps from the valve's series), `dop853`
    /// or `taylor`.
    #[arg(long, value_enum, default_value_t = Flights::Auto)]
    pub flights: Flights,
    /// Error bound on chatter accumulation times for the chatter map.
    #[arg(long, default_value_t = SimOptions::DEFAULT_CHATTER_TOL, allow_negative_numbers = true)]
    pub chatter_tol: f64,
    /// Impacts slower than this on a holding seat start sticking.
    #[arg(long, default_value_t = SimOptions::default().velocity_floor, allow_negative_numbers = true)]
    pub velocity_floor: f64,
    /// Stop with an error after this many steps (the trajectory has one row per step, so this
    /// also bounds its size: about 80 bytes a row).
    #[arg(long, default_value_t = SimOptions::DEFAULT_MAX_STEPS)]
    pub max_steps: u64,
    /// Stop with an error after this many events.
    #[arg(long, default_value_t = SimOptions::DEFAULT_MAX_EVENTS)]
    pub max_events: u64,
    /// Output folder.
    #[arg(long, default_value = "out/simulate")]
    pub out: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Do not write trajectory.csv (events and summary only).
    #[arg(long)]
    pub no_trajectory: bool,
    /// Do not locate the maxima of the lift (no maxima.csv): the same work as `poppet bench`.
    #[arg(long)]
    pub no_maxima: bool,
    /// Print one JSON line with the run's summary on stdout.
    #[arg(long)]
    pub json: bool,
}

/// How samples show summed chatter (see [`ChatterSamples`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ChatterForm {
    /// The bounces.
    Motion,
    /// The whole sequence on the seat.
    Seat,
}

/// The valve and the library's simulation study the flags describe (validated whole, the
/// start included).
pub fn setup(a: &SimulateArgs) -> CliResult<(Valve, SimulationStudy)> {
    let valve = a.valve.valve()?;
    let y0 = match &a.y0 {
        Some(s) => Some(parse_state(s)?),
        None => None,
    };
    let opts = SimOptions {
        stepper: StepperOptions {
            rtol: a.rtol,
            atol: a.atol,
            max_step: a.max_step.unwrap_or(f64::INFINITY),
            ..StepperOptions::default()
        },
        chatter: if a.resolve_chatter {
            ChatterMode::Resolve
        } else {
            ChatterMode::Sum { tol: a.chatter_tol }
        },
        velocity_floor: a.velocity_floor,
        reuse_chatter: !a.no_chatter_reuse,
        flights: a.flights.method(),
        // Samples only where something takes them: the trajectory file, the figures or the
        // physical summary (the events are the same either way).
        sampling: match a.dt {
            _ if a.no_trajectory && a.no_figures && a.valve.valve.is_none() => Sampling::None,
            Some(dt) => Sampling::Every(dt),
            None if a.points_per_step == 1 => Sampling::Steps,
            None => Sampling::Dense(a.points_per_step),
        },
        chatter_samples: match a.chatter_samples {
            ChatterForm::Motion => ChatterSamples::Motion {
                min_lift: a.min_lift,
            },
            ChatterForm::Seat => ChatterSamples::Seat,
        },
        max_steps: a.max_steps,
        max_events: a.max_events,
        maxima: !a.no_maxima,
        ..SimOptions::default()
    };
    opts.validate()?;
    if !(a.t_end.is_finite() && a.t_end > 0.0) {
        return Err(CliError(format!(
            "--t-end {} must be finite and > 0",
            a.t_end
        )));
    }
    // The start is checked here, before any output file exists.
    let study = SimulationStudy {
        y0,
        t_end: a.t_end,
        options: opts,
    };
    study.validate(&valve)?;
    Ok((valve, study))
}

/// Checks the flags, the start and the output folder, without running.
pub fn check(a: &SimulateArgs) -> CliResult<()> {
    setup(a)?;
    crate::output::check_writable(&a.out)
}

/// The summary of a run as JSON (parameters, tolerances, counts, version).
pub fn summary(
    valve: &Valve,
    opts: &SimOptions,
    y0: &[f64; 3],
    stats: &RunStats<3>,
    wall: f64,
) -> serde_json::Value {
    let params: serde_json::Map<String, serde_json::Value> = valve
        .param_list()
        .into_iter()
        .map(|(k, v)| (k.to_string(), json!(v)))
        .collect();
    let error = match &stats.stop {
        Stop::Completed | Stop::Settled => serde_json::Value::Null,
        Stop::Failed(e) => json!(e.to_string()),
    };
    json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "model": valve.name(),
        "parameters": params,
        "y0": y0,
        "options": opts,
        "completed": !matches!(stats.stop, Stop::Failed(_)),
        "error": error,
        "wall_s": wall,
        "nfev": stats.nfev,
        "steps": stats.steps,
        "rejected": stats.rejected,
        "series_steps": stats.series_steps,
        "impacts": stats.impacts,
        "impacts_summed": stats.impacts_summed,
        "grazes": stats.grazes,
        "chatters": stats.chatters,
        "chatters_reused": stats.chatters_reused,
        "sticks": stats.sticks,
        "releases": stats.releases,
        "maxima": stats.maxima,
        "max_chatter_error": stats.max_chatter_error,
        "t_end": stats.t_end,
        "y_end": stats.y_end,
    })
}

/// Runs `poppet simulate`.
pub fn run(a: &SimulateArgs) -> CliResult<()> {
    execute(a, true).map(|_| ())
}

/// Which files a run writes beside `events.csv`, `chatter.csv` and `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunFiles {
    /// `trajectory.csv`.
    pub trajectory: bool,
    /// `maxima.csv` (the study's options must locate maxima).
    pub maxima: bool,
    /// The time series and phase portraits.
    pub figures: bool,
    /// Keep the (decimated) samples and events in memory for the caller.
    pub series: bool,
}

/// A run written to its folder: the counts, the wall time (the run and its tables), and the
/// decimated samples and events kept for figures.
pub struct Written {
    /// The run's counts and end state.
    pub stats: RunStats<3>,
    /// Wall time, seconds.
    pub wall: f64,
    /// Samples `(t, y)` kept for figures.
    pub samples: Vec<(f64, [f64; 3])>,
    /// Events `(kind, t, y)` kept for figures.
    pub events: Vec<(EventKind, f64, [f64; 3])>,
}

/// Runs `study` on `valve` into `out`: the tables streamed as the run goes, the figures after
/// it. The files of an earlier run that this one does not write are removed.
pub fn write_run(
    out: &std::path::Path,
    valve: &Valve,
    study: &SimulationStudy,
    files: RunFiles,
) -> CliResult<Written> {
    prepare_dir(out)?;
    let mut stale: Vec<&str> = Vec::new();
    if !files.trajectory {
        stale.push("trajectory.csv");
    }
    if !files.maxima {
        stale.push("maxima.csv");
    }
    if !files.figures {
        stale.extend(["timeseries.png", "timeseries.svg", "phase.png", "phase.svg"]);
    }
    crate::output::remove_stale(out, &stale)?;
    let names = valve.state_names();
    let mut head = vec!["t"];
    head.extend(names);
    let mut ev_head = vec!["kind", "t"];
    ev_head.extend(names);
    let tables = RunTables {
        trajectory: if files.trajectory {
            Some(Table::create(&out.join("trajectory.csv"), &head)?)
        } else {
            None
        },
        events: Table::create(&out.join("events.csv"), &ev_head)?,
        maxima: if files.maxima {
            Some(Table::create(&out.join("maxima.csv"), &ev_head)?)
        } else {
            None
        },
        chatter: Table::create(
            &out.join("chatter.csv"),
            &[
                "t_first",
                "t_start",
                "t_end",
                "impacts_summed",
                "complete",
                "error",
            ],
        )?,
    };
    let keep_plots = files.figures || files.series;
    // The wall time covers the run and its tables, written and in place.
    let start = Instant::now();
    let mut w = RunWriter::<3>::start(tables, keep_plots, 200_000, 20_000)?;
    let stats = match study.run_into(valve, &mut w) {
        Ok(s) => s,
        Err(e) => {
            w.abandon();
            return Err(e.into());
        }
    };
    let written = w.finish();
    let wall = start.elapsed().as_secs_f64();
    let (samples, events, bands) = written?;
    if files.figures {
        let p = valve.p;
        let title = format!(
            "relief valve: q = {}, δ = {}, κ = {}, β = {}, r = {}",
            p.q, p.delta, p.kappa, p.beta, p.r
        );
        figures::simulation(out, &title, &samples.points, &events.points, &bands)?;
    }
    Ok(Written {
        stats,
        wall,
        samples: samples.points,
        events: events.points,
    })
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute(a: &SimulateArgs, print: bool) -> CliResult<serde_json::Value> {
    let (valve, study) = setup(a)?;
    let (opts, y0) = (study.options, study.start(&valve));
    let files = RunFiles {
        trajectory: !a.no_trajectory,
        maxima: !a.no_maxima,
        figures: !a.no_figures,
        series: a.valve.valve.is_some(),
    };
    let Written {
        stats,
        wall,
        samples,
        events,
    } = write_run(&a.out, &valve, &study, files)?;
    let mut s = summary(&valve, &opts, &y0, &stats, wall);
    crate::physical::attach(&mut s, &a.valve, |u| {
        let (mut lift, mut pmin, mut pmax) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
        for (_, y) in &samples {
            lift = lift.max(y[0]);
            pmin = pmin.min(y[2]);
            pmax = pmax.max(y[2]);
        }
        let speed = events
            .iter()
            .filter(|e| e.0 == EventKind::Impact)
            .map(|e| e.2[1].abs())
            .fold(0.0, f64::max);
        json!({
            "duration_s": u.s(stats.t_end),
            "max_lift_mm": u.mm(lift),
            "pressure_range_bar": [u.bar(pmin), u.bar(pmax)],
            "max_impact_velocity_m_per_s": u.m_per_s(speed),
            "end_state": {"lift_mm": u.mm(stats.y_end[0]), "velocity_m_per_s": u.m_per_s(stats.y_end[1]), "pressure_bar": u.bar(stats.y_end[2])},
        })
    })?;
    write_json(&a.out.join("summary.json"), &s)?;
    if print && a.json {
        println!("{}", serde_json::to_string(&s)?);
    }
    if let Stop::Failed(e) = &stats.stop {
        return Err(CliError(format!(
            "{e} (results up to t = {} written to {})",
            stats.t_end,
            a.out.display()
        )));
    }
    Ok(s)
}
