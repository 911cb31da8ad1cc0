//! `poppet reproduce --out DIR`: runs the paper's analyses at the reference parameters, each as
//! a `poppet` command in its own sub-folder (its log kept in `logs/`), then draws the combined
//! bifurcation diagram and writes `index.html`, a self-contained report. `--quick` runs the same
//! parts at reduced resolution (for tests and a first look).

pub mod diagram;
pub mod html;

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, write_atomic, write_json};
use clap::Args;
use diagram::{Curve, Diagram, Mark};
use html::{Block, Section};
use plotters::style::RGBColor;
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

/// Runs one job as a child `poppet` process; its output goes to `logs/`.
fn run_job(out: &Path, j: &Job) -> Result<(), String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the poppet binary: {e}"))?;
    let mut args = j.args.clone();
    args.push("--out".into());
    args.push(out.join(&j.dir).to_string_lossy().into_owned());
    let res = std::process::Command::new(exe)
        .args(&args)
        .output()
        .map_err(|e| format!("cannot start poppet {}: {e}", args.join(" ")))?;
    let stdout = String::from_utf8_lossy(&res.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&res.stderr).into_owned();
    let log = format!("$ poppet {}\n{stdout}{stderr}", args.join(" "));
    let name = j.dir.replace('/', "_");
    let _ = std::fs::write(out.join("logs").join(format!("{name}.log")), log);
    if res.status.success() {
        Ok(())
    } else {
        Err(format!(
            "poppet {} failed: {}",
            j.args.join(" "),
            stderr.lines().last().unwrap_or("(no message)")
        ))
    }
}

fn summary(out: &Path, dir: &str) -> Value {
    std::fs::read_to_string(out.join(dir).join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null)
}

type Rows = Vec<BTreeMap<String, String>>;

fn read_csv(path: &Path) -> CliResult<Rows> {
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| CliError(format!("cannot read {}: {e}", path.display())))?;
    let head = r.headers()?.clone();
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec?;
        rows.push(
            head.iter()
                .zip(rec.iter())
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect(),
        );
    }
    Ok(rows)
}

fn f(row: &BTreeMap<String, String>, k: &str) -> f64 {
    row.get(k).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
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
        },
        Part {
            id: "diagram",
            title: "One-parameter bifurcation diagram (δ = 10)",
            text: "Brute force: for each q the attractor reached by sweeping up and down (hysteresis shows as \
                   two clouds). Continuation: the equilibrium, the smooth cycle from the Hopf point down to its \
                   grazing, and the period-1 impacting orbit in both directions with its period doublings, \
                   the doubled branch followed from the first one.",
            jobs: vec![
                job(
                    "diagram/sweep",
                    &["sweep", "--param", "q", "--from", "0.05", "--to", "10", "--n", pick("300", "40"), "--quiet"],
                ),
                job("diagram/hopf-cycle", &["continue", "--from", "hopf", "--to", "7"]),
                job("diagram/impacting-up", &["continue", "--from", "orbit", "--q", "2", "--to", "9"]),
                job("diagram/impacting-down", &["continue", "--from", "orbit", "--q", "2", "--to", "0.3", "--switch"]),
            ],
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
                        "--y2", pick("-1:-0.005:160", "-1:-0.005:24"),
                        "--y3", pick("10:20:160", "10:20:24"),
                        "--preimages", pick("5", "3"), "--quiet",
                    ],
                ),
            ],
        },
    ]
}

/// Label of a branch point worth marking.
fn marked(label: &str) -> bool {
    matches!(
        label,
        "hopf" | "grazing" | "period-doubling" | "fold" | "torus"
    )
}

fn branch_curve(rows: &Rows, label: &str, colour: RGBColor) -> Curve {
    Curve {
        label: label.to_string(),
        points: rows
            .iter()
            .map(|r| {
                (
                    f(r, "q"),
                    f(r, "amplitude"),
                    r.get("stable").map(|s| s == "true").unwrap_or(false),
                )
            })
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect(),
        colour,
    }
}

/// Draws the combined diagram from the part's CSV files.
fn combined_diagram(out: &Path) -> CliResult<Vec<Vec<String>>> {
    let d = out.join("diagram");
    let samples = read_csv(&d.join("sweep/samples.csv"))?;
    let cloud_max: Vec<(f64, f64)> = samples
        .iter()
        .filter(|r| r.get("kind").map(String::as_str) == Some("maximum"))
        .map(|r| (f(r, "q"), f(r, "value")))
        .collect();
    let cloud_impact: Vec<(f64, f64)> = samples
        .iter()
        .filter(|r| r.get("kind").map(String::as_str) == Some("impact"))
        .map(|r| (f(r, "q"), f(r, "value").abs()))
        .collect();
    let mut specials = Vec::new();
    let mut marks = Vec::new();
    let eq = read_csv(&out.join("equilibria/branch/equilibria.csv"))?;
    let eq_curve = Curve {
        label: "equilibrium".into(),
        points: eq
            .iter()
            .map(|r| {
                (
                    f(r, "q"),
                    f(r, "y1"),
                    r.get("stable").map(|s| s == "true").unwrap_or(false),
                )
            })
            .collect(),
        colour: RGBColor(40, 40, 40),
    };
    let mut note = |rows: &Rows, what: &str, panel: usize, ycol: &str, marks: &mut Vec<Mark>| {
        for r in rows {
            let l = r.get("label").cloned().unwrap_or_default();
            if marked(&l) {
                let q = f(r, "q");
                marks.push(Mark {
                    x: q,
                    y: f(r, ycol),
                    label: format!("{l} {q:.4}"),
                    panel,
                });
                specials.push(vec![
                    what.to_string(),
                    l,
                    format!("{q:.6}"),
                    r.get("period").cloned().unwrap_or_default(),
                ]);
            }
        }
    };
    note(&eq, "equilibrium", 0, "y1", &mut marks);
    let hopf = read_csv(&d.join("hopf-cycle/branch.csv"))?;
    note(&hopf, "smooth cycle", 0, "amplitude", &mut marks);
    let up = read_csv(&d.join("impacting-up/branch.csv"))?;
    note(&up, "period-1 impacting (up)", 1, "amplitude", &mut marks);
    let down = read_csv(&d.join("impacting-down/branch.csv"))?;
    note(
        &down,
        "period-1 impacting (down)",
        1,
        "amplitude",
        &mut marks,
    );
    let doubled = read_csv(&d.join("impacting-down/branch-doubled.csv")).unwrap_or_default();
    note(&doubled, "period-2 impacting", 1, "amplitude", &mut marks);
    let top = vec![
        eq_curve,
        branch_curve(&hopf, "smooth cycle (max lift)", RGBColor(31, 119, 180)),
    ];
    let mut period1 = branch_curve(&down, "period-1 impacting orbit", RGBColor(214, 39, 40));
    period1.points.reverse();
    period1
        .points
        .extend(branch_curve(&up, "", RGBColor(0, 0, 0)).points);
    let mut bottom = vec![period1];
    if !doubled.is_empty() {
        bottom.push(branch_curve(
            &doubled,
            "period-2 impacting orbit",
            RGBColor(44, 160, 44),
        ));
    }
    diagram::write(
        &d,
        "diagram",
        &Diagram {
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
fn blocks(out: &Path, id: &str) -> CliResult<Vec<Block>> {
    let fig = |file: &str, caption: &str| Block::Figure {
        file: file.to_string(),
        caption: caption.to_string(),
    };
    let mut b = Vec::new();
    match id {
        "regimes" => {
            let mut rows = Vec::new();
            for (dir, label, q, d) in REGIMES {
                let s = summary(out, &format!("regimes/{dir}"));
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
            let s = summary(out, "equilibria/branch");
            let mut rows = Vec::new();
            for p in s["special"].as_array().into_iter().flatten() {
                // The first Lyapunov coefficient at the Hopf point, from exact derivatives.
                let (mut omega, mut l1, mut kind) = (String::new(), String::new(), String::new());
                if p["kind"] == "hopf" {
                    let y = [p["y"][0].as_f64(), p["y"][1].as_f64(), p["y"][2].as_f64()];
                    if let ([Some(a), Some(b), Some(c)], Some(q)) = (y, p["q"].as_f64()) {
                        let v = crate::valve_args::ValveArgs {
                            q: Some(q),
                            ..Default::default()
                        }
                        .valve()?;
                        if let Ok((w, l)) = poppet::equilibria::hopf::first_lyapunov(&v, &[a, b, c])
                        {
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
            let c = summary(out, "equilibria/hopf-curve");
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
            let specials = combined_diagram(out)?;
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
            b.push(fig(
                "diagram/sweep/sweep.svg",
                "Brute-force sweeps up and down in q: impact speeds",
            ));
            b.push(fig(
                "diagram/hopf-cycle/branch.svg",
                "The smooth cycle from the Hopf point to grazing",
            ));
            b.push(fig(
                "diagram/impacting-up/branch.svg",
                "The period-1 impacting orbit continued up in q",
            ));
        }
        "chart" => {
            let s = summary(out, "chart");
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
            let p = summary(out, "geometry/preimages");
            let s = summary(out, "geometry/basins");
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
    let total_jobs: usize = parts.iter().map(|p| p.jobs.len()).sum();
    let pb = crate::progress::bar(total_jobs as u64, "reproduce", a.quiet);
    let clock = Instant::now();
    let mut sections = Vec::new();
    let mut failures = Vec::new();
    let mut timings = Vec::new();
    for p in &parts {
        let start = Instant::now();
        let mut failed = Vec::new();
        for j in &p.jobs {
            pb.set_message(format!("{}: {}", p.title, j.dir));
            if let Err(e) = run_job(&a.out, j) {
                failed.push(e);
            }
            pb.inc(1);
        }
        // Curves the chart could not compute are failures of the report, not warnings in a log.
        if failed.is_empty() {
            for j in &p.jobs {
                let s = summary(&a.out, &j.dir);
                for f in s["failures"].as_array().into_iter().flatten() {
                    failed.push(format!(
                        "no {} curve: {}",
                        f["curve"].as_str().unwrap_or("?"),
                        f["error"].as_str().unwrap_or("?")
                    ));
                }
            }
        }
        let mut content = vec![Block::Text(p.text.to_string())];
        for e in &failed {
            content.push(Block::Failure(e.clone()));
        }
        if failed.is_empty() || p.id == "chart" {
            match blocks(&a.out, p.id) {
                Ok(bs) => content.extend(bs),
                Err(e) => failed.push(e.0.clone()),
            }
        }
        let wall = start.elapsed().as_secs_f64();
        timings.push(vec![
            p.title.to_string(),
            p.jobs.len().to_string(),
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
