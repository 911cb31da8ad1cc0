//! The `poppet` binary end to end: files written by `simulate`, its JSON line, and one-line
//! errors with exit code 2 for bad input.

use std::path::Path;
use std::process::{Command, Output};

fn poppet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_poppet"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Runs the binary and requires success (showing its stderr otherwise).
fn succeeds(args: &[&str]) -> Output {
    let out = poppet(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs the binary, requires success and parses its standard output as JSON.
fn json_of(args: &[&str]) -> serde_json::Value {
    serde_json::from_slice(&succeeds(args).stdout).expect("JSON on stdout")
}

fn fails_cleanly(args: &[&str], needle: &str) {
    let out = poppet(args);
    assert_eq!(out.status.code(), Some(2), "{args:?} should exit with 2");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(needle),
        "{args:?}: stderr {err:?} lacks {needle:?}"
    );
    assert_eq!(err.trim().lines().count(), 1, "one-line error, got {err:?}");
    assert!(!err.contains("panicked"));
}

#[test]
fn simulate_writes_data_summary_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("run");
    let out = succeeds(&[
        "simulate",
        "--q",
        "0.1",
        "--delta",
        "20",
        "--t-end",
        "12",
        "--out",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    let line = String::from_utf8(out.stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(line.trim()).unwrap();
    for key in [
        "wall_s", "nfev", "steps", "impacts", "sticks", "t_end", "y_end",
    ] {
        assert!(v.get(key).is_some(), "JSON lacks {key}");
    }
    assert!(v["sticks"].as_u64().unwrap() >= 1);
    assert_eq!(v["t_end"].as_f64().unwrap(), 12.0);
    for f in [
        "trajectory.csv",
        "events.csv",
        "summary.json",
        "timeseries.png",
        "timeseries.svg",
        "phase.png",
        "phase.svg",
    ] {
        assert!(out_dir.join(f).exists(), "{f} missing");
    }
    let events = std::fs::read_to_string(out_dir.join("events.csv")).unwrap();
    let mut lines = events.lines();
    assert_eq!(lines.next(), Some("kind,t,y1,y2,y3"));
    let kinds: std::collections::BTreeSet<&str> =
        lines.map(|l| l.split(',').next().unwrap()).collect();
    for k in &kinds {
        assert!(
            ["impact", "graze", "chatter", "stick", "release"].contains(k),
            "{k}"
        );
    }
    assert!(kinds.contains("impact") && kinds.contains("stick") && kinds.contains("release"));
    let traj = std::fs::read_to_string(out_dir.join("trajectory.csv")).unwrap();
    assert!(traj.starts_with("t,y1,y2,y3\n"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["parameters"]["delta"], 20.0);
    assert!(summary["poppet_version"].is_string());
    assert!(!Path::new(&format!("{}.part", out_dir.join("events.csv").display())).exists());
}

#[test]
fn bad_input_gets_one_line_and_exit_code_two() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("x");
    let o = o.to_str().unwrap();
    fails_cleanly(&["simulate", "--r", "1", "--out", o], "r = 1");
    fails_cleanly(&["simulate", "--r", "-0.5", "--out", o], "restitution");
    fails_cleanly(&["simulate", "--beta", "0", "--out", o], "beta");
    fails_cleanly(&["simulate", "--kappa", "-1", "--out", o], "kappa");
    fails_cleanly(&["simulate", "--q", "-1", "--out", o], "flow rate");
    fails_cleanly(&["simulate", "--q", "NaN", "--out", o], "finite");
    fails_cleanly(
        &["simulate", "--y0", "-0.1,0,10", "--out", o],
        "below the seat",
    );
    fails_cleanly(&["simulate", "--y0", "0.1,0,0", "--out", o], "domain");
    fails_cleanly(&["simulate", "--y0", "0.1,0", "--out", o], "three");
    fails_cleanly(&["simulate", "--y0", "a,b,c", "--out", o], "not a number");
    fails_cleanly(&["simulate", "--t-end", "0", "--out", o], "t-end");
    fails_cleanly(&["simulate", "--t-end", "-5", "--out", o], "t-end");
    fails_cleanly(&["simulate", "--rtol", "0", "--out", o], "rtol");
    fails_cleanly(&["simulate", "--atol", "2", "--out", o], "atol");
    fails_cleanly(&["simulate", "--dt", "0", "--out", o], "dt");
}

#[test]
fn unwritable_output_folder_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let inside = file.join("sub");
    fails_cleanly(
        &[
            "simulate",
            "--t-end",
            "1",
            "--out",
            inside.to_str().unwrap(),
        ],
        "output folder",
    );
}

#[test]
fn a_budget_stop_still_writes_what_it_has() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("b");
    let out = poppet(&[
        "simulate",
        "--q",
        "0.1",
        "--delta",
        "20",
        "--t-end",
        "1000",
        "--max-events",
        "20",
        "--no-figures",
        "--out",
        o.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("event budget"), "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["completed"], false);
    // The budget counts every event; maxima are written to their own table.
    let rows = |f: &str| std::fs::read_to_string(o.join(f)).unwrap().lines().count() - 1;
    assert_eq!(rows("events.csv") + rows("maxima.csv"), 20);
}

#[test]
fn bench_prints_a_case_as_json() {
    // Case (a): the counts and end state are the library's run of the same case, and the
    // impacts are the run's length over the attracting orbit's period (it is stable, with
    // multipliers well inside the circle, so the transient costs at most a couple).
    use poppet::sim::{Discard, SimOptions, Simulator};
    use poppet::valve::{Valve, ValveParams};
    let out = poppet(&["bench", "--repeat", "1", "--json", "--case", "a"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let cases: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(cases.len(), 1);
    let c = &cases[0];
    assert!(c["wall_s"].as_f64().unwrap() > 0.0);
    let v = Valve::new(ValveParams {
        q: 2.0,
        delta: 10.0,
        ..ValveParams::default()
    })
    .unwrap();
    let mut o = SimOptions::at_tolerance(1e-10);
    o.maxima = false;
    let s = Simulator::new(&v, o)
        .unwrap()
        .run(0.0, [0.1, 0.0, 10.0], 2000.0, &mut Discard)
        .unwrap();
    assert_eq!(c["impacts"].as_u64().unwrap(), s.impacts);
    assert_eq!(c["steps"].as_u64().unwrap(), s.steps);
    assert_eq!(c["sticks"].as_u64().unwrap(), 0);
    for i in 0..3 {
        assert_eq!(c["y_end"][i].as_f64().unwrap(), s.y_end[i], "y_end[{i}]");
    }
    let orbit = poppet(&["orbit", "--q", "2", "--delta", "10", "--json"]);
    let o: serde_json::Value = serde_json::from_slice(&orbit.stdout).unwrap();
    assert_eq!(o["impacts_per_period"], 1);
    let per = 2000.0 / o["period"].as_f64().unwrap();
    let n = s.impacts as f64;
    assert!(
        n <= per.ceil() && n >= per.floor() - 2.0,
        "{n} impacts, {per} periods"
    );
}

#[test]
fn hopf_json_lists_points_with_their_kind() {
    let out = poppet(&["hopf", "--delta", "10", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 1);
    for key in ["q", "delta", "omega", "l1", "kind"] {
        assert!(pts[0].get(key).is_some(), "{key}");
    }
    assert_eq!(pts[0]["kind"], "supercritical");
    assert_eq!(pts[0]["delta"], 10.0);
}

#[test]
fn no_hopf_point_is_an_answer_not_an_error() {
    let out = poppet(&["hopf", "--delta", "10", "--q-max", "5"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("no Hopf point for δ = 10"), "{text}");
    let out = poppet(&["hopf", "--delta", "10", "--q-max", "5", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["points"].as_array().unwrap().is_empty());
}

#[test]
fn hopf_curve_writes_csv_figure_and_json_with_the_bautin_point() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("hc");
    let v = json_of(&[
        "hopf-curve",
        "--delta-min",
        "0.01",
        "--delta-max",
        "50",
        "--out",
        o.to_str().unwrap(),
        "--json",
    ]);
    let b = v["bautin"].as_array().unwrap();
    assert_eq!(b.len(), 1);
    assert!(b[0]["q"].as_f64().unwrap() > 0.0 && b[0]["delta"].as_f64().unwrap() > 0.0);
    let pts = v["points"].as_array().unwrap();
    assert!(pts.len() > 20);
    let kinds: std::collections::BTreeSet<&str> =
        pts.iter().map(|p| p["kind"].as_str().unwrap()).collect();
    assert!(kinds.contains("supercritical") && kinds.contains("subcritical"));
    for f in [
        "hopf_curve.csv",
        "summary.json",
        "hopf_curve.png",
        "hopf_curve.svg",
    ] {
        assert!(o.join(f).exists(), "{f}");
    }
}

#[test]
fn equilibrium_point_and_branch() {
    let out = poppet(&["equilibrium", "--q", "2", "--delta", "10", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["eigenvalues"].as_array().unwrap().len(), 3);
    assert_eq!(v["stable"], false);
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("eq");
    let v = json_of(&[
        "equilibrium",
        "--param",
        "q",
        "--to",
        "20",
        "--out",
        o.to_str().unwrap(),
        "--json",
    ]);
    let kinds: Vec<&str> = v["special"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["kind"].as_str().unwrap())
        .collect();
    assert!(
        kinds.contains(&"hopf") && kinds.contains(&"boundary"),
        "{kinds:?}"
    );
    assert!(o.join("equilibria.csv").exists());
}

#[test]
fn bad_input_to_the_stability_commands() {
    fails_cleanly(&["hopf", "--delta", "-1"], "delta");
    fails_cleanly(&["hopf", "--q-min", "5", "--q-max", "1"], "q range");
    fails_cleanly(
        &["hopf-curve", "--delta-min", "5", "--delta-max", "1"],
        "δ range",
    );
    fails_cleanly(&["hopf-curve", "--kappa", "-1"], "kappa");
    fails_cleanly(&["equilibrium", "--param", "q"], "--to");
    fails_cleanly(
        &["equilibrium", "--param", "nope", "--to", "3"],
        "unknown parameter",
    );
    fails_cleanly(&["equilibrium", "--r", "1.5"], "restitution");
}

fn map_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "map",
        "--q",
        "0.2:10:24",
        "--delta",
        "1:20:20",
        "--probe",
        "--quiet",
        "--no-figures",
        "--out",
        out,
    ];
    v.extend_from_slice(extra);
    v
}

#[test]
fn map_shards_merged_equal_the_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let out = poppet(&map_args(whole.to_str().unwrap(), &[]));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let shard_dirs: Vec<std::path::PathBuf> =
        (0..3).map(|i| dir.path().join(format!("s{i}"))).collect();
    // Three separate processes, one per shard.
    let children: Vec<_> = shard_dirs
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let shard = format!("{i}/3");
            Command::new(env!("CARGO_BIN_EXE_poppet"))
                .args(map_args(d.to_str().unwrap(), &["--shard", &shard]))
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let merged = dir.path().join("merged");
    let mut args = vec!["merge", "--no-figures", "--out", merged.to_str().unwrap()];
    args.extend(shard_dirs.iter().map(|d| d.to_str().unwrap()));
    let out = poppet(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let a = std::fs::read(whole.join("map.csv")).unwrap();
    let b = std::fs::read(merged.join("map.csv")).unwrap();
    assert_eq!(a, b, "merged shards differ from the unsharded map");
    // Merging an incomplete set, or shards of another study, is refused.
    let out = poppet(&[
        "merge",
        "--no-figures",
        "--out",
        merged.to_str().unwrap(),
        shard_dirs[0].to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let other = dir.path().join("other");
    poppet(&[
        "map",
        "--q",
        "0.2:10:24",
        "--delta",
        "1:20:21",
        "--shard",
        "1/3",
        "--quiet",
        "--no-figures",
        "--out",
        other.to_str().unwrap(),
    ]);
    let out = poppet(&[
        "merge",
        "--no-figures",
        "--out",
        merged.to_str().unwrap(),
        shard_dirs[0].to_str().unwrap(),
        other.to_str().unwrap(),
        shard_dirs[2].to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("another study"));
}

#[test]
fn killed_map_resumes_to_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    assert!(poppet(&map_args(whole.to_str().unwrap(), &[]))
        .status
        .success());
    let expected = std::fs::read(whole.join("map.csv")).unwrap();
    // A real kill part-way.
    let killed = dir.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_poppet"))
        .args(map_args(killed.to_str().unwrap(), &[]))
        .spawn()
        .unwrap();
    let csv = killed.join("map.csv");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&csv)
        .map(|t| t.lines().count())
        .unwrap_or(0)
        < 20
        && start.elapsed().as_secs() < 20
    {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(poppet(&map_args(killed.to_str().unwrap(), &[]))
        .status
        .success());
    assert_eq!(std::fs::read(&csv).unwrap(), expected);
    // A torn last line (killed mid-write) is dropped and recomputed.
    let torn = dir.path().join("torn");
    std::fs::create_dir_all(&torn).unwrap();
    std::fs::copy(whole.join("study.json"), torn.join("study.json")).unwrap();
    let text = String::from_utf8(expected.clone()).unwrap();
    let keep: String = text.lines().take(100).map(|l| format!("{l}\n")).collect();
    std::fs::write(torn.join("map.csv"), format!("{keep}17,0.2,4.0,impact")).unwrap();
    assert!(poppet(&map_args(torn.to_str().unwrap(), &[]))
        .status
        .success());
    assert_eq!(std::fs::read(torn.join("map.csv")).unwrap(), expected);
}

#[test]
fn bad_map_and_sweep_input() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("m");
    let o = o.to_str().unwrap();
    fails_cleanly(&["map", "--q", "0.1:10:5", "--out", o], "exactly two axes");
    fails_cleanly(
        &["map", "--q", "0.1:10:5", "--delta", "1:2", "--out", o],
        "A:B:N",
    );
    fails_cleanly(
        &[
            "map", "--q", "0.1:10:5", "--delta", "1:5:5", "--r", "x", "--out", o,
        ],
        "neither a number",
    );
    fails_cleanly(
        &[
            "map", "--q", "0.1:10:5", "--delta", "1:5:5", "--shard", "3/3", "--out", o,
        ],
        "shard",
    );
    fails_cleanly(
        &["map", "--q", "-1:10:5", "--delta", "1:5:5", "--out", o],
        "flow rate",
    );
    fails_cleanly(
        &["sweep", "--from", "1", "--to", "1", "--n", "5", "--out", o],
        "distinct",
    );
    fails_cleanly(
        &[
            "sweep", "--from", "1", "--to", "3", "--window", "0", "--out", o,
        ],
        "window",
    );
}

#[test]
fn sweep_writes_classes_samples_and_figure() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("s");
    succeeds(&[
        "sweep",
        "--delta",
        "10",
        "--from",
        "1",
        "--to",
        "9",
        "--n",
        "5",
        "--quiet",
        "--out",
        o.to_str().unwrap(),
    ]);
    let classes = std::fs::read_to_string(o.join("classes.csv")).unwrap();
    let mut lines = classes.lines();
    assert_eq!(
        lines.next().unwrap(),
        "q,class,period,direction,amplitude,max_impact_velocity"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 10, "5 values up and down");
    for f in ["samples.csv", "summary.json", "sweep.png", "sweep.svg"] {
        assert!(o.join(f).exists(), "{f}");
    }
    // Classes where the attractor is known at δ = 10: above the (supercritical) Hopf point
    // q ≈ 8.49 the equilibrium, on the stable part of the period-1 branch (q between its
    // doublings, 1.37 and 6.07) the period-1 impacting orbit, with the period `poppet orbit`
    // computes by Newton on the impact map.
    let class_at = |q: &str| -> Vec<(String, String)> {
        rows.iter()
            .filter(|r| r[0] == q)
            .map(|r| (r[1].clone(), r[2].clone()))
            .collect()
    };
    assert_eq!(class_at("9").len(), 2, "q = 9 up and down");
    for (class, _) in class_at("9") {
        assert_eq!(class, "equilibrium");
    }
    for q in ["3", "5"] {
        let orbit = json_of(&["orbit", "--q", q, "--delta", "10", "--json"]);
        let t = orbit["period"].as_f64().unwrap();
        assert_eq!(class_at(q).len(), 2, "q = {q} up and down");
        for (class, period) in class_at(q) {
            assert_eq!(class, "impacting-periodic-1", "q = {q}");
            let p: f64 = period.parse().unwrap();
            assert!((p / t - 1.0).abs() < 1e-6, "q = {q}: period {p}, orbit {t}");
        }
    }
    // Just below the Hopf point (above grazing at 7.56) a smooth cycle, and at a small flow
    // periodic chatter with sticking (up to q ≈ 0.02 at δ = 10; from 0.03 the motion is
    // irregular, with sticking in some windows only).
    for (q, class) in [("8", "periodic"), ("0.02", "chatter-sticking")] {
        succeeds(&[
            "sweep",
            "--delta",
            "10",
            "--from",
            q,
            "--to",
            q,
            "--n",
            "1",
            "--quiet",
            "--no-figures",
            "--out",
            o.to_str().unwrap(),
        ]);
        let c = std::fs::read_to_string(o.join("classes.csv")).unwrap();
        let row = c.lines().nth(1).unwrap();
        assert_eq!(row.split(',').nth(1), Some(class), "q = {q}: {row}");
    }
}

#[test]
fn preimages_and_basins_write_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p");
    let v = json_of(&[
        "preimages",
        "--q",
        "0.1",
        "--delta",
        "10",
        "--k",
        "3",
        "--samples",
        "40",
        "--out",
        p.to_str().unwrap(),
        "--json",
    ]);
    assert!(v["points_per_k"]["3"].as_u64().unwrap() > 0);
    let csv = std::fs::read_to_string(p.join("preimages.csv")).unwrap();
    assert!(csv.starts_with("k,branch,y1,y2,y3\n"));
    assert!(p.join("preimages.png").exists() && p.join("preimages.svg").exists());
    let b = dir.path().join("b");
    let v = json_of(&[
        "basins",
        "--q",
        "0.1",
        "--delta",
        "10",
        "--y2",
        "-0.6:-0.01:30",
        "--y3",
        "7:10:30",
        "--preimages",
        "2",
        "--quiet",
        "--out",
        b.to_str().unwrap(),
        "--json",
    ]);
    let counts = v["counts"].as_object().unwrap();
    assert!(
        counts.contains_key("complete") && counts.contains_key("incomplete"),
        "{counts:?}"
    );
    assert_eq!(
        counts.values().map(|c| c.as_u64().unwrap()).sum::<u64>(),
        900
    );
    for f in [
        "basins.csv",
        "preimages.csv",
        "summary.json",
        "basins.png",
        "basins.svg",
    ] {
        assert!(b.join(f).exists(), "{f}");
    }
    fails_cleanly(
        &[
            "preimages",
            "--section",
            "y3=1",
            "--out",
            p.to_str().unwrap(),
        ],
        "choose impact",
    );
    fails_cleanly(
        &["preimages", "--k", "0", "--out", p.to_str().unwrap()],
        "--k",
    );
    fails_cleanly(
        &["preimages", "--r", "0", "--out", p.to_str().unwrap()],
        "cannot be reversed",
    );
    fails_cleanly(
        &["basins", "--y2", "0.1:0.5:4", "--out", b.to_str().unwrap()],
        "negative",
    );
}

#[test]
fn orbit_json_has_period_multipliers_and_stability() {
    let v = json_of(&["orbit", "--q", "2", "--delta", "10", "--json"]);
    for key in [
        "period",
        "impacts_per_period",
        "sticks",
        "multipliers",
        "stable",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    assert_eq!(v["impacts_per_period"], 1);
    assert_eq!(v["sticks"], false);
    assert_eq!(v["signature"], serde_json::json!(["flight", "impact"]));
    assert_eq!(v["multipliers"].as_array().unwrap().len(), 3);
    let out = poppet(&["orbit", "--q", "0.1", "--delta", "20", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["sticks"], true);
    fails_cleanly(
        &["orbit", "--q", "20", "--delta", "10"],
        "settles on an equilibrium",
    );
}

#[test]
fn continue_from_hopf_and_from_orbit() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("h");
    let v = json_of(&[
        "continue",
        "--from",
        "hopf",
        "--delta",
        "10",
        "--to",
        "0.5",
        "--out",
        o.to_str().unwrap(),
        "--json",
    ]);
    let kinds: Vec<&str> = v["special"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["kind"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["hopf", "grazing"]);
    for s in v["special"].as_array().unwrap() {
        for key in ["kind", "q", "delta", "period"] {
            assert!(s.get(key).is_some(), "{key}");
        }
    }
    for f in ["branch.csv", "summary.json", "branch.png", "branch.svg"] {
        assert!(o.join(f).exists(), "{f}");
    }
    let o = dir.path().join("o");
    let v = json_of(&[
        "continue",
        "--from",
        "orbit",
        "--q",
        "2",
        "--delta",
        "10",
        "--to",
        "0.5",
        "--out",
        o.to_str().unwrap(),
        "--json",
    ]);
    assert!(v["special"]
        .as_array()
        .unwrap()
        .iter()
        .any(|s| s["kind"] == "period-doubling"));
    fails_cleanly(
        &[
            "continue",
            "--to",
            "3",
            "--stop-at",
            "nope",
            "--out",
            o.to_str().unwrap(),
        ],
        "unknown event",
    );
    // An orbit with sticking is followed to where sticking ends.
    let o3 = dir.path().join("st");
    let v = json_of(&[
        "continue",
        "--q",
        "0.1",
        "--delta",
        "20",
        "--to",
        "3",
        "--out",
        o3.to_str().unwrap(),
        "--json",
    ]);
    assert!(v["special"]
        .as_array()
        .unwrap()
        .iter()
        .any(|s| s["kind"] == "sticking-onset"));
}

#[test]
fn curve_commands_write_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("g");
    let v = json_of(&[
        "curve",
        "grazing",
        "--delta",
        "10",
        "--delta-min",
        "8",
        "--delta-max",
        "12",
        "--out",
        o.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["kind"], "grazing");
    assert!(v["points"].as_array().unwrap().len() > 3);
    for f in ["curve.csv", "summary.json", "curve.png", "curve.svg"] {
        assert!(o.join(f).exists(), "{f}");
    }
    let o = dir.path().join("pd");
    succeeds(&[
        "curve",
        "period-doubling",
        "--q",
        "2",
        "--delta",
        "10",
        "--delta-min",
        "9",
        "--delta-max",
        "11",
        "--out",
        o.to_str().unwrap(),
        "--json",
        "--no-figures",
    ]);
    fails_cleanly(
        &[
            "curve",
            "grazing",
            "--delta",
            "10",
            "--delta-min",
            "20",
            "--delta-max",
            "30",
            "--out",
            o.to_str().unwrap(),
        ],
        "δ range",
    );
    fails_cleanly(
        &[
            "curve",
            "period-doubling",
            "--q",
            "0.1",
            "--delta",
            "20",
            "--delta-min",
            "10",
            "--delta-max",
            "30",
            "--out",
            o.to_str().unwrap(),
        ],
        "impacting orbit",
    );
}

#[test]
fn chart_draws_curves_over_the_map() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("c");
    let v = json_of(&[
        "chart",
        "--n",
        "12",
        "--quiet",
        "--out",
        o.to_str().unwrap(),
        "--json",
    ]);
    let kinds: Vec<&str> = v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["kind"].as_str().unwrap())
        .collect();
    for k in ["hopf", "grazing", "period-doubling"] {
        assert!(kinds.contains(&k), "{kinds:?}");
    }
    for c in v["curves"].as_array().unwrap() {
        assert!(c["points"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p.get("q").is_some() && p.get("delta").is_some()));
        assert!(c.get("special").is_some());
    }
    for f in [
        "chart.png",
        "chart.svg",
        "curves.csv",
        "summary.json",
        "map/map.csv",
    ] {
        assert!(o.join(f).exists(), "{f}");
    }
    // Values, each checked by the one-parameter tools at the middle point of a curve.
    let middle = |kind: &str| -> (f64, f64) {
        let c = v["curves"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["kind"] == kind)
            .max_by_key(|c| c["points"].as_array().unwrap().len())
            .unwrap();
        let pts = c["points"].as_array().unwrap();
        let p = &pts[pts.len() / 2];
        (p["q"].as_f64().unwrap(), p["delta"].as_f64().unwrap())
    };
    let num = |x: f64| format!("{x}");
    // Hopf: the equilibrium is stable just above the curve's q and unstable just below
    // (the supercritical part), and `poppet hopf` at that δ finds the same q.
    let (qh, dh) = middle("hopf");
    let stable = |q: f64| {
        json_of(&["equilibrium", "--q", &num(q), "--delta", &num(dh), "--json"])["stable"]
            .as_bool()
            .unwrap()
    };
    assert!(
        stable(qh * 1.01) != stable(qh * 0.99),
        "no change of stability at ({qh}, {dh})"
    );
    let h = json_of(&["hopf", "--delta", &num(dh), "--json"]);
    let qs: Vec<f64> = h["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["q"].as_f64().unwrap())
        .collect();
    assert!(
        qs.iter().any(|q| (q - qh).abs() < 1e-6 * qh),
        "{qs:?} vs {qh}"
    );
    // Grazing: the branch from the Hopf point at that δ grazes at the curve's q.
    let (qg, dg) = middle("grazing");
    let b = json_of(&[
        "continue",
        "--from",
        "hopf",
        "--delta",
        &num(dg),
        "--json",
        "--no-figures",
        "--out",
        o.join("g").to_str().unwrap(),
    ]);
    let graze = b["special"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["kind"] == "grazing")
        .unwrap()["q"]
        .as_f64()
        .unwrap();
    assert!(
        (graze - qg).abs() < 1e-6 * qg,
        "grazing at {graze}, curve {qg}"
    );
    // Period doubling: either side of the curve the attractor differs (a period-1 orbit on
    // one side, a doubled or other attractor on the other).
    // The doubling at the smallest flows (the period-1 orbit loses stability to the period-2
    // orbit below it, as in the paper); the one at larger flows coexists with other
    // attractors, which the default start may reach instead.
    let (qp, dp) = v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["kind"] == "period-doubling")
        .map(|c| {
            let pts = c["points"].as_array().unwrap();
            let p = &pts[pts.len() / 2];
            (p["q"].as_f64().unwrap(), p["delta"].as_f64().unwrap())
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    let orbit = |q: f64| {
        let o = json_of(&["orbit", "--q", &num(q), "--delta", &num(dp), "--json"]);
        (
            o["impacts_per_period"].as_u64().unwrap(),
            o["period"].as_f64().unwrap(),
        )
    };
    let (lo, hi) = (orbit(qp * 0.97), orbit(qp * 1.03));
    assert_eq!(
        (lo.0, hi.0),
        (2, 1),
        "period 2 below the doubling at ({qp}, {dp}), period 1 above: {lo:?} {hi:?}"
    );
    fails_cleanly(
        &["chart", "--q-range", "5:1", "--out", o.to_str().unwrap()],
        "q-range",
    );
}

#[test]
fn a_reader_closing_the_pipe_early_is_not_a_panic() {
    use std::process::Stdio;
    // The folder must outlive the child (a temporary TempDir would be removed while it runs).
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_poppet"))
        .args([
            "hopf-curve",
            "--delta-min",
            "0.01",
            "--delta-max",
            "100",
            "--no-figures",
            "--out",
        ])
        .arg(dir.path().join("h"))
        .arg("--json")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the pipe before the child writes: its first write then fails with a broken pipe,
    // however little it prints.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "{:?}: {err}", out.status);
}

#[test]
fn continue_through_grazing_reaches_the_branch_found_from_simulation() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    succeeds(&[
        "continue",
        "--from",
        "hopf",
        "--to",
        "1",
        "--through-grazing",
        "--no-figures",
        "--out",
        a.to_str().unwrap(),
    ]);
    succeeds(&[
        "continue",
        "--from",
        "orbit",
        "--q",
        "2",
        "--to",
        "10",
        "--no-figures",
        "--out",
        b.to_str().unwrap(),
    ]);
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p.join("summary.json")).unwrap()).unwrap()
    };
    let (sa, sb) = (read(&a), read(&b));
    assert!(a.join("branch-impacting.csv").exists());
    let q_of = |v: &serde_json::Value, key: &str, kind: &str| -> Vec<f64> {
        v[key]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["kind"] == kind)
            .map(|p| p["q"].as_f64().unwrap())
            .collect()
    };
    // The impacting branch starts at the smooth cycle's grazing point ...
    let g_smooth = q_of(&sa, "special", "grazing");
    let g_imp = q_of(&sa, "impacting_special", "grazing");
    assert_eq!(g_smooth.len(), 1);
    assert_eq!(g_imp, g_smooth);
    // ... and is the branch continued from the simulated orbit at q = 2: the same period
    // doubling, and that branch's own grazing end at the same place.
    let pd_a = q_of(&sa, "impacting_special", "period-doubling");
    let pd_b = q_of(&sb, "special", "period-doubling");
    assert!(
        pd_b.iter()
            .all(|q| pd_a.iter().any(|p| (p - q).abs() < 1e-6)),
        "{pd_a:?} {pd_b:?}"
    );
    let g_b = q_of(&sb, "special", "grazing");
    assert!((g_b[0] - g_smooth[0]).abs() < 1e-5, "{g_b:?} {g_smooth:?}");
}

#[test]
fn fold_and_sticking_onset_curves_and_curve_starts() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("fold");
    let v = json_of(&[
        "curve",
        "fold",
        "--from",
        "hopf",
        "--delta",
        "35",
        "--delta-min",
        "15",
        "--delta-max",
        "40",
        "--no-figures",
        "--json",
        "--out",
        f.to_str().unwrap(),
    ]);
    assert_eq!(v["kind"], "fold");
    assert!(v["special"]
        .as_array()
        .unwrap()
        .iter()
        .any(|p| p["kind"] == "bautin"));
    let s = dir.path().join("stick");
    let v = json_of(&[
        "curve",
        "sticking-onset",
        "--delta",
        "20",
        "--delta-min",
        "20",
        "--delta-max",
        "30",
        "--no-figures",
        "--json",
        "--out",
        s.to_str().unwrap(),
    ]);
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 40);
    // The ends: the one-parameter sticking ends at δ = 20 and 30.
    assert!((pts[0]["q"].as_f64().unwrap() - 0.10911).abs() < 1e-4);
    assert!((pts[39]["q"].as_f64().unwrap() - 0.22449).abs() < 1e-4);
    fails_cleanly(
        &["curve", "grazing", "--from", "orbit"],
        "does not start a grazing curve",
    );
    fails_cleanly(
        &["curve", "period-doubling", "--from", "x,1"],
        "give hopf, orbit or a point",
    );
    fails_cleanly(&["curve", "fold", "--delta", "10"], "no fold of cycles");
}

#[test]
fn a_chart_curve_that_cannot_be_computed_is_an_error_unless_allowed() {
    // A heavily damped valve: no impacting orbit and no sticking over δ in [1, 2].
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("chart");
    let o = out.to_str().unwrap();
    let args = [
        "chart",
        "--kappa",
        "20",
        "--delta-range",
        "1:2",
        "--q-range",
        "0.05:3",
        "--n",
        "4",
        "--quiet",
        "--out",
        o,
    ];
    fails_cleanly(&args, "no period-doubling curve");
    let mut allowed = args.to_vec();
    allowed.push("--allow-missing");
    succeeds(&allowed);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let missing: Vec<&str> = s["failures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["curve"].as_str().unwrap())
        .collect();
    assert!(missing.contains(&"period-doubling") && missing.contains(&"sticking-onset"));
    assert_eq!(s["map_failed"], 0);
    assert!(out.join("chart.png").exists());
}

#[test]
fn continue_from_hopf_needs_no_end_value_on_either_side_of_the_bautin_point() {
    let dir = tempfile::tempdir().unwrap();
    for d in ["10", "25", "40"] {
        let o = dir.path().join(d);
        let v = json_of(&[
            "continue",
            "--from",
            "hopf",
            "--delta",
            d,
            "--json",
            "--no-figures",
            "--out",
            o.to_str().unwrap(),
        ]);
        assert_eq!(v["stop"], "event", "δ = {d}: {v}");
        let kinds: Vec<&str> = v["special"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["kind"].as_str().unwrap())
            .collect();
        assert_eq!(kinds.first(), Some(&"hopf"), "δ = {d}");
        assert_eq!(kinds.last(), Some(&"grazing"), "δ = {d}");
    }
    fails_cleanly(
        &[
            "continue",
            "--from",
            "orbit",
            "--out",
            dir.path().join("x").to_str().unwrap(),
        ],
        "--to is needed",
    );
}

#[test]
fn curve_ranges_and_directions_are_checked_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("c");
    let o = o.to_str().unwrap();
    for (extra, needle) in [
        (
            ["--delta-min", "9", "--delta-max", "inf"],
            "delta-max = inf",
        ),
        (["--delta-min", "9", "--delta-max", "1e308"], "at most"),
        (["--delta-min", "-1", "--delta-max", "30"], "delta-min = -1"),
        (
            ["--direction", "sideways", "--delta-max", "30"],
            "choose down or up",
        ),
    ] {
        let mut args = vec!["curve", "grazing", "--delta", "10", "--out", o];
        args.extend(extra);
        let clock = std::time::Instant::now();
        fails_cleanly(&args, needle);
        assert!(clock.elapsed().as_secs_f64() < 5.0, "{args:?} took long");
        assert!(
            !dir.path().join("c").exists(),
            "{args:?} created its folder"
        );
    }
}

/// Adversarial inputs of the hardening issue that must be one-line errors (exit 2) before any
/// work or output: each case is (arguments, a fragment of the message).
#[test]
fn adversarial_inputs_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("out");
    let o = o.to_str().unwrap();
    let oil = example("oil-valve.toml");
    let cases: &[(&[&str], &str)] = &[
        (&["bench", "--case", "z"], "--case z"),
        (&["bench", "--repeat", "0"], "--repeat 0"),
        (&["equilibrium", "--to", "3"], "--to needs --param"),
        (
            &["equilibrium", "--param", "q", "--to", "-1", "--out", o],
            "q = -1",
        ),
        (
            &["equilibrium", "--param", "delta", "--to", "0", "--out", o],
            "delta = 0",
        ),
        (
            &["equilibrium", "--param", "r", "--to", "1.5", "--out", o],
            "r = 1.5",
        ),
        (
            &[
                "equilibrium",
                "--param",
                "q",
                "--q",
                "2",
                "--to",
                "2",
                "--out",
                o,
            ],
            "empty",
        ),
        (
            &["continue", "--param", "r", "--to", "1.5", "--out", o],
            "r = 1.5",
        ),
        (
            &["continue", "--param", "delta", "--to", "-1", "--out", o],
            "delta = -1",
        ),
        (&["continue", "--q", "2", "--to", "2", "--out", o], "empty"),
        (
            &["curve", "grazing", "--delta-min", "-1", "--out", o],
            "delta-min = -1",
        ),
        (
            &["curve", "grazing", "--direction", "sideways", "--out", o],
            "choose down or up",
        ),
        // Found by a sweep over every flag (2026-12-21): these ran for minutes or hours.
        (
            &["simulate", "--t-end", "50", "--dt", "1e-9", "--out", o],
            "step budget",
        ),
        (&["orbit", "--transient", "1e300"], "transient + window"),
        (
            &[
                "sweep", "--from", "1", "--to", "3", "--window", "1e300", "--out", o,
            ],
            "transient + window",
        ),
        (
            &[
                "map",
                "--q",
                "1:3:3",
                "--delta",
                "5:10:3",
                "--transient",
                "1e7",
                "--out",
                o,
            ],
            "transient + window",
        ),
        (&["diagram", "--lift-max", "1e-100", "--out", o], "lift_max"),
        (
            &["check", &oil, "--lift-limit", "1e-300", "--out", o],
            "lift_max",
        ),
    ];
    for (args, needle) in cases {
        let clock = std::time::Instant::now();
        fails_cleanly(args, needle);
        assert!(clock.elapsed().as_secs_f64() < 5.0, "{args:?} took long");
        assert!(
            !dir.path().join("out").exists(),
            "{args:?} created its folder"
        );
    }
}

/// `run --check` refuses exactly what the real run refuses, and a study runs nothing when any
/// of its runs is bad.
#[test]
fn run_check_agrees_with_the_run_and_a_bad_run_stops_the_whole_study() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "x").unwrap();
    let out = |n: &str| dir.path().join(n).to_string_lossy().replace('\\', "/");
    let bad = [
        ("t_end = inf", "--t-end inf"),
        ("y0 = \"0.1,0\"", "three comma-separated"),
        ("valve = \"missing.toml\"", "cannot read valve file"),
        ("t_end = 1\nbeta = 1e9", "beta = 1e9"),
    ];
    for (i, (body, needle)) in bad.iter().enumerate() {
        let f = dir.path().join(format!("s{i}.toml"));
        std::fs::write(
            &f,
            format!(
                "[[run]]\ncommand = \"simulate\"\nout = \"{}\"\n{body}\n",
                out(&format!("o{i}"))
            ),
        )
        .unwrap();
        for check in [true, false] {
            let mut args = vec!["run", f.to_str().unwrap()];
            if check {
                args.push("--check");
            }
            fails_cleanly(&args, needle);
        }
    }
    for (i, body) in [
        "command = \"map\"\nq = \"1:2:0\"\ndelta = \"1:2:3\"".to_string(),
        "command = \"map\"\nq = \"1:2:3\"".to_string(),
        format!("command = \"simulate\"\nout = \"{}/sub\"", out("afile")),
    ]
    .iter()
    .enumerate()
    {
        let f = dir.path().join(format!("m{i}.toml"));
        std::fs::write(&f, format!("[[run]]\n{body}\n")).unwrap();
        let out = poppet(&["run", f.to_str().unwrap(), "--check"]);
        assert_eq!(out.status.code(), Some(2), "{body}");
    }
    // The second run is bad: the first must not have run.
    let f = dir.path().join("two.toml");
    std::fs::write(
        &f,
        format!(
            "[[run]]\ncommand = \"simulate\"\nt_end = 1\nout = \"{}\"\n\n[[run]]\ncommand = \"simulate\"\nt_end = -1\nout = \"{}\"\n",
            out("first"),
            out("second")
        ),
    )
    .unwrap();
    fails_cleanly(&["run", f.to_str().unwrap()], "02-simulate");
    assert!(!dir.path().join("first").exists(), "the first run ran");
}

/// Data is never mixed: a map folder with rows but no study.json is refused, a resumed map
/// drops rows whose coordinates are not their index's, merge never writes into a shard or
/// another study, simulate leaves no stale file, and uniform samples end at t_end.
#[test]
fn data_is_never_mixed_across_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n);
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    // Rows without a study.json.
    std::fs::create_dir_all(d("orphan")).unwrap();
    std::fs::write(d("orphan").join("map.csv"), "index,q,delta\n0,1,1\n").unwrap();
    fails_cleanly(
        &[
            "map",
            "--q",
            "1:2:2",
            "--delta",
            "1:2:2",
            "--out",
            &s(&d("orphan")),
            "--quiet",
            "--no-figures",
        ],
        "no study.json",
    );
    // A resumed map with a row whose coordinates disagree with its index: recomputed.
    let m = s(&d("m"));
    let args = [
        "map",
        "--q",
        "1:2:2",
        "--delta",
        "9:10:2",
        "--out",
        &m,
        "--quiet",
        "--no-figures",
    ];
    succeeds(&args);
    let csv = std::fs::read_to_string(d("m").join("map.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let good = lines[1].clone();
    let mut cols: Vec<&str> = good.split(',').collect();
    cols[1] = "7.5";
    cols[3] = "forged";
    lines[1] = cols.join(",");
    std::fs::write(d("m").join("map.csv"), lines.join("\n") + "\n").unwrap();
    succeeds(&args);
    let again = std::fs::read_to_string(d("m").join("map.csv")).unwrap();
    assert!(!again.contains("forged"), "the forged row was kept");
    assert_eq!(again.lines().count(), 5);
    // Merge into one of its shards, or into another study's folder.
    fails_cleanly(
        &["merge", &m, "--out", &m, "--no-figures"],
        "one of the shards",
    );
    let other = s(&d("other"));
    succeeds(&[
        "map",
        "--q",
        "1:2:2",
        "--delta",
        "3:4:2",
        "--out",
        &other,
        "--quiet",
        "--no-figures",
    ]);
    fails_cleanly(
        &["merge", &m, "--out", &other, "--no-figures"],
        "another study",
    );
    // Stale files of an earlier simulation.
    let sim = s(&d("sim"));
    succeeds(&["simulate", "--t-end", "2", "--out", &sim, "--no-figures"]);
    assert!(d("sim").join("trajectory.csv").exists());
    succeeds(&[
        "simulate",
        "--t-end",
        "2",
        "--out",
        &sim,
        "--no-figures",
        "--no-trajectory",
    ]);
    assert!(
        !d("sim").join("trajectory.csv").exists(),
        "stale trajectory kept"
    );
    // --dt samples include t_end.
    for dt in ["0.3", "0.1", "0.7"] {
        succeeds(&[
            "simulate",
            "--t-end",
            "10",
            "--dt",
            dt,
            "--out",
            &sim,
            "--no-figures",
        ]);
        let t = std::fs::read_to_string(d("sim").join("trajectory.csv")).unwrap();
        let last: f64 = t
            .lines()
            .last()
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            (last - 10.0).abs() < 1e-12,
            "--dt {dt}: last sample at {last}"
        );
    }
}

fn example(name: &str) -> String {
    format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn check_prints_the_designers_json_and_writes_its_page() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("check");
    let v = json_of(&[
        "check",
        &example("oil-valve.toml"),
        "--points",
        "12",
        "--lift-limit",
        "0.5",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    for key in [
        "set_pressure_bar",
        "rated_flow_lpm",
        "ranges",
        "hopf",
        "overpressure_mean_percent",
        "overpressure_peak_percent",
        "overpressure_transient_percent",
        "blowdown_percent",
        "verdicts",
        "overall",
        "definitions",
        "what_if",
    ] {
        assert!(v.get(key).is_some(), "no {key} in {v}");
    }
    // The oil valve: set pressure from its file (spring × precompression / area), rated flow
    // its pump's 10 l/min, no lift dependence (no blowdown).
    assert!((v["rated_flow_lpm"].as_f64().unwrap() - 10.0).abs() < 1e-9);
    assert!(v["blowdown_percent"].is_null());
    for r in v["ranges"].as_array().unwrap() {
        for k in ["from_lpm", "to_lpm", "regime", "direction"] {
            assert!(r.get(k).is_some(), "range lacks {k}: {r}");
        }
        assert!(r["from_lpm"].as_f64() <= r["to_lpm"].as_f64());
    }
    for verdict in v["verdicts"].as_array().unwrap() {
        for k in ["name", "threshold", "value", "pass"] {
            assert!(verdict.get(k).is_some(), "verdict lacks {k}: {verdict}");
        }
    }
    // The what-if has a stop at half the full lift, and is pinned at the rated flow.
    let w = &v["what_if"];
    assert!(w["max_lift_mm"].as_f64().unwrap() > 0.0);
    let stable = w["verdicts"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["name"] == "stable-at-rated-flow")
        .unwrap();
    assert_eq!(stable["pass"], true);
    for f in [
        "check.json",
        "check.html",
        "points.csv",
        "points-limited.csv",
        "check.png",
        "check-limited.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let html = std::fs::read_to_string(out.join("check.html")).unwrap();
    assert!(html.contains("lift limited to") && html.contains("overpressure"));
}

#[test]
fn check_refuses_bad_requests_in_one_line() {
    let oil = example("oil-valve.toml");
    for (args, needle) in [
        (vec!["check", "/nonexistent.toml"], "cannot read"),
        (vec!["check", &oil, "--points", "1"], "points"),
        (vec!["check", &oil, "--lift-limit", "2"], "lift_limit"),
        (vec!["check", &oil, "--flow", "10 bar"], "--flow"),
        (vec!["check", &oil, "--flow-range", "5"], "--flow-range"),
        (
            vec!["check", &oil, "--flow-range", "0:5"],
            "outside the flow range",
        ),
        (vec!["check", &oil, "--blowdown-band", "20,2"], "blowdown"),
        (vec!["check", &oil, "--lift-max", "-1"], "lift_max"),
        (vec!["check", &oil, "--valve", &oil], "not --valve"),
    ] {
        fails_cleanly(&args, needle);
    }
}

#[test]
fn diagram_writes_its_parts_and_locates_the_hopf_point_of_the_hopf_scan() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("diagram");
    let out = dir.to_str().unwrap();
    succeeds(&[
        "diagram",
        "--delta",
        "10",
        "--q-range",
        "0.3:9",
        "--n",
        "12",
        "--out",
        out,
        "--quiet",
    ]);
    for f in [
        "samples.csv",
        "equilibrium.csv",
        "smooth-cycle.csv",
        "impacting.csv",
        "doubled.csv",
        "summary.json",
        "diagram.png",
        "diagram.svg",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["failures"].as_array().unwrap().len(), 0, "{s}");
    // The equilibrium branch's Hopf point is the Hopf scan's (an independent search).
    let eq = std::fs::read_to_string(dir.join("equilibrium.csv")).unwrap();
    let q_branch: f64 = eq
        .lines()
        .find(|l| l.ends_with(",hopf"))
        .expect("a Hopf point on the branch")
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let h = json_of(&["hopf", "--delta", "10", "--json"]);
    let q_scan = h["points"][0]["q"].as_f64().unwrap();
    assert!((q_branch - q_scan).abs() < 1e-6, "{q_branch} vs {q_scan}");
    // Every impacting point lies inside the range it was given.
    let imp = std::fs::read_to_string(dir.join("impacting.csv")).unwrap();
    for l in imp.lines().skip(1) {
        let q: f64 = l.split(',').next().unwrap().parse().unwrap();
        assert!((0.3..=9.0).contains(&q), "impacting point at q = {q}");
    }
    fails_cleanly(&["diagram", "--n", "1", "--out", out], "--n");
    fails_cleanly(&["diagram", "--q-range", "5:1", "--out", out], "q-range");
    fails_cleanly(
        &["diagram", "--impacting-range", "x", "--out", out],
        "impacting-range",
    );
}

/// The rows of a CSV table after its header: the first field and the numbers after it.
fn table(path: &Path) -> Vec<(String, Vec<f64>)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split(',');
            let kind = f.next().unwrap().to_string();
            (kind, f.map(|x| x.parse().unwrap()).collect())
        })
        .collect()
}

/// The library's run of case (b) (q = 0.1, δ = 20, from (0.1, 0, 20)) with `opts` over
/// [0, t_end], recorded: the reference the CLI's tables must reproduce.
fn library_run_b(opts: poppet::sim::SimOptions, t_end: f64) -> poppet::sim::Recorder<3> {
    use poppet::valve::{Valve, ValveParams};
    let v = Valve::new(ValveParams {
        q: 0.1,
        delta: 20.0,
        ..ValveParams::default()
    })
    .unwrap();
    let mut rec = poppet::sim::Recorder::default();
    poppet::sim::Simulator::new(&v, opts)
        .unwrap()
        .run(0.0, [0.1, 0.0, 20.0], t_end, &mut rec)
        .unwrap();
    rec
}

#[test]
fn simulate_tables_are_the_library_runs_events_bit_for_bit() {
    // Case (b) over [0, 2000]: about 30 000 events, so the tables cross many of the writer's
    // batches. Every row must be the library's event, in order, with every number reading
    // back to the same bits; with --no-maxima, the same events and no maxima table.
    use poppet::sim::{Event, SimOptions};
    let rec = library_run_b(SimOptions::at_tolerance(1e-10), 2000.0);
    let row = |e: &Event<3>| {
        let (t, y) = e.time_state();
        (e.kind().to_string(), vec![t, y[0], y[1], y[2]])
    };
    let events: Vec<_> = rec
        .events
        .iter()
        .filter(|e| !matches!(e, Event::Maximum { .. }))
        .map(row)
        .collect();
    let maxima: Vec<_> = rec
        .events
        .iter()
        .filter(|e| matches!(e, Event::Maximum { .. }))
        .map(row)
        .collect();
    let chatter: Vec<Vec<f64>> = rec
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Chatter {
                t_start,
                t_end,
                impacts,
                error,
                ..
            } => Some(vec![*t_start, *t_end, *impacts as f64, *error]),
            _ => None,
        })
        .collect();
    assert!(events.len() > 20_000 && maxima.len() > 1000 && chatter.len() > 500);
    let dir = tempfile::tempdir().unwrap();
    for no_maxima in [false, true] {
        let o = dir.path().join(format!("b{no_maxima}"));
        let mut args = vec![
            "simulate",
            "--q",
            "0.1",
            "--delta",
            "20",
            "--t-end",
            "2000",
            "--no-trajectory",
            "--no-figures",
            "--out",
            o.to_str().unwrap(),
        ];
        if no_maxima {
            args.push("--no-maxima");
        }
        succeeds(&args);
        assert_eq!(table(&o.join("events.csv")), events);
        if no_maxima {
            assert!(!o.join("maxima.csv").exists());
        } else {
            assert_eq!(table(&o.join("maxima.csv")), maxima);
        }
        // chatter.csv: t_first, t_start, t_end, impacts_summed, complete, error.
        let text = std::fs::read_to_string(o.join("chatter.csv")).unwrap();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                [1, 2, 3, 5]
                    .iter()
                    .map(|&i| f[i].parse().unwrap())
                    .collect()
            })
            .collect();
        assert_eq!(rows, chatter);
        let leftovers: Vec<_> = std::fs::read_dir(&o)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".part"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }
}

#[test]
fn simulate_trajectory_is_the_library_runs_samples_bit_for_bit() {
    // Uniform samples (dt = 0.01 over [0, 300]: 30 001 rows, many batches) and step samples
    // with the default points inside each step.
    use poppet::sim::{Sampling, SimOptions};
    let dir = tempfile::tempdir().unwrap();
    for dt in [Some(0.01), None] {
        let mut opts = SimOptions::at_tolerance(1e-10);
        opts.sampling = match dt {
            Some(dt) => Sampling::Every(dt),
            None => Sampling::Dense(Sampling::DEFAULT_POINTS_PER_STEP),
        };
        let rec = library_run_b(opts, 300.0);
        let o = dir.path().join(format!("{dt:?}"));
        let dt_text = dt.map(|d| d.to_string());
        let mut args = vec![
            "simulate",
            "--q",
            "0.1",
            "--delta",
            "20",
            "--t-end",
            "300",
            "--no-figures",
            "--out",
            o.to_str().unwrap(),
        ];
        if let Some(d) = &dt_text {
            args.extend(["--dt", d]);
        }
        succeeds(&args);
        let text = std::fs::read_to_string(o.join("trajectory.csv")).unwrap();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        let want: Vec<Vec<f64>> = rec
            .samples
            .iter()
            .map(|(t, y)| vec![*t, y[0], y[1], y[2]])
            .collect();
        assert!(want.len() > 8 * 1024, "{}", want.len());
        assert_eq!(rows, want);
    }
}

/// Map points whose runs fail (a discharge coefficient 1 - y1 that turns negative as the valve
/// opens wide: the pressure leaves its domain) are an error unless allowed: the count in one
/// line naming the first failure, every failed row marked `failed` with all its columns (with
/// and without the probe), and the count in the JSON summary, a resumed run's too.
#[test]
fn failed_map_points_are_an_error_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    for probe in [false, true] {
        let out = dir.path().join(format!("map-{probe}"));
        let o = out.to_str().unwrap();
        let mut args = vec![
            "map",
            "--discharge=-1,0",
            "--q",
            "0.05:12:6",
            "--delta",
            "1:20:6",
            "--quiet",
            "--no-figures",
            "--out",
            o,
        ];
        if probe {
            args.push("--probe");
        }
        let run = poppet(&args);
        assert_eq!(run.status.code(), Some(2), "probe {probe}");
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        let csv = std::fs::read_to_string(out.join("map.csv")).unwrap();
        let mut lines = csv.lines();
        let columns = lines.next().unwrap().split(',').count();
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), 36);
        assert!(rows.iter().all(|r| r.len() == columns), "probe {probe}");
        let failed = rows.iter().filter(|r| r[3] == "failed").count();
        assert!(failed > 0 && failed < 36, "probe {probe}: {failed} failed");
        assert!(
            err.contains(&format!("{failed} of 36 map points failed, first point ")),
            "{err}"
        );
        args.extend(["--allow-missing", "--json"]);
        let s = json_of(&args);
        assert_eq!(s["computed"], 0, "resumed");
        assert_eq!(s["failed"], failed as u64);
    }
    // With no failed point, no error.
    let out = dir.path().join("fine");
    succeeds(&[
        "map",
        "--q",
        "1:3:3",
        "--delta",
        "8:10:3",
        "--quiet",
        "--no-figures",
        "--out",
        out.to_str().unwrap(),
    ]);
}

/// Two map runs of one study into one folder, the second started at several offsets while the
/// first runs: one is refused with one line, and the map is complete; a lock left by a killed
/// run is taken over.
#[test]
fn a_folder_holds_one_map_run_at_a_time() {
    use std::process::Stdio;
    let args = [
        "map",
        "--q",
        "0.1:10:60",
        "--delta",
        "1:20:60",
        "--probe",
        "--quiet",
        "--no-figures",
    ];
    for (k, offset_ms) in [0u64, 150, 400].into_iter().enumerate() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(format!("m{k}"));
        let spawn = || {
            Command::new(env!("CARGO_BIN_EXE_poppet"))
                .args(args)
                .args(["--out", out.to_str().unwrap()])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let a = spawn();
        std::thread::sleep(std::time::Duration::from_millis(offset_ms));
        let b = spawn();
        let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let refused: Vec<&Output> = [&a, &b]
            .into_iter()
            .filter(|o| !o.status.success())
            .collect();
        // The map takes over a second: the second run starts while the first holds the folder.
        assert_eq!(refused.len(), 1, "offset {offset_ms} ms");
        for r in &refused {
            assert_eq!(r.status.code(), Some(2));
            let e = String::from_utf8_lossy(&r.stderr);
            assert!(e.contains("in use by another poppet run"), "{e}");
            assert_eq!(e.trim().lines().count(), 1, "{e}");
        }
        let csv = std::fs::read_to_string(out.join("map.csv")).unwrap();
        let rows: Vec<usize> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(rows, (0..3600).collect::<Vec<_>>(), "offset {offset_ms} ms");
        assert!(
            !out.join(".poppet-lock").exists(),
            "the lock is left behind"
        );
    }
    // A lock whose process has ended (a killed run) does not hold the folder.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stale");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(".poppet-lock"), "4194304999").unwrap();
    succeeds(&[
        "map",
        "--q",
        "0.1:10:4",
        "--delta",
        "1:20:4",
        "--quiet",
        "--no-figures",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!out.join(".poppet-lock").exists());
}

/// Input files are bounded: a valve or study file that never ends (`/dev/zero`) is refused
/// in one line, as is one a byte over the limit; one at the limit is read.
#[test]
fn input_files_have_a_size_limit() {
    #[cfg(target_os = "linux")]
    for args in [
        vec!["check", "/dev/zero"],
        vec!["run", "/dev/zero"],
        vec![
            "simulate",
            "--valve",
            "/dev/zero",
            "--out",
            "/nonexistent/x",
        ],
        vec!["units", "/dev/zero"],
    ] {
        let t = std::time::Instant::now();
        fails_cleanly(&args, "is larger than 1024 KiB");
        assert!(t.elapsed().as_secs_f64() < 5.0, "{args:?}");
    }
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let valve = std::fs::read_to_string(root.join("examples/hand-valve.toml")).unwrap();
    let limit = 1usize << 20;
    let padded = |n: usize| {
        let mut t = valve.clone();
        if !t.ends_with('\n') {
            t.push('\n');
        }
        t.push('#');
        while t.len() < n - 1 {
            t.push('x');
        }
        t.push('\n');
        assert_eq!(t.len(), n);
        t
    };
    let at = dir.path().join("at.toml");
    std::fs::write(&at, padded(limit)).unwrap();
    succeeds(&["units", at.to_str().unwrap()]);
    let over = dir.path().join("over.toml");
    std::fs::write(&over, padded(limit + 1)).unwrap();
    fails_cleanly(
        &["units", over.to_str().unwrap()],
        "is larger than 1024 KiB",
    );
}

/// Merge validates every row's values: a shard row with a class poppet does not name, a NaN
/// amplitude, a negative count or a coexistence mark that is not true or false is refused
/// with one line naming the file and the row; the untouched shards merge.
#[test]
fn merge_refuses_rows_poppet_did_not_write() {
    let dir = tempfile::tempdir().unwrap();
    let shard = |i: usize| dir.path().join(format!("sh{i}"));
    for i in 0..2 {
        let spec = format!("{i}/2");
        succeeds(&[
            "map",
            "--q",
            "1:9:4",
            "--delta",
            "5:15:3",
            "--probe",
            "--shard",
            &spec,
            "--quiet",
            "--no-figures",
            "--out",
            shard(i).to_str().unwrap(),
        ]);
    }
    let merge = |out: &str| {
        poppet(&[
            "merge",
            shard(0).to_str().unwrap(),
            shard(1).to_str().unwrap(),
            "--no-figures",
            "--out",
            dir.path().join(out).to_str().unwrap(),
        ])
    };
    assert!(merge("good").status.success());
    let csv = shard(1).join("map.csv");
    let original = std::fs::read_to_string(&csv).unwrap();
    // Columns: index, q, delta, class, period, amplitude, velocity, impacts, sticks, near, mark.
    for (k, (col, value, needle)) in [
        (3, "invented", "unknown class"),
        (5, "NaN", "not a finite number"),
        (7, "-3", "not a count"),
        (9, "nowhere", "unknown class"),
        (10, "maybe", "true or false"),
    ]
    .into_iter()
    .enumerate()
    {
        let mut lines: Vec<String> = original.lines().map(String::from).collect();
        let mut cols: Vec<String> = lines[1].split(',').map(String::from).collect();
        cols[col] = value.to_string();
        lines[1] = cols.join(",");
        std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
        let out = merge(&format!("bad{k}"));
        assert_eq!(out.status.code(), Some(2), "{value}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains(needle) && e.contains("sh1"), "{value}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
    }
    std::fs::write(&csv, &original).unwrap();
    assert!(merge("again").status.success());
}

/// A check or a diagram leaves no file of an earlier run that it does not write itself; a
/// check whose flow range ends below the Hopf search's usual floor (10⁻³) still runs.
#[test]
fn checks_and_diagrams_leave_no_stale_files_and_tiny_flows_check() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let oil = root.join("examples/oil-valve.toml");
    let out = dir.path().join("check");
    let o = out.to_str().unwrap();
    succeeds(&[
        "check",
        oil.to_str().unwrap(),
        "--points",
        "6",
        "--lift-limit",
        "0.5",
        "--quiet",
        "--out",
        o,
    ]);
    assert!(out.join("points-limited.csv").exists());
    succeeds(&[
        "check",
        oil.to_str().unwrap(),
        "--points",
        "6",
        "--quiet",
        "--out",
        o,
    ]);
    for f in [
        "points-limited.csv",
        "check-limited.png",
        "check-limited.svg",
    ] {
        assert!(!out.join(f).exists(), "{f} of the earlier check is left");
    }
    let out = dir.path().join("diagram");
    let o = out.to_str().unwrap();
    succeeds(&[
        "diagram", "--delta", "10", "--n", "16", "--quiet", "--out", o,
    ]);
    assert!(out.join("doubled.csv").exists());
    succeeds(&[
        "diagram",
        "--delta",
        "12",
        "--n",
        "16",
        "--no-switch",
        "--quiet",
        "--out",
        o,
    ]);
    assert!(
        !out.join("doubled.csv").exists(),
        "the δ = 10 doubled branch is left"
    );
    for v in ["oil-valve", "water-valve", "hand-valve"] {
        let f = root.join(format!("examples/{v}.toml"));
        for flow in ["0.001 l/min", "0.002 l/min"] {
            let o = dir.path().join(format!("tiny-{v}-{flow}"));
            let j = json_of(&[
                "check",
                f.to_str().unwrap(),
                "--flow",
                flow,
                "--points",
                "6",
                "--quiet",
                "--json",
                "--out",
                o.to_str().unwrap(),
            ]);
            assert!(
                j["failures"].as_array().unwrap().is_empty(),
                "{v} at {flow}: {j}"
            );
        }
    }
}

/// `units --to-physical` and back keeps every dimensionless parameter of every example valve,
/// the lift stop, its restitution and a lift shape included (one given to the hand valve).
#[test]
fn units_to_physical_and_back_keeps_the_stop_and_the_shape() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.to_string_lossy().ends_with("valve.toml")
                || p.to_string_lossy().ends_with("lift.toml")
        })
        .collect();
    files.sort();
    let shaped = dir.path().join("shaped.toml");
    let hand = std::fs::read_to_string(root.join("hand-valve-lift.toml")).unwrap();
    std::fs::write(
        &shaped,
        format!("{hand}\n[seat.lift_dependence]\nlift_unit = \"mm\"\narea = [0.5, 0.0]\ndischarge = [-0.1, 0.0]\n"),
    )
    .unwrap();
    files.push(shaped);
    assert!(files.len() >= 7, "{files:?}");
    for f in &files {
        let f = f.to_str().unwrap();
        let before = json_of(&["units", f]);
        let text = String::from_utf8(succeeds(&["units", f, "--to-physical"]).stdout).unwrap();
        let back = dir.path().join("back.toml");
        std::fs::write(&back, text).unwrap();
        let after = json_of(&["units", back.to_str().unwrap()]);
        let (a, b) = (&before["dimensionless"], &after["dimensionless"]);
        for key in ["kappa", "delta", "beta", "q", "r", "lift_max", "r_stop"] {
            match (a[key].as_f64(), b[key].as_f64()) {
                (Some(x), Some(y)) => {
                    assert!((x - y).abs() <= 1e-12 * x.abs(), "{f}: {key} {x} vs {y}")
                }
                _ => assert_eq!(a[key], b[key], "{f}: {key}"),
            }
        }
        for part in ["area", "discharge"] {
            let (x, y) = (&a["shape"][part], &b["shape"][part]);
            if x.is_null() {
                assert!(y.is_null(), "{f}: {part}");
                continue;
            }
            for i in 0..2 {
                let (x, y) = (x[i].as_f64().unwrap(), y[i].as_f64().unwrap());
                assert!(
                    (x - y).abs() <= 1e-12 * x.abs().max(1e-300),
                    "{f}: {part} {x} vs {y}"
                );
            }
        }
        if f.ends_with("lift.toml") {
            assert!(a["lift_max"].as_f64().is_some(), "{f}: no stop read");
        }
    }
}
