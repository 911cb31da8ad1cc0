//! `poppet equilibrium`: the valve's equilibrium with its eigenvalues, or its branch in one
//! parameter (CSV) with located special points.

use crate::error::{CliError, CliResult};
use crate::output::{prepare_dir, Table};
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::equilibria::{self, analyse};
use poppet::model::{Parameters, VectorField};
use poppet::valve::studies::{EquilibriumBranch, EquilibriumBranchStudy};
use serde_json::json;
use std::path::PathBuf;

/// Flags of `poppet equilibrium`.
#[derive(Args, Debug, Clone)]
pub struct EquilibriumArgs {
    /// Valve parameters.
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Continue the equilibrium in this parameter (q, delta, kappa, beta, r) up to --to.
    #[arg(long)]
    pub param: Option<String>,
    /// End value of the continued parameter.
    #[arg(long, allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// Output folder for the branch (equilibria.csv, summary.json).
    #[arg(long, default_value = "out/equilibrium")]
    pub out: PathBuf,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn eig_json(ev: &[[f64; 2]]) -> serde_json::Value {
    json!(ev.iter().map(|z| json!([z[0], z[1]])).collect::<Vec<_>>())
}

/// Runs `poppet equilibrium`.
pub fn run(a: &EquilibriumArgs) -> CliResult<()> {
    execute(a, true).map(|_| ())
}

/// Checks the flags (and, for a branch, the output folder), without computing.
pub fn check(a: &EquilibriumArgs) -> CliResult<()> {
    let valve = a.valve.valve()?;
    if branch_plan(a, &valve)?.is_some() {
        crate::output::check_writable(&a.out)?;
    }
    Ok(())
}

/// For a branch: the parameter, its start and end values, checked.
fn branch_plan(
    a: &EquilibriumArgs,
    valve: &poppet::valve::Valve,
) -> CliResult<Option<(String, f64, f64)>> {
    let Some(param) = &a.param else {
        if a.to.is_some() {
            return Err(CliError(
                "--to needs --param (the parameter the branch runs in)".into(),
            ));
        }
        return Ok(None);
    };
    let to =
        a.to.ok_or_else(|| CliError("--param needs --to (the end value of the parameter)".into()))?;
    if !to.is_finite() {
        return Err(CliError(format!("--to {to} must be finite")));
    }
    let from = valve.param(param)?;
    // The end of the branch must be a valid valve too, and differ from the start.
    valve.with_param(param, to)?;
    if to == from {
        return Err(CliError(format!(
            "--to {to}: the branch would be empty ({param} is already {from})"
        )));
    }
    Ok(Some((param.clone(), from, to)))
}

/// Writes a computed equilibrium branch into `out` (`equilibria.csv`) and returns its summary
/// (without the physical block).
pub fn write_branch(
    out: &std::path::Path,
    valve: &poppet::valve::Valve,
    study: &EquilibriumBranchStudy,
    branch: &EquilibriumBranch,
) -> CliResult<serde_json::Value> {
    let param: &str = &study.param;
    prepare_dir(out)?;
    let mut t = Table::create(
        &out.join("equilibria.csv"),
        &[
            param, "y1", "y2", "y3", "re1", "im1", "re2", "im2", "re3", "im3", "stable", "label",
        ],
    )?;
    let mut special = Vec::new();
    for p in &branch.points {
        let mut row = vec![
            p.value.to_string(),
            p.y[0].to_string(),
            p.y[1].to_string(),
            p.y[2].to_string(),
        ];
        for z in &p.eigenvalues {
            row.push(z[0].to_string());
            row.push(z[1].to_string());
        }
        row.push(p.stable.to_string());
        row.push(p.label.map(|l| l.to_string()).unwrap_or_default());
        t.row(row)?;
        if let Some(l) = &p.label {
            special.push(
                json!({"kind": l, param: p.value, "y": p.y, "eigenvalues": eig_json(&p.eigenvalues)}),
            );
        }
    }
    t.finish()?;
    Ok(json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": valve.param_list().into_iter().collect::<std::collections::BTreeMap<_, _>>(),
        "param": param, "from": branch.from, "to": study.to, "points": branch.points.len(),
        "special": special, "stop": branch.stop, "settings": branch.settings,
    }))
}

/// Computes and writes the results into `--out`, printing only when `print`; returns the summary.
pub fn execute(a: &EquilibriumArgs, print: bool) -> CliResult<serde_json::Value> {
    let valve = a.valve.valve()?;
    let plan = branch_plan(a, &valve)?;
    let Some((param, _, to)) = plan else {
        let guess = valve
            .equilibrium_guess()
            .unwrap_or([0.0, 0.0, valve.p.delta]);
        let y = equilibria::find(&valve, &guess)?;
        let e = analyse(&valve, &y);
        let mut v = json!({
            "parameters": valve.param_list().into_iter().collect::<std::collections::BTreeMap<_, _>>(),
            "y": e.y, "eigenvalues": eig_json(&e.eigenvalues), "stable": e.stable,
        });
        crate::physical::attach(&mut v, &a.valve, |u| {
            json!({
                "lift_mm": u.mm(y[0]), "pressure_bar": u.bar(y[2]),
                "eigenvalues_per_s": e.eigenvalues.iter().map(|z| json!([z[0] / u.s(1.0), z[1] / u.s(1.0)])).collect::<Vec<_>>(),
                "oscillation_hz": e.eigenvalues.iter().map(|z| u.hz(z[1].abs())).fold(0.0, f64::max),
            })
        })?;
        if print && a.json {
            println!("{v}");
        } else if print {
            if let Some(ph) = v.get("physical") {
                println!(
                    "equilibrium lift {:.6} mm, pressure {:.6} bar (valve file)",
                    ph["lift_mm"], ph["pressure_bar"]
                );
            }
            println!("equilibrium y = ({:.12}, {:.3e}, {:.12})", y[0], y[1], y[2]);
            for z in &e.eigenvalues {
                println!("  eigenvalue {:+.9} {:+.9}i", z[0], z[1]);
            }
            println!("  {}", if e.stable { "stable" } else { "unstable" });
        }
        return Ok(v);
    };
    let study = EquilibriumBranchStudy {
        param: param.clone(),
        to,
    };
    let branch = study.compute(&valve, &poppet::study::Quiet)?;
    let mut summary = write_branch(&a.out, &valve, &study, &branch)?;
    let special: Vec<serde_json::Value> =
        summary["special"].as_array().cloned().unwrap_or_default();
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if print && a.json {
        println!("{summary}");
    } else if print {
        println!(
            "{} points written to {}",
            branch.points.len(),
            a.out.join("equilibria.csv").display()
        );
        for s in &special {
            println!("  {s}");
        }
    }
    Ok(summary)
}
