//! Units, study files and the reproduction report, end to end through the binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn poppet_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_poppet"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn err(out: &Output) -> String {
    assert_eq!(out.status.code(), Some(2), "should fail with exit code 2");
    let e = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!e.contains("panicked"), "{e}");
    e
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[test]
fn units_converts_the_hand_computed_valve_both_ways() {
    let r = root();
    let out = ok(&poppet_in(&r, &["units", "examples/hand-valve.toml"]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let d = &v["dimensionless"];
    for (k, want) in [
        ("kappa", 1.25),
        ("delta", 10.0),
        ("beta", 20.0),
        ("q", 2.0),
        ("r", 0.8),
    ] {
        assert!(close(d[k].as_f64().unwrap(), want, 1e-12), "{k}: {}", d[k]);
    }
    let sc = &v["physical"]["scales"];
    assert!(close(sc["lift_mm"].as_f64().unwrap(), 1.0, 1e-12));
    assert!(close(sc["pressure_bar"].as_f64().unwrap(), 0.4, 1e-12));
    assert!(close(sc["flow_l_per_min"].as_f64().unwrap(), 12.0, 1e-12));
    assert!(close(sc["time_ms"].as_f64().unwrap(), 1.0, 1e-12));
    // Back to a physical valve at q = 1 (12 l/min), and forward again.
    let text = ok(&poppet_in(
        &r,
        &[
            "units",
            "examples/hand-valve.toml",
            "--to-physical",
            "--q",
            "1",
            "--delta",
            "15",
        ],
    ));
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("back.toml");
    std::fs::write(&f, text).unwrap();
    let out = ok(&poppet_in(&r, &["units", f.to_str().unwrap()]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(close(v["dimensionless"]["q"].as_f64().unwrap(), 1.0, 1e-12));
    assert!(close(
        v["dimensionless"]["delta"].as_f64().unwrap(),
        15.0,
        1e-12
    ));
    assert!(close(
        v["physical"]["pump_flow_l_per_min"].as_f64().unwrap(),
        12.0,
        1e-12
    ));
    assert!(close(
        v["physical"]["set_pressure_bar"].as_f64().unwrap(),
        6.0,
        1e-12
    ));
}

#[test]
fn a_valve_file_adds_physical_units_to_the_summary() {
    // The hand valve is the reference point with X = 1 mm, P = 0.4 bar, X ω0 = 1 m/s, 1/ω0 = 1 ms.
    let r = root();
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("sim");
    let out = ok(&poppet_in(
        &r,
        &[
            "simulate",
            "--valve",
            "examples/hand-valve.toml",
            "--t-end",
            "20",
            "--no-figures",
            "--out",
            o.to_str().unwrap(),
            "--json",
        ],
    ));
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(close(v["parameters"]["q"].as_f64().unwrap(), 2.0, 1e-12));
    let y = v["y_end"].as_array().unwrap();
    let ph = &v["physical"];
    assert!(close(ph["duration_s"].as_f64().unwrap(), 0.020, 1e-12));
    let end = &ph["end_state"];
    assert!(close(
        end["lift_mm"].as_f64().unwrap(),
        y[0].as_f64().unwrap(),
        1e-12
    ));
    assert!(close(
        end["velocity_m_per_s"].as_f64().unwrap(),
        y[1].as_f64().unwrap(),
        1e-12
    ));
    assert!(close(
        end["pressure_bar"].as_f64().unwrap(),
        0.4 * y[2].as_f64().unwrap(),
        1e-12
    ));
    // The same run without the file has the same dimensionless result.
    let out2 = ok(&poppet_in(
        &r,
        &[
            "simulate",
            "--t-end",
            "20",
            "--no-figures",
            "--out",
            o.to_str().unwrap(),
            "--json",
        ],
    ));
    let w: serde_json::Value = serde_json::from_str(out2.trim()).unwrap();
    assert!(w.get("physical").is_none());
    for i in 0..3 {
        let (a, b) = (y[i].as_f64().unwrap(), w["y_end"][i].as_f64().unwrap());
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    // The Hopf point in physical units: the frequency is ω · 1000/(2π) Hz.
    let out = ok(&poppet_in(
        &r,
        &["hopf", "--valve", "examples/hand-valve.toml", "--json"],
    ));
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let p = &v["points"][0];
    let ph = &v["physical"]["points"][0];
    let hz = p["omega"].as_f64().unwrap() * 1000.0 / (2.0 * std::f64::consts::PI);
    assert!(close(ph["frequency_hz"].as_f64().unwrap(), hz, 1e-12));
    assert!(close(
        ph["flow_l_per_min"].as_f64().unwrap(),
        12.0 * p["q"].as_f64().unwrap(),
        1e-12
    ));
}

#[test]
fn bad_valve_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root().join("examples/hand-valve.toml")).unwrap();
    let cases = [
        (
            base.replace("mass = \"10 g\"", "mass = \"10 mm\""),
            "not a unit of mass",
        ),
        (base.replace("mass = \"10 g\"", "mass = 10"), "has no unit"),
        (
            base.replace("restitution = 0.8", "restitution = 1.2"),
            "restitution",
        ),
        (
            base.replace("[pump]", "[pump]\npressure = \"3 bar\""),
            "unknown field `pressure`",
        ),
        // Values whose scales overflow are named in the file's terms, not as a NaN parameter.
        (
            base.replace("spring_rate = \"10 N/mm\"", "spring_rate = \"1e300 N/mm\""),
            "too far apart",
        ),
        // The lift scale is fixed once.
        (
            base.replace("beta = 20", "beta = 20\nlift = \"1 mm\""),
            "give beta or lift, not both",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let f = dir.path().join(format!("v{i}.toml"));
        std::fs::write(&f, text).unwrap();
        let e = err(&poppet_in(dir.path(), &["units", f.to_str().unwrap()]));
        assert!(e.contains(needle), "case {i}: {e}");
        assert!(!e.contains("NaN"), "case {i}: {e}");
        let e = err(&poppet_in(
            dir.path(),
            &["equilibrium", "--valve", f.to_str().unwrap()],
        ));
        assert!(e.contains(needle), "case {i}: {e}");
    }
    let e = err(&poppet_in(dir.path(), &["units", "no-such-file.toml"]));
    assert!(e.contains("cannot read"), "{e}");
}

fn copy_examples(to: &Path) {
    let ex = to.join("examples");
    std::fs::create_dir_all(&ex).unwrap();
    for entry in std::fs::read_dir(root().join("examples")).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, ex.join(p.file_name().unwrap())).unwrap();
    }
}

#[test]
fn every_study_in_the_readme_parses_and_runs() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let studies: Vec<&str> = readme
        .split_whitespace()
        .map(|w| w.trim_matches(|c| matches!(c, '`' | '(' | ')' | ',' | '.' | ':')))
        .collect::<Vec<_>>()
        .windows(3)
        .filter(|w| w[0] == "poppet" && w[1] == "run" && w[2].ends_with(".toml"))
        .map(|w| w[2].trim_matches('`'))
        .collect();
    assert!(studies.len() >= 2, "README shows study files: {studies:?}");
    let dir = tempfile::tempdir().unwrap();
    copy_examples(dir.path());
    for s in studies {
        let out = poppet_in(dir.path(), &["run", s]);
        ok(&out);
    }
    // The runs wrote their folders under the study's `out`.
    assert!(dir.path().join("out/study/chatter/summary.json").exists());
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/oil-valve/at-10-l-min/summary.json"))
            .unwrap(),
    )
    .unwrap();
    assert!(close(
        s["physical"]["pump_flow_l_per_min"].as_f64().unwrap(),
        10.0,
        1e-12
    ));
}

#[test]
fn study_errors_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "[[run]]\ncommand = \"simulate\"\nq = 0.1\nbogus = 3\n",
            "4:1",
            "unknown key `bogus`",
        ),
        (
            "[[run]]\ncommand = \"simulate\"\nr = 1.5\n",
            "3:5",
            "restitution",
        ),
        (
            "[[run]]\ncommand = \"simulate\"\nt_end = \"x\"\n",
            "3:9",
            "invalid value",
        ),
        (
            "[[run]]\ncommand = \"simulat\"\n",
            "2:11",
            "unknown command",
        ),
        ("[[run]]\nq = 1\n", "1:1", "no `command`"),
        ("[study]\nnme = 1\n", "s5.toml:2:1", "unknown field"),
        (
            "[[run]]\ncommand = \"simulate\"\nno_figures = 2\n",
            "3:14",
            "switch",
        ),
        ("# nothing\n", "", "no [[run]]"),
    ];
    for (i, (text, at, needle)) in cases.iter().enumerate() {
        let f = dir.path().join(format!("s{i}.toml"));
        std::fs::write(&f, text).unwrap();
        let out = poppet_in(dir.path(), &["run", f.to_str().unwrap()]);
        let e = err(&out);
        assert!(e.contains(needle) && e.contains(at), "case {i}: {e}");
    }
    // A run-time error is located too, and nothing ran before the check.
    let f = dir.path().join("late.toml");
    std::fs::write(
        &f,
        "[[run]]\ncommand = \"simulate\"\nt_end = 5\nno_figures = true\nout = \"a\"\n\n[[run]]\ncommand = \"simulate\"\nbad = 1\n",
    )
    .unwrap();
    let e = err(&poppet_in(dir.path(), &["run", f.to_str().unwrap()]));
    assert!(e.contains(":9:1:"), "{e}");
    assert!(
        !dir.path().join("a").exists(),
        "no run starts before every run is checked"
    );
}

#[test]
fn reproduce_quick_writes_every_figure_and_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    ok(&poppet_in(
        dir.path(),
        &[
            "reproduce",
            "--quick",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
    ));
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let mut figures = vec![
        "equilibria/hopf-curve/hopf_curve.svg".to_string(),
        "diagram/diagram.svg".into(),
        "chart/chart.svg".into(),
        "geometry/preimages/preimages.svg".into(),
        "geometry/basins/basins.svg".into(),
    ];
    for r in [
        "equilibrium",
        "smooth-cycle",
        "period-1",
        "period-2",
        "chatter",
    ] {
        figures.push(format!("regimes/{r}/timeseries.svg"));
        figures.push(format!("regimes/{r}/phase.svg"));
    }
    for f in &figures {
        assert!(out.join(f).exists(), "{f} missing");
        assert!(
            out.join(f.replace(".svg", ".png")).exists(),
            "{f} PNG missing"
        );
        assert!(
            html.contains(&format!("data-file=\"{f}\"")),
            "the report does not show {f}"
        );
    }
    // Each figure once: inlined when small, its PNG embedded when large, so that the page
    // copied alone shows every figure (no image refers to a file beside it).
    let large = figures
        .iter()
        .filter(|f| std::fs::metadata(out.join(f)).unwrap().len() > 120_000)
        .count();
    assert_eq!(html.matches("<svg").count(), figures.len() - large);
    assert_eq!(html.matches("<img ").count(), large);
    assert_eq!(
        html.matches("<img src=\"data:image/png;base64,").count(),
        large
    );
    assert_eq!(
        html.matches("src=\"").count(),
        html.matches("src=\"data:").count(),
        "an image refers to a file beside the page"
    );
    assert!(html.len() < 8_000_000, "the page is {} bytes", html.len());
    assert!(!html.contains("class=\"fail\""), "a part failed");
    assert!(
        !html.contains("src=\"http") && !html.contains("href=\"http"),
        "self-contained"
    );
    for part in [
        "regimes",
        "equilibria",
        "diagram",
        "chart",
        "geometry",
        "points",
    ] {
        assert!(html.contains(&format!("<section id=\"{part}\">")), "{part}");
    }
    assert!(html.contains(env!("CARGO_PKG_VERSION")));
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(rep["failures"].as_array().unwrap().len(), 0);
    assert_eq!(rep["parts"].as_array().unwrap().len(), 6);
}
