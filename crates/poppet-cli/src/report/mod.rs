//! `poppet reproduce --out DIR`: runs the paper's analyses at the reference parameters in this
//! process, each part as the library study or the `poppet` command it is (the command line is
//! kept in `logs/` so any part can be rerun alone), takes the tables from the results
//! returned (no file is read back), and writes `index.html`, a self-contained report.
//! `--quick` runs the same parts at reduced resolution (for tests and a first look).

pub mod html;
mod points;

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, write_atomic, write_json};
use clap::Args;
use html::{Block, Section};
use poppet::valve::studies::{ConvergenceStudy, Diagram, DiagramStudy};
use poppet::valve::Valve;
use serde_json::{json, Value};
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

/// One `poppet` command of a part, writing into `<out>/<dir>`.
struct Job {
    dir: String,
    args: Vec<String>,
}

fn job(dir: &str, args: &[&str]) -> Job {
    Job {
        dir: dir.to_string(),
        args: args.iter().map(|s| s.to_string()).collect(),
    }
}

/// Runs one job in this process (its command line and one-line outcome go to `logs/`) and
/// returns the summary it wrote.
fn run_job(out: &Path, j: &Job) -> Result<Value, String> {
    use clap::Parser;
    let mut args = vec!["poppet".to_string()];
    args.extend(j.args.iter().cloned());
    args.push("--out".into());
    args.push(out.join(&j.dir).to_string_lossy().into_owned());
    let line = args[1..].join(" ");
    let res = match crate::Cli::try_parse_from(&args) {
        Err(e) => Err(CliError(format!("bad report command: {e}"))),
        Ok(cli) => match cli.command {
            crate::Command::Simulate(a) => crate::simulate::execute(&a, false),
            crate::Command::Equilibrium(a) => crate::equilibrium::execute(&a, false),
            crate::Command::HopfCurve(a) => crate::hopf::execute_curve(&a, false),
            crate::Command::Chart(a) => crate::chart::execute(&a, false),
            crate::Command::Preimages(a) => crate::geometry::execute_preimages(&a, false),
            crate::Command::Basins(a) => crate::geometry::execute_basins(&a, false),
            _ => Err(CliError(format!("not a report command: {line}"))),
        },
    };
    let log = match &res {
        Ok(_) => format!("$ poppet {line}\nok\n"),
        Err(e) => format!("$ poppet {line}\nerror: {e}\n"),
    };
    let name = j.dir.replace('/', "_");
    let _ = std::fs::write(out.join("logs").join(format!("{name}.log")), log);
    res.map_err(|e| format!("poppet {} failed: {e}", j.args.join(" ")))
}

fn fmt(v: &Value) -> String {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if x.fract() != 0.0 => format!("{x:.6}"),
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        Value::Null => String::new(),
        other => other.to_string(),
    }
}

/// The parts of the report: id, title, explanation, jobs.
struct Part {
    id: &'static str,
    title: &'static str,
    text: &'static str,
    jobs: Vec<Job>,
    /// The diagram study (the diagram part).
    diagram: Option<DiagramStudy>,
}

/// The five regimes shown as time series and phase portraits: folder, label, q, δ.
const REGIMES: [(&str, &str, &str, &str); 5] = [
    ("equilibrium", "stable equilibrium", "9.5", "10"),
    ("smooth-cycle", "smooth limit cycle (no impact)", "8", "10"),
    ("period-1", "period-1 impacting orbit", "2", "10"),
    (
        "period-2",
        "period-2 impacting orbit (after period doubling)",
        "1.2",
        "10",
    ),
    ("chatter", "chatter with sticking on the seat", "0.1", "20"),
];

fn parts(quick: bool) -> Vec<Part> {
    let pick = |full: &'static str, q: &'static str| if quick { q } else { full };
    let regimes = REGIMES
        .iter()
        .map(|(dir, _, q, d)| {
            job(
                &format!("regimes/{dir}"),
                &[
                    "simulate", "--q", q, "--delta", d, "--t-end", "60", "--dt", "0.01",
                ],
            )
        })
        .collect();
    vec![
        Part {
            id: "regimes",
            title: "Regimes of motion",
            text: "Time series and phase portraits at δ = 10 (and δ = 20 for chatter), from y = (0.1, 0, δ). \
                   Impacts, chatter sequences (summed to their accumulation point) and sticking are marked.",
            jobs: regimes,
            diagram: None,
        },
        Part {
            id: "equilibria",
            title: "Equilibria and the Hopf curve",
            text: "The equilibrium branch in q at δ = 10, its Hopf point with the first Lyapunov coefficient, \
                   and the Hopf curve in the (q, δ) plane with its Bautin point (super- and subcritical parts).",
            jobs: vec![
                job("equilibria/branch", &["equilibrium", "--param", "q", "--q", "0.05", "--to", "10"]),
                job("equilibria/hopf-curve", &["hopf-curve", "--delta-min", "0.01", "--delta-max", "50"]),
            ],
            diagram: None,
        },
        Part {
            id: "diagram",
            title: "One-parameter bifurcation diagram (δ = 10)",
            text: "Brute force: for each q the attractor reached by sweeping up and down (hysteresis shows as \
                   two clouds). Continuation: the equilibrium, the smooth cycle from the Hopf point down to its \
                   grazing, and the period-1 impacting orbit in both directions with its period doublings, \
                   the doubled branch followed from the first one.",
            jobs: Vec::new(),
            diagram: Some(DiagramStudy {
                impacting_range: Some((0.3, 9.0)),
                impacting_starts: vec![2.0],
                switch: true,
                ..DiagramStudy::new((0.05, 10.0), if quick { 40 } else { 300 })
            }),
        },
        Part {
            id: "chart",
            title: "Two-parameter stability chart",
            text: "The Hopf, grazing and period-doubling curves in (q, δ) over the brute-force map of \
                   attractor classes, with coexistence of a stable equilibrium and an oscillation probed \
                   from two starts.",
            jobs: vec![job(
                "chart",
                &["chart", "--n", pick("100", "14"), "--q-range", "0.05:50", "--delta-range", "1:40", "--quiet", "--allow-missing"],
            )],
            diagram: None,
        },
        Part {
            id: "geometry",
            title: "Geometry of chatter (q = 0.1, δ = 20)",
            text: "Pre-images of the grazing set on the impact section, and the basins of complete chatter \
                   (sequences that accumulate and stick) with the pre-images drawn over them.",
            jobs: vec![
                job("geometry/preimages", &["preimages", "--q", "0.1", "--delta", "20", "--k", pick("5", "3")]),
                job(
                    "geometry/basins",
                    &[
                        "basins", "--q", "0.1", "--delta", "20",
                        "--y2", pick("-0.75:-0.005:160", "-0.75:-0.005:24"),
                        "--y3", pick("17.2:20:160", "17.2:20:24"),
                        "--preimages", pick("5", "3"), "--quiet",
                    ],
                ),
            ],
            diagram: None,
        },
    ]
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

/// The blocks of one part after its jobs ran.
fn blocks(
    out: &Path,
    id: &str,
    results: &BTreeMap<String, Value>,
    diagram: Option<&Diagram>,
) -> CliResult<Vec<Block>> {
    let summary = |dir: &str| results.get(dir).cloned().unwrap_or(Value::Null);
    let fig = |file: &str, caption: &str| Block::Figure {
        file: file.to_string(),
        caption: caption.to_string(),
    };
    let mut b = Vec::new();
    match id {
        "regimes" => {
            let mut rows = Vec::new();
            for (dir, label, q, d) in REGIMES {
                let s = summary(&format!("regimes/{dir}"));
                rows.push(vec![
                    label.to_string(),
                    q.to_string(),
                    d.to_string(),
                    fmt(&s["impacts"]),
                    fmt(&s["impacts_summed"]),
                    fmt(&s["chatters"]),
                    fmt(&s["sticks"]),
                    fmt(&s["steps"]),
                    format!("{:.3}", s["wall_s"].as_f64().unwrap_or(f64::NAN)),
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
            let s = summary("equilibria/branch");
            let mut rows = Vec::new();
            for p in s["special"].as_array().into_iter().flatten() {
                // The first Lyapunov coefficient at the Hopf point, from exact derivatives.
                let (mut omega, mut l1, mut kind) = (String::new(), String::new(), String::new());
                if p["kind"] == "hopf" {
                    let y = [p["y"][0].as_f64(), p["y"][1].as_f64(), p["y"][2].as_f64()];
                    if let ([Some(a), Some(b), Some(c)], Some(q)) = (y, p["q"].as_f64()) {
                        if let Some((w, l)) = points::hopf_l1(q, [a, b, c]) {
                            omega = format!("{w:.6}");
                            l1 = format!("{l:.4e}");
                            kind = if l < 0.0 {
                                "supercritical"
                            } else {
                                "subcritical"
                            }
                            .into();
                        }
                    }
                }
                rows.push(vec![
                    fmt(&p["kind"]),
                    fmt(&p["q"]),
                    fmt(&p["y"][0]),
                    fmt(&p["y"][2]),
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
            let c = summary("equilibria/hopf-curve");
            let mut rows = Vec::new();
            for p in c["bautin"].as_array().into_iter().flatten() {
                rows.push(vec![
                    "Bautin point (l1 = 0)".into(),
                    fmt(&p["q"]),
                    fmt(&p["delta"]),
                    fmt(&p["omega"]),
                ]);
            }
            for p in c["ends"].as_array().into_iter().flatten() {
                rows.push(vec![
                    "end of the computed curve".into(),
                    fmt(&p["q"]),
                    fmt(&p["delta"]),
                    String::new(),
                ]);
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
            let Some(d) = diagram else {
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
            let s = summary("chart");
            let mut rows = Vec::new();
            for c in s["curves"].as_array().into_iter().flatten() {
                let pts = c["points"].as_array().map(|a| a.len()).unwrap_or(0);
                let special: Vec<String> = c["special"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .map(|p| {
                        format!(
                            "{} at (q, δ) = ({:.4}, {:.4})",
                            fmt(&p["kind"]),
                            p["q"].as_f64().unwrap_or(f64::NAN),
                            p["delta"].as_f64().unwrap_or(f64::NAN)
                        )
                    })
                    .collect();
                rows.push(vec![
                    fmt(&c["kind"]),
                    fmt(&c["part"]),
                    pts.to_string(),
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
            let p = summary("geometry/preimages");
            let s = summary("geometry/basins");
            let mut rows = Vec::new();
            if let Some(m) = p["points_per_k"].as_object() {
                for (k, v) in m {
                    rows.push(vec![format!("pre-image order {k}"), fmt(v)]);
                }
            }
            if let Some(m) = s["counts"].as_object() {
                for (k, v) in m {
                    rows.push(vec![format!("basin cells: {k} chatter"), fmt(v)]);
                }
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
    let parts = parts(a.quick);
    let total_jobs: usize = parts
        .iter()
        .map(|p| p.jobs.len() + usize::from(p.diagram.is_some()))
        .sum::<usize>()
        + 1;
    let pb = crate::progress::bar(total_jobs as u64, "reproduce", a.quiet);
    let clock = Instant::now();
    let mut sections = Vec::new();
    let mut failures = Vec::new();
    let mut timings = Vec::new();
    // Every part's results and the diagram, for the table of special points.
    let mut all = BTreeMap::new();
    let mut kept_diagram: Option<Diagram> = None;
    for p in &parts {
        let start = Instant::now();
        let mut failed = Vec::new();
        let mut results = BTreeMap::new();
        for j in &p.jobs {
            pb.set_message(format!("{}: {}", p.title, j.dir));
            match run_job(&a.out, j) {
                Ok(s) => {
                    // Curves the chart could not compute are failures of the report.
                    for f in s["failures"].as_array().into_iter().flatten() {
                        failed.push(format!(
                            "no {} curve: {}",
                            f["curve"].as_str().unwrap_or("?"),
                            f["error"].as_str().unwrap_or("?")
                        ));
                    }
                    // So are the chart's map points that failed.
                    if let Some(n) = s["map_failed"].as_u64().filter(|n| *n > 0) {
                        failed.push(format!(
                            "{n} map points failed, first {}",
                            s["map_first_failure"].as_str().unwrap_or("resumed")
                        ));
                    }
                    results.insert(j.dir.clone(), s);
                }
                Err(e) => failed.push(e),
            }
            pb.inc(1);
        }
        let mut diagram = None;
        if let Some(study) = &p.diagram {
            pb.set_message(format!("{}: diagram", p.title));
            let valve = crate::valve_args::reference();
            match Valve::new(valve).map_err(CliError::from).and_then(|v| {
                study
                    .compute(&v, &poppet::study::Quiet)
                    .map_err(CliError::from)
            }) {
                Ok(d) => {
                    for f in &d.failures {
                        failed.push(format!("no {}: {}", f.part.name(), f.error));
                    }
                    diagram = Some(d);
                }
                Err(e) => failed.push(format!("diagram: {e}")),
            }
            pb.inc(1);
        }
        let mut content = vec![Block::Text(p.text.to_string())];
        for e in &failed {
            content.push(Block::Failure(e.clone()));
        }
        match blocks(&a.out, p.id, &results, diagram.as_ref()) {
            Ok(bs) => content.extend(bs),
            Err(e) => {
                content.push(Block::Failure(e.0.clone()));
                failed.push(e.0.clone());
            }
        }
        for (k, v) in &results {
            all.insert(k.clone(), v.clone());
        }
        if diagram.is_some() {
            kept_diagram = diagram.take();
        }
        let wall = start.elapsed().as_secs_f64();
        timings.push(vec![
            p.title.to_string(),
            (p.jobs.len() + usize::from(p.diagram.is_some())).to_string(),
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
        let conv = Valve::new(crate::valve_args::reference())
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
        content.push(points::special_points_table(
            &all,
            kept_diagram.as_ref(),
            conv.as_ref().ok(),
        ));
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
    let r = crate::valve_args::reference();
    let intro = vec![
        Block::Text(
            "The analyses of Hős & Champneys, Grazing bifurcations and chatter in a pressure relief valve model \
             (Physica D 2012), recomputed by poppet at the reference parameters. Every figure below is also a \
             file in this folder (SVG and PNG) with its data (CSV) and summary (JSON) beside it; logs/ holds each \
             command's output."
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
