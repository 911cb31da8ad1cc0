//! `poppet units`: a physical valve file to its dimensionless parameters and scales, or back
//! (`--to-physical`).

use crate::error::{CliError, CliResult};
use crate::physical::scales_json;
use crate::valve_args::load_physical;
use clap::Args;
use poppet::valve::ValveParams;
use serde_json::json;
use std::path::PathBuf;

/// Flags of `poppet units`.
#[derive(Args, Debug, Clone)]
pub struct UnitsArgs {
    /// The physical valve file (TOML with units).
    pub file: PathBuf,
    /// Convert back: print the physical valve (TOML) that has these dimensionless parameters,
    /// keeping the file's mass, spring, seat, fluid and lift scale. Give any of --q, --delta,
    /// --kappa, --beta, --r; the others keep the file's values.
    #[arg(long)]
    pub to_physical: bool,
    /// Dimensionless q for --to-physical.
    #[arg(long, allow_negative_numbers = true)]
    pub q: Option<f64>,
    /// Dimensionless δ for --to-physical.
    #[arg(long, allow_negative_numbers = true)]
    pub delta: Option<f64>,
    /// Dimensionless κ for --to-physical.
    #[arg(long, allow_negative_numbers = true)]
    pub kappa: Option<f64>,
    /// Dimensionless β for --to-physical.
    #[arg(long, allow_negative_numbers = true)]
    pub beta: Option<f64>,
    /// Restitution r for --to-physical.
    #[arg(long, allow_negative_numbers = true)]
    pub r: Option<f64>,
}

/// Checks the valve file and the target parameters, without printing.
pub fn check(a: &UnitsArgs) -> CliResult<()> {
    let v = load_physical(&a.file)?;
    let (p, _) = v.dimensionless()?;
    if a.to_physical {
        target(a, &p)?;
    }
    Ok(())
}

/// The file's dimensionless parameters with the flags' changes: the lift stop, its
/// restitution and the lift shape kept as the file gives them.
fn target(a: &UnitsArgs, p: &ValveParams) -> CliResult<ValveParams> {
    let t = ValveParams {
        kappa: a.kappa.unwrap_or(p.kappa),
        delta: a.delta.unwrap_or(p.delta),
        beta: a.beta.unwrap_or(p.beta),
        q: a.q.unwrap_or(p.q),
        r: a.r.unwrap_or(p.r),
        ..*p
    };
    t.validate()?;
    Ok(t)
}

/// Runs `poppet units`.
pub fn run(a: &UnitsArgs) -> CliResult<()> {
    let v = load_physical(&a.file)?;
    let (p, sc) = v.dimensionless()?;
    if a.to_physical {
        let target = target(a, &p)?;
        let w = v.with_dimensionless(&target)?;
        let text = toml::to_string(&w).map_err(|e| CliError(format!("toml: {e}")))?;
        println!(
            "# physical valve with κ = {}, δ = {}, β = {}, q = {}, r = {}",
            target.kappa, target.delta, target.beta, target.q, target.r
        );
        print!("{text}");
        return Ok(());
    } else if a.q.is_some()
        || a.delta.is_some()
        || a.kappa.is_some()
        || a.beta.is_some()
        || a.r.is_some()
    {
        return Err(CliError(
            "--q, --delta, --kappa, --beta and --r are for --to-physical".into(),
        ));
    }
    let out = json!({
        "dimensionless": {"kappa": p.kappa, "delta": p.delta, "beta": p.beta, "q": p.q, "r": p.r,
                          "lift_max": p.lift_max, "r_stop": p.r_stop,
                          "shape": p.shape},
        "physical": scales_json(&v, &sc),
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
