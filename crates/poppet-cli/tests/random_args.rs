//! Random argument vectors never crash or hang the binary: each case is a command with a few
//! of its flags set to values drawn from a pool of edge cases (negative, zero, huge, NaN,
//! infinite, malformed, empty axes) and ordinary ones. Every run must end within its time
//! bound with exit code 0 or 2, and an error must be one line without a panic.

use proptest::prelude::*;
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Commands and the flags the cases draw from (the long-running `serve`, `bench` and
/// `reproduce` are left out: they run until stopped or for minutes by design).
const COMMANDS: &[(&str, &[&str])] = &[
    (
        "simulate",
        &[
            "--q",
            "--delta",
            "--beta",
            "--r",
            "--kappa",
            "--y0",
            "--t-end",
            "--dt",
            "--rtol",
            "--max-step",
            "--max-steps",
        ],
    ),
    (
        "equilibrium",
        &["--q", "--delta", "--beta", "--param", "--to"],
    ),
    ("hopf", &["--delta", "--q-min", "--q-max"]),
    (
        "hopf-curve",
        &["--delta-min", "--delta-max", "--q-max", "--beta"],
    ),
    (
        "orbit",
        &["--q", "--delta", "--y0", "--transient", "--window"],
    ),
    (
        "continue",
        &[
            "--q",
            "--delta",
            "--param",
            "--to",
            "--from",
            "--stop-at",
            "--tol",
        ],
    ),
    (
        "curve",
        &[
            "--delta",
            "--delta-min",
            "--delta-max",
            "--direction",
            "--from",
            "--tol",
        ],
    ),
    (
        "sweep",
        &[
            "--param",
            "--from",
            "--to",
            "--n",
            "--transient",
            "--window",
            "--y0",
            "--tol",
        ],
    ),
    (
        "map",
        &[
            "--q",
            "--delta",
            "--kappa",
            "--beta",
            "--r",
            "--shard",
            "--transient",
            "--window",
            "--tol",
        ],
    ),
    (
        "preimages",
        &["--k", "--samples", "--y3-max", "--section", "--delta"],
    ),
    (
        "basins",
        &["--y2", "--y3", "--preimages", "--tol", "--delta"],
    ),
    ("chart", &["--n", "--q-range", "--delta-range"]),
    ("units", &["--q", "--delta"]),
];

/// Values: edge cases and a few ordinary ones (counts stay small, so a valid case is quick).
const VALUES: &[&str] = &[
    "-1",
    "0",
    "1",
    "2",
    "3",
    "10",
    "0.5",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "abc",
    "",
    "1:2:0",
    "0:1:3",
    "1:1:3",
    "-1:-0.5:3",
    "0.1,0,10",
    "1e6,0,10",
    "q",
    "delta",
    "r",
    "hopf",
    "orbit",
    "up",
    "sideways",
    "0/2",
    "3/2",
    "fold",
    "9223372036854775807",
];

/// Runs the binary with `args` for at most `limit`; `None` if it had to be killed.
fn run_bounded(args: &[String], limit: Duration) -> Option<(Option<i32>, String)> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_poppet"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                let _ = e.read_to_string(&mut err);
            }
            return Some((status.code(), err));
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_arguments_end_cleanly(
        cmd in 0..COMMANDS.len(),
        picks in proptest::collection::vec((0usize..16, 0..VALUES.len()), 0..4),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let (name, flags) = COMMANDS[cmd];
        let mut args: Vec<String> = vec![name.to_string()];
        if name == "curve" {
            args.push("grazing".into());
        }
        if name == "units" {
            args.push(dir.path().join("none.toml").to_string_lossy().into_owned());
        }
        for (f, v) in &picks {
            args.push(flags[f % flags.len()].to_string());
            args.push(VALUES[*v].to_string());
        }
        if name != "units" {
            args.push("--out".into());
            args.push(dir.path().join("out").to_string_lossy().into_owned());
        }
        if !["units", "equilibrium", "hopf", "orbit"].contains(&name) {
            args.push("--no-figures".into());
        }
        let r = run_bounded(&args, Duration::from_secs(60));
        let Some((code, err)) = r else {
            return Err(TestCaseError::fail(format!("{args:?} did not end within 60 s")));
        };
        prop_assert!(matches!(code, Some(0) | Some(2)), "{args:?}: exit {code:?}, stderr {err}");
        prop_assert!(!err.contains("panicked") && !err.contains("internal error"), "{args:?}: {err}");
        if code == Some(2) {
            prop_assert_eq!(err.trim().lines().count(), 1, "{:?}: {}", args, err);
        }
    }
}
