//! One question, one answer: the same request asked through the command line, the
//! explorer's API and a study file builds the same library study and gets the same result,
//! for the paper's valve and for a valve with a lift stop and a lift-dependent shape.

use crate::{Cli, Command};
use clap::Parser;
use poppet_serve::api;
use serde_json::json;

fn cli(args: &[&str]) -> Command {
    let mut all = vec!["poppet"];
    all.extend_from_slice(args);
    Cli::try_parse_from(all)
        .unwrap_or_else(|e| panic!("{args:?}: {e}"))
        .command
}

fn chart_args(args: &[&str]) -> crate::chart::ChartArgs {
    match cli(args) {
        Command::Chart(a) => a,
        c => panic!("not a chart: {c:?}"),
    }
}

/// The chart's request in both doors' words: CLI flags and the API's JSON body.
struct ChartAsk {
    flags: Vec<String>,
    body: serde_json::Value,
}

fn asks(n: usize) -> Vec<ChartAsk> {
    let n_s = n.to_string();
    vec![
        ChartAsk {
            flags: [
                "chart",
                "--n",
                &n_s,
                "--q-range",
                "0.05:14",
                "--delta-range",
                "1:20",
            ]
            .map(String::from)
            .to_vec(),
            body: json!({"q_range": [0.05, 14], "delta_range": [1, 20], "n": n, "curves": true}),
        },
        ChartAsk {
            flags: [
                "chart",
                "--n",
                &n_s,
                "--q-range",
                "0.5:10",
                "--delta-range",
                "2:20",
                "--lift-max",
                "1",
                "--r-stop",
                "0.5",
                "--area=0.05,-0.01",
                "--discharge=-0.02,0",
                "--kappa",
                "1",
                "--beta",
                "25",
            ]
            .map(String::from)
            .to_vec(),
            body: json!({"q_range": [0.5, 10], "delta_range": [2, 20], "n": n, "curves": true,
                         "lift_max": 1, "r_stop": 0.5, "area": [0.05, -0.01],
                         "discharge": [-0.02, 0], "kappa": 1, "beta": 25}),
        },
    ]
}

#[test]
fn the_cli_and_the_explorer_build_the_same_chart_study() {
    for ask in asks(12) {
        let flags: Vec<&str> = ask.flags.iter().map(String::as_str).collect();
        let (valve_cli, study_cli) = crate::chart::plan(&chart_args(&flags)).unwrap();
        let req: api::ChartReq = serde_json::from_value(ask.body.clone()).unwrap();
        let (valve_api, study_api) = api::chart_study(&req, &api::Limits::default())
            .unwrap_or_else(|e| panic!("{}", e.message));
        assert_eq!(valve_cli.p, valve_api.p, "{flags:?}");
        assert_eq!(study_cli, study_api, "{flags:?}");
        assert_eq!(
            study_cli.map_study(&valve_cli).unwrap(),
            study_api.map_study(&valve_api).unwrap()
        );
    }
}

#[test]
fn the_cli_and_the_explorer_classify_every_chart_cell_alike() {
    let dir = tempfile::tempdir().unwrap();
    for (k, ask) in asks(8).into_iter().enumerate() {
        let out = dir.path().join(format!("c{k}"));
        let mut flags: Vec<String> = ask.flags.clone();
        flags.extend(["--out".into(), out.to_string_lossy().into_owned()]);
        flags.extend(["--quiet".into(), "--allow-missing".into()]);
        let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
        let summary = crate::chart::execute(&chart_args(&flags), false).unwrap();
        let req: api::ChartReq = serde_json::from_value(ask.body.clone()).unwrap();
        let resp =
            api::chart(&req, &api::Limits::default()).unwrap_or_else(|e| panic!("{}", e.message));
        // The CLI's cells as it wrote them, in grid order (δ slow, q fast).
        let csv = std::fs::read_to_string(out.join("map/map.csv")).unwrap();
        let mut lines = csv.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
        let (ci, cc, cq, cd) = (col("class"), col("coexistence"), col("q"), col("delta"));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), 64);
        assert_eq!(resp.classes.len(), 64);
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r[0], i.to_string());
            assert_eq!(r[ci], resp.classes[i], "cell {i} of ask {k}");
            assert_eq!(r[cc] == "true", resp.coexistence[i], "cell {i} of ask {k}");
            assert_eq!(r[cq].parse::<f64>().unwrap(), resp.q[i % 8]);
            assert_eq!(r[cd].parse::<f64>().unwrap(), resp.delta[i / 8]);
        }
        // The curves, point by point.
        let cli_curves = summary["curves"].as_array().unwrap();
        assert_eq!(cli_curves.len(), resp.curves.len(), "ask {k}");
        for (c, a) in cli_curves.iter().zip(&resp.curves) {
            assert_eq!(c["part"], a.kind.as_str());
            let pts = c["points"].as_array().unwrap();
            assert_eq!(pts.len(), a.points.len());
            for (p, q) in pts.iter().zip(&a.points) {
                assert_eq!(p["q"].as_f64().unwrap(), q[0]);
                assert_eq!(p["delta"].as_f64().unwrap(), q[1]);
            }
        }
        assert!(!resp.curves.is_empty(), "ask {k}: no curves");
    }
}

/// Every default of every command's flags, as the library defines it: `(command, flag, value)`.
fn library_defaults() -> Vec<(&'static str, &'static str, String)> {
    use poppet::flow::StepperOptions;
    use poppet::sim::SimOptions;
    use poppet::sweep::WindowSettings;
    use poppet::valve::studies::geometry as geo;
    use poppet::valve::studies::{
        BranchStudy, ChartStudy, CheckStudy, CurveStudy, DiagramStudy, HopfCurveStudy, HopfScan,
        MapStudy, OrbitStudy, Thresholds,
    };
    let pair = |(a, b): (f64, f64)| format!("{a}:{b}");
    let s = |v: &dyn std::fmt::Display| v.to_string();
    let stepper = StepperOptions::default();
    let sim = SimOptions::default();
    let check = CheckStudy::default();
    let band = Thresholds::default().blowdown_percent;
    vec![
        (
            "simulate",
            "t_end",
            s(&poppet::valve::studies::SimulationStudy::DEFAULT_T_END),
        ),
        ("simulate", "rtol", s(&stepper.rtol)),
        ("simulate", "atol", s(&stepper.atol)),
        (
            "simulate",
            "chatter_tol",
            s(&SimOptions::DEFAULT_CHATTER_TOL),
        ),
        ("simulate", "velocity_floor", s(&sim.velocity_floor)),
        ("simulate", "max_steps", s(&sim.max_steps)),
        ("simulate", "max_events", s(&sim.max_events)),
        ("hopf", "q_min", s(&HopfScan::DEFAULT.q_min)),
        ("hopf", "q_max", s(&HopfScan::DEFAULT.q_max)),
        (
            "hopf-curve",
            "delta_min",
            s(&HopfCurveStudy::DEFAULT.delta_min),
        ),
        (
            "hopf-curve",
            "delta_max",
            s(&HopfCurveStudy::DEFAULT.delta_max),
        ),
        ("hopf-curve", "q_max", s(&HopfCurveStudy::DEFAULT.q_max)),
        ("orbit", "transient", s(&OrbitStudy::default().transient)),
        ("orbit", "window", s(&OrbitStudy::default().window)),
        ("continue", "tol", s(&BranchStudy::DEFAULT_TOL)),
        ("curve", "delta_min", s(&CurveStudy::DEFAULT_DELTA_RANGE.0)),
        ("curve", "delta_max", s(&CurveStudy::DEFAULT_DELTA_RANGE.1)),
        ("curve", "tol", s(&CurveStudy::DEFAULT_TOL)),
        ("chart", "q_range", pair(ChartStudy::DEFAULT_Q_RANGE)),
        (
            "chart",
            "delta_range",
            pair(ChartStudy::DEFAULT_DELTA_RANGE),
        ),
        ("chart", "n", s(&ChartStudy::DEFAULT_N)),
        ("sweep", "n", s(&poppet::sweep::sweep1d::DEFAULT_POINTS)),
        ("sweep", "transient", s(&WindowSettings::DEFAULT.transient)),
        ("sweep", "window", s(&WindowSettings::DEFAULT.window)),
        ("sweep", "tol", s(&poppet::sweep::sweep1d::DEFAULT_TOL)),
        ("diagram", "q_range", pair(DiagramStudy::DEFAULT_Q_RANGE)),
        ("diagram", "n", s(&DiagramStudy::DEFAULT_N)),
        ("map", "transient", s(&MapStudy::DEFAULT_WINDOW.transient)),
        ("map", "window", s(&MapStudy::DEFAULT_WINDOW.window)),
        ("map", "tol", s(&MapStudy::DEFAULT_TOL)),
        ("preimages", "k", s(&geo::DEFAULT_ORDER)),
        ("preimages", "samples", s(&geo::DEFAULT_SAMPLES)),
        (
            "basins",
            "y2",
            format!(
                "{}:{}:{}",
                geo::DEFAULT_Y2.0,
                geo::DEFAULT_Y2.1,
                geo::DEFAULT_Y2.2
            ),
        ),
        ("basins", "preimages", s(&geo::DEFAULT_ORDER)),
        ("basins", "tol", s(&geo::DEFAULT_TOL)),
        (
            "simulate",
            "points_per_step",
            s(&poppet::sim::Sampling::DEFAULT_POINTS_PER_STEP),
        ),
        (
            "simulate",
            "min_lift",
            s(&poppet::sim::ChatterSamples::DEFAULT_MIN_LIFT),
        ),
        ("check", "points", s(&check.points)),
        (
            "check",
            "max_overpressure",
            s(&Thresholds::default().max_overpressure_percent),
        ),
        ("check", "blowdown_band", format!("{},{}", band[0], band[1])),
        ("check", "transient", s(&check.window.transient)),
        ("check", "window", s(&check.window.window)),
    ]
}

/// Flags whose defaults are the shell's own, not numerics: where files go, which choice of an
/// enumeration, the server's and the benchmark's knobs.
const SHELL_KNOBS: &[(&str, &str)] = &[
    ("*", "out"),
    ("*", "param"),
    ("*", "direction"),
    ("*", "flights"),
    ("simulate", "chatter_samples"),
    ("continue", "from"),
    ("continue", "stop_at"),
    ("curve", "direction"),
    ("preimages", "section"),
    ("serve", "port"),
    ("serve", "bind"),
    ("serve", "workers"),
    ("serve", "time_limit"),
    ("bench", "repeat"),
];

#[test]
fn every_flag_default_is_the_library_s() {
    use clap::CommandFactory;
    let table = library_defaults();
    let mut seen = 0;
    let mut missing = Vec::new();
    for cmd in Cli::command().get_subcommands() {
        let name = cmd.get_name();
        for arg in cmd.get_arguments() {
            let id = arg.get_id().as_str();
            let defaults = arg.get_default_values();
            if defaults.is_empty() || defaults.iter().all(|v| v == "false") {
                continue;
            }
            let got: Vec<String> = defaults
                .iter()
                .map(|v| v.to_string_lossy().into_owned())
                .collect();
            let got = got.join(",");
            if SHELL_KNOBS
                .iter()
                .any(|(c, f)| (*c == "*" || *c == name) && *f == id)
            {
                continue;
            }
            match table.iter().find(|(c, f, _)| *c == name && *f == id) {
                Some((_, _, want)) => {
                    assert_eq!(&got, want, "poppet {name} --{id}");
                    seen += 1;
                }
                None => missing.push(format!("{name} --{id} = {got}")),
            }
        }
    }
    assert!(
        missing.is_empty(),
        "flags whose default has no home in the library: {missing:?}"
    );
    assert_eq!(seen, table.len(), "every library default is some flag's");
}

#[test]
fn the_cli_and_the_explorer_simulate_the_same_events() {
    let dir = tempfile::tempdir().unwrap();
    let asks = [
        (
            vec!["--q", "0.1", "--delta", "20"],
            json!({"q": 0.1, "delta": 20, "t_end": 40, "samples": 400}),
        ),
        (
            vec![
                "--q",
                "3",
                "--delta",
                "10",
                "--lift-max",
                "0.6",
                "--r-stop",
                "0.5",
                "--area=0.05,-0.01",
                "--discharge=-0.02,0",
            ],
            json!({"q": 3, "delta": 10, "t_end": 40, "samples": 400, "lift_max": 0.6,
                   "r_stop": 0.5, "area": [0.05, -0.01], "discharge": [-0.02, 0]}),
        ),
    ];
    for (k, (flags, body)) in asks.iter().enumerate() {
        let out = dir.path().join(format!("s{k}"));
        let out_s = out.to_string_lossy().into_owned();
        let mut all = vec!["simulate", "--t-end", "40", "--no-figures", "--out", &out_s];
        all.extend(flags.iter().copied());
        let a = match cli(&all) {
            Command::Simulate(a) => a,
            c => panic!("{c:?}"),
        };
        crate::simulate::execute(&a, false).unwrap();
        let req: api::SimulateReq = serde_json::from_value(body.clone()).unwrap();
        let resp = api::simulate(&req, &api::Limits::default())
            .unwrap_or_else(|e| panic!("{}", e.message));
        let csv = std::fs::read_to_string(out.join("events.csv")).unwrap();
        let rows: Vec<Vec<&str>> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|r| r[0] != "maximum")
            .collect();
        assert!(rows.len() > 10, "ask {k}: {} events", rows.len());
        assert_eq!(rows.len(), resp.events.len(), "ask {k}");
        assert_eq!(resp.events_dropped, 0);
        for (r, e) in rows.iter().zip(&resp.events) {
            assert_eq!(r[0], e.kind, "ask {k}");
            let t: f64 = r[1].parse().unwrap();
            let want = if e.kind == "chatter" { e.t_end } else { e.t };
            assert_eq!(t, want, "ask {k}: {} at {t}", e.kind);
            for i in 0..3 {
                assert_eq!(r[2 + i].parse::<f64>().unwrap(), e.y[i], "ask {k}");
            }
        }
        if k == 1 {
            assert!(
                rows.iter()
                    .any(|r| r[0] == "impact" && r[2].parse::<f64>().unwrap() > 0.5),
                "the stop is reached"
            );
        }
    }
}

#[test]
fn the_cli_and_the_explorer_build_the_same_diagram_study() {
    for (flags, body) in [
        (
            vec!["diagram", "--q-range", "0.05:10", "--delta", "10"],
            json!({"q_range": [0.05, 10], "delta": 10}),
        ),
        (
            vec![
                "diagram",
                "--q-range",
                "0.5:9",
                "--n",
                "80",
                "--delta",
                "12",
                "--lift-max",
                "1",
                "--r-stop",
                "0.4",
                "--area=0.1,0",
            ],
            json!({"q_range": [0.5, 9], "n": 80, "delta": 12, "lift_max": 1, "r_stop": 0.4,
                   "area": [0.1, 0]}),
        ),
    ] {
        let a = match cli(&flags) {
            Command::Diagram(a) => a,
            c => panic!("{c:?}"),
        };
        let (v_cli, s_cli) = crate::diagram::plan(&a).unwrap();
        let req: api::DiagramReq = serde_json::from_value(body).unwrap();
        let (v_api, s_api) = api::diagram_study(&req, &api::Limits::default())
            .unwrap_or_else(|e| panic!("{}", e.message));
        assert_eq!(v_cli.p, v_api.p, "{flags:?}");
        assert_eq!(s_cli, s_api, "{flags:?}");
    }
}
