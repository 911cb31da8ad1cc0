//! `poppet reproduce --out DIR`: runs the paper's analyses at the reference parameters in this
//! process, each part as the library study it is (simulations, the equilibrium branch, the
//! Hopf curve, the diagram, the chart, the pre-images and basins), written by the commands'
//! own writers; the tables come from the typed results (no command line is parsed, no file is
//! read back). `logs/` keeps the equivalent command line of each part, so any part can be
//! rerun alone. `--quick` runs the same parts at reduced resolution.

pub mod html;
mod points;

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, write_atomic, write_json};
use clap::Args;
use html::{Block, Section};
use poppet::equilibria::hopf_curve::HopfCurve;
use poppet::sim::{RunStats, Sampling, SimOptions};
use poppet::study::Quiet;
use poppet::valve::geometry::preimages::{PreimagePoint, Section as PreimageSection};
use poppet::valve::studies::{
    Chart, ChartStudy, ChatterGeometry, ChatterGeometryStudy, ConvergenceStudy, Diagram,
    DiagramStudy, EquilibriumBranch, EquilibriumBranchStudy, HopfCurveStudy, SimulationStudy,
};
use poppet::valve::{Valve, ValveParams};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Flags of `poppet reproduce`.
#[derive(Args, Debug, Clone)]
pub struct ReproduceArgs {
    /// Output folder: index.html, report.json, one sub-folder per analysis, logs/.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Reduced resolution everywhere (seconds instead of a minute or two).
    #[arg(long)]
    pub quick: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Exit 0 even when a curve or part could not be computed (it is still shown in red and
    /// listed under `failures` in report.json).
    #[arg(long)]
    pub allow_missing: bool,
}

/// What the parts computed, typed: the report's tables are made from these.
#[derive(Default)]
pub(crate) struct Results {
    /// The regimes' runs (in the order of [`REGIMES`]) with their wall times.
    regimes: Vec<Option<(RunStats<3>, f64)>>,
    /// The equilibrium branch in q at δ = 10.
    pub(crate) branch: Option<EquilibriumBranch>,
    /// The Hopf curve.
    pub(crate) hopf_curve: Option<HopfCurve>,
    /// The diagram.
    pub(crate) diagram: Option<Diagram>,
    /// The stability chart.
    pub(crate) chart: Option<Chart>,
    /// The pre-images of the grazing set.
    preimages: Option<Vec<PreimagePoint>>,
    /// The basins of complete chatter.
    basins: Option<ChatterGeometry>,
}

/// The five regimes shown as time series and phase portraits: folder, label, q, δ.
const REGIMES: [(&str, &str, f64, f64); 5] = [
    ("equilibrium", "stable equilibrium", 9.5, 10.0),
    ("smooth-cycle", "smooth limit cycle (no impact)", 8.0, 10.0),
    ("period-1", "period-1 impacting orbit", 2.0, 10.0),
    (
        "period-2",
        "period-2 impacting orbit (after period doubling)",
        1.2,
        10.0,
    ),
    ("chatter", "chatter with sticking on the seat", 0.1, 20.0),
];

/// A part of the report: id, title, explanation.
struct Part {
    id: &'static str,
    title: &'static str,
    text: &'static str,
}

const PARTS: [Part; 5] = [
    Part {
        id: "regimes",
        title: "Regimes of motion",
        text: "Time series and phase portraits at δ = 10 (and δ = 20 for chatter), from y = (0.1, 0, δ). \
               Impacts, chatter sequences (summed to their accumulation point) and sticking are marked.",
    },
    Part {
        id: "equilibria",
        title: "Equilibria and the Hopf curve",
        text: "The equilibrium branch in q at δ = 10, its Hopf point with the first Lyapunov coefficient, \
               and the Hopf curve in the (q, δ) plane with its Bautin point (super- and subcritical parts).",
    },
    Part {
        id: "diagram",
        title: "One-parameter bifurcation diagram (δ = 10)",
        text: "Brute force: for each q the attractor reached by sweeping up and down (hysteresis shows as \
               two clouds). Continuation: the equilibrium, the smooth cycle from the Hopf point down to its \
               grazing, and the period-1 impacting orbit in both directions with its period doublings, \
               the doubled branch followed from the first one.",
    },
    Part {
        id: "chart",
        title: "Two-parameter stability chart",
        text: "The Hopf, grazing and period-doubling curves in (q, δ) over the brute-force map of \
               attractor classes, with coexistence of a stable equilibrium and an oscillation probed \
               from two starts.",
    },
    Part {
        id: "geometry",
        title: "Geometry of chatter (q = 0.1, δ = 20)",
        text: "Pre-images of the grazing set on the impact section, and the basins of complete chatter \
               (sequences that accumulate and stick) with the pre-images drawn over them.",
    },
];

/// The reference valve at (q, δ).
fn valve_at(q: f64, delta: f64) -> CliResult<Valve> {
    Ok(Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })?)
}

/// The resolution of the parts: full, or reduced with `--quick`.
struct Sizes {
    diagram_n: usize,
    chart_n: usize,
    preimage_order: usize,
    basin_cells: usize,
}

impl Sizes {
    fn of(quick: bool) -> Sizes {
        if quick {
            Sizes {
                diagram_n: 40,
                chart_n: 14,
                preimage_order: 3,
                basin_cells: 24,
            }
        } else {
            Sizes {
                diagram_n: 300,
                chart_n: 100,
                preimage_order: 5,
                basin_cells: 160,
            }
        }
    }
}

/// Runs one part: fills `r`, writes its files under `out`, returns the equivalent command
/// lines (for `logs/`) and what could not be computed.
fn run_part(
    out: &Path,
    id: &str,
    sz: &Sizes,
    r: &mut Results,
    quiet: bool,
) -> (Vec<String>, Vec<String>) {
    let mut lines = Vec::new();
    let mut failed = Vec::new();
    let mut note = |line: String, res: CliResult<()>, failed: &mut Vec<String>| {
        if let Err(e) = res {
            failed.push(format!("{line}: {e}"));
        }
        lines.push(line);
    };
    match id {
        "regimes" => {
            for (dir, _, q, d) in REGIMES {
                let line = format!(
                    "poppet simulate --q {q} --delta {d} --t-end 60 --dt 0.01 --out {}",
                    out.join("regimes").join(dir).display()
                );
                let study = SimulationStudy {
                    options: SimOptions {
                        sampling: Sampling::Every(0.01),
                        ..SimOptions::default()
                    },
                    ..SimulationStudy::new(60.0)
                };
                let files = crate::simulate::RunFiles {
                    trajectory: true,
                    maxima: true,
                    figures: true,
                    series: false,
                };
                let res = valve_at(q, d).and_then(|v| {
                    let w = crate::simulate::write_run(
                        &out.join("regimes").join(dir),
                        &v,
                        &study,
                        files,
                    )?;
                    let s = crate::simulate::summary(
                        &v,
                        &study.options,
                        &study.start(&v),
                        &w.stats,
                        w.wall,
                    );
                    write_json(&out.join("regimes").join(dir).join("summary.json"), &s)?;
                    if let poppet::sim::Stop::Failed(e) = &w.stats.stop {
                        return Err(CliError(format!(
                            "the run stopped at t = {}: {e}",
                            w.stats.t_end
                        )));
                    }
                    r.regimes.push(Some((w.stats, w.wall)));
                    Ok(())
                });
                if res.is_err() {
                    r.regimes.push(None);
                }
                note(line, res, &mut failed);
            }
        }
        "equilibria" => {
            let dir = out.join("equilibria/branch");
            let line = format!(
                "poppet equilibrium --param q --q 0.05 --to 10 --out {}",
                dir.display()
            );
            let study = EquilibriumBranchStudy {
                param: "q".into(),
                to: 10.0,
            };
            let res = valve_at(0.05, 10.0).and_then(|v| {
                let b = study.compute(&v, &Quiet)?;
                let s = crate::equilibrium::write_branch(&dir, &v, &study, &b)?;
                write_json(&dir.join("summary.json"), &s)?;
                r.branch = Some(b);
                Ok(())
            });
            note(line, res, &mut failed);
            let dir = out.join("equilibria/hopf-curve");
            let line = format!(
                "poppet hopf-curve --delta-min 0.01 --delta-max 50 --out {}",
                dir.display()
            );
            let study = HopfCurveStudy {
                delta_min: 0.01,
                delta_max: 50.0,
                ..HopfCurveStudy::DEFAULT
            };
            let res = Valve::new(ValveParams::default())
                .map_err(CliError::from)
                .and_then(|v| {
                    let clock = Instant::now();
                    let c = study.compute(&v)?;
                    let wall = clock.elapsed().as_secs_f64();
                    let s = crate::hopf::write_curve(&dir, &v, &study, &c, wall, true)?;
                    write_json(&dir.join("summary.json"), &s)?;
                    r.hopf_curve = Some(c);
                    Ok(())
                });
            note(line, res, &mut failed);
        }
        "diagram" => {
            let study = DiagramStudy {
                impacting_range: Some((0.3, 9.0)),
                impacting_starts: vec![2.0],
                switch: true,
                ..DiagramStudy::new((0.05, 10.0), sz.diagram_n)
            };
            let line = format!(
                "poppet diagram --q-range 0.05:10 --n {} --impacting-range 0.3:9 --impacting-start 2 --out {}",
                sz.diagram_n,
                out.join("diagram").display()
            );
            let res = Valve::new(ValveParams::default())
                .map_err(CliError::from)
                .and_then(|v| {
                    let d = study.compute(&v, &Quiet)?;
                    for f in &d.failures {
                        failed.push(format!("no {}: {}", f.part.name(), f.error));
                    }
                    r.diagram = Some(d);
                    Ok(())
                });
            note(line, res, &mut failed);
        }
        "chart" => {
            let dir = out.join("chart");
            let line = format!(
                "poppet chart --n {} --q-range 0.05:50 --delta-range 1:40 --out {}",
                sz.chart_n,
                dir.display()
            );
            let study = ChartStudy::new((0.05, 50.0), (1.0, 40.0), sz.chart_n);
            let res = Valve::new(ValveParams::default())
                .map_err(CliError::from)
                .and_then(|v| {
                    let (c, s) = crate::chart::compute_into(&dir, &v, &study, quiet)?;
                    write_json(&dir.join("summary.json"), &s)?;
                    // Curves the chart could not compute, and failed map points, are failures
                    // of the report.
                    failed.extend(c.missing());
                    r.chart = Some(c);
                    Ok(())
                });
            note(line, res, &mut failed);
        }
        "geometry" => {
            let dir = out.join("geometry/preimages");
            let k = sz.preimage_order;
            let line = format!(
                "poppet preimages --q 0.1 --delta 20 --k {k} --out {}",
                dir.display()
            );
            let res = valve_at(0.1, 20.0).and_then(|v| {
                let clock = Instant::now();
                let pts = crate::geometry::compute_preimages(
                    &v,
                    k,
                    None,
                    poppet::valve::studies::geometry::DEFAULT_SAMPLES,
                    PreimageSection::Impact,
                )?;
                let wall = clock.elapsed().as_secs_f64();
                let s = crate::geometry::write_preimage_files(
                    &dir,
                    &v,
                    &pts,
                    PreimageSection::Impact,
                    k,
                    wall,
                    true,
                )?;
                write_json(&dir.join("summary.json"), &s)?;
                r.preimages = Some(pts);
                Ok(())
            });
            note(line, res, &mut failed);
            let dir = out.join("geometry/basins");
            let n = sz.basin_cells;
            let line = format!(
                "poppet basins --q 0.1 --delta 20 --y2 -0.75:-0.005:{n} --y3 17.2:20:{n} --preimages {k} --out {}",
                dir.display()
            );
            let res = valve_at(0.1, 20.0).and_then(|v| {
                let study = ChatterGeometryStudy {
                    y2: poppet::sweep::Axis::new("y2", -0.75, -0.005, n)?,
                    y3: Some(poppet::sweep::Axis::new("y3", 17.2, 20.0, n)?),
                    preimages: k,
                    tol: poppet::valve::studies::geometry::DEFAULT_TOL,
                };
                study.validate(&v)?;
                let clock = Instant::now();
                let g = study.compute(&v, &Quiet)?;
                let wall = clock.elapsed().as_secs_f64();
                let s = crate::geometry::write_basins(&dir, &v, &g, wall, true)?;
                write_json(&dir.join("summary.json"), &s)?;
                r.basins = Some(g);
                Ok(())
            });
            note(line, res, &mut failed);
        }
        _ => {}
    }
    (lines, failed)
}

/// A table's number: six decimals, or as written when it is whole (`10.0`).
fn f6(x: f64) -> String {
    if x.fract() != 0.0 {
        format!("{x:.6}")
    } else {
        format!("{x:?}")
    }
}

fn now_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86400, secs % 86400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// The blocks of one part after it ran.
fn blocks(out: &Path, id: &str, r: &Results) -> CliResult<Vec<Block>> {
    let fig = |file: &str, caption: &str| Block::Figure {
        file: file.to_string(),
        caption: caption.to_string(),
    };
    let mut b = Vec::new();
    match id {
        "regimes" => {
            let mut rows = Vec::new();
            for ((_, label, q, d), run) in REGIMES.iter().zip(&r.regimes) {
                let Some((s, wall)) = run else { continue };
                rows.push(vec![
                    label.to_string(),
                    q.to_string(),
                    d.to_string(),
                    s.impacts.to_string(),
                    s.impacts_summed.to_string(),
                    s.chatters.to_string(),
                    s.sticks.to_string(),
                    s.steps.to_string(),
                    format!("{wall:.3}"),
                ]);
            }
            b.push(Block::Table {
                head: [
                    "regime",
                    "q",
                    "δ",
                    "impacts",
                    "impacts summed",
                    "chatter sequences",
                    "sticks",
                    "steps",
                    "wall s",
                ]
                .map(String::from)
                .to_vec(),
                rows,
            });
            for (dir, label, q, d) in REGIMES {
                b.push(fig(
                    &format!("regimes/{dir}/timeseries.svg"),
                    &format!("{label}: time series, q = {q}, δ = {d}"),
                ));
                b.push(fig(
                    &format!("regimes/{dir}/phase.svg"),
                    &format!("{label}: phase portraits, q = {q}, δ = {d}"),
                ));
            }
        }
        "equilibria" => {
            let mut rows = Vec::new();
            for p in r.branch.iter().flat_map(|b| b.special()) {
                // The first Lyapunov coefficient at the Hopf point, from exact derivatives.
                let (mut omega, mut l1, mut kind) = (String::new(), String::new(), String::new());
                if p.label == Some(poppet::cont::Special::Hopf) {
                    if let Some((w, l)) = points::hopf_l1(p.value, p.y) {
                        omega = f6(w);
                        l1 = format!("{l:.4e}");
                        kind = if l < 0.0 {
                            "supercritical"
                        } else {
                            "subcritical"
                        }
                        .into();
                    }
                }
                rows.push(vec![
                    p.label.map(|l| l.to_string()).unwrap_or_default(),
                    f6(p.value),
                    f6(p.y[0]),
                    f6(p.y[2]),
                    omega,
                    l1,
                    kind,
                ]);
            }
            b.push(Block::Table {
                head: ["point (δ = 10)", "q", "y1", "y3", "ω", "l1", "type"]
                    .map(String::from)
                    .to_vec(),
                rows,
            });
            let mut rows = Vec::new();
            if let Some(c) = &r.hopf_curve {
                for p in &c.bautin {
                    rows.push(vec![
                        "Bautin point (l1 = 0)".into(),
                        f6(p.param("q")),
                        f6(p.param("delta")),
                        f6(p.omega),
                    ]);
                }
                for e in &c.ends {
                    let get = |n: &str| e.iter().find(|(k, _)| k == n).map(|v| v.1);
                    rows.push(vec![
                        "end of the computed curve".into(),
                        get("q").map(f6).unwrap_or_default(),
                        get("delta").map(f6).unwrap_or_default(),
                        String::new(),
                    ]);
                }
            }
            if !rows.is_empty() {
                b.push(Block::Table {
                    head: ["Hopf curve point", "q", "δ", "ω"]
                        .map(String::from)
                        .to_vec(),
                    rows,
                });
            }
            b.push(fig(
                "equilibria/hopf-curve/hopf_curve.svg",
                "Hopf curve in (q, δ): supercritical and subcritical parts, Bautin point",
            ));
        }
        "diagram" => {
            let Some(d) = &r.diagram else {
                return Ok(b);
            };
            prepare_dir(&out.join("diagram"))?;
            let specials = crate::diagram::write(&out.join("diagram"), d, true)?;
            b.push(fig(
                "diagram/diagram.svg",
                "Continuation branches over the brute-force diagram, δ = 10",
            ));
            b.push(Block::Table {
                head: ["branch", "point", "q", "period"]
                    .map(String::from)
                    .to_vec(),
                rows: specials,
            });
        }
        "chart" => {
            let mut rows = Vec::new();
            for c in r
                .chart
                .iter()
                .flat_map(|c| &c.curves)
                .flat_map(|c| &c.curves)
            {
                let special: Vec<String> = c
                    .special
                    .iter()
                    .map(|p| format!("{} at (q, δ) = ({:.4}, {:.4})", p.kind.name(), p.q, p.delta))
                    .collect();
                rows.push(vec![
                    c.kind.family().to_string(),
                    c.kind.name().to_string(),
                    c.points.len().to_string(),
                    special.join("; "),
                ]);
            }
            b.push(Block::Table {
                head: ["curve", "part", "points", "special points"]
                    .map(String::from)
                    .to_vec(),
                rows,
            });
            b.push(fig(
                "chart/chart.svg",
                "Stability chart in (q, δ): curves over the brute-force map",
            ));
        }
        "geometry" => {
            let mut rows = Vec::new();
            let mut per_k = BTreeMap::new();
            for p in r.preimages.iter().flatten() {
                *per_k.entry(p.k).or_insert(0usize) += 1;
            }
            for (k, v) in per_k {
                rows.push(vec![format!("pre-image order {k}"), v.to_string()]);
            }
            for (k, v) in r.basins.iter().flat_map(|g| &g.counts) {
                rows.push(vec![format!("basin cells: {k} chatter"), v.to_string()]);
            }
            b.push(Block::Table {
                head: ["quantity", "count"].map(String::from).to_vec(),
                rows,
            });
            b.push(fig(
                "geometry/preimages/preimages.svg",
                "Pre-images of the grazing set on the impact section",
            ));
            b.push(fig(
                "geometry/basins/basins.svg",
                "Basins of complete chatter with the pre-images",
            ));
        }
        _ => {}
    }
    Ok(b)
}

/// Runs `poppet reproduce`.
pub fn run(a: &ReproduceArgs) -> CliResult<()> {
    prepare_dir(&a.out)?;
    prepare_dir(&a.out.join("logs"))?;
    let sz = Sizes::of(a.quick);
    let pb = crate::progress::bar(PARTS.len() as u64 + 1, "reproduce", a.quiet);
    let clock = Instant::now();
    let mut sections = Vec::new();
    let mut failures = Vec::new();
    let mut timings = Vec::new();
    let mut results = Results::default();
    for p in &PARTS {
        let start = Instant::now();
        pb.set_message(p.title.to_string());
        let (lines, mut failed) = run_part(&a.out, p.id, &sz, &mut results, true);
        let log: String = lines
            .iter()
            .map(|l| format!("$ {l}\n"))
            .chain(failed.iter().map(|f| format!("error: {f}\n")))
            .collect();
        let _ = std::fs::write(a.out.join("logs").join(format!("{}.log", p.id)), log);
        pb.inc(1);
        let mut content = vec![Block::Text(p.text.to_string())];
        match blocks(&a.out, p.id, &results) {
            Ok(bs) => content.extend(bs),
            Err(e) => failed.push(e.0.clone()),
        }
        for (k, e) in failed.iter().enumerate() {
            content.insert(1 + k, Block::Failure(e.clone()));
        }
        let wall = start.elapsed().as_secs_f64();
        timings.push(vec![
            p.title.to_string(),
            lines.len().to_string(),
            format!("{wall:.2}"),
        ]);
        failures.extend(failed.iter().map(|e| format!("{}: {e}", p.title)));
        sections.push(Section {
            id: p.id.to_string(),
            title: p.title.to_string(),
            blocks: content,
            wall_s: wall,
        });
    }
    // The special points located by the parts, and a few located again at two tolerances.
    {
        let start = Instant::now();
        pb.set_message("special points: convergence");
        let mut failed = Vec::new();
        let conv = ConvergenceStudy::default();
        let conv = Valve::new(ValveParams::default())
            .map_err(CliError::from)
            .and_then(|v| conv.compute(&v).map_err(CliError::from));
        let mut content = vec![Block::Text(
            "Every special point the parts above located, with its values; then four of them located \
             again at two integration tolerances (10⁻⁸ and 10⁻¹⁰): the change is the accuracy to give them."
                .into(),
        )];
        match &conv {
            Ok(c) => {
                for r in &c.rows {
                    for e in r.q.iter().filter_map(|q| q.as_ref().err()) {
                        failed.push(format!("{}: {e}", r.point.describe()));
                    }
                }
            }
            Err(e) => failed.push(format!("convergence: {e}")),
        }
        for e in &failed {
            content.push(Block::Failure(e.clone()));
        }
        content.push(points::special_points_table(&results, conv.as_ref().ok()));
        if let Ok(c) = &conv {
            content.push(points::convergence_table(c));
        }
        let wall = start.elapsed().as_secs_f64();
        timings.push(vec![
            "Special points".into(),
            "1".into(),
            format!("{wall:.2}"),
        ]);
        failures.extend(failed.iter().map(|e| format!("Special points: {e}")));
        sections.push(Section {
            id: "points".into(),
            title: "Special points and their accuracy".into(),
            blocks: content,
            wall_s: wall,
        });
    }
    pb.finish_and_clear();
    let total = clock.elapsed().as_secs_f64();
    let r = ValveParams::default();
    let intro = vec![
        Block::Text(
            "The analyses of Hős & Champneys, Grazing bifurcations and chatter in a pressure relief valve model \
             (Physica D 2012), recomputed by poppet at the reference parameters. Every figure below is also a \
             file in this folder (SVG and PNG) with its data (CSV) and summary (JSON) beside it; logs/ holds the \
             equivalent command line of each part, to rerun it alone."
                .into(),
        ),
        Block::Table {
            head: ["parameter", "value"].map(String::from).to_vec(),
            rows: vec![
                vec!["κ (damping)".into(), r.kappa.to_string()],
                vec!["β (compressibility)".into(), r.beta.to_string()],
                vec!["r (restitution)".into(), r.r.to_string()],
                vec!["δ (precompression)".into(), "10 (chatter and geometry: 20; chart: 1 to 40)".into()],
                vec!["q (flow rate)".into(), "swept 0.05 to 10 (chart: to 50)".into()],
            ],
        },
        Block::Table {
            head: ["run", ""].map(String::from).to_vec(),
            rows: vec![
                vec!["poppet version".into(), env!("CARGO_PKG_VERSION").into()],
                vec!["platform".into(), format!("{} {}", std::env::consts::OS, std::env::consts::ARCH)],
                vec!["threads".into(), rayon::current_num_threads().to_string()],
                vec!["generated".into(), now_utc()],
                vec!["resolution".into(), if a.quick { "quick (--quick)".into() } else { "full".into() }],
                vec!["command".into(), format!("poppet reproduce --out {}{}", a.out.display(), if a.quick { " --quick" } else { "" })],
                vec!["total wall time".into(), format!("{total:.1} s")],
            ],
        },
        Block::Table { head: ["part", "commands", "wall s"].map(String::from).to_vec(), rows: timings.clone() },
    ];
    let page = html::render(
        &a.out,
        "poppet: the relief valve of Hős & Champneys, reproduced",
        &intro,
        &sections,
    );
    write_atomic(&a.out.join("index.html"), page.as_bytes())?;
    write_json(
        &a.out.join("report.json"),
        &json!({
            "poppet_version": env!("CARGO_PKG_VERSION"), "quick": a.quick, "wall_s": total,
            "parts": timings.iter().map(|t| json!({"part": t[0], "commands": t[1], "wall_s": t[2]})).collect::<Vec<_>>(),
            "failures": failures,
        }),
    )?;
    if !failures.is_empty() && !a.allow_missing {
        return Err(CliError(format!(
            "{} part(s) failed ({}); the report {} shows the rest",
            failures.len(),
            failures.join("; "),
            a.out.join("index.html").display()
        )));
    }
    for f in &failures {
        eprintln!("poppet: missing (--allow-missing): {f}");
    }
    println!(
        "report written to {} in {total:.1} s",
        a.out.join("index.html").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    //! The report's parts are the commands' answers: the same study with the same defaults.
    use super::*;
    use clap::Parser;

    #[test]
    fn the_report_s_chart_and_regimes_are_the_commands_own() {
        let dir = tempfile::tempdir().unwrap();
        let sz = Sizes::of(true);
        let mut r = Results::default();
        let (_, failed) = run_part(dir.path(), "chart", &sz, &mut r, true);
        assert!(failed.is_empty(), "{failed:?}");
        let (_, failed) = run_part(dir.path(), "regimes", &sz, &mut r, true);
        assert!(failed.is_empty(), "{failed:?}");
        // The chart part's command line, run as a command: the same map, cell by cell.
        let cli = dir.path().join("cli-chart");
        let c = crate::Cli::try_parse_from([
            "poppet",
            "chart",
            "--n",
            "14",
            "--q-range",
            "0.05:50",
            "--delta-range",
            "1:40",
            "--quiet",
            "--allow-missing",
            "--out",
            cli.to_str().unwrap(),
        ])
        .unwrap();
        let crate::Command::Chart(a) = c.command else {
            panic!("not a chart")
        };
        crate::chart::execute(&a, false).unwrap();
        for f in ["map/map.csv", "curves.csv"] {
            assert_eq!(
                std::fs::read(dir.path().join("chart").join(f)).unwrap(),
                std::fs::read(cli.join(f)).unwrap(),
                "{f}"
            );
        }
        // A regime's events, as `poppet simulate` writes them with the part's command line.
        let sim = dir.path().join("cli-sim");
        let c = crate::Cli::try_parse_from([
            "poppet",
            "simulate",
            "--q",
            "0.1",
            "--delta",
            "20",
            "--t-end",
            "60",
            "--dt",
            "0.01",
            "--out",
            sim.to_str().unwrap(),
        ])
        .unwrap();
        let crate::Command::Simulate(a) = c.command else {
            panic!("not a simulation")
        };
        crate::simulate::execute(&a, false).unwrap();
        for f in ["events.csv", "trajectory.csv", "chatter.csv"] {
            assert_eq!(
                std::fs::read(dir.path().join("regimes/chatter").join(f)).unwrap(),
                std::fs::read(sim.join(f)).unwrap(),
                "{f}"
            );
        }
    }
}
