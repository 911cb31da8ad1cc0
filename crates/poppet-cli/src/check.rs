//! `poppet check VALVE.toml`: the designer's verdict on a physical valve (the library's
//! `CheckStudy`), printed, as JSON, and as a one-page HTML summary with its figure.

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, write_atomic, write_json, Table};
use crate::progress::{bar, BarObserver};
use crate::valve_args::{load_physical, ValveArgs};
use clap::Args;
use poppet::sweep::WindowSettings;
use poppet::valve::studies::check::{Check, Threshold, Verdict, DEFINITIONS};
use poppet::valve::studies::{CheckStudy, Thresholds};
use poppet::valve::units::{FlowRate, PhysicalValve};
use poppet_render as figures;
use std::path::PathBuf;

/// The check's terms for `--help`, from the library's definitions.
pub fn definitions_help() -> String {
    let mut s =
        String::from("Definitions (as on the page and under `definitions` in check.json):\n");
    for d in &DEFINITIONS {
        s += &format!("  {}: {}\n", d.term, d.meaning);
    }
    s
}

/// A band as its flag's text, `LO,HI`.
fn band_text([lo, hi]: [f64; 2]) -> String {
    format!("{lo},{hi}")
}

/// Flags of `poppet check`.
#[derive(Args, Debug, Clone)]
pub struct CheckArgs {
    /// The physical valve file (TOML with units, see examples/).
    pub file: PathBuf,
    /// Dimensionless overrides of the file's values (--lift-max, --r-stop, --area, ...).
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Rated flow, with its unit (e.g. "30 l/min") [default: the file's pump flow].
    #[arg(long, value_name = "FLOW")]
    pub flow: Option<String>,
    /// Flow range checked, in l/min, as FROM:TO [default: 0 to 1.2 × rated].
    #[arg(long, value_name = "FROM:TO")]
    pub flow_range: Option<String>,
    /// Flows in each sweep (the rated flow is added).
    #[arg(long, default_value_t = CheckStudy::default().points)]
    pub points: usize,
    /// Also check with the lift limited to this fraction of the full lift (the file's
    /// max_lift, or else the equilibrium lift at the top of the range), side by side.
    #[arg(long, value_name = "FRACTION")]
    pub lift_limit: Option<f64>,
    /// Largest overpressure at the rated flow, % of the set pressure.
    #[arg(long, default_value_t = Thresholds::default().max_overpressure_percent)]
    pub max_overpressure: f64,
    /// Accepted blowdown band, % of the set pressure, as LO,HI.
    #[arg(long, value_name = "LO,HI", default_value_t = band_text(Thresholds::default().blowdown_percent))]
    pub blowdown_band: String,
    /// Time discarded at each flow before the regime is read.
    #[arg(long, default_value_t = CheckStudy::default().window.transient)]
    pub transient: f64,
    /// Time over which the regime is read at each flow.
    #[arg(long, default_value_t = CheckStudy::default().window.window)]
    pub window: f64,
    /// Output folder (check.json, check.html, points.csv, check.png/svg).
    #[arg(long, default_value = "out/check")]
    pub out: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_pair(what: &str, s: &str, sep: char) -> CliResult<(f64, f64)> {
    let bad = || {
        CliError(format!(
            "--{what}: expected two numbers as A{sep}B, got {s:?}"
        ))
    };
    let (a, b) = s.split_once(sep).ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    Ok((a, b))
}

/// The valve (file with overrides) and the study, validated.
fn plan(a: &CheckArgs) -> CliResult<(PhysicalValve, CheckStudy)> {
    if a.valve.valve.is_some() {
        return Err(CliError(
            "poppet check takes the valve file as its argument, not --valve".into(),
        ));
    }
    let file = load_physical(&a.file)?;
    let overrides = ValveArgs {
        valve: Some(a.file.clone()),
        ..a.valve.clone()
    };
    let p = overrides.params()?;
    p.validate()?;
    let physical = file.with_dimensionless(&p)?;
    let rated = match &a.flow {
        Some(s) => Some(
            s.parse::<FlowRate>()
                .map_err(|e| CliError(format!("--flow: {e}")))?
                .in_unit("l/min")?,
        ),
        None => None,
    };
    let range = match &a.flow_range {
        Some(s) => Some(parse_pair("flow-range", s, ':')?),
        None => None,
    };
    let (b0, b1) = parse_pair("blowdown-band", &a.blowdown_band, ',')?;
    let study = CheckStudy {
        rated_flow_lpm: rated,
        flow_range_lpm: range,
        points: a.points,
        lift_limit: a.lift_limit,
        thresholds: Thresholds {
            max_overpressure_percent: a.max_overpressure,
            blowdown_percent: [b0, b1],
        },
        window: WindowSettings {
            transient: a.transient,
            window: a.window,
            ..WindowSettings::default()
        },
        ..CheckStudy::default()
    };
    study.validate(&physical)?;
    Ok((physical, study))
}

/// Checks the flags, the file and the output folder without running.
pub fn check(a: &CheckArgs) -> CliResult<()> {
    plan(a)?;
    crate::output::check_writable(&a.out)
}

/// Runs `poppet check`.
pub fn run(a: &CheckArgs) -> CliResult<()> {
    let (physical, study) = plan(a)?;
    prepare_dir(&a.out)?;
    let pb = bar(0, "check", a.quiet || a.json);
    let clock = std::time::Instant::now();
    let result = study.compute(&physical, &BarObserver(pb.clone()));
    pb.finish_and_clear();
    let c = result?;
    let wall = clock.elapsed().as_secs_f64();
    // Files of an earlier check in this folder that this one does not write (a what-if,
    // figures) would sit beside the new page as if they belonged to it: remove them.
    let mut stale = Vec::new();
    if c.what_if.is_none() {
        stale.extend([
            "points-limited.csv",
            "check-limited.png",
            "check-limited.svg",
        ]);
    }
    if a.no_figures {
        stale.extend([
            "check.png",
            "check.svg",
            "check-limited.png",
            "check-limited.svg",
        ]);
    }
    crate::output::remove_stale(&a.out, &stale)?;
    write_json(&a.out.join("check.json"), &c)?;
    points_csv(&a.out.join("points.csv"), &c)?;
    if let Some(w) = &c.what_if {
        points_csv(&a.out.join("points-limited.csv"), w)?;
    }
    if !a.no_figures {
        figures::check(&a.out, "check", &c)?;
        if let Some(w) = &c.what_if {
            figures::check(&a.out, "check-limited", w)?;
        }
    }
    let uri = |stem: &str| crate::embed::png_uri(&a.out.join(format!("{stem}.png")));
    let figs = if a.no_figures {
        [None, None]
    } else {
        [
            Some(uri("check")?),
            c.what_if
                .as_ref()
                .map(|_| uri("check-limited"))
                .transpose()?,
        ]
    };
    let from = Provenance {
        file: (
            a.file.display().to_string(),
            std::fs::read_to_string(&a.file).unwrap_or_default(),
        ),
        command: std::env::args().collect::<Vec<_>>().join(" "),
        date: crate::embed::today(),
    };
    write_atomic(
        &a.out.join("check.html"),
        page(&c, [figs[0].as_deref(), figs[1].as_deref()], &from).as_bytes(),
    )?;
    if a.json {
        println!("{}", serde_json::to_string(&c)?);
    } else {
        print!("{}", text(&c));
        if let Some(w) = &c.what_if {
            println!();
            println!(
                "with the lift limited to {} of full lift ({:.3} mm):",
                study.lift_limit.unwrap_or(1.0),
                w.max_lift_mm.unwrap_or(f64::NAN)
            );
            print!("{}", text(w));
        }
        println!(
            "checked in {wall:.1} s; written to {} (check.html, check.json, points.csv)",
            a.out.display()
        );
    }
    let failures: Vec<&String> = c
        .failures
        .iter()
        .chain(c.what_if.iter().flat_map(|w| &w.failures))
        .collect();
    if !failures.is_empty() {
        return Err(CliError(format!(
            "{} part(s) of the check could not be computed: {}",
            failures.len(),
            failures
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join("; ")
        )));
    }
    Ok(())
}

fn points_csv(path: &std::path::Path, c: &Check) -> CliResult<()> {
    let mut t = Table::create(
        path,
        &[
            "flow_lpm",
            "q",
            "direction",
            "regime",
            "mean_pressure_bar",
            "peak_pressure_bar",
            "transient_peak_pressure_bar",
            "impact_velocity_m_s",
            "max_lift_mm",
        ],
    )?;
    for p in &c.points {
        t.row([
            p.flow_lpm.to_string(),
            p.q.to_string(),
            p.direction.name().to_string(),
            p.regime.name().to_string(),
            p.mean_pressure_bar.to_string(),
            p.peak_pressure_bar.to_string(),
            p.transient_peak_pressure_bar.to_string(),
            p.impact_velocity_m_s.to_string(),
            p.max_lift_mm.to_string(),
        ])?;
    }
    t.finish()
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("—".into(), |x| format!("{x:.3} {unit}"))
}

fn threshold(t: &Threshold) -> String {
    match t {
        Threshold::AtMost(x) => format!("≤ {x} %"),
        Threshold::Within([a, b]) => format!("{a} to {b} %"),
        Threshold::Property(_) => "—".into(),
    }
}

/// PASS, FAIL, `n/a` (the verdict does not apply to this valve) or `—` (it applies but has no
/// value: not judged).
fn mark(v: &Verdict) -> &'static str {
    match (v.pass, v.applies) {
        (Some(true), _) => "PASS",
        (Some(false), _) => "FAIL",
        (None, false) => "n/a",
        (None, true) => "—",
    }
}

/// The check as text.
fn text(c: &Check) -> String {
    let mut s = String::new();
    let name = c.name.as_deref().unwrap_or("valve");
    s += &format!(
        "{name}: set pressure {:.3} bar, rated flow {:.3} l/min, checked over {:.3} to {:.3} l/min\n",
        c.set_pressure_bar, c.rated_flow_lpm, c.flow_range_lpm.0, c.flow_range_lpm.1
    );
    for v in c.verdicts.iter().chain([&c.overall]) {
        s += &format!("  {:<5} {:<22} {}\n", mark(v), v.name, v.note);
    }
    let t = &c.study.thresholds;
    let d = Thresholds::default();
    s += &format!(
        "  thresholds: --max-overpressure {} (default {}), --blowdown-band {},{} (default {},{})\n",
        t.max_overpressure_percent,
        d.max_overpressure_percent,
        t.blowdown_percent[0],
        t.blowdown_percent[1],
        d.blowdown_percent[0],
        d.blowdown_percent[1]
    );
    s += "  regimes:\n";
    for r in &c.ranges {
        s += &format!(
            "    {:<5} {:>10.3} to {:>10.3} l/min  {}\n",
            r.direction.name(),
            r.from_lpm,
            r.to_lpm,
            r.regime.name()
        );
    }
    for (a, b) in &c.hysteresis {
        s += &format!("  hysteresis: up and down differ from {a:.3} to {b:.3} l/min\n");
    }
    match &c.hopf {
        Some(h) => {
            s += &format!(
                "  Hopf point at {:.3} l/min ({})\n",
                h.flow_lpm,
                h.kind.name()
            )
        }
        None => s += "  no Hopf point in the range\n",
    }
    if let Some(g) = &c.grazing {
        s += &format!(
            "  the Hopf cycle grazes the seat at {:.3} l/min\n",
            g.flow_lpm
        );
    }
    if let Some(p) = &c.pinned_from {
        s += &format!(
            "  pinned on the upper stop possible from {:.3} l/min\n",
            p.flow_lpm
        );
    }
    s += &format!(
        "  overpressure at the rated flow: mean {}, peak {}, transient {}\n",
        opt(c.overpressure_mean_percent, "%"),
        opt(c.overpressure_peak_percent, "%"),
        opt(c.overpressure_transient_percent, "%"),
    );
    s += &format!(
        "  blowdown {}, highest pressure {}, peak impact velocity {}\n",
        opt(c.blowdown_percent, "%"),
        opt(c.peak_pressure_bar, "bar"),
        opt(c.peak_impact_velocity_m_s, "m/s")
    );
    for f in &c.failures {
        s += &format!("  NOT COMPUTED: {f}\n");
    }
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// One column of the page: verdicts, numbers, regimes, figure.
fn column(c: &Check, title: &str, figure: Option<&str>) -> String {
    let mut h = format!("<div class=\"col\"><h2>{}</h2>", esc(title));
    h += "<table><tr><th>verdict</th><th>threshold</th><th>value</th><th></th><th>note</th></tr>";
    for v in c.verdicts.iter().chain([&c.overall]) {
        let class = match v.pass {
            Some(true) => "pass",
            Some(false) => "fail",
            None => "na",
        };
        h += &format!(
            "<tr class=\"{class}\"><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            v.name,
            esc(&threshold(&v.threshold)),
            v.value.map_or("—".into(), |x| format!("{x:.3}")),
            mark(v),
            esc(&v.note)
        );
    }
    for f in &c.failures {
        h += &format!(
            "<tr class=\"fail\"><td colspan=\"5\">not computed: {}</td></tr>",
            esc(f)
        );
    }
    h += "</table><table>";
    let mut row = |k: &str, v: String| h += &format!("<tr><td>{k}</td><td>{}</td></tr>", esc(&v));
    row("set pressure", format!("{:.3} bar", c.set_pressure_bar));
    row("rated flow", format!("{:.3} l/min", c.rated_flow_lpm));
    row("upper lift stop", opt(c.max_lift_mm, "mm"));
    row(
        "Hopf point",
        c.hopf.as_ref().map_or("none in the range".into(), |x| {
            format!("{:.3} l/min ({})", x.flow_lpm, x.kind.name())
        }),
    );
    row(
        "grazing of the Hopf cycle",
        opt(c.grazing.map(|g| g.flow_lpm), "l/min"),
    );
    row(
        "pinned on the stop from",
        opt(c.pinned_from.map(|g| g.flow_lpm), "l/min"),
    );
    row(
        "overpressure (mean) at rated flow",
        opt(c.overpressure_mean_percent, "%"),
    );
    row(
        "overpressure (peak) at rated flow",
        opt(c.overpressure_peak_percent, "%"),
    );
    row(
        "overpressure (transient) at rated flow",
        opt(c.overpressure_transient_percent, "%"),
    );
    row("blowdown", opt(c.blowdown_percent, "%"));
    row("highest pressure", opt(c.peak_pressure_bar, "bar"));
    row(
        "peak impact velocity",
        opt(c.peak_impact_velocity_m_s, "m/s"),
    );
    h += "</table><table><tr><th>sweep</th><th>from (l/min)</th><th>to (l/min)</th><th>regime</th></tr>";
    for r in &c.ranges {
        h += &format!(
            "<tr><td>{}</td><td>{:.3}</td><td>{:.3}</td><td>{}</td></tr>",
            r.direction.name(),
            r.from_lpm,
            r.to_lpm,
            r.regime.name()
        );
    }
    h += "</table>";
    if let Some(uri) = figure {
        h += &format!("<img src=\"{uri}\" alt=\"regimes and pressure against flow\">");
    }
    h + "</div>"
}

/// What the page was made from: the valve file as given, the command line, version and date.
pub struct Provenance {
    /// The valve file's name and text.
    pub file: (String, String),
    /// The command line.
    pub command: String,
    /// The date (UTC).
    pub date: String,
}

/// The one-page summary, self-contained: `figures` are the embedded figures (as built, and
/// with the lift limited).
fn page(c: &Check, figures: [Option<&str>; 2], from: &Provenance) -> String {
    let name = esc(c.name.as_deref().unwrap_or("valve"));
    let mut body = column(c, "as built", figures[0]);
    if let Some(w) = &c.what_if {
        let title = format!(
            "lift limited to {:.3} mm",
            w.max_lift_mm.unwrap_or(f64::NAN)
        );
        body += &column(w, &title, figures[1]);
    }
    body += "</div><h2>Definitions</h2><dl>";
    for d in &c.definitions {
        body += &format!("<dt>{}</dt><dd>{}</dd>", esc(d.term), esc(d.meaning));
    }
    body += &format!(
        "</dl><h2>Inputs</h2><p>Command: <code>{}</code><br>poppet {} · {}</p>\
         <p>Valve file <code>{}</code>:</p><pre>{}</pre><div>",
        esc(&from.command),
        c.poppet_version,
        esc(&from.date),
        esc(&from.file.0),
        esc(&from.file.1)
    );
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>poppet check: {name}</title>\
         <style>body{{font-family:sans-serif;margin:1.5em}}.cols{{display:flex;gap:2em;flex-wrap:wrap}}\
         .col{{flex:1;min-width:28em}}table{{border-collapse:collapse;margin:.8em 0}}\
         td,th{{border:1px solid #ccc;padding:.2em .5em;text-align:left}}\
         tr.pass td{{background:#e3f4e0}}tr.fail td{{background:#f9d6d5}}tr.na td{{background:#f2f2f2}}\
         img{{max-width:100%}}</style></head><body><h1>poppet check: {name}</h1>\
         <p>poppet {} · regimes from sweeps up and down in flow ({} flows each), margins from \
         the Hopf point and the grazing of its cycle. Thresholds are flags of <code>poppet check</code>: \
         <code>--max-overpressure {}</code> (default {}), <code>--blowdown-band {},{}</code> (default {},{}).</p>\
         <div class=\"cols\">{body}</div></body></html>\n",
        c.poppet_version,
        c.study.points,
        c.study.thresholds.max_overpressure_percent,
        Thresholds::default().max_overpressure_percent,
        c.study.thresholds.blowdown_percent[0],
        c.study.thresholds.blowdown_percent[1],
        Thresholds::default().blowdown_percent[0],
        Thresholds::default().blowdown_percent[1],
    )
}
